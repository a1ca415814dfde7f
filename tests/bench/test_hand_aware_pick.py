"""The hand-aware planner end to end: a short block between taller neighbours on both grasp axes.

Under the spec's rules nothing obstructs it (every neighbour is beyond the clearance), so the spec's
plan is one pick; but the Panda's palm, 20 cm long, would meet a neighbour whichever way the hand
turns. Under the Panda's rules DTS moves a neighbour first, and the controller carries the plan out in
MuJoCo."""

from __future__ import annotations

from typing import Any

from dlgp_bench.execute import execute
from dlgp_interfaces.problem import parse_problem
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.grasps import hand_violations
from dlgp_planner.state import WorldState
from dlgp_planner.validate import validate_plan
from support.problems import problem_document


def _boxed_in() -> dict[str, Any]:
    blocks = [
        {"name": "T", "height": 0.04, "pose": [0.5, 0.0, 0.0]},
        {"name": "N", "height": 0.10, "pose": [0.5, 0.095, 0.0]},
        {"name": "E", "height": 0.10, "pose": [0.595, 0.0, 0.0]},
    ]
    return problem_document("boxed-in", "op", blocks, {"holding": "T"})


def test_a_short_target_between_taller_neighbours_is_taken_after_one_of_them_moves() -> None:
    problem = parse_problem(_boxed_in())
    spec = dynamic_tree_search(problem, rules="spec")
    assert [(a.kind, a.object) for a in spec.actions] == [("pick", "T")]  # the spec sees no obstruction
    assert hand_violations(WorldState.initial(problem), spec.actions) != []  # but the hand would hit
    plan = dynamic_tree_search(problem)
    assert plan.solved, plan.reason
    assert plan.actions[0].kind == "move" and plan.actions[0].object in ("N", "E")
    assert plan.actions[-1].kind == "pick" and plan.actions[-1].object == "T"
    assert validate_plan(problem, plan.actions).ok
    assert hand_violations(WorldState.initial(problem), plan.actions) == []
    run = execute(problem, plan.actions, None)
    assert run.ok, run.failure
