"""The ``dlgp-action-status/1`` document on ``/dlgp/action_status`` (control -> planner).

idle / executing / paused / done / failed with a reason, the phase, what the hand holds (judged by the
finger width), the TCP position and the action it refers to (docs/action-format.md). Validated against
``dlgp_interfaces/schemas/status.schema.json``.
"""

from __future__ import annotations

from typing import Any, Literal

from dlgp_interfaces.action_command import ActionCommand
from dlgp_interfaces.documents import check_schema

STATUS_FORMAT = "dlgp-action-status/1"
State = Literal["idle", "executing", "paused", "done", "failed"]
"""What the controller is doing: see docs/action-format.md for each state's meaning."""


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
        "state": state,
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
