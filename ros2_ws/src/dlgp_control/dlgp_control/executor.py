"""The action executor's state machine: from plan actions to one TCP setpoint per control cycle.

States (:class:`dlgp_interfaces.action_status.State`): idle (no action yet), executing, paused,
done, failed. What an action does is up to the skills (:mod:`dlgp_control.skills`); here:

- The same task republished (the planner does, at 10 Hz) never restarts it; after it is done or
  failed, the same task under a new ``(plan_id, seq)`` runs again.
- A new action replaces the current one safely: a gripper phase (grasp, release) finishes first; a held
  object is never let go unless the new action places it; an action that the hand's contents forbid
  fails at once with the reason, and the arm holds still where it is.
- Stale block poses, a rejected action document or no action document for too long (the node's
  ``action_timeout``, :meth:`ActionExecutor.set_stale_action`) pause the action: the arm holds still,
  the gripper as it was, with the reason; it resumes when fresh input returns, and time spent paused
  does not count toward phase limits.
- A phase's failure (a missed grasp, a dropped object, a goal missed, a time limit) fails the action;
  the arm then holds still where it is.
- With a ``park`` pose: once an action is over (done or failed) and no action document has come for
  the node's ``action_timeout``, the arm parks (:mod:`dlgp_control.skills.park`: out of the camera's
  way, with what the hand holds) and holds still there; the state stays done or failed, the phase is
  ``park`` on the way. A new action starts from wherever the arm is; a park that stalls or times out
  ends where the arm stopped (:attr:`ActionExecutor.park_outcome` says why).

Lengths in m, angles in rad, times in s of sim time, poses in the world frame (x forward, y left, z up).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from dlgp_interfaces.action_command import ActionCommand
from dlgp_interfaces.action_status import State, status_document
from dlgp_interfaces.hook import HookGeometry
from dlgp_interfaces.problem import Problem
from dlgp_interfaces.transforms import Pose

from dlgp_control.executor_config import ExecutorConfig
from dlgp_control.phases import Observation, Phase, PhaseName, Setpoint
from dlgp_control.skills.grip import Grip
from dlgp_control.skills.park import park_phases
from dlgp_control.skills.scene import Scene, UnknownFrameError
from dlgp_control.skills.sequence import ActionRefusedError, action_phases

HOLD: PhaseName = "hold"
"""The phase reported when none runs (done, failed, or idle after an action)."""

StatusKey = tuple[State, str | None, str | None, str | None, tuple[str, int] | None]
"""State, phase, reason, hand contents and ``(plan_id, seq)``: what a status document says that
matters to its reader (not the stamp, finger width or TCP position)."""


@dataclass(frozen=True)
class _InputFault:
    """Why the action input pauses the arm: a ``rejected`` document or a ``stale`` action topic."""

    kind: Literal["rejected", "stale"]
    reason: str


def _phase_cycle(phase: Phase, obs: Observation) -> tuple[Setpoint, str | None]:
    """One cycle of ``phase`` (started now if it has not been): its setpoint, and why it fails now
    (its own failure, or its time limit passed; None if neither)."""
    if phase.started is None:
        phase.start(obs)
    setpoint = phase.setpoint(obs)
    reason = phase.failure(obs)
    if reason is None and phase.elapsed(obs.t) > phase.timeout:
        reason = f"{phase.name} did not finish within {phase.timeout:.1f} s"
        progress = phase.progress(obs)
        if progress:
            reason = f"{reason}: {progress}"
    return setpoint, reason


class ActionExecutor:
    """Runs one action at a time and reports its status; call :meth:`step` every control cycle."""

    def __init__(
        self,
        problem: Problem,
        config: ExecutorConfig | None = None,
        hook: HookGeometry | None = None,
        park: Pose | None = None,
    ) -> None:
        self.config = config or ExecutorConfig()
        self.scene = Scene(problem, self.config, hook or HookGeometry())
        self.grip = Grip({n: d.width for n, d in self.scene.dims.items()}, self.config.width_tolerance)
        self._command: ActionCommand | None = None
        self._pending: ActionCommand | None = None
        self._state = State.IDLE
        self._reason: str | None = None
        self._phases: list[Phase] = []
        self._index = 0
        self._input_fault: _InputFault | None = None
        self._hold_pose: Pose | None = None
        """Where the arm holds still when no phase runs (None before the first cycle)."""
        self._paused_since: float | None = None
        self._before_pause: tuple[State, str | None] = (State.IDLE, None)
        self._last_setpoint: Setpoint | None = None
        """The last setpoint a running phase gave (its gripper opening is kept while paused)."""
        self.park = park
        """TCP pose (world) the arm parks at while no action runs and none comes; None: it holds still
        where the last action left it."""
        self._park_wanted = False
        self._park_phases: list[Phase] | None = None
        self._park_index = 0
        self.park_outcome: str | None = None
        """How the last park ended: ``parked``, or why it stopped short (None: none since the last action)."""

    # ----------------------------------------------------------------------------- inputs
    def submit(self, command: ActionCommand) -> None:
        """A (valid) action document arrived; the planner republishes the same one at 10 Hz."""
        self._input_fault = None
        current = self._command
        if current is not None and command.same_task(current):
            renumbered = (command.plan_id, command.seq) != (current.plan_id, current.seq)
            if not (renumbered and self._state.ended):
                self._command = command
                return
        self._pending = command

    def reject(self, reason: str) -> None:
        """A malformed action document arrived: hold still and say why until a valid one comes."""
        self._input_fault = _InputFault("rejected", reason)

    def set_stale_action(self, age: float) -> None:
        """No valid action document for ``age`` s (more than the node's ``action_timeout``): while an
        action runs (or is paused), hold still until one comes; after an action, park (if a ``park``
        pose is set and the arm has not parked since)."""
        if self._running():
            self._input_fault = _InputFault("stale", f"/dlgp/action stale ({age:.1f} s old)")
        else:
            self.clear_stale_action()
            if self.park is not None and self._command is not None and self.park_outcome is None:
                self._park_wanted = True

    def clear_stale_action(self) -> None:
        """Action documents arrive in time again (a rejected document still pauses)."""
        if self._input_fault is not None and self._input_fault.kind == "stale":
            self._input_fault = None

    # ----------------------------------------------------------------------------- queries
    def _running(self) -> bool:
        """Whether an action runs (executing, or paused while executing)."""
        if self._state == State.PAUSED:
            return self._before_pause[0] == State.EXECUTING
        return self._state == State.EXECUTING

    @property
    def parking(self) -> bool:
        """Whether the arm is on its way to the park pose."""
        return self._park_wanted and self._state != State.PAUSED

    @property
    def state(self) -> State:
        return self._state

    @property
    def reason(self) -> str | None:
        """Why the executor is paused or the action failed (None otherwise)."""
        return self._reason

    @property
    def command(self) -> ActionCommand | None:
        """The action document the state refers to (None before the first)."""
        return self._command

    @property
    def finished(self) -> bool:
        """Whether the last action submitted is over (done or failed) with no other waiting to start."""
        return self._state.ended and self._pending is None

    @property
    def held(self) -> str | None:
        """The object last grasped and not released (see :meth:`holds` for what the fingers say)."""
        return self.grip.held

    def holds(self, finger_width: float) -> str | None:
        """The object in the hand, judged by the finger width (None if the fingers do not match it)."""
        return self.grip.holds(finger_width)

    @property
    def phase(self) -> PhaseName | None:
        """The running phase; ``hold`` when none runs after an action; None before any."""
        if self._state in (State.EXECUTING, State.PAUSED) and self._index < len(self._phases):
            return self._phases[self._index].name
        if self.parking and self._park_phases is not None:
            return self._park_phases[self._park_index].name
        return HOLD if self._command is not None else None

    def status_key(self, obs: Observation) -> StatusKey:
        """What this cycle's status document says, apart from stamp, finger width and TCP position:
        a status is worth publishing at once when this changes."""
        command = self._command
        ids = None if command is None else (command.plan_id, command.seq)
        return (self._state, self.phase, self._reason, self.holds(obs.finger_width), ids)

    def report(self, obs: Observation, paused_reason: str | None = None) -> dict[str, Any]:
        """The ``dlgp-action-status/1`` document of this cycle; with ``paused_reason``, reported as
        paused for that reason, which the executor does not see (no joint states reach the node)."""
        position = obs.tcp.position
        return status_document(
            obs.t,
            self._state if paused_reason is None else State.PAUSED,
            self.phase,
            self._command,
            self.holds(obs.finger_width),
            obs.finger_width,
            self._reason if paused_reason is None else paused_reason,
            (float(position[0]), float(position[1]), float(position[2])),
        )

    # ----------------------------------------------------------------------------- the cycle
    def step(self, obs: Observation, poses_age: float | None) -> Setpoint:
        """The setpoint of this cycle; ``poses_age`` = sim time since the last block poses (None: never)."""
        if self._hold_pose is None:
            self._hold_pose = obs.tcp
        stale = None
        if poses_age is None:
            stale = "no block poses received yet"
        elif poses_age > self.config.pose_timeout:
            stale = f"block poses stale ({poses_age:.2f} s old)"
        pause_reason = (self._input_fault.reason if self._input_fault is not None else None) or stale
        if pause_reason is not None:
            return self._pause(obs, pause_reason)
        if self._state == State.PAUSED:
            self._resume(obs)
        current = self._current()
        in_gripper_phase = (
            self._state == State.EXECUTING and current is not None and not current.interruptible
        )
        if self._pending is not None and not in_gripper_phase:
            command, self._pending = self._pending, None
            self._begin(command, obs)
        if self._state != State.EXECUTING:
            return self._park(obs) if self._park_wanted else self._hold(obs)
        try:
            return self._run(obs)
        except UnknownFrameError as exc:
            self._fail(obs, f"no pose known for {exc.args[0]!r}")
            return self._hold(obs)

    def _current(self) -> Phase | None:
        return self._phases[self._index] if self._index < len(self._phases) else None

    def _run(self, obs: Observation) -> Setpoint:
        phase = self._phases[self._index]
        setpoint, reason = _phase_cycle(phase, obs)
        if reason is not None:
            self._fail(obs, reason)
            return self._hold(obs)
        if phase.goes_back(obs) and self._index > 0:
            self._index -= 1
            self._phases[self._index].start(obs)
            return setpoint
        if phase.finished(obs, setpoint):
            reason = phase.done(obs)
            if reason is not None:
                self._fail(obs, reason)
                return self._hold(obs)
            self._index += 1
            if self._index >= len(self._phases):
                self._state, self._reason = State.DONE, None
                self._hold_pose = setpoint.tcp
            else:
                self._phases[self._index].start(obs)
        self._last_setpoint = setpoint
        return setpoint

    def _park(self, obs: Observation) -> Setpoint:
        """This cycle's setpoint on the way to the park pose; holds where the arm is if the way fails."""
        assert self.park is not None
        if self._park_phases is None:
            self._park_phases, self._park_index = park_phases(self.scene, self.grip, self.park, obs), 0
        phase = self._park_phases[self._park_index]
        setpoint, reason = _phase_cycle(phase, obs)
        if reason is not None:
            self._end_park(obs.tcp, reason)
            return self._hold(obs)
        if phase.finished(obs, setpoint):
            self._park_index += 1
            if self._park_index >= len(self._park_phases):
                self._end_park(setpoint.tcp, "parked")
            else:
                self._park_phases[self._park_index].start(obs)
        return setpoint

    def _end_park(self, hold: Pose, outcome: str) -> None:
        self._hold_pose, self.park_outcome = hold, outcome
        self._park_wanted, self._park_phases = False, None

    def _hold(self, obs: Observation) -> Setpoint:
        assert self._hold_pose is not None
        opening = 0.0 if self.holds(obs.finger_width) is not None else self.scene.empty_opening
        return Setpoint(self._hold_pose, opening)

    def _pause(self, obs: Observation, reason: str) -> Setpoint:
        """Hold still where the arm is, gripper as it was, until the reason clears."""
        if self._state != State.PAUSED:
            self._before_pause = (self._state, self._reason)
            self._state, self._paused_since = State.PAUSED, obs.t
            self._hold_pose = obs.tcp
        self._reason = reason
        last = self._last_setpoint
        opening = (
            last.opening if self._before_pause[0] == State.EXECUTING and last else self._hold(obs).opening
        )
        assert self._hold_pose is not None
        return Setpoint(self._hold_pose, opening)

    def _resume(self, obs: Observation) -> None:
        if self._paused_since is not None:
            for phase in [*self._phases, *(self._park_phases or [])]:
                phase.shift(obs.t - self._paused_since)
        self._paused_since = None
        self._state, self._reason = self._before_pause

    def _fail(self, obs: Observation, reason: str) -> None:
        self._state, self._reason = State.FAILED, reason
        self._hold_pose = obs.tcp
        self.grip.forget_unless_held(obs.finger_width)

    def _begin(self, command: ActionCommand, obs: Observation) -> None:
        """Start ``command`` now, from what the hand holds (an object the fingers lost is forgotten)."""
        self._command, self._reason, self._index = command, None, 0
        self._paused_since = None
        self._park_wanted, self._park_phases, self.park_outcome = False, None, None
        self.grip.forget_unless_held(obs.finger_width)
        try:
            phases = action_phases(command, obs, self.scene, self.grip)
        except ActionRefusedError as exc:
            self._fail(obs, exc.reason)
            return
        except UnknownFrameError as exc:
            self._fail(obs, f"no pose known for {exc.args[0]!r}")
            return
        self._phases = phases
        self._state = State.EXECUTING if phases else State.DONE
