"""The anytime full optimisation: its incumbent is DTS's plan from the start and never worse, every
incumbent is a valid plan (and keeps the hand's rules under ``panda``), ``stop`` ends a long solve,
the CPU clock bounds the CPU time, and the certified lower bound lies below every valid plan that a
brute-force grid finds."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.full_optimization import AnytimeFullOptimization, full_optimization
from dlgp_planner.full_optimization.slots import build_skeleton
from dlgp_planner.generators import generate
from dlgp_planner.grasps import hand_violations
from dlgp_planner.metrics import ee_displacement
from dlgp_planner.placement import feasible_region
from dlgp_planner.state import WorldState
from dlgp_planner.validate import validate_plan
from support.skeletons import instance


@pytest.mark.parametrize(
    ("family", "x", "seed", "rules"),
    [("op", 6, 0, "spec"), ("tower", 8, 1, "spec"), ("op", 6, 1, "panda"), ("tower_tool", 4, 0, "panda")],
)
def test_the_incumbent_is_dts_at_once_and_every_later_one_is_valid_and_shorter(
    family: str, x: int, seed: int, rules: str
) -> None:
    problem = generate(family, x, seed)
    dts = dynamic_tree_search(problem, rules=rules)
    assert dts.solved
    run = AnytimeFullOptimization(problem, dts.actions, time_limit=20.0, rules=rules)
    first = run.best()  # before any solve: DTS's plan, its exact metric
    assert first.source == "dts"
    assert first.ee_displacement == pytest.approx(ee_displacement(WorldState.initial(problem), dts.actions))
    result = run.start().wait(timeout=120.0)
    assert result is not None and run.done
    previous = math.inf
    for inc in run.history:
        report = validate_plan(problem, inc.actions)
        assert report.ok, report.errors
        assert report.ee_displacement == pytest.approx(inc.ee_displacement)
        if rules == "panda":
            assert hand_violations(WorldState.initial(problem), inc.actions) == []
        assert inc.ee_displacement <= first.ee_displacement + 1e-12
        assert inc.ee_displacement < previous  # strictly improving
        assert 0.0 <= inc.bound <= inc.ee_displacement + 1e-12
        previous = inc.ee_displacement
    # the result is the best incumbent, with the same certified bound
    assert result.ee_displacement == pytest.approx(run.best().ee_displacement)
    assert result.bound == pytest.approx(run.best().bound)
    assert result.certified_gap == pytest.approx(run.best().gap)
    # the blocking call gives the same plan length
    again = full_optimization(problem, dts.actions, time_limit=20.0, rules=rules)
    if result.status == "optimal" and again.status == "optimal":
        assert again.ee_displacement == pytest.approx(result.ee_displacement, abs=1e-6)


def test_stop_ends_a_long_solve_soon_and_the_best_plan_stays_valid() -> None:
    """OP-12 seed 1 (7 slots) does not close its gap in minutes: a stop after 0.5 s ends the solve."""
    problem = generate("op", 12, 1)
    dts = dynamic_tree_search(problem, rules="spec")
    run = AnytimeFullOptimization(problem, dts.actions, time_limit=600.0, rules="spec").start()
    time.sleep(0.5)
    asked = time.perf_counter()
    run.stop()
    result = run.wait(timeout=60.0)
    assert result is not None
    assert time.perf_counter() - asked < 30.0
    assert result.status in ("stopped", "optimal")
    assert validate_plan(problem, result.actions).ok
    assert result.ee_displacement <= dts.ee_displacement + 1e-9
    assert run.best().ee_displacement == pytest.approx(result.ee_displacement)


def test_the_cpu_clock_bounds_the_process_cpu_time() -> None:
    problem = generate("op", 12, 1)
    dts = dynamic_tree_search(problem, rules="spec")
    cpu0 = time.process_time()
    result = full_optimization(problem, dts.actions, time_limit=1.0, rules="spec", clock="cpu")
    used = time.process_time() - cpu0
    assert result.status == "time_limit"
    assert used < 1.0 + 1.5  # the limit, plus building the programs and replaying the incumbents
    assert validate_plan(problem, result.actions).ok


@pytest.mark.parametrize("name", ["fig3", "op", "fig3-stacked-on-slot"])
def test_the_certified_bound_is_below_every_valid_plan_of_a_brute_force_grid(name: str) -> None:
    """One-slot skeletons: every placement of a 5 mm grid over P is replayed by the validator; the
    certified lower bound is below the shortest valid one, and the returned plan is within the facets'
    factor of it (plus the grid's Lipschitz error, the detour having slope <= 2)."""
    problem, actions = instance(name)
    skeleton = build_skeleton(problem, list(actions))
    assert len(skeleton.slots) == 1 and skeleton.slots[0].line is None
    result = full_optimization(problem, list(actions), time_limit=30.0, rules="spec")
    assert result.status == "optimal"
    slot = skeleton.slots[0]
    region = feasible_region(skeleton.states[slot.action])
    step = 0.005
    lo, hi = region.min(axis=0), region.max(axis=0)
    best = math.inf
    for x in np.arange(lo[0], hi[0] + step, step):
        for y in np.arange(lo[1], hi[1] + step, step):
            report = validate_plan(problem, skeleton.with_values([np.array([x, y])]))
            if report.ok and report.ee_displacement is not None:
                best = min(best, report.ee_displacement)
    assert math.isfinite(best)
    assert result.bound <= best + 1e-9
    assert result.ee_displacement <= best / math.cos(math.pi / 32) + 1e-9
    assert result.ee_displacement >= result.bound
    assert result.certified_gap <= 1.0 - math.cos(math.pi / 32) + 2e-4
