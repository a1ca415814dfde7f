"""The controller's ``dlgp-action-status/1`` document as the planner reads it (docs/action-format.md).

Plain Python, no ROS: the planner node hands the text of each ``/dlgp/action_status`` message to
:func:`parse_controller_status` and keeps the latest :class:`ControllerStatus`. What the planner needs of
it: what the hand holds (``hand.holds``), and whether the action it refers to (``plan_id``, ``seq``) is
executing, paused, done or failed. A document that is not JSON, breaks the schema, carries a non-finite
stamp or names an object the problem does not have raises :class:`~dlgp_interfaces.documents.DocumentError`
with the reason; the caller logs it and keeps its previous status.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

from dlgp_interfaces.action_status import State
from dlgp_interfaces.documents import DocumentError, check_schema
from dlgp_interfaces.problem import Problem


@dataclass(frozen=True)
class ControllerStatus:
    """One status of the controller.

    ``stamp``: sim time (s) of the control cycle that made it; ``state``: idle / executing / paused /
    done / failed; ``plan_id`` and ``seq``: the action it refers to (None before the first);
    ``holds``: the block or tool in the hand (None: empty); ``reason``: why (paused, failed); ``ee``:
    the TCP's position (m, world)."""

    stamp: float
    state: State
    plan_id: str | None = None
    seq: int | None = None
    holds: str | None = None
    reason: str = ""
    ee: tuple[float, float, float] | None = None
    """The TCP's position in world (m), if the status gives it."""
    phase: str | None = None
    """The phase the controller runs (``grasp``, ``release``, ...; ``hold`` when none; None before any)."""
    kind: str | None = None
    """The kind of the action it refers to (``pick``, ``move``, ...; None before the first)."""
    object: str | None = None
    """The object of the action it refers to (None before the first)."""

    @property
    def holds_after_gripper(self) -> str | None:
        """What the hand will hold once a grasp under way ends: the controller finishes a grasp before it
        starts a new action (docs/action-format.md), so a plan made during the grasp of a pick or a move
        must start from the object in the hand (Tower-4 s1, closed loop: a re-plan during the grasp of
        D sent ``move A``, which the hand holding D refused). A release under way is not anticipated:
        the object would need a pose where it is let go, which perception cannot see yet."""
        if self.state == State.EXECUTING and self.phase == "grasp" and self.kind in ("pick", "move"):
            return self.object
        return self.holds

    def refers_to(self, plan_id: str, seq: int) -> bool:
        """Whether this status is about action ``seq`` of plan ``plan_id``."""
        return self.plan_id == plan_id and self.seq == seq


def parse_controller_status(text: str, problem: Problem) -> ControllerStatus:
    """Parse and check one ``dlgp-action-status/1`` document of ``problem``'s controller."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise DocumentError("", f"malformed JSON: {exc.msg}") from exc
    check_schema(doc, "status")
    stamp = float(doc["stamp"])
    if not math.isfinite(stamp):
        raise DocumentError("stamp", "must be finite")
    known = set(problem.block_names) | ({problem.tool.name} if problem.tool is not None else set())
    holds = doc["hand"]["holds"]
    if holds is not None and holds not in known:
        raise DocumentError("hand.holds", f"{holds!r} is no block or tool of problem {problem.name!r}")
    action = doc["action"]
    if action is not None and action["object"] not in known:
        raise DocumentError("action.object", f"{action['object']!r} is no block or tool of {problem.name!r}")
    ee = doc.get("ee")
    if ee is not None and not all(math.isfinite(float(v)) for v in ee):
        raise DocumentError("ee", "must be finite")
    return ControllerStatus(
        ee=None if ee is None else (float(ee[0]), float(ee[1]), float(ee[2])),
        stamp=stamp,
        state=State(doc["state"]),
        plan_id=None if action is None else str(action["plan_id"]),
        seq=None if action is None else int(action["seq"]),
        holds=holds,
        reason=str(doc.get("reason", "")),
        phase=doc.get("phase"),
        kind=None if action is None else str(action["kind"]),
        object=None if action is None else str(action["object"]),
    )
