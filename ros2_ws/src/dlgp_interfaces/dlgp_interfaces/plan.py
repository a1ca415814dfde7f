"""Plan documents (``dlgp-plan/1``, docs/spec/problem-and-plan.md): building, writing and reading them."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

from dlgp_interfaces.actions import Action, action_from_dict
from dlgp_interfaces.documents import DocumentError, check_schema, read_json, write_json_atomic

PLAN_FORMAT = "dlgp-plan/1"


@dataclass
class PlanResult:
    """Outcome of a planner run. ``status``: ``solved``, ``infeasible`` (proved: ``reason`` is the proof),
    ``exhausted`` (every alternative tried, no proof) or ``timeout`` (the time limit ran out)."""

    status: str
    actions: list[Action]
    planner: str
    time_s: float
    nodes: int
    ee_displacement: float | None = None
    reason: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def makespan(self) -> int:
        return len(self.actions)

    @property
    def solved(self) -> bool:
        return self.status == "solved"

    def to_dict(self, problem_name: str) -> dict[str, Any]:
        doc: dict[str, Any] = {
            "format": PLAN_FORMAT,
            "problem": problem_name,
            "planner": self.planner,
            "status": self.status,
            "time_s": round(self.time_s, 6),
            "nodes": self.nodes,
            "actions": [a.to_dict() for a in self.actions] if self.solved else [],
            "makespan": self.makespan if self.solved else 0,
            "ee_displacement": None if self.ee_displacement is None else round(self.ee_displacement, 6),
        }
        if self.reason:
            doc["reason"] = self.reason
        doc.update(self.extra)
        return doc


def save_plan(result: PlanResult, problem_name: str, path: str | os.PathLike[str]) -> None:
    """Write the plan document atomically."""
    write_json_atomic(path, result.to_dict(problem_name))


def parse_plan(doc: Any, source: str | None = None) -> tuple[dict[str, Any], list[Action]]:
    """Check a decoded plan document; returns it with its actions parsed."""
    check_schema(doc, "plan", source)
    actions = []
    for i, entry in enumerate(doc["actions"]):
        try:
            actions.append(action_from_dict(entry, f"actions[{i}]"))
        except DocumentError as exc:
            raise DocumentError(exc.field, exc.reason, source) from exc
    return doc, actions


def load_plan(path: str | os.PathLike[str]) -> tuple[dict[str, Any], list[Action]]:
    """Read and check a plan file (bad files raise :class:`DocumentError`)."""
    return parse_plan(read_json(path), str(path))
