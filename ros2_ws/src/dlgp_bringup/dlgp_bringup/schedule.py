"""Disturbance schedules (``dlgp-disturbances/1``) for ``dlgp run --disturb FILE`` (no ROS).

A JSON or YAML file (docs/launcher.md; schema ``dlgp_interfaces/schemas/disturbances.schema.json``)::

    format: dlgp-disturbances/1
    disturbances:
      - at: 4.0                                  # sim time (s)
        teleport: {body: B, x: 0.45, y: -0.30}   # yaw (rad) optional: keeps its yaw
      - after_actions: 1                         # once 1 action was reported done ...
        delay: 0.5                               # ... and 0.5 s of sim time later
        push: {body: A, force: [3.0, 0.0], duration: 0.2}
      - after_actions: 2
        knock: {body: A}

:class:`ScheduleClock` says which entries are due, given the sim time and the number of actions done.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from dlgp_interfaces.documents import DocumentError, check_schema

from dlgp_bringup.disturbances import Disturbance, DisturbanceError, Knock, Push, Teleport

SCHEDULE_FORMAT = "dlgp-disturbances/1"


@dataclass(frozen=True)
class ScheduleEntry:
    """One disturbance and when: at sim time ``at`` (s), or ``delay`` s of sim time after the
    ``after_actions``-th action reported done (exactly one of ``at`` and ``after_actions`` is set)."""

    disturbance: Disturbance
    at: float | None = None
    after_actions: int | None = None
    delay: float = 0.0

    def describe_trigger(self) -> str:
        if self.at is not None:
            return f"at t = {self.at + self.delay:g} s"
        delay = f" + {self.delay:g} s" if self.delay else ""
        return f"after {self.after_actions} action(s) done{delay}"


def _entry(doc: dict[str, Any], where: str) -> ScheduleEntry:
    try:
        disturbance: Disturbance
        if "teleport" in doc:
            t = doc["teleport"]
            disturbance = Teleport(t["body"], t["x"], t["y"], t.get("yaw"))
        elif "push" in doc:
            p = doc["push"]
            disturbance = Push(p["body"], p["force"][0], p["force"][1], p.get("duration", 0.2))
        else:
            disturbance = Knock(doc["knock"]["body"])
        for key in ("at", "delay"):
            if key in doc and not math.isfinite(float(doc[key])):
                raise DisturbanceError(f"{key} must be finite")
    except DisturbanceError as exc:
        raise DocumentError(where, str(exc)) from None
    return ScheduleEntry(
        disturbance,
        at=None if "at" not in doc else float(doc["at"]),
        after_actions=doc.get("after_actions"),
        delay=float(doc.get("delay", 0.0)),
    )


def parse_schedule(doc: Any, source: str | None = None) -> list[ScheduleEntry]:
    """The entries of a decoded schedule document, in file order (:class:`DocumentError` naming the
    field: a schema violation, a non-finite number)."""
    check_schema(doc, "disturbances", source)
    entries = []
    for i, entry in enumerate(doc["disturbances"]):
        try:
            entries.append(_entry(entry, f"disturbances[{i}]"))
        except DocumentError as exc:
            raise DocumentError(exc.field, exc.reason, source) from None
    return entries


def load_schedule(path: str | Path) -> list[ScheduleEntry]:
    """Read a schedule file: YAML (``.yaml``, ``.yml``) or JSON (anything else)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise DocumentError("", f"cannot read: {exc.strerror}", str(path)) from None
    try:
        doc = yaml.safe_load(text) if path.suffix in (".yaml", ".yml") else json.loads(text)
    except (yaml.YAMLError, json.JSONDecodeError) as exc:
        raise DocumentError(
            "", f"not valid {'YAML' if path.suffix in ('.yaml', '.yml') else 'JSON'}: {exc}", str(path)
        ) from None
    return parse_schedule(doc, str(path))


@dataclass
class ScheduleClock:
    """The entries of a schedule not applied yet, released by :meth:`due` as their time comes."""

    entries: list[ScheduleEntry]
    _pending: list[int] = field(default_factory=list)
    _armed: dict[int, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._pending = list(range(len(self.entries)))

    def due(self, sim_time: float, actions_done: int) -> list[ScheduleEntry]:
        """The entries whose time has come at ``sim_time`` (s) with ``actions_done`` actions done, each
        released once, in file order. An ``after_actions`` entry is armed at the first call that sees
        enough actions done; its ``delay`` counts from that call's sim time."""
        out: list[ScheduleEntry] = []
        for index in list(self._pending):
            entry = self.entries[index]
            if entry.at is not None:
                ready = sim_time >= entry.at + entry.delay
            else:
                assert entry.after_actions is not None
                if index not in self._armed and actions_done >= entry.after_actions:
                    self._armed[index] = sim_time
                ready = index in self._armed and sim_time >= self._armed[index] + entry.delay
            if ready:
                out.append(entry)
                self._pending.remove(index)
        return out

    @property
    def pending(self) -> int:
        """How many entries are not applied yet."""
        return len(self._pending)
