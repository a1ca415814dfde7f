"""Pull a block with the hook in hand: approach (the hook's foot above a point just behind the block
on its radial line), hook (lower the foot there), drag (along the radial line until the block's centre
reaches ``to``), retreat (lift the hook to transit height).

The radial line runs from the goal through the block's centre (away from the base when the block is
further out); it follows the block until the drag begins and is frozen from then on. The tool frame
(:mod:`dlgp_interfaces.hook`: origin at the grasp point, x along the handle) is laid along the line,
the foot's inner face against the block's far side; the TCP goes where the grasp's offset
(:attr:`Grip.offset`) puts it. Lengths in m, angles in rad, times in s, world frame.

A pull whose hand yaw, where the hook comes down or where the drag ends, lies outside the wrist's
window (:func:`~dlgp_interfaces.hand.wrist_allows` with :data:`~dlgp_interfaces.hand.PLACE_REL_MAX`,
the window the planner's pulls keep by their reach table) is refused before the arm moves
(:func:`wrist_refusal`), and fails at once when the block, seen again during the approach or the
hook's lowering, takes it there: the planner's pulls run along the radial line and keep the hand near
its neutral wrist, but a pull sent for a block that has moved since (hidden from the planner under the
arm: closed loop, adversarial Tower-Tool-4 seed 3, a block dropped on the tower's base) can ask for a
heading that drives joint 7 into its limit, where the approach used to stall for 2 s before failing.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from dlgp_interfaces.action_command import ObjectTarget
from dlgp_interfaces.hand import PLACE_REL_MAX, wrist_allows
from dlgp_interfaces.transforms import Pose, wrap_angle

from dlgp_control.hand_turn import yaw_of
from dlgp_control.phases import CheckFn, Observation, Phase, Reach
from dlgp_control.skills.grip import Grip
from dlgp_control.skills.scene import ActionRefusedError, Scene
from dlgp_control.skills.transit import StraightUp

DEFAULT_HOOK_REACH = 0.3
"""Hook reach (m) assumed when the problem has no tool (a pull then fails before it starts)."""


class RadialLine:
    """The line the block is pulled along: a unit (x, y) ``direction`` from the goal toward the block,
    followed live until :meth:`freeze` (the drag's start), fixed after."""

    def __init__(self, scene: Scene, name: str, goal_xy: Any) -> None:
        self.scene = scene
        self.name = name
        self.goal_xy = goal_xy
        self.frozen: Any = None
        """The direction fixed when the drag began (None before)."""
        self.since: float | None = None
        """Sim time (s) the drag began (None before): only poses seen since then are judged."""

    def direction(self, obs: Observation) -> Any:
        """Unit (x, y) vector from the goal toward the block (from the base toward the goal if they
        coincide)."""
        if self.frozen is not None:
            return self.frozen
        away = self.scene.frame_pose(self.name, obs).position[:2] - self.goal_xy
        n = float(np.linalg.norm(away))
        return away / n if n > 1e-6 else self.goal_xy / max(float(np.linalg.norm(self.goal_xy)), 1e-6)

    def freeze(self, obs: Observation) -> None:
        """Fix the line where it is now, at sim time ``obs.t``."""
        self.frozen = self.direction(obs)
        self.since = obs.t


class HookPoses:
    """Where the TCP goes to pull ``name`` to ``goal`` with the tool held in ``grip``."""

    def __init__(self, scene: Scene, grip: Grip, name: str, goal: ObjectTarget) -> None:
        cfg, hook = scene.config, scene.hook
        self.scene = scene
        self.grip = grip
        self.name = name
        self.goal = goal
        self.goal_xy = np.array(goal.position[:2])
        self.line = RadialLine(scene, name, self.goal_xy)
        self.reach = scene.problem.tool.hook_reach if scene.problem.tool is not None else DEFAULT_HOOK_REACH
        self.across = (hook.pad / 2.0 + hook.foot) / 2.0
        """Where along the foot (m, across the handle from its axis) it meets the block."""
        self.tool_z = hook.height / 2.0 + cfg.drag_height
        """Height (m) of the tool frame while the foot is down."""

    def contact_x(self, obs: Observation) -> float:
        """The block's centre along the tool's x when the foot touches the block's far side: a block
        turned by d about the pull direction reaches (w/2)(|cos d| + |sin d|) out, up to w/sqrt(2).
        Re-read every cycle from the block's seen yaw: a block pulled by a corner turns toward the
        foot while it is dragged, and the hand then has to come further in."""
        u = self.line.direction(obs)
        d = self.scene.frame_pose(self.name, obs).yaw - math.atan2(u[1], u[0])
        half = self.scene.dims[self.name].width / 2.0 * (abs(math.cos(d)) + abs(math.sin(d)))
        return self.reach - self.scene.hook.width / 2.0 - half

    def hand_for(self, obs: Observation, centre_xy: Any, gap: float, z: float) -> Pose:
        """The TCP's pose with the foot ``gap`` (m) beyond a block centred at ``centre_xy`` on the line
        and the tool frame at height ``z``."""
        u = self.line.direction(obs)
        v = np.array([-u[1], u[0]])
        origin = centre_xy - u * (self.contact_x(obs) - gap) - v * self.across
        tool_pose = Pose.from_xyz_yaw(float(origin[0]), float(origin[1]), z, math.atan2(u[1], u[0]))
        offset = self.grip.offset
        assert offset is not None, "pulling with no grasp of the tool recorded"
        return tool_pose @ offset

    def behind(self, obs: Observation) -> Pose:
        """Foot down ``hook_gap`` behind the block as seen now."""
        centre = self.scene.frame_pose(self.name, obs).position[:2]
        return self.hand_for(obs, centre, self.scene.config.hook_gap, self.tool_z)

    def above(self, obs: Observation) -> Pose:
        """On the way to over :meth:`behind` with the tool, over what lies under the path
        (:meth:`Scene.transit_to`)."""
        pose = self.behind(obs)
        target, _ = self.scene.transit_to(obs, self.grip, pose, 0.0)
        return target

    def drag_target(self, obs: Observation) -> Pose:
        """Foot touching a block centred at the goal: where the drag ends."""
        return self.hand_for(obs, self.goal_xy, 0.0, self.tool_z)

    def drifted(self, obs: Observation) -> bool:
        """Whether the block has moved the lowering point sideways from the TCP by more than
        ``follow_tolerance``."""
        xy = self.behind(obs).position[:2] - obs.tcp.position[:2]
        return bool(np.linalg.norm(xy) > self.scene.config.follow_tolerance)

    def arrived(self, obs: Observation) -> bool:
        """Whether the block, seen since the drag began, is within ``pull_tolerance`` of the goal."""
        pose = obs.poses.get(self.name)
        since = self.line.since if self.line.since is not None else math.inf
        fresh = obs.seen.get(self.name, -math.inf) >= since
        return (
            pose is not None
            and fresh
            and bool(np.linalg.norm(pose.position[:2] - self.goal_xy) < self.scene.config.pull_tolerance)
        )


class Drag(Reach):
    """Drag the block along the radial line (frozen when the drag starts), at ``drag_speed`` at most;
    done at the drag target or as soon as the block is seen at its goal."""

    def __init__(self, scene: Scene, poses: HookPoses, check: CheckFn) -> None:
        cfg = scene.config
        super().__init__(
            "drag",
            poses.drag_target,
            0.0,
            scene.tolerance(True),
            cfg.phase_timeout,
            check=check,
            max_speed=cfg.drag_speed,
            done_when=poses.arrived,
        )
        self.line = poses.line

    def start(self, obs: Observation) -> None:
        super().start(obs)
        self.line.freeze(obs)


class Retreat(StraightUp):
    """Lift the hook straight up to transit height; done, it judges the block, seen since the drag
    began, against its goal: within ``goal_check`` along the pull's line and ``pull_slide`` across it."""

    def __init__(self, scene: Scene, poses: HookPoses, check: CheckFn) -> None:
        grip = poses.grip
        super().__init__(
            "retreat",
            lambda o, start: scene.transit_z(o, grip),
            0.0,
            scene.tolerance(False),
            scene.config.phase_timeout,
            check=check,
        )
        self.scene = scene
        self.poses = poses
        self.goal_pose = Pose.from_xyz_yaw(*poses.goal.position, poses.goal.yaw)

    def done(self, obs: Observation) -> str | None:
        since = self.poses.line.since
        assert since is not None, "retreat after a drag that never began"
        name, cfg = self.poses.name, self.scene.config
        pose = obs.poses.get(name)
        if pose is None or obs.seen.get(name, -math.inf) < since:
            return None  # not seen since the drag began (under the hook, say): not judged
        u = self.poses.line.direction(obs)
        miss = pose.position[:2] - self.goal_pose.position[:2]
        along, across = abs(float(miss @ u)), abs(float(miss @ np.array([-u[1], u[0]])))
        if along > cfg.goal_check or across > cfg.pull_slide:
            return (
                f"{name} ended {float(np.linalg.norm(miss)):.3f} m from its goal "
                f"({along:.3f} m along the pull, {across:.3f} m across)"
            )
        return None


def wrist_refusal(poses: HookPoses, obs: Observation) -> str | None:
    """Why the wrist cannot make the pull of ``poses`` as the block is seen in ``obs`` (None: it can):
    the hand's yaw from radial (rad) where the hook comes down (:meth:`HookPoses.behind`) or where the
    drag ends (:meth:`HookPoses.drag_target`) outside :func:`~dlgp_interfaces.hand.wrist_allows`'s
    window for :data:`~dlgp_interfaces.hand.PLACE_REL_MAX`."""
    for where, pose in (
        ("where the hook comes down", poses.behind(obs)),
        ("where the drag ends", poses.drag_target(obs)),
    ):
        x, y = float(pose.position[0]), float(pose.position[1])
        rel = wrap_angle(yaw_of(pose.rotation) - math.atan2(y, x))
        if not wrist_allows(rel, PLACE_REL_MAX):
            return (
                f"the pull of {poses.name} turns the hand {math.degrees(rel):.0f} deg from radial {where}: "
                "beyond the wrist's window (joint 7's range)"
            )
    return None


def pull_phases(
    scene: Scene, grip: Grip, name: str, goal: ObjectTarget, obs: Observation | None = None
) -> list[Phase]:
    """approach, hook, drag, retreat for pulling ``name`` to ``goal`` with the tool in the hand.

    With ``obs`` (the cycle the action starts), raises :class:`ActionRefusedError` when the wrist
    cannot make the pull from where the block is seen (:func:`wrist_refusal`)."""
    cfg = scene.config
    tool = grip.held
    assert tool is not None, "a pull needs the tool in the hand"
    poses = HookPoses(scene, grip, name, goal)
    if obs is not None:
        refusal = wrist_refusal(poses, obs)
        if refusal is not None:
            raise ActionRefusedError(refusal)

    def holding(o: Observation) -> str | None:
        return grip.dropped(tool, o)

    judged: dict[bytes, str | None] = {}

    def holding_and_turnable(o: Observation) -> str | None:
        # until the drag freezes the line, the heading follows the block as it is seen: a block that
        # shows up elsewhere (hidden under the arm when the pull began) can take it out of the wrist's
        # window, and the approach would stall there with joint 7 at its limit. The verdict changes
        # only with the block's seen pose (30 Hz), not every control cycle: judged once per pose
        dropped = holding(o)
        if dropped is not None:
            return dropped
        seen = o.poses.get(name)
        key = b"" if seen is None else seen.position.tobytes() + seen.rotation.tobytes()
        if key not in judged:
            judged.clear()
            judged[key] = wrist_refusal(poses, o)
        return judged[key]

    precise = scene.tolerance(True)
    # No feed-forward here: the hook is lowered against the block, and a block it nudges would drag
    # the target (and the hook) after it (measured: a pull then turned the block 41 deg, not 29).
    approach = Reach("approach", poses.above, 0.0, precise, cfg.phase_timeout, check=holding_and_turnable)
    lower = Reach(
        "hook",
        poses.behind,
        0.0,
        precise,
        cfg.phase_timeout,
        check=holding_and_turnable,
        back_when=poses.drifted,
    )
    return [approach, lower, Drag(scene, poses, holding), Retreat(scene, poses, holding)]
