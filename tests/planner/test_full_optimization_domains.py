"""Exact domain reduction: its lower bounds hold and its boxes contain the optimum of the unreduced
program, so reducing never cuts off an optimum (the reduced program finds the same optimum)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_planner import polygons as pg
from dlgp_planner.full_optimization.domains import (
    COARSE_GRID_STEP,
    GRID_STEP,
    bound_detour,
    domain_bounds,
    grid_box,
    slot_boxes,
)
from dlgp_planner.full_optimization.milp import SkeletonProgram
from dlgp_planner.full_optimization.slots import Skeleton, Slot, build_skeleton
from dlgp_planner.metrics import path_length
from dlgp_planner.placement import ForbiddenRegion, region_depths
from support.skeletons import INSTANCES, instance, unreduced_boxes

FACETS = 32
#: HiGHS accepts MIP solutions that violate bounds and rows by up to its mip_feasibility_tolerance.
SOLVER_TOL = 1e-6


def _own_detour(bound, u: np.ndarray) -> float:
    total = 0.0
    for prev, nxt in bound.own:
        total += float(np.linalg.norm(u - prev))
        if nxt is not None:
            total += float(np.linalg.norm(u - nxt) - np.linalg.norm(nxt - prev))
    return total


def _solve_unreduced(skeleton: Skeleton) -> tuple[float, list[np.ndarray]]:
    program = SkeletonProgram(skeleton, unreduced_boxes(skeleton), skeleton.dts_values(), "highs", FACETS)
    outcome = program.solve(60.0)
    assert outcome.status == "optimal"
    return outcome.objective, program.values()


def _inside(u: np.ndarray, box, tol: float = 1e-9) -> bool:
    lo, hi = box
    return bool(np.all(u >= lo - tol) and np.all(u <= hi + tol))


@pytest.mark.parametrize("name", INSTANCES)
def test_lower_bounds_hold_for_the_dts_plan_and_the_optimum(name: str) -> None:
    problem, actions = instance(name)
    skeleton = build_skeleton(problem, list(actions))
    bounds = domain_bounds(skeleton)
    _, optimum = _solve_unreduced(skeleton)
    for values in (skeleton.dts_values(), optimum):
        length = path_length(skeleton.keyframes_at(values))
        assert bounds.l_fixed + bounds.total_lower <= length + SOLVER_TOL
        for slot, u in zip(skeleton.slots, values, strict=True):
            detour = bounds.detours[slot.index]
            assert detour.lb <= _own_detour(detour, u) + SOLVER_TOL


@pytest.mark.parametrize("name", INSTANCES)
def test_boxes_contain_the_unreduced_optimum(name: str) -> None:
    problem, actions = instance(name)
    skeleton = build_skeleton(problem, list(actions))
    bounds = domain_bounds(skeleton)
    _, optimum = _solve_unreduced(skeleton)
    exact = path_length(skeleton.keyframes_at(optimum))
    dts_length = path_length(skeleton.keyframes_at(skeleton.dts_values()))
    # the tightest budget that this plan meets, and the one the optimiser uses (DTS incumbent)
    for budget in (exact, dts_length / math.cos(math.pi / FACETS) + 1e-6):
        boxes = slot_boxes(skeleton, bounds, budget, skeleton.dts_values(), None)
        for u, box in zip(optimum, boxes, strict=True):
            assert _inside(u, box, SOLVER_TOL), (budget, u, box)


@pytest.mark.parametrize("name", INSTANCES)
def test_the_reduced_program_has_the_unreduced_optimum(name: str) -> None:
    problem, actions = instance(name)
    skeleton = build_skeleton(problem, list(actions))
    bounds = domain_bounds(skeleton)
    dts_length = path_length(skeleton.keyframes_at(skeleton.dts_values()))
    boxes = slot_boxes(
        skeleton, bounds, dts_length / math.cos(math.pi / FACETS) + 1e-6, skeleton.dts_values(), None
    )
    reduced = SkeletonProgram(skeleton, boxes, skeleton.dts_values(), "highs", FACETS)
    unreduced = SkeletonProgram(skeleton, unreduced_boxes(skeleton), skeleton.dts_values(), "highs", FACETS)
    out_reduced, out_unreduced = reduced.solve(60.0), unreduced.solve(60.0)
    assert out_reduced.status == out_unreduced.status == "optimal"
    # both within HiGHS's default relative gap tolerance (1e-4) of the same optimum
    assert out_reduced.objective == pytest.approx(out_unreduced.objective, rel=2e-4)
    assert reduced.n_binaries <= unreduced.n_binaries


@pytest.mark.parametrize("name", INSTANCES)
def test_trust_region_boxes_hold_the_start_and_stay_within_the_radius(name: str) -> None:
    problem, actions = instance(name)
    skeleton = build_skeleton(problem, list(actions))
    bounds = domain_bounds(skeleton)
    start = skeleton.dts_values()
    for budget in (0.0, 1e3):  # a budget no plan meets still keeps the start inside its box
        for u, (lo, hi) in zip(start, slot_boxes(skeleton, bounds, budget, start, 0.05), strict=True):
            assert _inside(u, (lo, hi), tol=0.0)
            assert np.all(lo >= u - 0.05 - 1e-12) and np.all(hi <= u + 0.05 + 1e-12)


# --- one slot, by hand ---------------------------------------------------------------------------
UNIT_SQUARE = pg.box_polygon((0.0, 1.0), (0.0, 1.0))
PREV = np.array([2.0, 0.5])
NOTCH = ForbiddenRegion.from_polygon("notch", pg.box_polygon((0.8, 1.2), (0.3, 0.7)))


def _hand_slot(relaxation: list[ForbiddenRegion]) -> Slot:
    return Slot(0, 0, np.array([0.5, 0.5]), None, relaxation)


@pytest.mark.parametrize(
    ("relaxation", "minimum"),
    [([], 1.0), ([NOTCH], math.sqrt(1.0 + 0.2**2))],  # nearest point (1, 0.5); with the notch (1, 0.3)
)
def test_detour_lower_bound_of_a_known_minimum(relaxation: list[ForbiddenRegion], minimum: float) -> None:
    """detour(u) = |u - PREV| at the plan's end, over [0, 1]^2 (minus the notch): lb <= min, and tight."""
    bound = bound_detour(_hand_slot(relaxation), UNIT_SQUARE, [(PREV, None)])
    assert bound.lb <= minimum
    assert bound.lb >= minimum - 3.0 * GRID_STEP  # the fine grid's resolution and Lipschitz error


@pytest.mark.parametrize("relaxation", [[], [NOTCH]])
def test_grid_box_holds_every_point_within_the_budget(relaxation: list[ForbiddenRegion]) -> None:
    slot = _hand_slot(relaxation)
    bound = bound_detour(slot, UNIT_SQUARE, [(PREV, None)])
    budget = 1.25
    box = grid_box(slot, bound, budget)
    assert box is not None
    rng = np.random.default_rng(0)
    pts = rng.uniform(0.0, 1.0, (20000, 2))
    if relaxation:
        pts = pts[np.all(region_depths(relaxation, pts) >= 0.0, axis=1)]
    pts = pts[np.linalg.norm(pts - PREV, axis=1) <= budget]
    assert len(pts) > 100
    assert all(_inside(u, box) for u in pts)
    # and no larger than the budget's disk grown by the grids' resolution
    assert box[0][0] >= PREV[0] - budget - COARSE_GRID_STEP - GRID_STEP
    assert grid_box(slot, bound, 0.9) is None  # nothing of [0, 1]^2 is within 0.9 of PREV
