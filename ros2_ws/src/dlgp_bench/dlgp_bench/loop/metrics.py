"""What one closed-loop episode showed, from its ``dlgp run`` report and planner log (no ROS).

Definitions (docs/closed-loop-bench.md):

- **re-plans**: the report's ``replans`` (distinct ``plan_id`` values on /dlgp/action after the first).
- **response** to a disturbance applied at sim time ``t_d``: the first change of the commanded action
  (the report's ``action_changes``) after ``t_d`` to a plan id not seen before ``t_d``; latency in sim s
  and in planner cycles of :data:`PLANNER_PERIOD` s. None: no new plan followed the disturbance.
- **flip-flops**: (a) *returns*: an action change to a plan id that was already followed before another
  one; (b) *unprovoked re-plans*: a new plan id (not the first) with no disturbance applied since the
  previous new plan id: the world changed only by the robot's own actions, which the plan foresaw
  (an action refused or failed changes nothing by itself, so the re-plans of a refuse-and-re-plan
  loop count here; the planner's reasons are kept in ``replan_reasons``). Their sum is the count.
- **visible poses fresh**: the share of the planner's cycles in which every block that a camera above
  can see (not in the hand, under no other block, out of the arm's shadow) had a pose younger than the planner's ``max_age``
  (the report's ``pose_freshness``, from the ``poses`` field of the planner's plan documents).
- **failure cause**: the report's outcome, the last failed action's reason, and the planner log's last
  verdict line other than ``advance`` (a wait, a re-plan and its reason, an infeasible proof).
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dlgp_bringup.run_report import FRESHNESS_RULE

#: The planner node's cycle (s of sim time; planner_node plans at 10 Hz).
PLANNER_PERIOD = 0.1

_VERDICT = re.compile(r"\]: (replan|wait|advance|hold|done|fail\w*|give up|infeasible\w*): (.*)$")


@dataclass(frozen=True)
class Response:
    """A disturbance and the first action of a new plan after it (None: no new plan)."""

    at: float
    """Sim time (s) the disturbance was applied."""
    description: str
    latency: float | None
    """Sim s from the disturbance to the first action of a new plan."""

    @property
    def cycles(self) -> float | None:
        """:attr:`latency` in planner cycles of :data:`PLANNER_PERIOD`."""
        return None if self.latency is None else self.latency / PLANNER_PERIOD


@dataclass(frozen=True)
class EpisodeMetrics:
    """The bench's numbers of one episode."""

    success: bool
    outcome: str
    sim_time: float
    """Sim s to the goal (``goal_reached_at``), else sim s the run lasted."""
    wall_time: float
    rtf: float | None
    replans: int
    actions_done: int
    responses: list[Response]
    returns: int
    unprovoked_replans: int
    failure: str = ""
    replan_reasons: list[str] = field(default_factory=list)
    visible_fresh: float | None = None
    """Share of the planner's cycles with a fresh pose of every block a camera above can see (the
    report's ``pose_freshness``); None: the report has no such count (an older planner)."""

    @property
    def flip_flops(self) -> int:
        return self.returns + self.unprovoked_replans


def plan_returns(changes: list[dict[str, Any]]) -> int:
    """How many action changes go back to a plan id followed before a different one."""
    seen: set[str] = set()
    current: str | None = None
    returns = 0
    for change in changes:
        plan_id = change["plan_id"]
        if plan_id != current:
            if plan_id in seen:
                returns += 1
            seen.add(plan_id)
            current = plan_id
    return returns


def new_plan_times(changes: list[dict[str, Any]]) -> list[tuple[float, str]]:
    """(sim time, plan id) of the first action of each plan id, in order."""
    seen: set[str] = set()
    out = []
    for change in changes:
        if change["plan_id"] not in seen:
            seen.add(change["plan_id"])
            out.append((float(change["sim_time"]), change["plan_id"]))
    return out


def unprovoked_replans(changes: list[dict[str, Any]], disturbance_times: list[float]) -> int:
    """New plan ids after the first with no disturbance applied since the previous new plan id."""
    firsts = new_plan_times(changes)
    count = 0
    for (previous, _), (now, _) in itertools.pairwise(firsts):
        if not any(previous <= t <= now for t in disturbance_times):
            count += 1
    return count


def responses(changes: list[dict[str, Any]], disturbances: list[dict[str, Any]]) -> list[Response]:
    """The response to each applied disturbance (see the module's definitions)."""
    out = []
    for d in disturbances:
        at = float(d["sim_time"])
        before = {c["plan_id"] for c in changes if float(c["sim_time"]) <= at}
        after = [c for c in changes if float(c["sim_time"]) > at and c["plan_id"] not in before]
        latency = None if not after else float(after[0]["sim_time"]) - at
        out.append(Response(at, str(d["disturbance"]), latency))
    return out


def planner_verdicts(log: str) -> list[str]:
    """The planner log's verdict lines (``replan: ...``, ``wait: ...``), without the ROS prefix."""
    out = []
    for line in log.splitlines():
        match = _VERDICT.search(line)
        if match:
            out.append(f"{match.group(1)}: {match.group(2)}")
    return out


def failure_cause(report: dict[str, Any], verdicts: list[str]) -> str:
    """Why an episode did not reach its goal: outcome, last failed action, last planner complaint."""
    if report.get("success"):
        return ""
    parts = [str(report.get("outcome", "?"))]
    failed = report.get("actions_failed") or []
    if failed:
        last = failed[-1]
        parts.append(
            f"last failed action {last.get('plan_id')}#{last.get('seq')} {last.get('kind')} "
            f"{last.get('object')}: {last.get('reason', '')}"
        )
    complaints = [v for v in verdicts if not v.startswith("advance:")]
    if complaints:
        parts.append(f"planner's last verdict: {complaints[-1]}")
    return "; ".join(parts)


def episode_metrics(report: dict[str, Any], planner_log: str = "") -> EpisodeMetrics:
    """The bench's numbers from a ``dlgp-run-report/1`` document and the planner's log text."""
    changes = list(report.get("action_changes") or [])
    disturbances = [d for d in report.get("disturbances") or [] if "error" not in d]
    verdicts = planner_verdicts(planner_log)
    reached = report.get("goal_reached_at")
    return EpisodeMetrics(
        success=bool(report.get("success")),
        outcome=str(report.get("outcome", "?")),
        sim_time=float(reached if reached is not None else report.get("sim_time_s", 0.0)),
        wall_time=float(report.get("wall_time_s", 0.0)),
        rtf=report.get("real_time_factor"),
        replans=int(report.get("replans", 0)),
        actions_done=len(report.get("actions_done") or []),
        responses=responses(changes, disturbances),
        returns=plan_returns(changes),
        unprovoked_replans=unprovoked_replans(changes, [float(d["sim_time"]) for d in disturbances]),
        failure=failure_cause(report, verdicts),
        replan_reasons=[v for v in verdicts if v.startswith("replan:")],
        visible_fresh=_visible_fresh(report.get("pose_freshness")),
    )


def _visible_fresh(counts: Any) -> float | None:
    """``all_visible_fresh / cycles`` of a report's ``pose_freshness`` (None without cycles)."""
    if not isinstance(counts, dict) or not counts.get("cycles") or counts.get("rule") != FRESHNESS_RULE:
        return None  # none, or counted by a planner that took the arm's shadow as visible
    return float(counts.get("all_visible_fresh", 0)) / float(counts["cycles"])


def read_episode(folder: Path) -> EpisodeMetrics:
    """:func:`episode_metrics` of a ``dlgp run --out FOLDER``."""
    import json

    report = json.loads((folder / "report.json").read_text())
    log = folder / "planner.log"
    return episode_metrics(report, log.read_text(errors="replace") if log.exists() else "")
