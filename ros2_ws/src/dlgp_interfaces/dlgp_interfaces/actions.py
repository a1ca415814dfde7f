"""Symbolic actions of a plan (``move``, ``pick``, ``place``, ``pull``) and their targets.

The JSON form is the plan file's (docs/spec/problem-and-plan.md): ``{"kind": "move", "object": "B",
"to": {"on": "table", "pose": [x, y, yaw]}}``, ``{"on": "S"}`` or ``{"on": "holder"}``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

from dlgp_interfaces.documents import DocumentError

ActionKind = Literal["move", "pick", "place", "pull"]
ACTION_KINDS: tuple[str, ...] = ("move", "pick", "place", "pull")


@dataclass(frozen=True)
class TableTarget:
    """Put the object on the table with its centre at ``pose`` = (x, y, yaw) in the world frame."""

    pose: tuple[float, float, float]


@dataclass(frozen=True)
class BlockTarget:
    """Stack the object centred on block ``block``."""

    block: str


@dataclass(frozen=True)
class HolderTarget:
    """Put the tool back in its holder."""


Target = TableTarget | BlockTarget | HolderTarget


@dataclass(frozen=True)
class Action:
    """One step of a plan: ``kind`` applied to ``object``, going ``to`` a target (not for ``pick``)."""

    kind: ActionKind
    object: str
    to: Target | None = None

    def to_dict(self) -> dict[str, Any]:
        doc: dict[str, Any] = {"kind": self.kind, "object": self.object}
        if self.to is not None:
            doc["to"] = target_to_dict(self.to)
        return doc

    def __str__(self) -> str:
        if self.to is None:
            return f"{self.kind}({self.object})"
        return f"{self.kind}({self.object} -> {target_str(self.to)})"


def target_to_dict(target: Target) -> dict[str, Any]:
    if isinstance(target, TableTarget):
        return {"on": "table", "pose": [round(float(v), 9) for v in target.pose]}
    if isinstance(target, BlockTarget):
        return {"on": target.block}
    return {"on": "holder"}


def target_str(target: Target) -> str:
    if isinstance(target, TableTarget):
        x, y, yaw = target.pose
        return f"table ({x:.3f}, {y:.3f}, {yaw:.2f})"
    if isinstance(target, BlockTarget):
        return target.block
    return "holder"


def target_from_dict(doc: Any, where: str) -> Target:
    if not isinstance(doc, dict) or "on" not in doc:
        raise DocumentError(where, "a target is an object with an 'on' field")
    on = doc["on"]
    if on == "table":
        pose = doc.get("pose")
        if not (isinstance(pose, list) and len(pose) == 3 and all(isinstance(v, int | float) for v in pose)):
            raise DocumentError(f"{where}.pose", "a table target needs pose [x, y, yaw]")
        if not all(math.isfinite(v) for v in pose):
            raise DocumentError(f"{where}.pose", "must be finite")
        return TableTarget((float(pose[0]), float(pose[1]), float(pose[2])))
    if on == "holder":
        return HolderTarget()
    if isinstance(on, str) and on:
        return BlockTarget(on)
    raise DocumentError(f"{where}.on", f"unknown target {on!r}")


def action_from_dict(doc: Any, where: str = "action") -> Action:
    """Parse one plan action; malformed actions raise :class:`DocumentError`."""
    if not isinstance(doc, dict):
        raise DocumentError(where, "an action is a JSON object")
    kind = doc.get("kind")
    if kind not in ACTION_KINDS:
        raise DocumentError(f"{where}.kind", f"unknown action kind {kind!r}")
    obj = doc.get("object")
    if not isinstance(obj, str) or not obj:
        raise DocumentError(f"{where}.object", "missing object name")
    to = None
    if kind == "pick":
        if "to" in doc:
            raise DocumentError(f"{where}.to", "a pick has no target")
    else:
        if "to" not in doc:
            raise DocumentError(f"{where}.to", f"a {kind} needs a target")
        to = target_from_dict(doc["to"], f"{where}.to")
    return Action(kind, obj, to)
