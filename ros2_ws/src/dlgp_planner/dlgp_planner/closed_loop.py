"""The planner's closed loop, one cycle at a time: perceived state -> plan monitor -> DTS when needed ->
the ``dlgp-plan/1`` document and the action to send. Plain Python, no ROS: ``planner_node`` calls
:meth:`ClosedLoopPlanner.cycle` from its 10 Hz timer, the benchmark calls it on replayed poses.

One cycle (sim time ``now``, s):

1. the WorldState from the latest block poses, the hand's contents and the TCP's position
   (:func:`~dlgp_planner.perceived_state.perceive_state`; during a grasp, the hand holds the object
   grasped: :attr:`~dlgp_planner.controller_status.ControllerStatus.holds_after_gripper`); when the controller reports the current
   action done and its object has not been seen since, the object is believed where the plan puts it
   until a pose at least as new arrives (a camera above cannot see a block the hand hovers over after
   placing it);
2. if there is none (a pose unknown, a block tilted, fallen, floating): while the controller reports
   the current action executing or paused, the plan and its action stay as they are (the block in
   transit is often hidden for a moment); otherwise the document says ``exhausted`` with the reason
   ``no world state: ...`` and no action is sent (the plan is kept, and followed again once the world
   agrees with it);
3. the plan monitor's verdict (:class:`~dlgp_planner.plan_monitor.PlanMonitor`): keep, advance (same
   ``plan_id``, ``seq + 1``) or re-plan;
4. a re-plan runs :func:`~dlgp_planner.dts.dynamic_tree_search` from the perceived state with the
   cycle's time limit; a solved plan gets a new ``plan_id`` (a state where the goal holds gives a solved
   plan with no actions); ``infeasible``, ``exhausted`` or ``timeout`` is published with DTS's reason,
   no action is sent, and the next cycle searches again (planning resumes by itself);
5. the document: the plan (every action from the state it was made in: ``seq`` indexes them) with the
   fields the node adds (below), and the current action as a ``dlgp-action/1`` command, stamped now.

Inputs stamped ahead of the loop's clock: a pose or a status stamped more than :data:`MAX_LEAD` after
``now`` is refused when it arrives (:meth:`ClosedLoopPlanner.update_poses`,
:meth:`~ClosedLoopPlanner.update_status` with ``now``), and one kept from before (it came while the
clock was unknown, or the clock went back) is dropped at the next cycle: the loop keeps the newest
stamp of each input, and one record stamped far ahead would otherwise hide every true one after it.

With a :class:`~dlgp_planner.plan_improvement.PlanImprover`, every new plan is handed to the full
optimisation in a background thread; its placements are adopted for the actions after the current one
in a cycle where the world agrees with the plan (``revision`` counts them).

Fields added to the ``dlgp-plan/1`` document: ``plan_id`` and ``seq`` (null without a plan), ``stamp``
(sim time, s), ``revision`` (improvements of later placements adopted under this plan_id),
``monitor`` (``{"verdict": keep | advance | replan | wait, "reason": ...}``) and ``cycle``
(``{"last_ms", "p50_ms", "p95_ms", "count"}``: wall time of steps 1-4 of this cycle and over the last
:data:`CYCLE_WINDOW` cycles) and ``poses`` (``{"stale": [...], "unseen": [...], "shadowed": [...]}``: the blocks whose
latest perceived pose is older than the perception tolerances' ``max_age`` at this cycle, and of those
the ones a camera above should see, not in the hand, under no other block and out of the arm's
shadow, and the stale ones in the arm's shadow: :func:`~dlgp_planner.perceived_state.pose_freshness`).
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from dlgp_interfaces.action_command import ActionCommand, make_action_command
from dlgp_interfaces.action_status import State
from dlgp_interfaces.block_poses import BlockPose
from dlgp_interfaces.camera import camera_from_problem
from dlgp_interfaces.plan import PlanResult
from dlgp_interfaces.problem import Problem

from dlgp_planner.controller_status import ControllerStatus
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.full_optimization import FullOptResult
from dlgp_planner.perceived_state import (
    ArmView,
    PerceptionTolerances,
    perceive_state,
    pose_freshness,
    poses_of_state,
)
from dlgp_planner.plan_improvement import PlanImprover, adopt_improvement, merge_improvement
from dlgp_planner.plan_monitor import MonitorTolerances, PlanMonitor, TrackedPlan, Verdict, default_plan_ids
from dlgp_planner.task_graph import rule_conflicts

#: Cycles over which the published p50 / p95 cycle times are taken.
CYCLE_WINDOW = 200
MAX_BACKOFF = 8.0
"""Longest wait (s of sim time) before an action that keeps failing is sent again."""
MAX_LEAD = 1.0
"""Largest lead (s of sim time) of an input's stamp over the loop's clock; more is refused."""


@dataclass(frozen=True)
class LoopConfig:
    """The loop's settings (the planner node's parameters)."""

    perception: PerceptionTolerances = field(default_factory=PerceptionTolerances)
    monitor: MonitorTolerances = field(default_factory=MonitorTolerances)
    dts_timeout: float = 1.0
    """Time limit (s of wall time) of one DTS search."""
    rules: str = "panda"
    """DTS's rules: ``panda`` (the robot's) or ``spec``."""
    retry_backoff: float = 1.0
    """Sim time (s) the loop waits before it sends again an action that has just failed, doubled at each
    further failure of the same action (up to :data:`MAX_BACKOFF`): a controller that refuses an action
    at once would otherwise be sent it again, under a new plan id, at every cycle."""
    camera_position: tuple[float, float, float] | None = None
    """The camera's optical centre (world, m) from which the arm's links may hide a stale pose
    (:mod:`~dlgp_planner.arm_occlusion`); None: the problem's camera (its ``"camera"`` field or the
    default one above the workspace, :func:`~dlgp_interfaces.camera.camera_from_problem`)."""
    camera_occlusion: bool = True
    """Whether a stale pose the arm hides from the camera is kept (False: only the arm seen from
    straight above, ``occlusion_radius``, counts)."""


@dataclass(frozen=True)
class CycleOutput:
    """What one cycle publishes: the plan document, and the action command (None: send nothing)."""

    plan: dict[str, Any]
    action: ActionCommand | None
    verdict: str
    reason: str
    cycle_s: float


def _camera_position(problem: Problem, config: LoopConfig) -> tuple[float, float, float] | None:
    """The camera position :attr:`LoopConfig.camera_position` names, else the problem's (None when
    :attr:`LoopConfig.camera_occlusion` is off, or the problem's camera is not valid: the planner then
    keeps only the poses under the arm seen from above, and perception reports the bad camera)."""
    if not config.camera_occlusion:
        return None
    if config.camera_position is not None:
        return config.camera_position
    try:
        return camera_from_problem(problem).position
    except ValueError:
        return None


class ClosedLoopPlanner:
    """The closed loop over one problem; feed it poses and statuses, call :meth:`cycle` at 10 Hz."""

    def __init__(
        self,
        problem: Problem,
        config: LoopConfig | None = None,
        plan_ids: Callable[[], str] | None = None,
        clock: Callable[[], float] = time.perf_counter,
        improver: PlanImprover | None = None,
    ) -> None:
        self.problem = problem
        self.config = config if config is not None else LoopConfig()
        rules = self.config.rules
        self.monitor = PlanMonitor(
            self.config.monitor,
            plan_ids if plan_ids is not None else default_plan_ids(),
            conflicts=lambda state, action: rule_conflicts(state, action, rules),
        )
        self.poses: dict[str, BlockPose] = {}
        self.status: ControllerStatus | None = None
        self.beliefs: dict[str, BlockPose] = {}
        self.clock = clock
        self.cycle_times: deque[float] = deque(maxlen=CYCLE_WINDOW)
        self.last_failure: PlanResult | None = None
        self.replans = 0
        self.camera = _camera_position(problem, self.config)
        """The camera's optical centre (world, m) for the arm's occlusion; None: not used."""
        self.improver = improver
        self._improved: tuple[str, FullOptResult] | None = None
        self.improvements = 0
        self.failures: dict[str, tuple[int, float]] = {}
        """Actions that failed (by their text): how often in a row, and the sim time until which the loop
        waits before it sends that action again."""

    # -- inputs ------------------------------------------------------------------------------------
    def update_poses(self, records: Iterable[BlockPose], now: float | None = None) -> list[str]:
        """Take the newest pose of each known object; returns one reason per record ignored (a name the
        problem does not have, or, given the loop's clock ``now`` (s of sim time, > 0), a stamp more
        than :data:`MAX_LEAD` ahead of it)."""
        known = set(self.problem.block_names) | (
            {self.problem.tool.name} if self.problem.tool is not None else set()
        )
        ignored = []
        for pose in records:
            if pose.name not in known:
                ignored.append(f"unknown object {pose.name!r}")
                continue
            ahead = _lead(pose.stamp, now)
            if ahead is not None:
                ignored.append(f"pose of {pose.name!r} {ahead}")
                continue
            old = self.poses.get(pose.name)
            if old is None or pose.stamp >= old.stamp:
                self.poses[pose.name] = pose
        return ignored

    def update_status(self, status: ControllerStatus, now: float | None = None) -> str | None:
        """The controller's latest status (an older stamp than the one kept is ignored); given the loop's
        clock ``now`` (s of sim time, > 0), a status stamped more than :data:`MAX_LEAD` ahead of it is
        refused: returns why (None: taken or older)."""
        ahead = _lead(status.stamp, now)
        if ahead is not None:
            return f"status {ahead}"
        if self.status is None or status.stamp >= self.status.stamp:
            self.status = status
        return None

    def _drop_future_inputs(self, now: float) -> None:
        """Forget a pose or status stamped more than :data:`MAX_LEAD` after ``now`` (taken while the clock
        was unknown, or before it went back)."""
        for name in [n for n, pose in self.poses.items() if _lead(pose.stamp, now) is not None]:
            del self.poses[name]
        if self.status is not None and _lead(self.status.stamp, now) is not None:
            self.status = None
        for name in [n for n, belief in self.beliefs.items() if _lead(belief.stamp, now) is not None]:
            del self.beliefs[name]

    def input_ages(self, now: float) -> tuple[float | None, float | None]:
        """How old (s of sim time) at ``now`` the newest block pose and the controller's status kept are
        (None: none yet); stamps, not arrival times: a perception that stops seeing updates nothing."""
        newest = max((pose.stamp for pose in self.poses.values()), default=None)
        return (
            None if newest is None else now - newest,
            None if self.status is None else now - self.status.stamp,
        )

    # -- the cycle ---------------------------------------------------------------------------------
    def cycle(self, now: float) -> CycleOutput:
        """One cycle at sim time ``now`` (s); see the module docstring."""
        start = self.clock()
        self._drop_future_inputs(now)
        verdict, reason = self._decide(now)
        if self.improver is not None:
            self._improve(verdict)
        elapsed = self.clock() - start
        self.cycle_times.append(elapsed)
        plan = self.monitor.plan
        action = None
        if verdict != "wait" and plan is not None and plan.current is not None:
            action = make_action_command(plan.plan_id, plan.seq, now, plan.current, self.problem)
        doc = self._document(now, verdict, reason, elapsed, plan if verdict != "wait" else None)
        return CycleOutput(doc, action, verdict, reason, elapsed)

    def _arm_view(self) -> ArmView | None:
        """The camera and the TCP of the latest status (None: either is not known)."""
        status = self.status
        if self.camera is None or status is None or status.ee is None:
            return None
        return ArmView(self.camera, status.ee)

    def _decide(self, now: float) -> tuple[str, str]:
        status = self.status
        holds = status.holds_after_gripper if status is not None else None
        hand_xy = None if status is None or status.ee is None else (status.ee[0], status.ee[1])
        self._believe_done()
        poses = self.believed_poses()
        perceived = perceive_state(
            self.problem, poses, now, holds, self.config.perception, hand_xy, self._arm_view()
        )
        monitor = self.monitor
        if perceived.state is None:
            if monitor.in_progress(self.status):
                return Verdict.KEEP.value, f"world state unknown during the action ({perceived.reason})"
            return "wait", f"no world state: {perceived.reason}"
        assessment = monitor.assess(perceived.state, self.status)
        if assessment.verdict == Verdict.ADVANCE:
            self.failures.clear()
            monitor.advance()
            return assessment.verdict.value, assessment.reason
        if assessment.verdict == Verdict.KEEP:
            return assessment.verdict.value, assessment.reason
        failed = self._failed_action(now)
        result = dynamic_tree_search(
            self.problem, initial=perceived.state, timeout=self.config.dts_timeout, rules=self.config.rules
        )
        self.replans += 1
        if result.solved:
            self.last_failure = None
            first = str(result.actions[0]) if result.actions else None
            if first is None or first not in self.failures:
                self.failures.clear()  # another first action: the world has changed
            else:
                count, until = self.failures[first]
                if now < until <= now + MAX_BACKOFF:  # further off: the clock went back since
                    monitor.drop()
                    return "wait", (
                        f"{first} failed {count} time(s) in a row; it is sent again from "
                        f"{until:.1f} s of sim time ({assessment.reason if failed else 'waiting'})"
                    )
            plan = monitor.adopt(result, perceived.state)
            if self.improver is not None:
                self.improver.submit(plan)
        else:
            self.last_failure = result
            monitor.drop()
        return Verdict.REPLAN.value, assessment.reason

    def _failed_action(self, now: float) -> str | None:
        """If the controller reports the current action failed: record it (the back-off of
        :attr:`LoopConfig.retry_backoff`) and return its text; else None."""
        plan, status = self.monitor.plan, self.status
        if (
            plan is None
            or plan.current is None
            or status is None
            or status.state != State.FAILED
            or not status.refers_to(plan.plan_id, plan.seq)
        ):
            return None
        key = str(plan.current)
        count = self.failures.get(key, (0, 0.0))[0] + 1
        wait = min(MAX_BACKOFF, self.config.retry_backoff * 2.0 ** (count - 1))
        self.failures[key] = (count, now + wait)
        return key

    def _improve(self, verdict: str) -> None:
        """Collect a finished full optimisation; adopt its later placements into the current plan in a
        cycle where the world agrees with that plan (:func:`~dlgp_planner.plan_improvement.merge_improvement`)."""
        assert self.improver is not None
        finished = self.improver.poll()
        if finished is not None and finished[1] is not None:
            self._improved = (finished[0], finished[1])
        plan = self.monitor.plan
        if self._improved is None or plan is None:
            return
        plan_id, result = self._improved
        if plan_id != plan.plan_id:
            self._improved = None  # for a plan given up since
            return
        if verdict not in (Verdict.KEEP.value, Verdict.ADVANCE.value):
            return  # not now: the world does not agree with the plan this cycle
        self._improved = None
        if result.status == "kept_dts":
            return
        merged = merge_improvement(plan, result.actions, self.config.rules)
        if merged is not None:
            adopt_improvement(plan, merged, result.summary())
            self.improvements += 1

    def close(self) -> None:
        """Let a running background job go (it is a daemon thread)."""
        if self.improver is not None:
            self.improver.close()

    def _believe_done(self) -> None:
        """The controller reports the current action done but its object (not in the hand) has not been
        seen since (a camera above sees the hand hovering over it, or the poses lag the status): until
        perception shows it, the object is believed where the plan puts it (``beliefs``, stamped with the
        status's time), and where the last place of it puts it if it was placed again before being seen
        (a belief is replaced by a newer one). A belief goes as soon as a pose at least as new arrives."""
        plan, status = self.monitor.plan, self.status
        if plan is None or plan.current is None or status is None:
            return
        if not (status.refers_to(plan.plan_id, plan.seq) and status.state == State.DONE):
            return
        obj = plan.current.object
        seen = self.poses.get(obj)
        if status.holds == obj or (seen is not None and seen.stamp >= status.stamp):
            return
        expected = poses_of_state(plan.states[plan.seq + 1], status.stamp).get(obj)
        older = self.beliefs.get(obj)
        if expected is not None and (older is None or older.stamp < expected.stamp):
            # a belief from an earlier place of the same object, never seen since, gives way
            self.beliefs[obj] = expected

    def believed_poses(self) -> dict[str, BlockPose]:
        """The latest poses, each replaced by a newer belief (:meth:`_believe_done`); stale beliefs are
        dropped."""
        for name, belief in list(self.beliefs.items()):
            seen = self.poses.get(name)
            if seen is not None and seen.stamp >= belief.stamp:
                del self.beliefs[name]
        return {**self.poses, **self.beliefs}

    def _document(
        self, now: float, verdict: str, reason: str, elapsed: float, plan: TrackedPlan | None
    ) -> dict[str, Any]:
        if plan is not None:
            doc = plan.result.to_dict(self.problem.name)
        elif verdict == "wait":
            doc = PlanResult("exhausted", [], "dts", 0.0, 0, reason=reason).to_dict(self.problem.name)
        else:
            assert self.last_failure is not None
            doc = self.last_failure.to_dict(self.problem.name)
        times = np.array(self.cycle_times) * 1e3
        status = self.status
        freshness = pose_freshness(
            self.problem,
            self.poses,
            now,
            status.holds_after_gripper if status is not None else None,
            self.config.perception,
            None if status is None or status.ee is None else (status.ee[0], status.ee[1]),
            self._arm_view(),
        )
        doc.update(
            plan_id=None if plan is None else plan.plan_id,
            seq=None if plan is None else plan.seq,
            stamp=round(now, 6),
            revision=0 if plan is None else plan.revision,
            monitor={"verdict": verdict, "reason": reason},
            cycle={
                "last_ms": round(elapsed * 1e3, 3),
                "p50_ms": round(float(np.percentile(times, 50)), 3),
                "p95_ms": round(float(np.percentile(times, 95)), 3),
                "count": len(times),
            },
            poses={
                "stale": list(freshness.stale),
                "unseen": list(freshness.unseen),
                "shadowed": list(freshness.shadowed),
            },
        )
        return doc


def _lead(stamp: float, now: float | None) -> str | None:
    """Why ``stamp`` (s) is too far ahead of the clock ``now`` (s of sim time; None or <= 0: unknown, no
    check); None if it is not."""
    if now is None or now <= 0.0 or stamp <= now + MAX_LEAD:
        return None
    return f"stamped {stamp:.10g} s, {stamp - now:.4g} s ahead of the clock"
