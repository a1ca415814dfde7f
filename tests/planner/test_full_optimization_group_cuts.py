"""Cuts of the skeleton's program: the detour cuts and the group (single and pair) cuts are valid,
they never cut off the exact length of a feasible plan, and the pair cuts raise the bound."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.full_optimization.domains import domain_bounds
from dlgp_planner.full_optimization.group_cuts import group_cut, pair_cuts
from dlgp_planner.full_optimization.milp import SkeletonProgram
from dlgp_planner.full_optimization.slots import Slot, build_skeleton
from dlgp_planner.generators import generate
from dlgp_planner.metrics import path_length
from support.skeletons import instance, unreduced_boxes

FACETS = 32


def _step_length(frames: list[np.ndarray], steps: tuple[int, ...]) -> float:
    return float(sum(np.linalg.norm(frames[k + 1] - frames[k]) for k in steps))


@pytest.mark.parametrize("name", ["op", "tower", "op-4-s0", "fig3-shared-gap", "tower_tool-4-s3"])
def test_detour_cuts_do_not_cut_off_the_plans_the_program_allows(name: str) -> None:
    """The program with cuts is between the program without them and the exact length of the
    latter's optimum (which, with its exact norms, meets every cut)."""
    problem, actions = instance(name)
    skeleton = build_skeleton(problem, list(actions))
    boxes = unreduced_boxes(skeleton)
    bounds = domain_bounds(skeleton)
    plain = SkeletonProgram(skeleton, boxes, skeleton.dts_values(), "highs", FACETS)
    cut = SkeletonProgram(skeleton, boxes, skeleton.dts_values(), "highs", FACETS, False, bounds)
    out_plain, out_cut = plain.solve(60.0), cut.solve(60.0)
    assert out_plain.status == out_cut.status == "optimal"
    exact_plain = path_length(skeleton.keyframes_at(plain.values()))
    assert out_plain.objective - 1e-6 <= out_cut.objective <= exact_plain + 1e-6
    # and the program with cuts still allows DTS's plan: its optimum is no longer than DTS's exact length
    assert out_cut.objective <= path_length(skeleton.keyframes_at(skeleton.dts_values())) + 1e-6


@pytest.mark.parametrize("name", ["op-4-s0", "fig3-shared-gap", "tower_tool-4-s3"])
def test_every_group_cut_is_below_its_steps_in_the_optimum_of_the_full_program(name: str) -> None:
    """A group's program is a relaxation on its steps: its bound is at most those steps' exact length
    in any plan the full program allows, its optimum in particular."""
    problem, actions = instance(name)
    skeleton = build_skeleton(problem, list(actions))
    boxes = unreduced_boxes(skeleton)
    bounds = domain_bounds(skeleton)
    full = SkeletonProgram(skeleton, boxes, skeleton.dts_values(), "highs", FACETS)
    assert full.solve(60.0).status == "optimal"
    frames = skeleton.keyframes_at(full.values())
    n = len(skeleton.slots)
    groups = [(i,) for i in range(n)] + list(itertools.combinations(range(n), 2))
    checked = 0
    for group in groups:
        cut = group_cut(skeleton, boxes, skeleton.dts_values(), "highs", FACETS, False, bounds, group, 5.0)
        if cut is None:
            continue
        checked += 1
        # the group's steps are those whose keyframes are fixed or slots of the group
        for k in cut.steps:
            ends = (skeleton.frames[k], skeleton.frames[k + 1])
            assert any(isinstance(f, Slot) for f in ends)
            assert all(not isinstance(f, Slot) or f.index in group for f in ends)
        assert cut.bound <= _step_length(frames, cut.steps) + 1e-6
    assert checked >= n


def test_pair_cuts_raise_the_root_bound_where_slots_compete() -> None:
    """OP-12 seed 1: its moved blocks compete for the free space by the cluster. With the pair cuts
    the program's bound after a short solve is higher than with the detour cuts alone, and still
    below DTS's length (a valid bound)."""
    problem = generate("op", 12, 1)
    dts = dynamic_tree_search(problem, rules="spec")
    skeleton = build_skeleton(problem, dts.actions)
    bounds = domain_bounds(skeleton)
    boxes = unreduced_boxes(skeleton)
    start = skeleton.dts_values()
    alone = SkeletonProgram(skeleton, boxes, start, "highs", FACETS, False, bounds)
    paired = SkeletonProgram(skeleton, boxes, start, "highs", FACETS, False, bounds)
    cuts = pair_cuts(paired, bounds, "highs", FACETS, False, lambda: 1.0)
    assert any(len(c.group) == 2 for c in cuts)
    b_alone = alone.solve(0.5).bound
    b_paired = paired.solve(0.5).bound
    assert b_paired > b_alone + 1e-3
    assert b_paired <= dts.ee_displacement + 1e-9
