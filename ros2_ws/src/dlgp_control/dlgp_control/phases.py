"""Phases of an action: each one a TCP setpoint (re-resolved every cycle) and a finishing condition.

A phase's target is a function of the latest :class:`Observation` (TCP pose, finger width, block poses),
so targets given in the frame of a block follow that block when it moves. Phases are small and
generic; the skills (:mod:`dlgp_control.skills`) string them together into pick / place / pull, and
subclass them where a phase keeps state of its own (an anchor recorded when it starts, say);
:class:`dlgp_control.executor.ActionExecutor` steps them.
Lengths in m, angles in rad, times in s (sim time), poses in the world frame.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from dlgp_description.panda import ARM_LOWER, ARM_UPPER
from dlgp_interfaces.transforms import Pose

from dlgp_control.osc import orientation_error

PhaseName = str
"""One of approach, descend, grasp, lift, transit, place, release, retreat, hook, drag, hold."""


@dataclass(frozen=True)
class Observation:
    """What the executor knows at one control cycle.

    ``t`` sim time (s); ``tcp`` TCP pose (world); ``tcp_speed`` its linear speed (m/s);
    ``finger_width`` opening between the pads (m); ``poses`` latest world pose of every block and of the
    tool (centre of a block; the tool frame of :mod:`dlgp_sim.hook`), as last seen, and ``seen`` the sim
    time (s) each was last seen (a block under the hand is not seen: its pose is older); ``q`` the arm's
    joint positions.
    """

    t: float
    tcp: Pose
    tcp_speed: float
    finger_width: float
    poses: Mapping[str, Pose]
    seen: Mapping[str, float] = field(default_factory=dict)
    q: tuple[float, ...] = ()
    """The arm's seven joint positions (rad), panda_joint1..7 (empty when the caller does not give them)."""


@dataclass(frozen=True)
class Setpoint:
    """What the arm and the gripper are asked to do now.

    ``tcp`` target TCP pose (world); ``opening`` commanded gripper opening (m, 0 = grasp);
    ``max_speed`` cap on the TCP's approach speed (m/s), None for the controller's default;
    ``feed_forward``: the target follows an object that is not in the hand, so the controller may feed
    the target's velocity forward (never for a target tied to the held object: that would feed the
    hand's own motion back into itself).
    """

    tcp: Pose
    opening: float
    max_speed: float | None = None
    feed_forward: bool = False


TargetFn = Callable[[Observation], Pose]
CheckFn = Callable[[Observation], str | None]
"""Returns a failure reason (the action fails at once) or None."""


@dataclass(frozen=True)
class Tolerance:
    """A reach is finished when the TCP is within ``position`` (m) and ``angle`` (rad) of its target and
    slower than ``speed`` (m/s); or, with ``blocked`` set, when it has been slower than ``speed`` for
    ``blocked`` s within ``blocked_distance`` (m): a contact stops it short (placing on a block)."""

    position: float
    angle: float
    speed: float
    blocked: float | None = None
    blocked_distance: float = 0.015


class Phase:
    """Base phase: a named setpoint generator with a finishing condition and a time limit (s).

    The executor calls, every cycle of the phase: :meth:`setpoint`, :meth:`failure`, then
    :meth:`goes_back` and :meth:`finished`; and :meth:`start` when the phase begins (again each time it
    is re-entered), :meth:`done` once when it finishes. Subclasses that keep state record it in
    :meth:`start` (calling ``super().start``) and may judge the outcome in :meth:`done`."""

    interruptible = True
    """Whether a new action may replace the current one during this phase (gripper phases: no)."""

    def __init__(self, name: PhaseName, timeout: float) -> None:
        self.name = name
        self.timeout = timeout
        self.started: float | None = None
        """Sim time (s) the phase began, shifted by the time spent paused since; None before."""

    def start(self, obs: Observation) -> None:
        """The phase begins (or begins again) at this cycle."""
        self.started = obs.t

    def elapsed(self, t: float) -> float:
        """Time (s) in the phase at sim time ``t``, paused time excluded."""
        return 0.0 if self.started is None else t - self.started

    def setpoint(self, obs: Observation) -> Setpoint:
        raise NotImplementedError

    def finished(self, obs: Observation, setpoint: Setpoint) -> bool:
        raise NotImplementedError

    def failure(self, obs: Observation) -> str | None:
        """A reason to abandon the action now, or None."""
        return None

    def goes_back(self, obs: Observation) -> bool:
        """Whether the action returns to the previous phase now (its object moved away)."""
        return False

    def progress(self, obs: Observation) -> str:
        """Where the phase stands now, for a failure's reason (empty: nothing to say)."""
        return ""

    def done(self, obs: Observation) -> str | None:
        """The phase has finished: act on it; a returned reason fails the action."""
        return None

    def shift(self, dt: float) -> None:
        """Delay the phase's clock by ``dt`` s (time spent paused does not count)."""
        if self.started is not None:
            self.started += dt


STALL_TIME = 2.0
"""A reach whose TCP has stood still this long (s) short of its target fails at once, with the cause."""
STALL_SPEED = 0.005
"""Standing still: the TCP slower than this (m/s)."""
STALL_DISTANCE = 0.015
"""Far from the target: further than this (m); nearer (but beyond the phase's tolerance) a still TCP
is stalled only if it does not close in by :data:`STALL_CLOSE` either."""
STALL_TURN = 0.01
"""A TCP standing still within :data:`STALL_DISTANCE` but turned from its target by more than the
phase's angle tolerance is stalled too unless its angle error shrinks by this much (rad) within
:data:`STALL_TIME` (a wrist at its joint limit: adversarial OP-6 seed 0, joint 7 at -2.90 rad, the
approach reported only at its 8 s time limit)."""
STALL_CLOSE = 0.001
"""A TCP standing still short of its target but within :data:`STALL_DISTANCE` (beyond the phase's
position tolerance) is stalled too unless it closes in by this much (m) within :data:`STALL_TIME`
(Tower-8 seed 3, closed loop: a pick's descent held 9 mm above its grasp, at 0 mm/s, reported only
at its 8 s time limit)."""
LIMIT_NEAR = 0.02
"""A joint within this (rad) of its limit is named as at it."""


def joints_at_limits(q: Sequence[float]) -> list[str]:
    """The arm's joints within :data:`LIMIT_NEAR` of a limit, as "joint 7 at its lower limit (-2.90 rad)"."""
    out = []
    for i, (qi, lo, hi) in enumerate(zip(q, ARM_LOWER, ARM_UPPER, strict=False)):
        if qi <= lo + LIMIT_NEAR:
            out.append(f"joint {i + 1} at its lower limit ({qi:.2f} rad)")
        elif qi >= hi - LIMIT_NEAR:
            out.append(f"joint {i + 1} at its upper limit ({qi:.2f} rad)")
    return out


def _offset_text(offset: np.ndarray) -> str:
    """A target-minus-TCP offset (m) as the text 'N mm from its target (+H mm in height, S mm
    sideways', its bracket left open for what the caller adds."""
    return (
        f"{1000 * float(np.linalg.norm(offset)):.0f} mm from its target "
        f"({1000 * float(offset[2]):+.0f} mm in height, {1000 * float(np.linalg.norm(offset[:2])):.0f} mm sideways"
    )


class Reach(Phase):
    """Move the TCP to ``target`` (re-resolved every cycle) with the gripper at ``opening``; finished
    at ``tolerance`` or as soon as ``done_when`` holds. A TCP that stands still (slower than
    :data:`STALL_SPEED`) for :data:`STALL_TIME`, further than :data:`STALL_DISTANCE` from the target
    or nearer but beyond its tolerance without closing in by :data:`STALL_CLOSE` (or turned from it
    without turning toward it), fails the action at once, saying where it stopped: something holds the
    hand (a neighbour under the palm, a finger on a block's edge, the arm at the edge of its reach),
    and the planner should know now, not at the time limit."""

    def __init__(
        self,
        name: PhaseName,
        target: TargetFn,
        opening: float,
        tolerance: Tolerance,
        timeout: float,
        check: CheckFn | None = None,
        max_speed: float | None = None,
        done_when: Callable[[Observation], bool] | None = None,
        back_when: Callable[[Observation], bool] | None = None,
        slow_within: float = float("inf"),
        follows_object: bool | Callable[[], bool] = False,
    ) -> None:
        super().__init__(name, timeout)
        self.follows_object = follows_object
        """The target is in the frame of an object not in the hand (see :attr:`Setpoint.feed_forward`),
        always or while the callable says so."""
        self.back_when = back_when
        """When true, the executor returns to the previous phase (the object moved away: re-approach)."""
        self.target = target
        self.opening = opening
        self.tolerance = tolerance
        self.check = check
        self.max_speed = max_speed
        self.done_when = done_when
        self.slow_within = slow_within
        """``max_speed`` applies only within this distance (m) of the target (a gentle touch-down)."""
        self._slow_since: float | None = None
        self._still_since: float | None = None
        self._still_angle = float("inf")
        self._still_distance = float("inf")
        self._last_target: Pose | None = None

    def setpoint(self, obs: Observation) -> Setpoint:
        target = self.target(obs)
        self._last_target = target
        near = float(np.linalg.norm(target.position - obs.tcp.position)) < self.slow_within
        follows = self.follows_object() if callable(self.follows_object) else self.follows_object
        return Setpoint(target, self.opening, self.max_speed if near else None, follows)

    def finished(self, obs: Observation, setpoint: Setpoint) -> bool:
        if self.done_when is not None and self.done_when(obs):
            return True
        tol = self.tolerance
        distance = float(np.linalg.norm(setpoint.tcp.position - obs.tcp.position))
        angle = float(np.linalg.norm(orientation_error(setpoint.tcp.rotation, obs.tcp.rotation)))
        slow = obs.tcp_speed < tol.speed
        if distance < tol.position and angle < tol.angle and slow:
            return True
        if tol.blocked is None:
            return False
        if slow and distance < tol.blocked_distance and angle < tol.angle:
            if self._slow_since is None:
                self._slow_since = obs.t
            return obs.t - self._slow_since >= tol.blocked
        self._slow_since = None
        return False

    def failure(self, obs: Observation) -> str | None:
        reason = None if self.check is None else self.check(obs)
        return reason if reason is not None else self._stalled(obs)

    def _error(self, obs: Observation) -> tuple[np.ndarray, float, float]:
        """The last target's position minus the TCP's (m, world), its norm (m) and the orientation
        error (rad); :attr:`_last_target` must be set."""
        assert self._last_target is not None
        offset = self._last_target.position - obs.tcp.position
        angle = float(np.linalg.norm(orientation_error(self._last_target.rotation, obs.tcp.rotation)))
        return offset, float(np.linalg.norm(offset)), angle

    def progress(self, obs: Observation) -> str:
        """The TCP's offset from the last target and its speed (and joints at their limits): what a
        time limit's failure reports, so that a reach that crept or circled says how far it got."""
        if self._last_target is None:
            return ""
        offset, _, angle = self._error(obs)
        text = (
            f"the TCP {_offset_text(offset)}, {np.degrees(angle):.0f} deg turned), "
            f"moving at {1000 * obs.tcp_speed:.0f} mm/s"
        )
        limits = joints_at_limits(obs.q)
        return f"{text}, {', '.join(limits)}" if limits else text

    def _stalled(self, obs: Observation) -> str | None:
        if self._last_target is None:
            return None
        offset, distance, angle = self._error(obs)
        far = distance > STALL_DISTANCE
        short = distance > self.tolerance.position
        turned = angle > self.tolerance.angle
        if obs.tcp_speed >= STALL_SPEED or not (short or turned):
            self._still_since = None
            return None
        progress = angle < self._still_angle - STALL_TURN or distance < self._still_distance - STALL_CLOSE
        if self._still_since is None or (not far and progress):
            # still, or still turning or closing in toward it
            self._still_since, self._still_angle, self._still_distance = obs.t, angle, distance
            return None
        if obs.t - self._still_since < STALL_TIME:
            return None
        limits = joints_at_limits(obs.q)
        held = f"{', '.join(limits)}" if limits else "the hand is held"
        if short:
            return f"{self.name} stalled {_offset_text(offset)}) with the TCP still for {STALL_TIME:.1f} s: {held}"
        return (
            f"{self.name} stalled {np.degrees(angle):.0f} deg from its target's orientation "
            f"({1000 * distance:.0f} mm from its position) with the TCP still for {STALL_TIME:.1f} s: "
            f"{held if limits else 'the wrist does not turn'}"
        )

    def start(self, obs: Observation) -> None:
        super().start(obs)
        self._still_since = None

    def shift(self, dt: float) -> None:
        super().shift(dt)
        self._still_since = None

    def goes_back(self, obs: Observation) -> bool:
        return self.back_when is not None and self.back_when(obs)


class Actuate(Phase):
    """Hold the TCP at ``target`` while the gripper goes to ``opening``; finished after ``duration`` s
    once the fingers have stopped (width changing slower than ``still_rate`` m/s) and ``ready`` holds.
    A gripper phase finishes before a new action may replace it."""

    interruptible = False

    def __init__(
        self,
        name: PhaseName,
        target: TargetFn,
        opening: float,
        duration: float,
        timeout: float,
        ready: Callable[[float], bool] | None = None,
        still_rate: float = 0.005,
    ) -> None:
        super().__init__(name, timeout)
        self.target = target
        self.opening = opening
        self.duration = duration
        self.ready = ready
        self.still_rate = still_rate
        self._last: tuple[float, float] | None = None
        self._rate = float("inf")

    def setpoint(self, obs: Observation) -> Setpoint:
        return Setpoint(self.target(obs), self.opening)

    def finished(self, obs: Observation, setpoint: Setpoint) -> bool:
        if self._last is None:
            self._last = (obs.t, obs.finger_width)
        elif obs.t - self._last[0] >= 0.05:  # rate over 50 ms windows: one step's change is noise
            self._rate = abs(obs.finger_width - self._last[1]) / (obs.t - self._last[0])
            self._last = (obs.t, obs.finger_width)
        rate = self._rate
        if self.elapsed(obs.t) < self.duration or rate > self.still_rate:
            return False
        return self.ready is None or self.ready(obs.finger_width)
