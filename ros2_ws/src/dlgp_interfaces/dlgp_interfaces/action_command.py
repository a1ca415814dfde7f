"""The ``dlgp-action/1`` document on ``/dlgp/action`` (planner -> control, docs/action-format.md).

The plan's first action exactly as in a ``dlgp-plan/1`` file (kind / object / to), a ``plan_id`` and
``seq`` (index in that plan), a ``stamp`` (sim time, s) and object-centric ``targets``: poses of the
action's object (its centre) in the frame of the block they refer to, ``world`` or ``holder``. Validated
against ``dlgp_interfaces/schemas/action.schema.json``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, Literal

from dlgp_interfaces.actions import Action, BlockTarget, HolderTarget, TableTarget, action_from_dict
from dlgp_interfaces.documents import DocumentError, check_schema
from dlgp_interfaces.problem import Problem

ACTION_FORMAT = "dlgp-action/1"
WORLD = "world"
HOLDER = "holder"
TargetRole = Literal["grasp", "goal"]


@dataclass(frozen=True)
class ObjectTarget:
    """Pose of ``object``'s centre in the frame of ``frame``: ``position`` (m) and ``yaw`` (rad about z).

    ``frame`` is ``"world"``, ``"holder"`` (the tool's resting pose in its holder) or the name of a block
    or the tool; the controller re-resolves it from the latest block poses at every cycle.
    """

    role: TargetRole
    object: str
    frame: str
    position: tuple[float, float, float]
    yaw: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "role": self.role,
            "object": self.object,
            "frame": self.frame,
            "position": list(self.position),
            "yaw": self.yaw,
        }


@dataclass(frozen=True)
class ActionCommand:
    """One ``dlgp-action/1`` document."""

    plan_id: str
    seq: int
    stamp: float
    action: Action
    targets: tuple[ObjectTarget, ...]
    problem: str | None = None

    def target(self, role: TargetRole) -> ObjectTarget | None:
        """The target of that role, if the document has one."""
        for target in self.targets:
            if target.role == role:
                return target
        return None

    def same_task(self, other: ActionCommand) -> bool:
        """Whether ``other`` asks for the very same motion (the planner republishes at 10 Hz)."""
        return self.action == other.action and self.targets == other.targets

    def to_dict(self) -> dict[str, Any]:
        doc: dict[str, Any] = {
            "format": ACTION_FORMAT,
            "plan_id": self.plan_id,
            "seq": self.seq,
            "stamp": self.stamp,
            "action": self.action.to_dict(),
            "targets": [target.to_dict() for target in self.targets],
        }
        if self.problem is not None:
            doc["problem"] = self.problem
        return doc


def object_targets(action: Action, problem: Problem) -> tuple[ObjectTarget, ...]:
    """The object-centric targets of ``action`` in ``problem``'s scene.

    grasp (move, pick): the object in its own frame (identity: the hand follows the object wherever it
    is); goal (move, place, pull): a table pose in ``world`` (centre at half the height), centred on a
    block S in S's frame (at half the sum of the heights), or the tool's resting pose in ``holder``.
    """
    name = action.object
    targets: list[ObjectTarget] = []
    if action.kind in ("move", "pick"):
        targets.append(ObjectTarget("grasp", name, name, (0.0, 0.0, 0.0), 0.0))
    to = action.to
    if isinstance(to, TableTarget):
        height = problem.block(name).height
        targets.append(ObjectTarget("goal", name, WORLD, (to.pose[0], to.pose[1], height / 2.0), to.pose[2]))
    elif isinstance(to, BlockTarget):
        z = (problem.block(name).height + problem.block(to.block).height) / 2.0
        targets.append(ObjectTarget("goal", name, to.block, (0.0, 0.0, z), 0.0))
    elif isinstance(to, HolderTarget):
        targets.append(ObjectTarget("goal", name, HOLDER, (0.0, 0.0, 0.0), 0.0))
    return tuple(targets)


def make_action_command(
    plan_id: str, seq: int, stamp: float, action: Action, problem: Problem
) -> ActionCommand:
    """The document the planner node publishes for ``action`` (targets from :func:`object_targets`)."""
    return ActionCommand(plan_id, seq, stamp, action, object_targets(action, problem), problem.name)


#: Largest coordinate (m) of a target position or a table pose: a target 10 m away is no target on a
#: table, and 1e308 made the controller's arithmetic overflow into non-finite torques.
MAX_TARGET_COORDINATE = 10.0
#: Largest yaw (rad, absolute) of a target or a table pose.
MAX_TARGET_YAW = 100.0


def _finite(values: list[float], where: str) -> None:
    if not all(math.isfinite(v) for v in values):
        raise DocumentError(where, "must be finite")


def _bounded(position: list[float], yaw: float, where: str) -> None:
    if max(abs(v) for v in position) > MAX_TARGET_COORDINATE:
        raise DocumentError(where, f"position {position} is beyond {MAX_TARGET_COORDINATE:g} m")
    if abs(yaw) > MAX_TARGET_YAW:
        raise DocumentError(where, f"yaw {yaw:g} is beyond {MAX_TARGET_YAW:g} rad")


def parse_action_command(text: str) -> ActionCommand:
    """Parse and check a ``dlgp-action/1`` document; anything malformed raises :class:`DocumentError`."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise DocumentError("", f"malformed JSON: {exc.msg}") from exc
    check_schema(doc, "action")
    action = action_from_dict(doc["action"])
    _finite([float(doc["stamp"])], "stamp")
    if isinstance(action.to, TableTarget):
        _finite(list(action.to.pose), "action.to.pose")
        _bounded(list(action.to.pose[:2]), action.to.pose[2], "action.to.pose")
    targets = []
    for i, entry in enumerate(doc["targets"]):
        _finite([*entry["position"], entry["yaw"]], f"targets[{i}]")
        _bounded([float(v) for v in entry["position"]], float(entry["yaw"]), f"targets[{i}]")
        if entry["object"] != action.object:
            raise DocumentError(
                f"targets[{i}].object", f"is {entry['object']!r}, the action's is {action.object!r}"
            )
        x, y, z = (float(v) for v in entry["position"])
        targets.append(
            ObjectTarget(entry["role"], entry["object"], entry["frame"], (x, y, z), float(entry["yaw"]))
        )
    command = ActionCommand(
        str(doc["plan_id"]), int(doc["seq"]), float(doc["stamp"]), action, tuple(targets), doc.get("problem")
    )
    roles = [t.role for t in command.targets]
    if len(set(roles)) != len(roles):
        raise DocumentError("targets", "one target per role")
    needs = {"move": ("grasp", "goal"), "pick": ("grasp",), "place": ("goal",), "pull": ("goal",)}[
        action.kind
    ]
    for role in needs:
        if role not in roles:
            raise DocumentError("targets", f"a {action.kind} needs a {role!r} target")
    return command
