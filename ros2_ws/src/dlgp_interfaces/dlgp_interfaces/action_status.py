"""The ``dlgp-action-status/1`` document on ``/dlgp/action_status`` (control -> planner).

idle / executing / paused / done / failed with a reason, the phase, what the hand holds (judged by the
finger width), the TCP position and the action it refers to (docs/action-format.md). Validated against
``dlgp_interfaces/schemas/status.schema.json``.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Any

from dlgp_interfaces.action_command import ActionCommand
from dlgp_interfaces.documents import check_schema

STATUS_FORMAT = "dlgp-action-status/1"


class State(StrEnum):
    """What the controller is doing (the status document's ``state``; docs/action-format.md).

    The one place that spells each state: a member equals its string (``State.DONE == "done"``), so
    parsed documents compare directly with it."""

    IDLE = "idle"
    """No action yet."""
    EXECUTING = "executing"
    """An action runs."""
    PAUSED = "paused"
    """Holding still because an input is stale or rejected; resumes by itself."""
    DONE = "done"
    """The action finished as asked."""
    FAILED = "failed"
    """The action was abandoned, with a reason."""

    @property
    def ended(self) -> bool:
        """Whether the action this state refers to is over (done or failed)."""
        return self in (State.DONE, State.FAILED)


def status_document(
    stamp: float,
    state: State,
    phase: str | None,
    command: ActionCommand | None,
    holds: str | None,
    finger_width: float,
    reason: str | None = None,
    ee: tuple[float, float, float] | None = None,
) -> dict[str, Any]:
    """A ``dlgp-action-status/1`` document (checked against its schema)."""
    doc: dict[str, Any] = {
        "format": STATUS_FORMAT,
        "stamp": max(0.0, float(stamp)),
        "state": State(state).value,
        "phase": phase,
        "action": None,
        "hand": {"holds": holds, "finger_width": round(max(0.0, float(finger_width)), 5)},
    }
    if command is not None:
        entry: dict[str, Any] = {"plan_id": command.plan_id, "seq": command.seq, **command.action.to_dict()}
        doc["action"] = entry
    if reason is not None:
        doc["reason"] = reason
    if ee is not None:
        doc["ee"] = [round(float(v), 5) for v in ee]
    check_schema(doc, "status")
    return doc
