"""Adversarial Tower-Tool-4 draws (``dlgp-gen tower_tool 4 --adversarial --seed S``) under the spec's
rules that the tree search used to end ``exhausted`` on (46 of seeds 0..199, docs/benchmarks.md): the
solvable ones are solved with a valid plan, the others proved infeasible by the spec's relaxation.

Of the 46, 11 are solvable: the reference search (``reference_search(p, "spec", max_depth=12,
max_states=100_000)``) found a valid plan for 8 (seeds 10, 33, 64, 106, 148, 166, 172, 196) and stopped
at its bound on 3 (70, 178, 190), for which DTS's plan, accepted by the validator, shows one exists. The
other 35 are proved by the spec's relaxation (33 ``far_pair``, 2 ``chain``); the reference finds no
plan for them either. A handful of each here."""

from __future__ import annotations

import numpy as np
import pytest
from dlgp_interfaces.actions import TableTarget
from dlgp_interfaces.hook import resting_footprint
from dlgp_planner import geometry as geo
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.generators import generate_adversarial
from dlgp_planner.polygons import outward_halfplanes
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
