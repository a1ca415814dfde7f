"""The TaskGraph's look-ahead that keeps the growing tower from obstructing a goal block it still needs
(:mod:`dlgp_planner.tower_obstruction`): the conflict itself, and the layout it was found on (the
outside generator's Tower-Tool-4 seed 3, here without the hook), where DTS looped before."""

from __future__ import annotations

from typing import Any

import pytest
from dlgp_interfaces.actions import Action, BlockTarget, TableTarget
from dlgp_interfaces.problem import Problem, parse_problem
from dlgp_planner import task_graph
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.state import WorldState
from dlgp_planner.tower_obstruction import obstruction_conflicts, pending_blocks
from dlgp_planner.validate import validate_plan


def beside_the_base() -> Problem:
    """B (7.7 cm) in place on the base from the start, A (6.5 cm) 1.5 cm beside it carrying D (4 cm);
    goal B-D-A. D onto B at once would leave A lower than the tower and closer than the clearance."""
    doc: dict[str, Any] = {
        "format": "dlgp-problem/1",
        "name": "tower-beside-base",
        "family": "tower",
        "workspace": {"x": [0.15, 0.85], "y": [-0.6, 0.6]},
        "reach": {"r_min": 0.25, "r_max": 0.75},
        "clearance": 0.02,
        "ee_home": [0.4, 0.0],
        "blocks": [
            {"name": "B", "marker_id": 0, "size": 0.05, "height": 0.077, "pose": [0.5, 0.0, 0.0]},
            {"name": "A", "marker_id": 1, "size": 0.05, "height": 0.065, "pose": [0.5, 0.065, 0.0]},
            {"name": "D", "marker_id": 2, "size": 0.05, "height": 0.04, "on": "A"},
        ],
        "goal": {"tower": {"base": [0.5, 0.0], "order": ["B", "D", "A"]}},
    }
    return parse_problem(doc)


def test_raising_the_tower_beside_a_lower_goal_block_is_a_conflict_naming_it() -> None:
    state = WorldState.initial(beside_the_base())
    assert pending_blocks(state) == ["D", "A"]
    conflicts = obstruction_conflicts(state, Action("move", "D", BlockTarget("B")))
    assert [(c.kind, c.object, c.blocker) for c in conflicts] == [("tower_obstruction", "A", "A")]
    assert "0.117 m" in conflicts[0].detail


def test_actions_that_do_not_raise_the_tower_have_no_such_conflict() -> None:
    state = WorldState.initial(beside_the_base())
    assert obstruction_conflicts(state, Action("move", "D", TableTarget((0.3, 0.3, 0.0)))) == []
    # with A away from the base, D onto B obstructs nothing
    away = state.apply(Action("move", "D", TableTarget((0.3, 0.3, 0.0))))
    away = away.apply(Action("move", "A", TableTarget((0.3, -0.3, 0.0))))
    assert obstruction_conflicts(away, Action("move", "D", BlockTarget("B"))) == []


def test_the_bottom_block_put_on_the_base_beside_a_lower_goal_block_is_a_conflict() -> None:
    state = WorldState.initial(beside_the_base())
    state = state.apply(Action("move", "D", TableTarget((0.3, 0.3, 0.0))))
    state = state.apply(Action("move", "B", TableTarget((0.3, -0.3, 0.0))))
    conflicts = obstruction_conflicts(state, Action("move", "B", TableTarget((0.5, 0.0, 0.0))))
    assert [c.object for c in conflicts] == ["A"]


@pytest.mark.parametrize("search", ["tree", "greedy"])
def test_dts_moves_the_base_block_and_its_lower_neighbour_apart_first(search: str) -> None:
    problem = beside_the_base()
    result = dynamic_tree_search(problem, rules="spec", search=search, timeout=20.0)
    assert result.solved, result.reason
    assert validate_plan(problem, result.actions).ok
    moved = [a.object for a in result.actions]
    assert moved.index("A") < moved.index("B", moved.index("B") + 1), "A goes before B comes back"


def test_without_the_look_ahead_the_search_loops(monkeypatch: pytest.MonkeyPatch) -> None:
    """The rule is what solves it: switched off, the spec's search meets the state it left."""
    monkeypatch.setattr(task_graph, "obstruction_conflicts", lambda state, action: [])
    result = dynamic_tree_search(beside_the_base(), rules="spec", timeout=20.0)
    assert result.status == "exhausted" and "comes back to a state" in result.reason
