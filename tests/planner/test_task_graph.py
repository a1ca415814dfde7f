"""The TaskGraph's sub-goals for the hand: a column moved out of a grasp's way stays out of it."""

from __future__ import annotations

import math
from typing import Any

from dlgp_interfaces.actions import Action, BlockTarget, TableTarget
from dlgp_interfaces.problem import parse_problem
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.grasps import blockers, grasp_conflicts, option_checks, pick_options, pick_site
from dlgp_planner.planar_solver import solve_planar
from dlgp_planner.state import WorldState
from dlgp_planner.task_graph import TaskGraph


def _boxed_in(offset: float) -> dict[str, Any]:
    """A 4 cm target with 10 cm neighbours ``offset`` away on both grasp axes."""
    block = {"size": 0.05}
    blocks = [
        {"name": "T", "marker_id": 0, "height": 0.04, "pose": [0.5, 0.0, 0.0], **block},
        {"name": "N", "marker_id": 1, "height": 0.10, "pose": [0.5, offset, 0.0], **block},
        {"name": "E", "marker_id": 2, "height": 0.10, "pose": [0.5 + offset, 0.0, 0.0], **block},
    ]
    return {
        "format": "dlgp-problem/1",
        "name": "boxed-in",
        "family": "op",
        "workspace": {"x": [0.15, 0.85], "y": [-0.6, 0.6]},
        "reach": {"r_min": 0.25, "r_max": 0.75},
        "clearance": 0.02,
        "ee_home": [0.4, 0.0],
        "blocks": blocks,
        "goal": {"holding": "T"},
    }


def _one_usable_axis() -> dict[str, Any]:
    """T (4 cm) goes onto D, 120 deg of azimuth away: of its two grasp axes only one also reaches the
    place (PLACE_REL_MAX), and the 10 cm N stands in that axis's way, 9.5 cm along the pads' axis; the
    other axis is clear at the pick."""
    yaw = math.radians(15.0)  # hand yaw of option 0; the pads close along yaw + 90 deg
    tx, ty = 0.5 * math.cos(math.radians(60.0)), 0.5 * math.sin(math.radians(60.0))
    along = yaw + math.pi / 2.0
    blocks = [
        {"name": "D", "marker_id": 0, "height": 0.05, "pose": [tx, -ty, 0.0]},
        {"name": "T", "marker_id": 1, "height": 0.04, "pose": [tx, ty, yaw]},
        {
            "name": "N",
            "marker_id": 2,
            "height": 0.10,
            "pose": [tx + 0.095 * math.cos(along), ty + 0.095 * math.sin(along), yaw],
        },
    ]
    for b in blocks:
        b["size"] = 0.05
    doc = _boxed_in(0.1)
    doc.update(
        name="one-axis",
        family="tower",
        blocks=blocks,
        goal={"tower": {"base": [tx, -ty], "order": ["D", "T"]}},
    )
    return doc


def test_a_neighbour_moved_out_of_the_only_usable_grasp_does_not_go_back_into_it() -> None:
    """The pick alone would let N block T's other axis or this one: the move T serves needs this one."""
    problem = parse_problem(_one_usable_axis())
    state = WorldState.initial(problem)
    move = Action("move", "T", BlockTarget("D"))
    checks = option_checks(state, "T", move.to, pick_options(state, "T"))
    usable_without_n = [c for c in checks if c.reachable]
    assert [c.at_pick for c in usable_without_n] == [("N",)]  # one reachable option, N in its way
    plan = dynamic_tree_search(problem)
    assert plan.solved, plan.reason
    assert [(a.kind, a.object) for a in plan.actions] == [("move", "N"), ("move", "T")]
    # N's first placement is the right one: no second move of N to merge, no backtrack
    assert plan.extra["merged"] == 0 and plan.extra["backtracks"] == 0, plan.extra
    after = state.apply(plan.actions[0])
    assert not grasp_conflicts(after, move)


def test_a_neighbour_moved_out_of_a_grasps_way_is_put_down_clear_of_that_grasp() -> None:
    for offset in (0.095, 0.11, 0.13):
        state = WorldState.initial(parse_problem(_boxed_in(offset)))
        graph = TaskGraph(solve_planar)
        exp = graph.expand(state)
        assert exp.feasible, exp.reason
        step = exp.steps[-1]
        assert step.kind == "move" and step.object in ("N", "E")
        assert step.keep_grasps, "the clearing step names the grasp it clears"
        assert isinstance(step.to, TableTarget)
        after = state.apply(step.action())
        cleared = [
            k
            for k in pick_options(state, "T")
            if step.object in blockers(state, pick_site(state, "T", k), ("T",))
        ]
        assert cleared
        for k in cleared:
            assert step.object not in blockers(after, pick_site(after, "T", k), ("T",)), (offset, k)
