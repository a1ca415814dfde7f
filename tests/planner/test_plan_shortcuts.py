"""Merging consecutive moves of one block: same end state, shorter plan, only where feasible."""

from __future__ import annotations

from pathlib import Path

from dlgp_interfaces.actions import Action, TableTarget
from dlgp_interfaces.problem import load_problem
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.feasibility import Conflict
from dlgp_planner.plan_shortcuts import merge_repeated_moves
from dlgp_planner.planar_solver import solve_planar
from dlgp_planner.state import WorldState
from dlgp_planner.task_graph import TaskGraph
from dlgp_planner.validate import validate_plan


def _final(state: WorldState, actions: list[Action]) -> WorldState:
    for a in actions:
        state = state.apply(a)
    return state


def test_a_detour_of_a_block_is_merged_into_its_last_move(fig3_path: Path) -> None:
    problem = load_problem(fig3_path)
    plan = dynamic_tree_search(problem).actions
    first = plan[0]  # move(B -> table ...)
    assert first.kind == "move" and isinstance(first.to, TableTarget)
    x, y, yaw = first.to.pose
    detour = Action("move", first.object, TableTarget((x + 0.03, y - 0.04, yaw)))
    padded = [detour, *plan]
    assert validate_plan(problem, padded).ok  # the padded plan is itself valid
    initial = WorldState.initial(problem)
    merged = merge_repeated_moves(initial, padded, TaskGraph(solve_planar).conflicts)
    assert merged == plan
    assert _final(initial, merged).pose == _final(initial, padded).pose


def test_a_run_that_puts_a_block_back_is_dropped(fig3_path: Path) -> None:
    problem = load_problem(fig3_path)
    initial = WorldState.initial(problem)
    plan = dynamic_tree_search(problem).actions
    c_at_base = plan[1]  # move(C -> tower base)
    after_first = initial.apply(plan[0])
    cx, cy, cyaw = after_first.pose["C"]
    away = Action("move", "C", TableTarget((cx, cy + 0.12, cyaw)))
    back = Action("move", "C", TableTarget((cx, cy, cyaw)))
    padded = [plan[0], away, back, c_at_base, *plan[2:]]
    merged = merge_repeated_moves(initial, padded, TaskGraph(solve_planar).conflicts)
    assert merged == plan


def test_a_merge_the_rules_refuse_is_not_made(fig3_path: Path) -> None:
    problem = load_problem(fig3_path)
    plan = dynamic_tree_search(problem).actions
    x, y, yaw = plan[0].to.pose  # type: ignore[union-attr]
    padded = [Action("move", "B", TableTarget((x + 0.03, y - 0.04, yaw))), *plan]

    def refuse(state: WorldState, action: Action) -> list[Conflict]:
        return [Conflict("refused", action.object)]

    assert merge_repeated_moves(WorldState.initial(problem), padded, refuse) == padded
