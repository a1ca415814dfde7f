"""The program over all keyframes: its objective is the facet length of the keyframe chain, its
optimum is a valid plan, its disjunctions keep only the half-planes the boxes allow, and every
backend finds the same optimum."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_planner.full_optimization.milp import SQUARE_NORMALS, SkeletonProgram
from dlgp_planner.full_optimization.slots import build_skeleton
from dlgp_planner.metrics import path_length
from dlgp_planner.mip_backends import MipSolverError, facet_directions, make_backend
from dlgp_planner.validate import validate_plan
from support.skeletons import INSTANCES, instance, unreduced_boxes

FACETS = 32


def _facet_length(frames: list[np.ndarray], slot_frame: list[bool]) -> float:
    """The program's objective at these keyframes: exact steps between fixed keyframes, facet ones
    where a slot is involved."""
    dirs = np.array(facet_directions(FACETS))
    total = 0.0
    for k in range(len(frames) - 1):
        step = frames[k + 1] - frames[k]
        total += (
            float(np.linalg.norm(step))
            if not (slot_frame[k] or slot_frame[k + 1])
            else float((dirs @ step).max())
        )
    return total


@pytest.mark.parametrize("name", INSTANCES)
def test_objective_at_the_dts_values_is_the_facet_length_of_the_chain(name: str) -> None:
    """Boxes of +-1e-7 m around DTS (as the optimiser's start margin): the optimum is the chain's
    facet length, up to what moving each slot by 1e-7 per coordinate can change (DTS placements lie
    on keep-out boundaries within the placement solver's tolerance, so the program may have to move
    them by that much)."""
    problem, actions = instance(name)
    skeleton = build_skeleton(problem, list(actions))
    dts = skeleton.dts_values()
    boxes = [(u - 1e-7, u + 1e-7) for u in dts]
    program = SkeletonProgram(skeleton, boxes, dts, "highs", FACETS)
    out = program.solve(30.0)
    assert out.status == "optimal"
    is_slot = [not isinstance(f, np.ndarray) for f in skeleton.frames]
    facet_dts = _facet_length(skeleton.keyframes_at(dts), is_slot)
    slack = 2.0 * math.sqrt(2.0) * 1e-7 * sum(is_slot)
    assert out.objective == pytest.approx(facet_dts, abs=slack)
    exact = path_length(skeleton.keyframes_at(dts))
    assert exact * math.cos(math.pi / FACETS) - slack <= out.objective <= exact + slack


@pytest.mark.parametrize("name", INSTANCES)
def test_the_unreduced_optimum_is_a_valid_plan_no_longer_than_dts(name: str) -> None:
    problem, actions = instance(name)
    skeleton = build_skeleton(problem, list(actions))
    program = SkeletonProgram(skeleton, unreduced_boxes(skeleton), skeleton.dts_values(), "highs", FACETS)
    out = program.solve(60.0)
    assert out.status == "optimal"
    values = program.values()
    report = validate_plan(problem, skeleton.with_values(values))
    assert report.ok, report.errors
    exact = path_length(skeleton.keyframes_at(values))
    assert report.ee_displacement == pytest.approx(exact)
    # the facet objective is at most the exact length and at least cos(pi / facets) of it
    assert out.objective <= exact + 1e-6
    assert exact * math.cos(math.pi / FACETS) <= out.objective + 1e-6
    # and DTS's plan is allowed by the program, so the optimum is no longer than its facet length
    dts_exact = path_length(skeleton.keyframes_at(skeleton.dts_values()))
    assert out.objective <= dts_exact + 1e-6


@pytest.mark.parametrize("solver", ["scip", "gurobi"])
@pytest.mark.parametrize("name", ["fig3", "op", "tower_tool"])
def test_every_backend_finds_the_same_optimum(solver: str, name: str) -> None:
    problem, actions = instance(name)
    skeleton = build_skeleton(problem, list(actions))
    boxes = unreduced_boxes(skeleton)
    reference = SkeletonProgram(skeleton, boxes, skeleton.dts_values(), "highs", FACETS).solve(60.0)
    try:
        out = SkeletonProgram(skeleton, boxes, skeleton.dts_values(), solver, FACETS).solve(60.0)
    except MipSolverError as exc:
        if solver == "gurobi":
            pytest.skip(f"gurobi unavailable or unlicensed for this model: {exc}")
        raise
    assert reference.status == out.status == "optimal"
    # each within its solver's default relative gap tolerance (1e-4) of the same optimum
    assert out.objective == pytest.approx(reference.objective, rel=2e-4)


def _program_with_box(box: tuple[np.ndarray, np.ndarray]) -> SkeletonProgram:
    """The fig3 program (one slot) with the slot's box replaced, to call ``outside`` on."""
    problem, actions = instance("fig3")
    skeleton = build_skeleton(problem, list(actions))
    assert len(skeleton.slots) == 1
    program = SkeletonProgram(skeleton, unreduced_boxes(skeleton), skeleton.dts_values(), "highs", FACETS)
    program.boxes[0] = box
    return program


CENTRE = np.array([0.5, 0.0])
HALF = 0.05


@pytest.mark.parametrize(
    ("lo", "hi", "added"),
    [
        ((0.56, -0.2), (0.7, 0.2), 0),  # x >= c + a everywhere: the disjunction holds, no binary
        ((0.4, -0.02), (0.7, 0.02), 2),  # only +x and -x can hold on the box: one binary each
        ((0.4, -0.2), (0.7, 0.2), 4),  # every half-plane can hold
    ],
)
def test_outside_keeps_the_half_planes_the_box_allows(
    lo: tuple[float, float], hi: tuple[float, float], added: int
) -> None:
    program = _program_with_box((np.array(lo), np.array(hi)))
    before = program.n_binaries
    program.outside(program.skeleton.slots[0], SQUARE_NORMALS, np.full(4, HALF), CENTRE)
    assert program.n_binaries - before == added


def test_outside_refuses_a_box_inside_the_polygon() -> None:
    program = _program_with_box((np.array([0.48, -0.01]), np.array([0.52, 0.01])))
    with pytest.raises(MipSolverError, match="cannot be satisfied"):
        program.outside(program.skeleton.slots[0], SQUARE_NORMALS, np.full(4, HALF), CENTRE)


@pytest.mark.parametrize(
    ("target", "distance"),
    [
        ((0.51, 0.02), 0.03),  # inside the square: pushed out through the nearest edge, y = 0.05
        ((0.58, 0.08), 0.0),  # outside it: reached, so the big-Ms cut nothing outside the square
        ((0.56, -0.09), 0.0),
    ],
)
def test_outside_with_big_ms_from_the_box_cuts_exactly_the_polygon(
    target: tuple[float, float], distance: float
) -> None:
    """A fresh model with only the slot (in the box [0.4, 0.6] x [-0.1, 0.1]) outside the square K of
    half-side 0.05 around CENTRE, minimising the (facet) distance to ``target``."""
    program = _program_with_box((np.array([0.4, -0.1]), np.array([0.6, 0.1])))
    program.backend = m = make_backend("highs")
    x, y = m.continuous(0.4, 0.6), m.continuous(-0.1, 0.1)
    program.variables[0].x, program.variables[0].y = x, y
    program.outside(program.skeleton.slots[0], SQUARE_NORMALS, np.full(4, HALF), CENTRE)
    m.minimize(m.norm_bound(x - target[0], y - target[1], 1.0, FACETS))
    out = m.solve(10.0)
    assert out.status == "optimal"
    assert out.objective == pytest.approx(distance, abs=1e-7)
    u = np.array([m.value(x), m.value(y)])
    assert np.abs(u - CENTRE).max() >= HALF - 1e-7
