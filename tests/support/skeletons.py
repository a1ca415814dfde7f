"""Skeletons for the full optimisation's unit tests: small instances and the unreduced program's boxes."""

from __future__ import annotations

import functools

import numpy as np
from dlgp_interfaces.actions import Action, BlockTarget, TableTarget
from dlgp_interfaces.problem import Problem
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.full_optimization.domains import Box
from dlgp_planner.full_optimization.slots import Skeleton
from dlgp_planner.generators import generate
from dlgp_planner.placement import feasible_region

from support.problems import problem_of

#: Instances small enough to solve the unreduced program in well under a second each.
INSTANCES = (
    "fig3",
    "op",
    "tower",
    "tower_tool",
    "op-4-s0",
    "tower_tool-4-s3",
    "fig3-shared-gap",
    "fig3-stacked-on-slot",
)


def shared_gap_plan() -> tuple[Problem, list[Action]]:
    """fig3 solved the long way round: A is placed twice in a row, so two slots share the gap between
    A's start and B's start (and the second one also has a gap of its own before the tower's top)."""
    problem = problem_of("fig3")
    actions = [
        Action("move", "A", TableTarget((0.45, 0.38, 0.0))),
        Action("move", "A", TableTarget((0.33, 0.30, 0.0))),
        Action("move", "B", TableTarget((0.33, -0.36, 0.0))),
        Action("move", "C", TableTarget((0.6, 0.0, 0.0))),
        Action("move", "B", BlockTarget("C")),
        Action("move", "A", BlockTarget("B")),
    ]
    return problem, actions


def stacked_on_slot_plan() -> tuple[Problem, list[Action]]:
    """fig3 with a detour: B is stacked on A where A was put on the table, so a block target, and the
    later picks of B and A, are at a slot's position."""
    problem = problem_of("fig3")
    actions = [
        Action("move", "A", TableTarget((0.40, 0.36, 0.0))),
        Action("move", "B", BlockTarget("A")),
        Action("move", "C", TableTarget((0.6, 0.0, 0.0))),
        Action("move", "B", BlockTarget("C")),
        Action("move", "A", BlockTarget("B")),
    ]
    return problem, actions


PLANS = {"fig3-shared-gap": shared_gap_plan, "fig3-stacked-on-slot": stacked_on_slot_plan}


@functools.cache
def instance(name: str) -> tuple[Problem, tuple[Action, ...]]:
    """A problem and a valid skeleton of it: DTS's plan, or one of :data:`PLANS`."""
    if name in PLANS:
        problem, actions = PLANS[name]()
        return problem, tuple(actions)
    if name.count("-") == 2:
        family, x, seed = name.split("-")
        problem = generate(family, int(x), int(seed[1:]))
    else:
        problem = problem_of(name)
    return problem, tuple(dynamic_tree_search(problem).actions)


def unreduced_boxes(skeleton: Skeleton) -> list[Box]:
    """Each slot's box without domain reduction: the bounding box of P, cut to a pull's segment."""
    boxes = []
    for slot in skeleton.slots:
        region = feasible_region(skeleton.states[slot.action])
        lo, hi = region.min(axis=0), region.max(axis=0)
        if slot.line is not None:
            p0, d, s_lo, s_hi = slot.line
            ends = np.stack([p0 + s_lo * d, p0 + s_hi * d])
            lo, hi = np.maximum(lo, ends.min(axis=0) - 1e-9), np.minimum(hi, ends.max(axis=0) + 1e-9)
        boxes.append((np.minimum(lo, slot.dts - 1e-7), np.maximum(hi, slot.dts + 1e-7)))
    return boxes
