"""From plan actions to TCP setpoints: move / pick / place / pull as sequences of phases.

- pick X: approach (above X at transit height), descend (to the grasp pose), grasp (close, force-limited),
  lift (straight up); move X = pick X + place X; place X: transit (above the goal), place (down onto
  it), release (open), retreat (up). Pull X with the hook in hand: approach (the hook's foot above a
  point just behind X on its radial line), hook (lower the foot there), drag (along the radial line
  until X's centre reaches ``to``), retreat (lift the hook).
- Grasp and goal targets are poses of the object in the frame of the block they refer to (or world, or
  the holder), resolved again at every cycle from the latest poses: the arm follows a block that moves.
  Once an object is in the hand, no target refers to its own pose any more (it moves with the hand).
- What the hand holds is judged by the finger width: holding X means an opening within
  ``width_tolerance`` of X's width across the pads. A width that drops below it fails the action.
- A new action replaces the current one safely: a gripper phase (grasp, release) finishes first; a held
  object is never let go unless the new action places it; an action that the hand's contents forbid
  fails at once with the reason, and the arm holds still where it is.
- Stale block poses or a rejected action document pause the action (the arm holds still) with the
  reason; it resumes when fresh input returns; time spent paused does not count toward phase limits.

Lengths in m, angles in rad, times in s of sim time, poses in the world frame (x forward, y left, z up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from dlgp_description.panda import MAX_OPENING
from dlgp_interfaces.action_command import HOLDER, WORLD, ActionCommand, ObjectTarget
from dlgp_interfaces.action_status import State, status_document
from dlgp_interfaces.hand import Neighbour, lowest_tcp
from dlgp_interfaces.hook import HookGeometry
from dlgp_interfaces.problem import Problem
from dlgp_interfaces.transforms import Pose, nearest_equivalent, top_down_hand, wrap_angle, yaw_rotation

from dlgp_control.phases import Actuate, Observation, Phase, Reach, Setpoint, Tolerance


@dataclass(frozen=True)
class ExecutorConfig:
    """Geometry and timing of the phases (m, rad, s, m/s)."""

    hover: float = 0.08
    """TCP height above a placed object's top when retreating, and the least above a grasp."""
    safe_margin: float = 0.06
    """Clearance between the lowest point of the hand (or what it holds) and the tallest object, in transit."""
    min_transit_height: float = 0.15
    grasp_depth: float = 0.02
    """The pads close this far below a block's top face (at most half its height)."""
    min_grasp_depth: float = 0.012
    """A grasp raised to clear the neighbours keeps the TCP at least this far below the block's top."""
    open_margin: float = 0.012
    """Opening beyond the object's width while approaching and after releasing."""
    place_lift: float = 0.004
    """The object is released this far above its goal height."""
    tolerance: float = 0.004
    via_tolerance: float = 0.015
    angle_tolerance: float = 0.04
    settle_speed: float = 0.02
    place_speed: float = 0.08
    """Speed cap (m/s) for the last 3 cm down onto a goal."""
    follow_tolerance: float = 0.015
    """A target that drifts this far sideways during a descent sends the arm back to approach."""
    grasp_time: float = 0.4
    release_time: float = 0.3
    phase_timeout: float = 8.0
    width_tolerance: float = 0.008
    pad_below_tcp: float = 0.0095
    """How far the finger pads reach below the TCP."""
    tool_droop: float = 0.35
    """The hook pitches in the grasp (its weight against the pads' torsional friction) by up to this
    much (rad, 15 degrees measured in MuJoCo): its tip hangs lower than the handle in transit."""
    hook_gap: float = 0.025
    """Gap between a block's far face and the hook's foot when the foot comes down."""
    drag_height: float = 0.003
    """Height of the hook's underside above the table while dragging."""
    drag_speed: float = 0.12
    pull_tolerance: float = 0.01
    goal_check: float = 0.02
    """A placed or pulled object further than this from its goal fails the action."""
    pose_timeout: float = 0.5
    """Block poses older than this (sim time) are stale: the arm holds still."""


@dataclass(frozen=True)
class ObjectDims:
    """``width`` across the pads when grasped (m), ``height`` (m), whether it is the tool."""

    width: float
    height: float
    is_tool: bool = False


class UnknownFrameError(LookupError):
    """A target refers to a block or tool that no pose message has named yet."""


class ActionExecutor:
    """Runs one action at a time and reports its status; call :meth:`step` every control cycle."""

    def __init__(
        self, problem: Problem, config: ExecutorConfig | None = None, hook: HookGeometry | None = None
    ) -> None:
        self.problem = problem
        self.config = config or ExecutorConfig()
        self.hook = hook or HookGeometry()
        self.dims: dict[str, ObjectDims] = {b.name: ObjectDims(b.size, b.height) for b in problem.blocks}
        if problem.tool is not None:
            self.dims[problem.tool.name] = ObjectDims(self.hook.width, self.hook.height, True)
        self.command: ActionCommand | None = None
        self.state: State = "idle"
        self.reason: str | None = None
        self.phases: list[Phase] = []
        self.index = 0
        self.held: str | None = None
        self.hand_offset: Pose | None = None
        """Pose of the TCP in the held object's frame (set at the grasp)."""
        self.pending: ActionCommand | None = None
        self.rejected: str | None = None
        self.hold_pose: Pose | None = None
        self.opening = min(MAX_OPENING, max(d.width for d in self.dims.values()) + self.config.open_margin)
        self._paused_since: float | None = None
        self._before_pause: tuple[State, str | None] = ("idle", None)
        self._last_setpoint: Setpoint | None = None

    # ----------------------------------------------------------------------------- inputs
    def submit(self, command: ActionCommand) -> None:
        """A (valid) action document arrived; the planner republishes the same one at 10 Hz."""
        self.rejected = None
        current = self.command
        if current is not None and command.same_task(current):
            renumbered = (command.plan_id, command.seq) != (current.plan_id, current.seq)
            if not (renumbered and self.state in ("done", "failed")):
                self.command = command
                return
        self.pending = command

    def reject(self, reason: str) -> None:
        """A malformed action document arrived: hold still and say why until a valid one comes."""
        self.rejected = reason

    # ----------------------------------------------------------------------------- queries
    def holds(self, finger_width: float) -> str | None:
        """The object in the hand, judged by the finger width (None if the fingers do not match it)."""
        if self.held is None:
            return None
        width = self.dims[self.held].width
        return self.held if abs(finger_width - width) <= self.config.width_tolerance else None

    @property
    def phase(self) -> str | None:
        if self.state in ("executing", "paused") and self.index < len(self.phases):
            return self.phases[self.index].name
        return "hold" if self.command is not None else None

    def status(self, obs: Observation) -> dict[str, Any]:
        """The ``dlgp-action-status/1`` document of this cycle."""
        position = obs.tcp.position
        return status_document(
            obs.t,
            self.state,
            self.phase,
            self.command,
            self.holds(obs.finger_width),
            obs.finger_width,
            self.reason,
            (float(position[0]), float(position[1]), float(position[2])),
        )

    # ----------------------------------------------------------------------------- the cycle
    def step(self, obs: Observation, poses_age: float | None) -> Setpoint:
        """The setpoint of this cycle; ``poses_age`` = sim time since the last block poses (None: never)."""
        if self.hold_pose is None:
            self.hold_pose = obs.tcp
        stale = None
        if poses_age is None:
            stale = "no block poses received yet"
        elif poses_age > self.config.pose_timeout:
            stale = f"block poses stale ({poses_age:.2f} s old)"
        pause_reason = self.rejected or stale
        if pause_reason is not None:
            return self._pause(obs, pause_reason)
        if self.state == "paused":
            self._resume(obs)
        in_gripper_phase = self.state == "executing" and isinstance(self._current(), Actuate)
        if self.pending is not None and not in_gripper_phase:
            command, self.pending = self.pending, None
            self._begin(command, obs)
        if self.state != "executing":
            return self._hold(obs)
        try:
            return self._run(obs)
        except UnknownFrameError as exc:
            self._fail(obs, f"no pose known for {exc.args[0]!r}")
            return self._hold(obs)

    def _current(self) -> Phase | None:
        return self.phases[self.index] if self.index < len(self.phases) else None

    def _run(self, obs: Observation) -> Setpoint:
        phase = self.phases[self.index]
        if phase.started is None:
            phase.start(obs)
        setpoint = phase.setpoint(obs)
        reason = phase.failure(obs)
        if reason is None and phase.elapsed(obs.t) > phase.timeout:
            reason = f"{phase.name} did not finish within {phase.timeout:.1f} s"
        if reason is not None:
            self._fail(obs, reason)
            return self._hold(obs)
        if (
            isinstance(phase, Reach)
            and phase.back_when is not None
            and phase.back_when(obs)
            and self.index > 0
        ):
            self.index -= 1
            self._restart(self.phases[self.index], obs)
            return setpoint
        if phase.finished(obs, setpoint):
            reason = phase.on_done(obs) if phase.on_done is not None else None
            if reason is not None:
                self._fail(obs, reason)
                return self._hold(obs)
            self.index += 1
            if self.index >= len(self.phases):
                self.state, self.reason = "done", None
                self.hold_pose = setpoint.tcp
            else:
                self._restart(self.phases[self.index], obs)
        self._last_setpoint = setpoint
        return setpoint

    @staticmethod
    def _restart(phase: Phase, obs: Observation) -> None:
        phase.started = None
        phase.start(obs)

    def _hold(self, obs: Observation) -> Setpoint:
        assert self.hold_pose is not None
        opening = 0.0 if self.holds(obs.finger_width) is not None else self.opening
        return Setpoint(self.hold_pose, opening)

    def _pause(self, obs: Observation, reason: str) -> Setpoint:
        """Hold still where the arm is, gripper as it was, until the reason clears."""
        if self.state != "paused":
            self._before_pause = (self.state, self.reason)
            self.state, self._paused_since = "paused", obs.t
            self.hold_pose = obs.tcp
        self.reason = reason
        executing = self._before_pause[0] == "executing" and self._last_setpoint is not None
        opening = (
            self._last_setpoint.opening if executing and self._last_setpoint else self._hold(obs).opening
        )
        assert self.hold_pose is not None
        return Setpoint(self.hold_pose, opening)

    def _resume(self, obs: Observation) -> None:
        if self._paused_since is not None:
            for phase in self.phases:
                phase.shift(obs.t - self._paused_since)
        self._paused_since = None
        self.state, self.reason = self._before_pause

    def _fail(self, obs: Observation, reason: str) -> None:
        self.state, self.reason = "failed", reason
        self.hold_pose = obs.tcp
        if self.held is not None and self.holds(obs.finger_width) is None:
            self.held, self.hand_offset = None, None

    # ----------------------------------------------------------------------------- starting an action
    def _begin(self, command: ActionCommand, obs: Observation) -> None:
        self.command, self.reason, self.index = command, None, 0
        self._paused_since = None
        holds = self.holds(obs.finger_width)
        if holds is None:
            self.held, self.hand_offset = None, None
        action = command.action
        name = action.object
        if name not in self.dims:
            self._fail(obs, f"unknown object {name!r}")
            return
        goal = command.target("goal")
        phases: list[Phase] = []
        if action.kind in ("pick", "move"):
            if holds == name:
                if action.kind == "pick":
                    self.state, self.phases = "done", []
                    return
            elif holds is not None:
                self._fail(obs, f"hand holds {holds}: cannot pick {name}")
                return
            else:
                grasp = command.target("grasp")
                assert grasp is not None
                phases += self._pick_phases(name, grasp, goal, obs)
            if action.kind == "move":
                assert goal is not None
                phases += self._place_phases(name, goal)
        elif action.kind == "place":
            if holds != name:
                self._fail(
                    obs, f"hand holds {holds}, not {name}: cannot place it" if holds else "hand is empty"
                )
                return
            assert goal is not None
            phases += self._place_phases(name, goal)
        else:  # pull
            tool = self.problem.tool.name if self.problem.tool is not None else None
            if tool is None or holds != tool:
                self._fail(obs, f"a pull needs the tool in the hand (holds {holds})")
                return
            if self.dims[name].is_tool:
                self._fail(obs, "cannot pull the tool with itself")
                return
            assert goal is not None
            phases += self._pull_phases(name, goal)
        if obs.tcp.position[2] < self._transit_z(obs, exclude=None) - 0.03:
            phases.insert(0, self._rise())
        self.phases, self.state = phases, "executing"

    # ----------------------------------------------------------------------------- geometry
    def frame_pose(self, frame: str, obs: Observation) -> Pose:
        """World pose of a target frame, from the latest poses (blocks flattened to their yaw)."""
        if frame == WORLD:
            return Pose.identity()
        if frame == HOLDER:
            if self.problem.tool is None:
                raise UnknownFrameError(HOLDER)
            x, y, yaw = self.problem.tool.holder
            return Pose.from_xyz_yaw(x, y, self.hook.height / 2.0, yaw)
        pose = obs.poses.get(frame)
        if pose is None:
            raise UnknownFrameError(frame)
        return Pose(pose.position, yaw_rotation(pose.yaw))

    def _top(self, name: str, pose: Pose) -> float:
        return float(pose.position[2]) + self.dims[name].height / 2.0

    def _transit_z(self, obs: Observation, exclude: str | None) -> float:
        """TCP height that clears every object by ``safe_margin`` with what the hand holds."""
        cfg = self.config
        tops = [self._top(n, p) for n, p in obs.poses.items() if n in self.dims and n != exclude]
        below = cfg.pad_below_tcp
        if exclude is not None and self.hand_offset is not None:
            below = max(below, float(self.hand_offset.position[2]) + self.dims[exclude].height / 2.0)
            if self.dims[exclude].is_tool and self.problem.tool is not None:
                below += self.problem.tool.hook_reach * math.sin(cfg.tool_droop)
        return max(cfg.min_transit_height, max(tops, default=0.0) + cfg.safe_margin + below)

    def _grasp_offset(self, name: str, delta: float, raise_by: float = 0.0) -> Pose:
        """TCP pose in the object's frame for a top-down grasp with the hand at yaw ``delta`` to it,
        ``raise_by`` (m) above the usual depth (to clear the neighbours, see :meth:`_choose_grasp`)."""
        dims = self.dims[name]
        z = 0.0 if dims.is_tool else dims.height / 2.0 - min(self.config.grasp_depth, dims.height / 2.0)
        return Pose(np.array([0.0, 0.0, z + raise_by]), top_down_hand(delta))

    def _choose_grasp(
        self, name: str, obs: Observation, goal_yaw_and_xy: tuple[float, Any] | None
    ) -> tuple[float, float]:
        """Hand yaw relative to the object and how much higher than usual to grasp it: near the arm's
        neutral wrist at grasp and goal, fingers closing away from close neighbours, and the palm and
        fingers clear of the neighbours' tops (:mod:`dlgp_interfaces.hand`): a grasp axis along
        which a tall neighbour would meet the palm is raised, or avoided when raising is not enough."""
        pose = self.frame_pose(name, obs)
        dims = self.dims[name]
        options = [0.0, math.pi] if dims.is_tool else [k * math.pi / 2.0 for k in range(4)]
        top = self._top(name, pose)
        neighbours = [
            Neighbour(float(p.position[0]), float(p.position[1]), p.yaw, self.dims[o].width, self._top(o, p))
            for o, p in obs.poses.items()
            if o != name and o in self.dims and not self.dims[o].is_tool
        ]
        nominal = float(self._grasp_offset(name, 0.0).position[2]) + float(pose.position[2])
        highest = top - self.config.min_grasp_depth
        opening = min(MAX_OPENING, dims.width + self.config.open_margin)
        best, best_raise, best_cost = options[0], 0.0, math.inf
        for delta in options:
            psi = pose.yaw + delta
            cost = abs(wrap_angle(psi - math.atan2(pose.position[1], pose.position[0])))
            if goal_yaw_and_xy is not None:
                goal_yaw, xy = goal_yaw_and_xy
                psi_goal = goal_yaw + delta
                cost = max(cost, abs(wrap_angle(psi_goal - math.atan2(xy[1], xy[0]))))
            axis = np.array([math.sin(psi), -math.cos(psi)])  # the TCP's y axis: where the pads go
            for other, other_pose in obs.poses.items():
                if other == name or other not in self.dims:
                    continue
                offset = other_pose.position[:2] - pose.position[:2]
                distance = float(np.linalg.norm(offset))
                reaches_pads = self._top(other, other_pose) > top - self.config.grasp_depth - 0.01
                if 1e-6 < distance < dims.width + 0.07 and reaches_pads:
                    cost += 3.0 * abs(float(axis @ offset)) / distance
            raise_by = 0.0
            if not dims.is_tool:
                lowest, _ = lowest_tcp(
                    float(pose.position[0]), float(pose.position[1]), psi, opening, neighbours
                )
                raise_by = max(0.0, min(lowest, highest) - nominal)
                cost += 10.0 * raise_by + (100.0 if lowest > highest else 0.0)
            if cost < best_cost:
                best, best_raise, best_cost = delta, raise_by, cost
        return best, best_raise

    def _goal_pose(self, name: str, goal: ObjectTarget, obs: Observation) -> Pose:
        """World pose of the object at its goal, resolved now (a block on a block: nearest of 4 yaws)."""
        pose = self.frame_pose(goal.frame, obs) @ Pose.from_xyz_yaw(*goal.position, goal.yaw)
        if goal.frame not in (WORLD, HOLDER) and not self.dims[name].is_tool and self.hand_offset is not None:
            current = (obs.tcp @ self.hand_offset.inverse()).yaw
            yaw = nearest_equivalent(pose.yaw, current, math.pi / 2.0)
            pose = Pose(pose.position, yaw_rotation(yaw))
        return pose

    # ----------------------------------------------------------------------------- phase builders
    def _tol(self, precise: bool) -> Tolerance:
        cfg = self.config
        if precise:
            return Tolerance(cfg.tolerance, cfg.angle_tolerance, cfg.settle_speed)
        return Tolerance(cfg.via_tolerance, 3.0 * cfg.angle_tolerance, 5.0 * cfg.settle_speed)

    def _rise(self) -> Phase:
        anchor: dict[str, Pose] = {}

        def target(obs: Observation) -> Pose:
            start = anchor["tcp"]
            z = max(float(start.position[2]), self._transit_z(obs, exclude=self.held))
            return Pose(np.array([start.position[0], start.position[1], z]), start.rotation)

        phase = Reach("retreat", target, self._hand_opening(), self._tol(False), self.config.phase_timeout)
        phase.on_start = lambda obs: anchor.update(tcp=obs.tcp)
        return phase

    def _hand_opening(self) -> float:
        return 0.0 if self.held is not None else self.opening

    def _holding_check(self, name: str) -> Any:
        def check(obs: Observation) -> str | None:
            if self.holds(obs.finger_width) != name:
                return f"dropped {name} (finger width {obs.finger_width:.3f} m)"
            return None

        return check

    def _pick_phases(
        self, name: str, grasp: ObjectTarget, goal: ObjectTarget | None, obs: Observation
    ) -> list[Phase]:
        cfg = self.config
        dims = self.dims[name]
        hint = None
        if goal is not None and goal.frame == WORLD:
            hint = (goal.yaw, np.array(goal.position[:2]))
        elif goal is not None and goal.frame in obs.poses:
            frame = self.frame_pose(goal.frame, obs)
            hint = (
                nearest_equivalent(frame.yaw, self.frame_pose(name, obs).yaw, math.pi / 2.0),
                frame.position,
            )
        offset = self._grasp_offset(name, *self._choose_grasp(name, obs, hint))
        opening = min(MAX_OPENING, dims.width + cfg.open_margin)
        grasp_frame = Pose.from_xyz_yaw(*grasp.position, grasp.yaw)

        def grasp_pose(o: Observation) -> Pose:
            return self.frame_pose(grasp.frame, o) @ grasp_frame @ offset

        def above(o: Observation) -> Pose:
            pose = grasp_pose(o)
            z = max(self._transit_z(o, exclude=None), float(pose.position[2]) + cfg.hover)
            return Pose(np.array([pose.position[0], pose.position[1], z]), pose.rotation)

        def drifted(o: Observation) -> bool:
            return bool(
                np.linalg.norm(grasp_pose(o).position[:2] - o.tcp.position[:2]) > cfg.follow_tolerance
            )

        approach = Reach("approach", above, opening, self._tol(True), cfg.phase_timeout, follows_object=True)
        descend = Reach(
            "descend",
            grasp_pose,
            opening,
            self._tol(True),
            cfg.phase_timeout,
            back_when=drifted,
            follows_object=True,
        )
        close = Actuate("grasp", grasp_pose, 0.0, cfg.grasp_time, cfg.phase_timeout)

        def grasped(o: Observation) -> str | None:
            if abs(o.finger_width - dims.width) > cfg.width_tolerance:
                return (
                    f"grasp of {name} missed (finger width {o.finger_width:.3f} m, expected {dims.width:.3f})"
                )
            self.held, self.hand_offset = name, offset
            return None

        close.on_done = grasped
        anchor: dict[str, Pose] = {}

        def lifted(o: Observation) -> Pose:
            start = anchor["tcp"]
            z = self._transit_z(o, exclude=name)
            return Pose(np.array([start.position[0], start.position[1], z]), start.rotation)

        lift = Reach(
            "lift", lifted, 0.0, self._tol(False), cfg.phase_timeout, check=self._holding_check(name)
        )
        lift.on_start = lambda o: anchor.update(tcp=grasp_pose(o))
        return [approach, descend, close, lift]

    def _place_phases(self, name: str, goal: ObjectTarget) -> list[Phase]:
        cfg = self.config
        dims = self.dims[name]

        def hand_at_goal(o: Observation) -> Pose:
            assert self.hand_offset is not None
            return self._goal_pose(name, goal, o) @ self.hand_offset

        def over_goal(o: Observation) -> Pose:
            pose = hand_at_goal(o)
            z = max(self._transit_z(o, exclude=name), float(pose.position[2]) + cfg.hover)
            return Pose(np.array([pose.position[0], pose.position[1], z]), pose.rotation)

        def down(o: Observation) -> Pose:
            return hand_at_goal(o).translated(np.array([0.0, 0.0, cfg.place_lift]))

        holding = self._holding_check(name)
        transit = Reach("transit", over_goal, 0.0, self._tol(True), cfg.phase_timeout, check=holding)
        precise = replace(self._tol(True), blocked=0.3)
        place = Reach(
            "place",
            down,
            0.0,
            precise,
            cfg.phase_timeout,
            check=holding,
            max_speed=cfg.place_speed,
            slow_within=0.03,
        )
        opening = min(MAX_OPENING, dims.width + cfg.open_margin)
        release = Actuate(
            "release",
            down,
            opening,
            cfg.release_time,
            cfg.phase_timeout,
            ready=lambda w: w > dims.width + 0.004,
        )

        def released(o: Observation) -> str | None:
            self.held, self.hand_offset = None, None
            return None

        release.on_done = released
        anchor: dict[str, Any] = {}

        def up(o: Observation) -> Pose:
            start: Pose = anchor["tcp"]
            z = float(start.position[2]) + dims.height / 2.0 + cfg.hover
            return Pose(np.array([start.position[0], start.position[1], z]), start.rotation)

        def start_retreat(o: Observation) -> None:
            anchor.update(tcp=o.tcp, goal=self._goal_pose(name, goal, o), t=o.t)

        retreat = Reach("retreat", up, opening, self._tol(False), cfg.phase_timeout)
        retreat.on_start = start_retreat
        retreat.on_done = lambda o: self._check_goal(name, anchor["goal"], o, anchor["t"])
        return [transit, place, release, retreat]

    def _check_goal(self, name: str, goal: Pose, obs: Observation, since: float) -> str | None:
        """Fail if ``name`` was seen since ``since`` (s) further than ``goal_check`` from ``goal``; an
        object not seen since (under the hand, say) is not judged."""
        pose = obs.poses.get(name)
        if pose is None or obs.seen.get(name, -math.inf) < since:
            return None
        miss = float(np.linalg.norm(pose.position - goal.position))
        if miss > self.config.goal_check:
            return f"{name} ended {miss:.3f} m from its goal"
        return None

    def _pull_phases(self, name: str, goal: ObjectTarget) -> list[Phase]:
        cfg, hook = self.config, self.hook
        dims = self.dims[name]
        tool = self.held
        assert tool is not None
        reach = self.problem.tool.hook_reach if self.problem.tool is not None else 0.3
        across_y = (hook.pad / 2.0 + hook.foot) / 2.0
        tool_z = hook.height / 2.0 + cfg.drag_height
        frozen: dict[str, Any] = {}

        def radial(o: Observation) -> Any:
            if "u" in frozen:
                return frozen["u"]
            goal_xy = np.array(goal.position[:2])
            away = self.frame_pose(name, o).position[:2] - goal_xy
            n = float(np.linalg.norm(away))
            return away / n if n > 1e-6 else goal_xy / max(float(np.linalg.norm(goal_xy)), 1e-6)

        def contact_x(o: Observation) -> float:
            """The block's centre along the tool's x when the foot touches the block's far side: a block
            turned by d about the pull direction reaches (w/2)(|cos d| + |sin d|) out, up to w/sqrt(2).
            Re-read every cycle from the block's seen yaw: a block pulled by a corner turns toward the
            foot while it is dragged, and the hand then has to come further in."""
            u = radial(o)
            d = self.frame_pose(name, o).yaw - math.atan2(u[1], u[0])
            half = dims.width / 2.0 * (abs(math.cos(d)) + abs(math.sin(d)))
            return reach - hook.width / 2.0 - half

        def hand_for(o: Observation, centre_xy: Any, gap: float, z: float) -> Pose:
            u = radial(o)
            v = np.array([-u[1], u[0]])
            origin = centre_xy - u * (contact_x(o) - gap) - v * across_y
            tool_pose = Pose.from_xyz_yaw(float(origin[0]), float(origin[1]), z, math.atan2(u[1], u[0]))
            assert self.hand_offset is not None
            return tool_pose @ self.hand_offset

        def behind(o: Observation) -> Pose:
            return hand_for(o, self.frame_pose(name, o).position[:2], cfg.hook_gap, tool_z)

        def above(o: Observation) -> Pose:
            pose = behind(o)
            z = self._transit_z(o, exclude=tool)
            return Pose(np.array([pose.position[0], pose.position[1], z]), pose.rotation)

        def drag_target(o: Observation) -> Pose:
            return hand_for(o, np.array(goal.position[:2]), 0.0, tool_z)

        def drifted(o: Observation) -> bool:
            return bool(np.linalg.norm(behind(o).position[:2] - o.tcp.position[:2]) > cfg.follow_tolerance)

        def arrived(o: Observation) -> bool:
            pose = o.poses.get(name)
            fresh = o.seen.get(name, -math.inf) >= frozen.get("t", math.inf)
            return (
                pose is not None
                and fresh
                and bool(np.linalg.norm(pose.position[:2] - np.array(goal.position[:2])) < cfg.pull_tolerance)
            )

        holding = self._holding_check(tool)
        # No feed-forward here: the hook is lowered against the block, and a block it nudges would drag
        # the target (and the hook) after it (measured: a pull then turned the block 41 deg, not 29).
        approach = Reach("approach", above, 0.0, self._tol(True), cfg.phase_timeout, check=holding)
        lower = Reach(
            "hook", behind, 0.0, self._tol(True), cfg.phase_timeout, check=holding, back_when=drifted
        )
        drag = Reach(
            "drag",
            drag_target,
            0.0,
            self._tol(True),
            cfg.phase_timeout,
            check=holding,
            max_speed=cfg.drag_speed,
            done_when=arrived,
        )
        drag.on_start = lambda o: frozen.update(u=radial(o), t=o.t)
        anchor: dict[str, Pose] = {}

        def up(o: Observation) -> Pose:
            start = anchor["tcp"]
            z = self._transit_z(o, exclude=tool)
            return Pose(np.array([start.position[0], start.position[1], z]), start.rotation)

        retreat = Reach("retreat", up, 0.0, self._tol(False), cfg.phase_timeout, check=holding)
        retreat.on_start = lambda o: anchor.update(tcp=o.tcp)
        goal_pose = Pose.from_xyz_yaw(*goal.position, goal.yaw)
        retreat.on_done = lambda o: self._check_goal(name, goal_pose, o, frozen["t"])
        return [approach, lower, drag, retreat]
