"""What the skills know of the objects: their dimensions, where a target's frame is now, and the
heights that clear them.

A target frame is ``world``, ``holder`` (the tool's resting pose in its holder) or a block or the tool,
resolved again at every cycle from the latest poses (a block's frame flattened to its yaw, and seated
on the table when its perceived height says it stands there: :meth:`Scene.seated_z`). A transit
clears the objects under the hand's path by ``safe_margin`` with what the hand holds hanging below the
TCP (:mod:`dlgp_control.transit_path`), not the tallest object anywhere.
Lengths in m, angles in rad, times in s of sim time, poses in the world frame (x forward, y left, z up).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from dlgp_description.panda import MAX_OPENING
from dlgp_interfaces.action_command import HOLDER, WORLD, ObjectTarget
from dlgp_interfaces.hand import PALM_HALF_ALONG, palm_half_across
from dlgp_interfaces.hook import HookGeometry
from dlgp_interfaces.problem import Problem
from dlgp_interfaces.seating import inside_each_other
from dlgp_interfaces.transforms import Pose, nearest_equivalent, top_down_hand, yaw_rotation

from dlgp_control.executor_config import ExecutorConfig
from dlgp_control.grasp_selection import GraspChoice, grasp_height
from dlgp_control.phases import Observation, Tolerance
from dlgp_control.skills.grip import Grip
from dlgp_control.transit_path import Column, transit_point


@dataclass(frozen=True)
class ObjectDims:
    """``width`` across the pads when grasped (m), ``height`` (m), whether it is the tool."""

    width: float
    height: float
    is_tool: bool = False


class UnknownFrameError(LookupError):
    """A target refers to a block or tool that no pose message has named yet."""


class ActionRefusedError(Exception):
    """The action cannot run (what the hand holds forbids it, an unknown object, a grasp the hand's
    rules forbid); ``reason`` says why."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class Scene:
    """The problem's blocks and tool as the skills handle them, with the executor's geometry."""

    def __init__(self, problem: Problem, config: ExecutorConfig, hook: HookGeometry) -> None:
        self.problem = problem
        self.config = config
        self.hook = hook
        self.dims: dict[str, ObjectDims] = {b.name: ObjectDims(b.size, b.height) for b in problem.blocks}
        if problem.tool is not None:
            self.dims[problem.tool.name] = ObjectDims(hook.width, hook.height, True)
        self.empty_opening = min(MAX_OPENING, max(d.width for d in self.dims.values()) + config.open_margin)
        """Gripper opening (m) with nothing in the hand: wide enough for any object."""
        self.placed: dict[str, tuple[Pose, float]] = {}
        """Objects this controller put down, with the goal pose (world) and the sim time (s) of their
        release: a pose of the object seen before then is out of date (the arm, hovering over what it has
        just placed, hides it from a camera above), and the placed pose stands in for it."""
        self._seated_for: dict[str, Pose] = {}
        self._seated: dict[str, float] = {}
        """:meth:`seated_z` of every object of the poses ``_seated_for``: the poses change with each
        pose message (30 Hz), the control cycle asks at 1 kHz, for every object, each time it plans a
        transit."""

    @property
    def tool(self) -> str | None:
        """Name of the tool, if the problem has one."""
        return self.problem.tool.name if self.problem.tool is not None else None

    def knows(self, name: str) -> bool:
        """Whether ``name`` is one of the problem's blocks or its tool."""
        return name in self.dims

    def opening_for(self, name: str) -> float:
        """Gripper opening (m) around ``name`` before the grasp and after the release."""
        return min(MAX_OPENING, self.dims[name].width + self.config.open_margin)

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
        position = np.array(pose.position, dtype=float)
        position[2] = self.seated_z(frame, obs)
        return Pose(position, yaw_rotation(pose.yaw))

    def seated_z(self, name: str, obs: Observation) -> float:
        """The height (m) of the centre of ``name`` as ``obs`` sees it: half its height when its perceived
        z is within ``seat_tolerance`` of that and no other block's footprint lies under it (it stands
        on the table, and the table does not move), else its perceived z (held, stacked, the tool).
        The camera's depth is its least precise coordinate: adversarial OP-6 s1 of the closed-loop
        bench had ``pick T`` refused with "the arm would touch O1, O3, O4" on poses where the planner's
        rules, and the controller's on the planned poses, allow it; the same check gives exactly that
        refusal with T 1 cm low or its neighbours 1 cm high. A block over another one
        (:func:`dlgp_interfaces.seating.inside_each_other`, the planner's test of two blocks on the
        table inside each other) is never seated on the table: perceived low, it is still on that
        block. Judged once per set of poses."""
        poses = obs.poses
        known = self._seated_for
        if poses.keys() != known.keys() or any(known[n] is not p for n, p in poses.items()):
            self._seated = {n: self._seat(n, p, poses) for n, p in poses.items()}
            self._seated_for = dict(poses)
        return self._seated[name]

    def _seat(self, name: str, pose: Pose, poses: Mapping[str, Pose]) -> float:
        """:meth:`seated_z` of ``name`` at ``pose`` among ``poses``."""
        z = float(pose.position[2])
        dims = self.dims.get(name)
        if dims is None or dims.is_tool:
            return z
        half = dims.height / 2.0
        if abs(z - half) > self.config.seat_tolerance:
            return z
        xy = (float(pose.position[0]), float(pose.position[1]))
        for other, seen in poses.items():
            d = self.dims.get(other)
            if other == name or d is None or d.is_tool:
                continue
            if inside_each_other(xy, dims.width, (float(seen.position[0]), float(seen.position[1])), d.width):
                return z
        return half

    def top(self, name: str, obs: Observation) -> float:
        """Height (m) of the top face of ``name`` as ``obs`` sees it (seated: :meth:`seated_z`)."""
        return self.seated_z(name, obs) + self.dims[name].height / 2.0

    def _below_tcp(self, grip: Grip | None) -> float:
        """How far (m) the hand, or what ``grip`` holds, reaches below the TCP."""
        cfg = self.config
        held = grip.held if grip is not None else None
        below = cfg.pad_below_tcp
        if held is not None and grip is not None and grip.offset is not None:
            below = max(below, float(grip.offset.position[2]) + self.dims[held].height / 2.0)
            if self.dims[held].is_tool and self.problem.tool is not None:
                below += self.problem.tool.hook_reach * math.sin(cfg.tool_droop)
        return below

    def _sideways(self, grip: Grip | None) -> float:
        """How far (m) the hand, or what ``grip`` holds, reaches sideways from the TCP, any yaw: the
        palm's half-diagonal, a held block's, or the hook's (handle and foot) from its grasp point."""
        reach = math.hypot(PALM_HALF_ALONG, palm_half_across(math.inf))
        held = grip.held if grip is not None else None
        if held is not None:
            dims = self.dims[held]
            if dims.is_tool and self.problem.tool is not None:
                reach = max(
                    reach, math.hypot(self.problem.tool.hook_reach, self.hook.foot) + self.hook.pad / 2.0
                )
            else:
                reach = max(reach, dims.width / math.sqrt(2.0))
        return reach

    def _footprint(self, name: str) -> float:
        """Radius (m) of the disc that holds ``name`` seen from above, any yaw."""
        dims = self.dims[name]
        if dims.is_tool and self.problem.tool is not None:
            return math.hypot(self.problem.tool.hook_reach + self.hook.rear, self.hook.foot)
        return dims.width / math.sqrt(2.0)

    def columns(self, obs: Observation, grip: Grip | None) -> list[Column]:
        """Every object but the held one as a :class:`~dlgp_control.transit_path.Column`: the TCP
        clears its top by ``safe_margin`` with what ``grip`` holds below it, while the hand (or what it
        holds) is within ``transit_side_margin`` of it sideways."""
        cfg = self.config
        held = grip.held if grip is not None else None
        below, sideways = self._below_tcp(grip), self._sideways(grip)
        return [
            Column(
                (float(p.position[0]), float(p.position[1])),
                self._footprint(n) + sideways + cfg.transit_side_margin,
                self.top(n, obs) + cfg.safe_margin + below,
            )
            for n, p in obs.poses.items()
            if n in self.dims and n != held
        ]

    def transit_z(self, obs: Observation, grip: Grip | None) -> float:
        """TCP height that clears, by ``safe_margin`` with what ``grip`` holds below the TCP, every
        object under the hand where the TCP is now (``None``: as if the hand were empty), and
        ``min_transit_height`` at least: the height of the straight-up moves."""
        xy = obs.tcp.position[:2]
        needs = [
            c.clear_z
            for c in self.columns(obs, grip)
            if math.hypot(xy[0] - c.xy[0], xy[1] - c.xy[1]) < c.radius
        ]
        return max([self.config.min_transit_height, *needs])

    def transit_to(
        self, obs: Observation, grip: Grip | None, goal: Pose, least_z: float
    ) -> tuple[Pose, bool]:
        """The TCP's target this cycle on the way to over ``goal`` (arriving at ``least_z`` or higher,
        and ``min_transit_height``), in ``goal``'s orientation, over what lies under the path only
        (:func:`~dlgp_control.transit_path.transit_point`); and whether it is the last leg."""
        z = max(self.config.min_transit_height, least_z)
        point = transit_point(obs.tcp.position, goal.position[:2], z, self.columns(obs, grip))
        return Pose(point.position, goal.rotation), point.last_leg

    def grasp_offset(self, name: str, choice: GraspChoice) -> Pose:
        """TCP pose in the object's frame for a top-down grasp with the hand at yaw ``choice.yaw`` to it,
        ``choice.raise_by`` (m) above the usual depth (:mod:`dlgp_control.grasp_selection`)."""
        dims = self.dims[name]
        z = grasp_height(dims.height, dims.is_tool, self.config.grasp_depth)
        return Pose(np.array([0.0, 0.0, z + choice.raise_by]), top_down_hand(choice.yaw))

    def goal_pose(self, name: str, goal: ObjectTarget, obs: Observation, grip: Grip) -> Pose:
        """World pose of the object at its goal, resolved now (a block on a block: the one of 4 yaws
        nearest to the held block's yaw now)."""
        pose = self.frame_pose(goal.frame, obs) @ Pose.from_xyz_yaw(*goal.position, goal.yaw)
        if goal.frame not in (WORLD, HOLDER) and not self.dims[name].is_tool and grip.offset is not None:
            current = (obs.tcp @ grip.offset.inverse()).yaw
            yaw = nearest_equivalent(pose.yaw, current, math.pi / 2.0)
            pose = Pose(pose.position, yaw_rotation(yaw))
        return pose

    def goal_missed(self, name: str, goal: Pose, obs: Observation, since: float) -> str | None:
        """Why the action fails if ``name`` was seen since ``since`` (s) further than ``goal_check``
        from ``goal``; None otherwise (an object not seen since, under the hand say, is not judged)."""
        pose = obs.poses.get(name)
        if pose is None or obs.seen.get(name, -math.inf) < since:
            return None
        miss = float(np.linalg.norm(pose.position - goal.position))
        if miss > self.config.goal_check:
            return f"{name} ended {miss:.3f} m from its goal"
        return None

    def tolerance(self, precise: bool) -> Tolerance:
        """When a reach counts as arrived: ``precise`` at a grasp or goal, else at a via point."""
        cfg = self.config
        if precise:
            return Tolerance(cfg.tolerance, cfg.angle_tolerance, cfg.settle_speed)
        return Tolerance(cfg.via_tolerance, 3.0 * cfg.angle_tolerance, 5.0 * cfg.settle_speed)
