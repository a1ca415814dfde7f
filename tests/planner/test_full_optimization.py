"""Full optimisation over all keyframes: never worse than DTS, valid, status and gap reported."""

from __future__ import annotations

import pytest
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.full_optimization import full_optimization
from dlgp_planner.generators import generate
from dlgp_planner.grasps import hand_violations
from dlgp_planner.state import WorldState
from dlgp_planner.validate import validate_plan


@pytest.mark.parametrize(("family", "x"), [("op", 6), ("tower", 4), ("tower", 8), ("tower_tool", 4)])
def test_full_optimization_improves_and_stays_valid(family: str, x: int) -> None:
    gains = []
    for seed in range(3):
        p = generate(family, x, seed)
        dts = dynamic_tree_search(p, rules="spec")
        full = full_optimization(p, dts.actions, time_limit=20.0, rules="spec")
        assert full.status in ("optimal", "time_limit", "kept_dts")
        report = validate_plan(p, full.actions)
        assert report.ok, report.errors
        assert [(a.kind, a.object) for a in full.actions] == [(a.kind, a.object) for a in dts.actions]
        assert full.ee_displacement <= dts.ee_displacement + 1e-9
        assert report.ee_displacement == pytest.approx(full.ee_displacement)
        if full.status == "optimal":
            assert full.gap <= 1e-4
        gains.append(dts.ee_displacement - full.ee_displacement)
    assert max(gains) > 0.0


@pytest.mark.parametrize(("family", "x"), [("op", 6), ("tower", 8), ("tower_tool", 4)])
def test_under_the_pandas_rules_the_optimised_plan_keeps_the_hands_rules(family: str, x: int) -> None:
    """The program keeps the hand's rules at every grasp (with DTS's options) and pulls where the hand
    follows: the optimised plan passes the spec and the hand's check, and is never longer than DTS's."""
    optimised = 0
    for seed in range(4):
        p = generate(family, x, seed)
        dts = dynamic_tree_search(p)
        if not dts.solved:
            continue
        full = full_optimization(p, dts.actions, time_limit=20.0)
        assert validate_plan(p, full.actions).ok
        assert hand_violations(WorldState.initial(p), full.actions) == []
        assert full.ee_displacement <= dts.ee_displacement + 1e-9
        assert "breaks the hand's rules" not in " ".join(full.notes)  # the program itself kept them
        optimised += full.status == "optimal"
    assert optimised >= 1


def test_the_spec_program_holds_dts_pull_ends_on_the_resting_hooks_footprint() -> None:
    """Under the spec's rules DTS may end a pull where the resting hook lies (a rule of the Panda's
    table only); the program took the hook's footprint under either rules, could not hold DTS's plan
    (Tower-Tool-8 seed 0: G pulled to (0.528, -0.411), inside it) and raised while building, which
    stopped Table III. Its rules are DTS's now: the plan is kept or improved, never refused."""
    p = generate("tower_tool", 8, 0)
    dts = dynamic_tree_search(p, rules="spec")
    full = full_optimization(p, dts.actions, time_limit=10.0, rules="spec")
    assert full.status in ("optimal", "time_limit")
    assert validate_plan(p, full.actions).ok
    assert full.ee_displacement <= dts.ee_displacement + 1e-9
