"""Adversarial Tower-Tool-4 draws (``dlgp-gen tower_tool 4 --adversarial --seed S``) under the spec's
rules that the tree search used to end ``exhausted`` on (46 of seeds 0..199, docs/benchmarks.md): the
solvable ones are solved with a valid plan, the others proved infeasible by the spec's relaxation.

Of the 46, 11 are solvable: the reference search (``reference_search(p, "spec", max_depth=12,
max_states=100_000)``) found a valid plan for 8 (seeds 10, 33, 64, 106, 148, 166, 172, 196) and stopped
at its bound on 3 (70, 178, 190), for which DTS's plan, accepted by the validator, shows one exists. The
other 35 are proved by the spec's relaxation (33 ``far_pair``, 2 ``chain``); the reference finds no
plan for them either. A handful of each here."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_interfaces.actions import BlockTarget, TableTarget
from dlgp_interfaces.hook import resting_footprint
from dlgp_interfaces.problem import Problem, TowerGoal
from dlgp_planner import geometry as geo
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.generators import generate_adversarial
from dlgp_planner.grasps import hand_violations
from dlgp_planner.planar_solver import solve_planar
from dlgp_planner.polygons import outward_halfplanes
from dlgp_planner.state import WorldState
from dlgp_planner.task_graph import Expansion, TaskGraph
from dlgp_planner.validate import validate_plan

SOLVED = {
    10: "in_corridor: B in the way of every pull of A (moved before the hook is fetched)",
    33: "by_holder: C in the way of the pull of D",
    64: "in_corridor: A's only stops (r = 0.726-0.730 m) are on the resting hook, which the spec allows",
    166: "in_corridor: D in the way of B's pull, B in the way of A's (two pulls in one tool episode)",
    178: "in_corridor: B's keep-out takes the stops its sweep leaves, though it is off the unavoidable sweep",
}
INFEASIBLE = {
    5: "far_pair: A and B beyond reach 0.062 m apart along the pull, each in the way of every pull of the other",
    11: "far_pair",
    116: "chain: A obstructed by B, B by C, C beyond reach with A and B in its pull",
    182: "chain",
}


def _inside(polygon: np.ndarray, xy: tuple[float, ...]) -> bool:
    normals, offsets = outward_halfplanes(polygon)
    return bool(np.all(normals @ np.asarray(xy[:2]) < offsets))


@pytest.mark.parametrize("seed", sorted(SOLVED))
def test_a_solvable_draw_is_solved_with_a_valid_plan(seed: int) -> None:
    p = generate_adversarial("tower_tool", 4, seed)
    r = dynamic_tree_search(p, rules="spec", search="tree")
    assert r.status == "solved", (seed, SOLVED[seed], r.reason)
    report = validate_plan(p, r.actions)
    assert report.ok, (seed, report.errors)


@pytest.mark.parametrize("seed", sorted(INFEASIBLE))
def test_an_unsolvable_draw_is_proved_infeasible(seed: int) -> None:
    p = generate_adversarial("tower_tool", 4, seed)
    for search in ("tree", "greedy"):
        r = dynamic_tree_search(p, rules="spec", search=search)
        assert r.status == "infeasible", (seed, INFEASIBLE[seed], r.status, r.reason)
        assert r.reason.startswith("proof (the spec's rules): ")
        assert "in the way of every pull" in r.reason
    # the spec's proof holds under the Panda's rules too (they only add conditions)
    assert dynamic_tree_search(p, rules="panda").status == "infeasible"


def test_the_spec_rules_allow_a_pull_onto_the_resting_hook_the_pandas_do_not() -> None:
    """Seed 64: under the spec's rules the plan pulls A onto the resting hook's rectangle (a project
    rule for the robot's table, not the spec's); under the Panda's, DTS keeps off it."""
    p = generate_adversarial("tower_tool", 4, 64)
    assert p.tool is not None
    grow = p.size / geo.SQRT2 + p.clearance
    rect = resting_footprint(p.tool, margin=grow)
    plan = dynamic_tree_search(p, rules="spec")
    pulls = [a for a in plan.actions if a.kind == "pull"]
    assert pulls and isinstance(pulls[0].to, TableTarget)
    assert _inside(rect, pulls[0].to.pose)
    panda = dynamic_tree_search(p, rules="panda")
    for a in panda.actions:
        if isinstance(a.to, TableTarget):
            assert not _inside(rect, a.to.pose), a


def test_seed_16_pulls_first_and_offers_a_column_to_park_on() -> None:
    """Seed 16 under the Panda's rules: the tower base lies in the hand's sweep of the pull of A. Before
    column parking and the pull-first order DTS ended ``exhausted`` after 2000 states (58 s); the
    reference plans it in 8 actions, B parked on D. With the pull sweeps' regions grown by the block's
    radius (2026-12-24) pass 0 plans it: 9 actions, B parked on the table, in 10 states (the 8-action
    plan with B on D took 51). Parking B on D stays among the root's alternatives, after B's table
    spots."""
    p = generate_adversarial("tower_tool", 4, 16)
    r = dynamic_tree_search(p, rules="panda", timeout=math.inf, max_states=400)
    assert r.solved, (r.status, r.reason)
    assert validate_plan(p, r.actions).ok
    assert hand_violations(WorldState.initial(p), r.actions) == []
    assert len(r.actions) <= 9 and r.extra["states"] <= 20
    assert isinstance(p.goal, TowerGoal)
    base = np.asarray(p.goal.base)
    on_base = next(
        i
        for i, a in enumerate(r.actions)
        if isinstance(a.to, TableTarget) and float(np.linalg.norm(np.asarray(a.to.pose[:2]) - base)) < 1e-6
    )
    assert [a.kind for a in r.actions].index("pull") < on_base
    graph = TaskGraph(solve_planar, rules="panda")
    firsts = [chain[-1].action() for chain in graph.chains(WorldState.initial(p), Expansion())]
    parked = [a for a in firsts if isinstance(a.to, BlockTarget) and not _goal_stack(p, a.object, a.to.block)]
    assert parked and parked[0].object == "B", [str(a) for a in firsts]
    table = [a for a in firsts if a.object == "B" and isinstance(a.to, TableTarget)]
    assert firsts.index(table[0]) < firsts.index(parked[0])


def _goal_stack(p: Problem, block: str, support: str) -> bool:
    assert isinstance(p.goal, TowerGoal)
    order = list(p.goal.order)
    return block in order and order.index(block) > 0 and order[order.index(block) - 1] == support


def test_the_tree_search_makes_the_greedy_plan_where_the_greedy_chain_solves() -> None:
    """Pass 0 of the limited discrepancy search is the greedy chain but for the pull-first order: on
    these seeds, wherever the greedy chain solves, the plans agree."""
    agreed = 0
    for seed in range(12):
        p = generate_adversarial("tower_tool", 4, seed)
        greedy = dynamic_tree_search(p, rules="panda", search="greedy", timeout=math.inf)
        if not greedy.solved:
            continue
        tree = dynamic_tree_search(p, rules="panda", timeout=math.inf, max_states=400)
        assert [str(a) for a in tree.actions] == [str(a) for a in greedy.actions], p.name
        assert tree.extra["backtracks"] == 0
        agreed += 1
    assert agreed >= 3
