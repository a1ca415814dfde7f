"""Place the held object: transit (above the goal at transit height), place (down onto it, slowly for
the last 3 cm, finished also when a contact stops it short), release (open), retreat (straight up).

The goal is a pose of the object in the frame of a block (or world, or the holder), resolved again at
every cycle: the hand's target is the object's goal pose composed with the grasp's TCP offset
(:attr:`Grip.offset`). The object is released ``place_lift`` above its goal; after the retreat, an
object seen since the release further than ``goal_check`` from its goal fails the place.
Lengths in m, times in s, poses in the world frame.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from dlgp_interfaces.action_command import ObjectTarget
from dlgp_interfaces.transforms import Pose

from dlgp_control.phases import Actuate, Observation, Phase, Reach
from dlgp_control.skills.grip import Grip
from dlgp_control.skills.scene import Scene
from dlgp_control.skills.transit import StraightUp

PLACE_BLOCKED = 0.3
"""A place counts as arrived after this long (s) stopped short by a contact (on a block)."""
SLOW_WITHIN = 0.03
"""The place is slowed to ``place_speed`` within this distance (m) of its target."""
RELEASED_BEYOND = 0.004
"""The release is over once the fingers have opened this far (m) beyond the object's width."""


class GoalPoses:
    """Where the TCP goes to set ``name`` at ``goal``, with the grasp's offset held in ``grip``."""

    def __init__(self, scene: Scene, grip: Grip, name: str, goal: ObjectTarget) -> None:
        self.scene = scene
        self.grip = grip
        self.name = name
        self.goal = goal

    def object_at_goal(self, obs: Observation) -> Pose:
        """The object's world pose at its goal, now."""
        return self.scene.goal_pose(self.name, self.goal, obs, self.grip)

    def hand_at_goal(self, obs: Observation) -> Pose:
        """The TCP's pose with the object exactly at its goal."""
        offset = self.grip.offset
        assert offset is not None, f"placing {self.name} with no grasp recorded"
        return self.object_at_goal(obs) @ offset

    def over_goal(self, obs: Observation) -> Pose:
        """On the way to above the goal with the object, over what lies under the path (``hover`` above
        the goal at least): :meth:`Scene.transit_to`."""
        pose = self.hand_at_goal(obs)
        target, _ = self.scene.transit_to(
            obs, self.grip, pose, float(pose.position[2]) + self.scene.config.hover
        )
        return target

    def release_pose(self, obs: Observation) -> Pose:
        """The TCP's pose with the object ``place_lift`` above its goal: where the fingers open."""
        return self.hand_at_goal(obs).translated(np.array([0.0, 0.0, self.scene.config.place_lift]))


class Release(Actuate):
    """Open the fingers at the release pose; done once they have opened past the object: nothing is
    in the hand any more (:meth:`Grip.release`)."""

    def __init__(self, scene: Scene, grip: Grip, poses: GoalPoses) -> None:
        cfg = scene.config
        width = scene.dims[poses.name].width
        super().__init__(
            "release",
            poses.release_pose,
            scene.opening_for(poses.name),
            cfg.release_time,
            cfg.phase_timeout,
            ready=lambda w: w > width + RELEASED_BEYOND,
        )
        self.grip = grip

    def done(self, obs: Observation) -> str | None:
        self.grip.release()
        return None


class Retreat(StraightUp):
    """Up ``hover`` above the released object's top from where the release ended; done, it judges the
    object against its goal as resolved when the retreat began (seen since then: within
    ``goal_check``)."""

    def __init__(self, scene: Scene, poses: GoalPoses) -> None:
        cfg = scene.config
        self.scene = scene
        self.poses = poses
        height = scene.dims[poses.name].height
        super().__init__(
            "retreat",
            lambda o, start: float(start.position[2]) + height / 2.0 + cfg.hover,
            scene.opening_for(poses.name),
            scene.tolerance(False),
            cfg.phase_timeout,
        )
        self.goal: Pose | None = None
        """The object's goal pose when the retreat began."""
        self.since: float | None = None
        """Sim time (s) the retreat began: only a pose seen since then is judged."""

    def start(self, obs: Observation) -> None:
        super().start(obs)
        self.goal = self.poses.object_at_goal(obs)
        self.since = obs.t

    def done(self, obs: Observation) -> str | None:
        assert self.goal is not None and self.since is not None
        missed = self.scene.goal_missed(self.poses.name, self.goal, obs, self.since)
        if missed is None:
            self.scene.placed[self.poses.name] = (self.goal, self.since)
        return missed


def place_phases(scene: Scene, grip: Grip, name: str, goal: ObjectTarget) -> list[Phase]:
    """transit, place, release, retreat for setting the held ``name`` at ``goal``."""
    cfg = scene.config
    poses = GoalPoses(scene, grip, name, goal)

    def holding(o: Observation) -> str | None:
        return grip.dropped(name, o)

    transit = Reach("transit", poses.over_goal, 0.0, scene.tolerance(True), cfg.phase_timeout, check=holding)
    place = Reach(
        "place",
        poses.release_pose,
        0.0,
        replace(scene.tolerance(True), blocked=PLACE_BLOCKED),
        cfg.phase_timeout,
        check=holding,
        max_speed=cfg.place_speed,
        slow_within=SLOW_WITHIN,
    )
    return [transit, place, Release(scene, grip, poses), Retreat(scene, poses)]
