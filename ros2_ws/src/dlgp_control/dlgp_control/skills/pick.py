"""Pick: approach (above the grasp at transit height), descend (to the grasp pose), grasp (close,
force-limited), lift (straight up to transit height with the object).

The grasp pose is the object's grasp target (a pose in some frame, usually the object's own) composed
with the hand's offset chosen by :func:`dlgp_control.grasp_selection.choose_grasp`; it is resolved again
at every cycle, so approach and descent follow a block that moves, and a descent whose target drifts
sideways by ``follow_tolerance`` goes back to the approach. Lengths in m, angles in rad, times in s.
"""

from __future__ import annotations

import math

import numpy as np
from dlgp_interfaces.action_command import WORLD, ObjectTarget
from dlgp_interfaces.hook import tool_grasp_delta
from dlgp_interfaces.transforms import Pose, nearest_equivalent

from dlgp_control.grasp_selection import (
    GoalHint,
    GraspChoice,
    GraspDepth,
    GraspedObject,
    NearbyObject,
    choose_grasp,
)
from dlgp_control.phases import Actuate, Observation, Phase, Reach
from dlgp_control.skills.grip import Grip
from dlgp_control.skills.scene import ActionRefusedError, Scene
from dlgp_control.skills.transit import StraightUp


class GraspPoses:
    """Where the TCP goes to grasp ``name``: ``grasp`` (the object's target, resolved each cycle)
    composed with ``offset`` (the TCP in the object's frame)."""

    def __init__(self, scene: Scene, name: str, grasp: ObjectTarget, offset: Pose) -> None:
        self.scene = scene
        self.name = name
        self.offset = offset
        self._frame = grasp.frame
        self._in_frame = Pose.from_xyz_yaw(*grasp.position, grasp.yaw)
        self.over_grasp = False
        """Whether the last :meth:`above` was the last leg of the approach (then the target moves only
        with the object, and the controller may feed its velocity forward)."""

    def at_grasp(self, obs: Observation) -> Pose:
        """The TCP's pose to close the fingers, now."""
        return self.scene.frame_pose(self._frame, obs) @ self._in_frame @ self.offset

    def above(self, obs: Observation) -> Pose:
        """On the way to above the grasp, over what the empty hand passes (``hover`` above the grasp at
        least): :meth:`Scene.transit_to`; :attr:`over_grasp` says whether this is the last leg."""
        pose = self.at_grasp(obs)
        target, self.over_grasp = self.scene.transit_to(
            obs, None, pose, float(pose.position[2]) + self.scene.config.hover
        )
        return target

    def drifted(self, obs: Observation) -> bool:
        """Whether the grasp has moved sideways from the TCP by more than ``follow_tolerance``."""
        xy = self.at_grasp(obs).position[:2] - obs.tcp.position[:2]
        return bool(np.linalg.norm(xy) > self.scene.config.follow_tolerance)


class Grasp(Actuate):
    """Close the fingers at the grasp pose; done when they have stopped on the object's width, which
    then is in the hand (:meth:`Grip.take`); a width that does not match fails the pick."""

    def __init__(self, scene: Scene, grip: Grip, poses: GraspPoses) -> None:
        cfg = scene.config
        super().__init__("grasp", poses.at_grasp, 0.0, cfg.grasp_time, cfg.phase_timeout)
        self.grip = grip
        self.poses = poses
        self.width = scene.dims[poses.name].width
        self.width_tolerance = cfg.width_tolerance

    def done(self, obs: Observation) -> str | None:
        name = self.poses.name
        if abs(obs.finger_width - self.width) > self.width_tolerance:
            return (
                f"grasp of {name} missed (finger width {obs.finger_width:.3f} m, expected {self.width:.3f})"
            )
        self.grip.take(name, self.poses.offset)
        return None


def goal_hint(scene: Scene, name: str, goal: ObjectTarget | None, obs: Observation) -> GoalHint | None:
    """The object's yaw, (x, y) and centre height at its goal, for the grasp choice: a table goal as
    given, a goal on a block seen now at that block (its yaw nearest the object's own of the 4, the
    blocks under it not counted as neighbours there); None otherwise."""
    if goal is not None and goal.frame == WORLD:
        return GoalHint(goal.yaw, goal.position[0], goal.position[1], goal.position[2])
    if goal is not None and goal.frame in obs.poses:
        frame = scene.frame_pose(goal.frame, obs)
        yaw = nearest_equivalent(frame.yaw, scene.frame_pose(name, obs).yaw, math.pi / 2.0)
        xy = frame.position[:2]
        below = tuple(
            o for o, p in obs.poses.items() if o != name and float(np.linalg.norm(p.position[:2] - xy)) < 0.01
        )
        z = float(frame.position[2]) + goal.position[2]
        return GoalHint(yaw, float(xy[0]), float(xy[1]), z, below)
    return None


def grasp_choice(scene: Scene, name: str, goal: ObjectTarget | None, obs: Observation) -> GraspChoice:
    """:func:`choose_grasp` for ``name`` as seen now, among every other object seen."""
    pose = scene.frame_pose(name, obs)
    dims = scene.dims[name]
    obj = GraspedObject(
        float(pose.position[0]),
        float(pose.position[1]),
        float(pose.position[2]),
        pose.yaw,
        dims.width,
        dims.height,
        dims.is_tool,
    )
    nearby = [
        NearbyObject(
            float(p.position[0]),
            float(p.position[1]),
            p.yaw,
            scene.dims[o].width,
            scene.top(o, obs),
            scene.dims[o].is_tool,
            o,
            # the blocks under the one grasped (its own column) are not neighbours of the grasp
            under=float(np.linalg.norm(p.position[:2] - pose.position[:2])) < 0.01,
        )
        for o, p in obs.poses.items()
        if o != name and o in scene.dims
    ]
    cfg = scene.config
    depth = GraspDepth(cfg.grasp_depth, cfg.min_grasp_depth, cfg.open_margin)
    options = [tool_grasp_delta(scene.problem.tool)] if dims.is_tool and scene.problem.tool else None
    return choose_grasp(obj, nearby, goal_hint(scene, name, goal, obs), depth, options)


def pick_phases(
    scene: Scene, grip: Grip, name: str, grasp: ObjectTarget, goal: ObjectTarget | None, obs: Observation
) -> list[Phase]:
    """approach, descend, grasp, lift for picking ``name`` at its ``grasp`` target; ``goal`` (where it
    goes next, if anywhere) steers the hand's yaw so that the wrist stays near neutral there too."""
    cfg = scene.config
    choice = grasp_choice(scene, name, goal, obs)
    if choice.blocked is not None:
        raise ActionRefusedError(f"no top-down grasp of {name} the hand's rules allow ({choice.blocked})")
    poses = GraspPoses(scene, name, grasp, scene.grasp_offset(name, choice))
    opening = scene.opening_for(name)
    precise = scene.tolerance(True)
    approach = Reach(
        "approach", poses.above, opening, precise, cfg.phase_timeout, follows_object=lambda: poses.over_grasp
    )
    descend = Reach(
        "descend",
        poses.at_grasp,
        opening,
        precise,
        cfg.phase_timeout,
        back_when=poses.drifted,
        follows_object=True,
    )

    def transit_with_object(o: Observation, start: Pose) -> float:
        return scene.transit_z(o, grip)

    lift = StraightUp(
        "lift",
        transit_with_object,
        0.0,
        scene.tolerance(False),
        cfg.phase_timeout,
        check=lambda o: grip.dropped(name, o),
        anchor_at=poses.at_grasp,
    )
    return [approach, descend, Grasp(scene, grip, poses), lift]
