"""The report of a ``dlgp run``: topic rates against the contract, outcome, disturbances (no ROS).

Rates are messages per second of **sim time** (docs/spec/ros-graph.md), measured from the messages'
own stamps (header, ``Clock.clock``, the action document's ``stamp``); ``/dlgp/plan``, which has
none, and ``/dlgp/block_poses``, whose stamps are each object's time last seen, count at the sim time
at which they arrived (the latest ground-truth stamp). :class:`RateMeter` collects
them in windows (the 1 kHz topics are only listened to part of the time, so the observer does not eat
the CPU the nodes need): rate = sum over windows of (messages - 1) / sum of the windows' stamp spans.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class TopicContract:
    """A topic's rate in the contract (Hz of sim time): nominal, and the least a run may show."""

    nominal: float
    minimum: float


#: The contract's rates (docs/spec/ros-graph.md, Topics) and the least accepted in a run: /clock and
#: /joint_states as the sim tests demand (> 800 Hz, >= 500 Hz), one effort command per joint state
#: (>= 500 Hz), the cameras (the side camera's only in runs that have it), the block poses, plan and
#: action at 80 % of nominal (an observer can lose a few 0.9 MB images in transport).
CONTRACT: dict[str, TopicContract] = {
    "/clock": TopicContract(1000.0, 800.0),
    "/joint_states": TopicContract(1000.0, 500.0),
    "/sim/effort_command": TopicContract(1000.0, 500.0),
    "/camera/image_raw": TopicContract(30.0, 24.0),
    "/camera_side/image_raw": TopicContract(10.0, 8.0),
    "/dlgp/block_poses": TopicContract(30.0, 24.0),
    "/dlgp/plan": TopicContract(10.0, 8.0),
    "/dlgp/action": TopicContract(10.0, 8.0),
}


@dataclass
class RateMeter:
    """Stamps (s of sim time) per topic, in windows; :meth:`rate` over all closed and open windows."""

    windows: dict[str, list[list[float]]] = field(default_factory=dict)

    def open_window(self, topic: str) -> None:
        """Start a new window of ``topic`` (stamps of two windows are never differenced)."""
        self.windows.setdefault(topic, []).append([])

    def add(self, topic: str, stamp: float) -> None:
        """One message of ``topic`` stamped ``stamp`` (s)."""
        windows = self.windows.setdefault(topic, [[]])
        if not windows:
            windows.append([])
        windows[-1].append(stamp)

    def count(self, topic: str) -> int:
        return sum(len(w) for w in self.windows.get(topic, []))

    def measured_span(self, topic: str) -> float:
        """Sim time (s) covered by the windows of ``topic``."""
        return sum(max(w) - min(w) for w in self.windows.get(topic, []) if len(w) >= 2)

    def rate(self, topic: str) -> float | None:
        """Messages per second of sim time, or None with fewer than two messages in any window."""
        intervals = sum(len(w) - 1 for w in self.windows.get(topic, []) if len(w) >= 2)
        span = self.measured_span(topic)
        if intervals == 0 or span <= 0.0:
            return None
        return intervals / span


@dataclass(frozen=True)
class TopicRate:
    """A measured rate against the contract; ``ok`` None when nothing was measured."""

    topic: str
    rate: float | None
    messages: int
    span: float
    contract: TopicContract

    @property
    def ok(self) -> bool | None:
        return None if self.rate is None else self.rate >= self.contract.minimum

    def to_dict(self) -> dict[str, Any]:
        return {
            "topic": self.topic,
            "rate_hz": None if self.rate is None else round(self.rate, 2),
            "messages": self.messages,
            "sim_seconds_measured": round(self.span, 3),
            "nominal_hz": self.contract.nominal,
            "minimum_hz": self.contract.minimum,
            "ok": self.ok,
        }


def topic_rates(meter: RateMeter, topics: Iterable[str] = CONTRACT) -> list[TopicRate]:
    """The contract topics' rates as ``meter`` measured them."""
    return [TopicRate(t, meter.rate(t), meter.count(t), meter.measured_span(t), CONTRACT[t]) for t in topics]


@dataclass(frozen=True)
class AppliedDisturbance:
    """A disturbance as it was sent: sim time (s), what, and why then (the schedule's trigger or
    ``"command line"``); ``error`` when it could not be sent."""

    sim_time: float
    description: str
    trigger: str
    error: str | None = None

    def to_dict(self) -> dict[str, Any]:
        doc: dict[str, Any] = {
            "sim_time": round(self.sim_time, 4),
            "disturbance": self.description,
            "trigger": self.trigger,
        }
        if self.error is not None:
            doc["error"] = self.error
        return doc


FRESHNESS_RULE = "arm shadow not visible"
"""The ``rule`` of a :class:`PoseFreshnessCount`: what counts as a block a camera above should see."""


@dataclass
class PoseFreshnessCount:
    """Planner cycles (``/dlgp/plan`` documents that say which poses were stale) and how many had a
    fresh pose of every block (``all_fresh``) and of every block a camera above should see
    (``all_visible_fresh``: not in the hand, under no other block, out of the arm's shadow);
    ``unseen``: per block, the cycles in which it was stale while a camera above should have seen it.
    Documents without ``poses.shadowed`` (a planner that counted the arm's shadow as visible) are
    not counted."""

    cycles: int = 0
    all_fresh: int = 0
    all_visible_fresh: int = 0
    unseen: dict[str, int] = field(default_factory=dict)

    def add(self, poses: Any) -> None:
        """Count one plan document's ``poses`` field (``{"stale": [...], "unseen": [...], "shadowed":
        [...]}``); a document without it or without ``shadowed`` (an older planner), or with a
        malformed one, is not counted."""
        if not isinstance(poses, dict):
            return
        stale, unseen, shadowed = poses.get("stale"), poses.get("unseen"), poses.get("shadowed")
        if not (isinstance(stale, list) and isinstance(unseen, list) and isinstance(shadowed, list)):
            return
        self.cycles += 1
        self.all_fresh += not stale
        self.all_visible_fresh += not unseen
        for name in unseen:
            self.unseen[str(name)] = self.unseen.get(str(name), 0) + 1

    def to_dict(self) -> dict[str, Any]:
        return {
            "cycles": self.cycles,
            "all_fresh": self.all_fresh,
            "all_visible_fresh": self.all_visible_fresh,
            "unseen_cycles_by_block": dict(sorted(self.unseen.items())),
            "rule": FRESHNESS_RULE,
        }

    def summary(self) -> str:
        if not self.cycles:
            return "no planner cycle reported its poses"
        share = lambda k: f"{k}/{self.cycles} ({100.0 * k / self.cycles:.0f} %)"  # noqa: E731
        unseen = ", ".join(f"{n}: {k}" for n, k in sorted(self.unseen.items())) or "none"
        return (
            f"planner cycles with a fresh pose of every block {share(self.all_fresh)}, of every block a "
            f"camera above can see {share(self.all_visible_fresh)}; cycles a visible block was stale: {unseen}"
        )


@dataclass
class RunReport:
    """What a run did. ``outcome``: ``goal reached``, ``budget exhausted``, ``interrupted``,
    ``node died: NAME (exit status N)`` or ``timeout``; ``success`` only for the first."""

    problem: str
    outcome: str
    success: bool
    sim_time: float
    wall_time: float
    settings: dict[str, Any]
    rates: list[TopicRate]
    actions_done: list[dict[str, Any]]
    actions_failed: list[dict[str, Any]]
    plan_ids: list[str]
    disturbances: list[AppliedDisturbance]
    block_errors: list[dict[str, Any]]
    goal_reached_at: float | None = None
    action_changes: list[dict[str, Any]] = field(default_factory=list)
    """Each change of the commanded (plan_id, seq) on /dlgp/action with the sim time (s) it arrived."""
    pauses: dict[str, int] = field(default_factory=dict)
    parks: list[float] = field(default_factory=list)
    """Sim times (s) at which the controller began to park the arm out of the camera's way."""
    rejected_documents: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Per topic, documents that failed their checks: ``{"count": n, "first": reason}``."""
    nodes: dict[str, Any] = field(default_factory=dict)
    pose_freshness: PoseFreshnessCount = field(default_factory=PoseFreshnessCount)

    @property
    def real_time_factor(self) -> float | None:
        return None if self.wall_time <= 0.0 else self.sim_time / self.wall_time

    @property
    def replans(self) -> int:
        """Plan changes: distinct ``plan_id`` values seen on /dlgp/action after the first."""
        return max(0, len(self.plan_ids) - 1)

    def to_dict(self) -> dict[str, Any]:
        rtf = self.real_time_factor
        return {
            "format": "dlgp-run-report/1",
            "problem": self.problem,
            "success": self.success,
            "outcome": self.outcome,
            "goal_reached_at": self.goal_reached_at,
            "sim_time_s": round(self.sim_time, 3),
            "wall_time_s": round(self.wall_time, 3),
            "real_time_factor": None if rtf is None else round(rtf, 4),
            "settings": self.settings,
            "rates": [r.to_dict() for r in self.rates],
            "rates_ok": all(r.ok is not False for r in self.rates),
            "actions_done": self.actions_done,
            "actions_failed": self.actions_failed,
            "plan_ids": self.plan_ids,
            "replans": self.replans,
            "action_changes": self.action_changes,
            "disturbances": [d.to_dict() for d in self.disturbances],
            "controller_pauses": self.pauses,
            "controller_parks": self.parks,
            "pose_freshness": self.pose_freshness.to_dict(),
            "rejected_documents": self.rejected_documents,
            "block_errors": self.block_errors,
            "nodes": self.nodes,
        }

    def to_markdown(self) -> str:
        rtf = self.real_time_factor
        lines = [
            f"# dlgp run: {self.problem}",
            "",
            f"- outcome: **{self.outcome}** (success: {self.success})",
            f"- sim time {self.sim_time:.2f} s, wall time {self.wall_time:.2f} s, real-time factor "
            + ("-" if rtf is None else f"{rtf:.3f}"),
            f"- actions done: {len(self.actions_done)}, failed: {len(self.actions_failed)}, "
            f"re-plans (plan_id changes): {self.replans}",
            "- controller pauses: "
            + (", ".join(f"{reason}: {n}" for reason, n in self.pauses.items()) or "none"),
            f"- controller parks (after an action, with none coming): {len(self.parks)}"
            + (f" (at t = {', '.join(f'{t:.2f}' for t in self.parks)} s)" if self.parks else ""),
            f"- poses: {self.pose_freshness.summary()}",
            "- documents rejected: "
            + (
                "; ".join(
                    f"`{t}` {r['count']} (first: {r['first']})" for t, r in self.rejected_documents.items()
                )
                or "none"
            ),
            "- settings: " + ", ".join(f"{k} = {v}" for k, v in self.settings.items()),
            "",
            "## Topic rates (Hz of sim time)",
            "",
            "| topic | measured | messages | sim s measured | contract | least accepted | ok |",
            "|---|---|---|---|---|---|---|",
        ]
        for r in self.rates:
            measured = "-" if r.rate is None else f"{r.rate:.1f}"
            ok = {None: "-", True: "yes", False: "**no**"}[r.ok]
            lines.append(
                f"| `{r.topic}` | {measured} | {r.messages} | {r.span:.2f} | {r.contract.nominal:g} | "
                f"{r.contract.minimum:g} | {ok} |"
            )
        lines += ["", "## Actions done", ""]
        if not self.actions_done:
            lines.append("none")
        for a in self.actions_done:
            lines.append(f"- t = {a['sim_time']:.2f} s: {a['plan_id']}#{a['seq']} {a['kind']} {a['object']}")
        for a in self.actions_failed:
            lines.append(
                f"- t = {a['sim_time']:.2f} s: FAILED {a['plan_id']}#{a['seq']} {a['kind']} "
                f"{a['object']}: {a.get('reason', '')}"
            )
        lines += ["", "## Disturbances", ""]
        if not self.disturbances:
            lines.append("none")
        for d in self.disturbances:
            error = f" -- not sent: {d.error}" if d.error else ""
            lines.append(f"- t = {d.sim_time:.2f} s ({d.trigger}): {d.description}{error}")
        lines += [
            "",
            "## Final block poses against the goal (ground truth)",
            "",
            "| block | position (m) | goal (m) | x-y error (mm) | z error (mm) | tilt (deg) |",
            "|---|---|---|---|---|---|",
        ]
        for e in self.block_errors:
            pos = ", ".join(f"{v:.3f}" for v in e["position"])
            goal = "-" if e["goal"] is None else ", ".join(f"{v:.3f}" for v in e["goal"])
            h = "-" if e["horizontal_error"] is None else f"{1e3 * e['horizontal_error']:.1f}"
            v = "-" if e["vertical_error"] is None else f"{1e3 * e['vertical_error']:.1f}"
            lines.append(f"| {e['name']} | {pos} | {goal} | {h} | {v} | {e['tilt_deg']:.1f} |")
        return "\n".join(lines) + "\n"

    def write(self, folder: Path) -> tuple[Path, Path]:
        """``report.json`` and ``report.md`` in ``folder``; returns their paths."""
        folder.mkdir(parents=True, exist_ok=True)
        json_path, md_path = folder / "report.json", folder / "report.md"
        json_path.write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        md_path.write_text(self.to_markdown())
        return json_path, md_path
