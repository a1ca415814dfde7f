"""The project's own checker of docs/spec/geometry.md: replays a plan and checks every rule."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from dlgp_interfaces.actions import Action
from dlgp_interfaces.problem import Problem

from dlgp_planner.feasibility import action_conflicts, goal_conflicts
from dlgp_planner.metrics import ee_displacement
from dlgp_planner.state import WorldState


@dataclass
class ValidationReport:
    """``ok`` iff every action is feasible where it is taken, the goal holds and the metrics agree."""

    errors: list[str] = field(default_factory=list)
    ee_displacement: float | None = None
    makespan: int = 0

    @property
    def ok(self) -> bool:
        return not self.errors


def validate_plan(
    problem: Problem,
    actions: list[Action],
    doc: dict[str, Any] | None = None,
    metric_tol: float = 1e-4,
    initial: WorldState | None = None,
) -> ValidationReport:
    """Replay ``actions`` from the problem's initial state (or from ``initial``, e.g. a perceived
    state); ``doc``'s reported metrics are checked too."""
    report = ValidationReport(makespan=len(actions))
    if doc is not None and doc.get("problem") != problem.name:
        report.errors.append(f"plan is for problem {doc.get('problem')!r}, not {problem.name!r}")
    if doc is not None and doc.get("status") != "solved":
        if actions:
            report.errors.append(f"a plan with status {doc.get('status')!r} must have no actions")
        return report
    start = initial if initial is not None else WorldState.initial(problem)
    state = start
    for i, action in enumerate(actions):
        conflicts = action_conflicts(state, action)
        if conflicts:
            report.errors += [f"actions[{i}] {action}: {c}" for c in conflicts]
            return report
        state = state.apply(action)
    report.errors += [f"goal: {c}" for c in goal_conflicts(state)]
    report.ee_displacement = ee_displacement(start, actions)
    if doc is not None:
        if doc.get("makespan") != len(actions):
            report.errors.append(f"makespan {doc.get('makespan')} != number of actions {len(actions)}")
        reported = doc.get("ee_displacement")
        if not isinstance(reported, int | float) or not math.isclose(
            reported, report.ee_displacement, abs_tol=metric_tol
        ):
            report.errors.append(f"ee_displacement {reported} != recomputed {report.ee_displacement:.6f}")
    return report
