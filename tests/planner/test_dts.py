"""Dynamic Tree Search with the conflict-driven TaskGraph: the paper's example, every generated
problem, problems from another distribution, and infeasible problems."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from dlgp_interfaces.actions import BlockTarget, TableTarget
from dlgp_interfaces.problem import load_problem, parse_problem
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.generators import generate
from dlgp_planner.grasps import hand_violations
from dlgp_planner.state import WorldState
from dlgp_planner.validate import validate_plan
from support.problems import problem_document


def test_fig3_gives_the_papers_skeleton(fig3_path: Path) -> None:
    """B on C, target tower C-B-A: move B aside (#p2), C to the base (#p3), then B, then A."""
    p = load_problem(fig3_path)
    r = dynamic_tree_search(p)
    assert r.solved
    assert [(a.kind, a.object) for a in r.actions] == [
        ("move", "B"),
        ("move", "C"),
        ("move", "B"),
        ("move", "A"),
    ]
    assert isinstance(r.actions[0].to, TableTarget)
    assert r.actions[1].to == TableTarget((0.6, 0.0, 0.0))
    assert r.actions[2].to == BlockTarget("C") and r.actions[3].to == BlockTarget("B")
    assert validate_plan(p, r.actions).ok
    assert r.nodes >= len(r.actions)


SIZES = {"op": range(2, 13), "tower": range(2, 13), "tower_tool": range(3, 13)}


@pytest.mark.parametrize("family", sorted(SIZES))
def test_every_generated_problem_is_solved_and_valid_under_the_specs_rules(family: str) -> None:
    for x in SIZES[family]:
        for seed in range(3):
            p = generate(family, x, seed)
            r = dynamic_tree_search(p, rules="spec")
            assert r.solved, (p.name, r.reason)
            report = validate_plan(p, r.actions)
            assert report.ok, (p.name, report.errors)
            assert report.ee_displacement == pytest.approx(r.ee_displacement)


@pytest.mark.parametrize("family", sorted(SIZES))
def test_under_the_pandas_rules_a_plan_keeps_them_and_no_plan_is_proved_or_exhausted(family: str) -> None:
    """A plan satisfies the spec and the hand's rules; without a plan the status says why (infeasible
    with its proof, or exhausted). The search is bounded by states, not by the clock, so that the
    outcome is the same on a slow machine. 150 states: Tower-Tool's 30 problems have the same 13 plans
    as with 400 (measured), in a third of the time (four of them exhaust the bound)."""
    solved = 0
    for x in SIZES[family]:
        for seed in range(3):
            p = generate(family, x, seed)
            r = dynamic_tree_search(p, timeout=math.inf, max_states=150)
            assert r.status in ("solved", "infeasible", "exhausted"), (p.name, r.status, r.reason)
            if r.solved:
                solved += 1
                assert validate_plan(p, r.actions).ok
                assert hand_violations(WorldState.initial(p), r.actions) == [], p.name
            elif r.status == "infeasible":
                assert r.reason.startswith("proof"), r.reason
    assert solved >= len(SIZES[family])  # most of these small problems have a plan


def _random_tower(seed: int) -> dict[str, Any]:
    """Problems from a different distribution than the generators': a dense grid of columns."""
    rng = np.random.default_rng(1000 + seed)
    names = [f"b{i}" for i in range(9)]
    blocks: list[dict[str, Any]] = []
    spots = [(0.35 + 0.085 * i, -0.3 + 0.085 * j) for i in range(3) for j in range(3)]
    for k, name in enumerate(names):
        entry: dict[str, Any] = {
            "name": name,
            "marker_id": k,
            "size": 0.05,
            "height": float(rng.uniform(0.02, 0.1)),
        }
        if k < 7:
            x, y = spots[k]
            entry["pose"] = [x, y, float(rng.uniform(-0.3, 0.3))]
        else:
            entry["on"] = names[k - 2]
        blocks.append(entry)
    order = [names[i] for i in rng.permutation(len(names))]
    return problem_document(f"grid-{seed}", "tower", blocks, {"tower": {"base": [0.5, 0.3], "order": order}})


@pytest.mark.parametrize("seed", range(5))
def test_other_distribution_solved(seed: int) -> None:
    p = parse_problem(_random_tower(seed))
    r = dynamic_tree_search(p, rules="spec")
    assert r.solved, r.reason
    assert validate_plan(p, r.actions).ok


def test_infeasible_base_beyond_reach(fig3_doc: dict[str, Any]) -> None:
    fig3_doc["goal"]["tower"]["base"] = [0.8, 0.4]  # r = 0.89 > r_max
    r = dynamic_tree_search(parse_problem(fig3_doc))
    assert r.status == "infeasible" and "base" in r.reason


def test_infeasible_block_beyond_reach_without_tool(fig3_doc: dict[str, Any]) -> None:
    fig3_doc["blocks"][0]["pose"] = [0.8, 0.35, 0.0]  # A at r = 0.87, no hook
    r = dynamic_tree_search(parse_problem(fig3_doc))
    assert r.status == "infeasible" and "A" in r.reason


def test_infeasible_block_inside_r_min(fig3_doc: dict[str, Any]) -> None:
    fig3_doc["blocks"][0]["pose"] = [0.2, 0.05, 0.0]
    fig3_doc["workspace"]["x"] = [0.1, 0.85]
    r = dynamic_tree_search(parse_problem(fig3_doc))
    assert r.status == "infeasible"


def test_hook_skeleton(fig3_doc: dict[str, Any]) -> None:
    """A beyond r_max but within the hook: pick the tool, pull A radially, put the tool back."""
    fig3_doc["family"] = "tower_tool"
    fig3_doc["workspace"]["x"] = [0.15, 1.0]
    fig3_doc["tool"] = {"name": "hook", "hook_reach": 0.3, "holder": [0.3, -0.55, 0.0]}
    fig3_doc["blocks"][0]["pose"] = [0.8, 0.35, 0.0]
    p = parse_problem(fig3_doc)
    r = dynamic_tree_search(p)
    assert r.solved, r.reason
    kinds = [(a.kind, a.object) for a in r.actions]
    i = kinds.index(("pull", "A"))
    assert kinds[i - 1] == ("pick", "hook") and kinds[i + 1] == ("place", "hook")
    pull = r.actions[i].to
    assert isinstance(pull, TableTarget)
    assert math.hypot(pull.pose[0], pull.pose[1]) <= 0.75 - 0.02 + 1e-9
    assert validate_plan(p, r.actions).ok


def test_blocks_stay_off_the_resting_hook() -> None:
    """Generated blocks and planned table placements keep clear of the hook's resting footprint.

    The search is bounded by states, not by the clock (two of these seeds searched for the whole 60 s
    default limit): the same plans on any machine, in seconds."""
    from dlgp_interfaces.hook import resting_footprint
    from dlgp_planner import geometry as geo
    from dlgp_planner.polygons import point_polygon_distance

    solved = 0
    for seed in range(12):
        p = generate("tower_tool", 8, seed)
        assert p.tool is not None
        foot = resting_footprint(p.tool, margin=p.size / geo.SQRT2 + p.clearance)
        table = [b.pose[:2] for b in p.blocks if b.pose is not None]
        r = dynamic_tree_search(p, timeout=math.inf, max_states=60)
        solved += r.solved
        table += [a.to.pose[:2] for a in r.actions if isinstance(a.to, TableTarget)]
        for xy in table:
            assert point_polygon_distance(np.asarray(xy), foot) > 0.0
    # seeds 2, 5 and 11 have plans within 60 states (measured; 8 and 10 need more since the planner
    # keeps room around pulled blocks, and 200 states do not find them either)
    assert solved >= 3


def test_the_state_bound_ends_a_search_exhausted_and_says_so() -> None:
    """Tower-Tool-8 seed 38 under the Panda's rules: 2191 states before its plan while the pull sweeps'
    regions were not grown by the block's radius (the old bound of 2000 ended it ``exhausted`` in the
    DTS bench; the default is 20 000), 25 now. A bound below what the search needs ends it
    ``exhausted`` with the bound named (a bound, not a proof); the default bound plans it."""
    p = generate("tower_tool", 8, 38)
    r = dynamic_tree_search(p, timeout=math.inf)
    assert r.solved, r.reason
    assert r.extra["states"] < 100
    assert validate_plan(p, r.actions).ok
    assert hand_violations(WorldState.initial(p), r.actions) == []
    bounded = dynamic_tree_search(p, timeout=math.inf, max_states=10)
    assert bounded.status == "exhausted"
    assert "search bound reached: 10 states expanded without a plan" in bounded.reason
