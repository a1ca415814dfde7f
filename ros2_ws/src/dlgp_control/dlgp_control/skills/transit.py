"""Straight-up moves: the lift after a grasp, the retreats, and the rise to transit height that starts an
action when the hand is low.

Each records its anchor (a pose, the TCP's by default) when it starts and keeps the anchor's x, y and
orientation while it rises to its height. Lengths in m, poses in the world frame (z up).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from dlgp_interfaces.transforms import Pose

from dlgp_control.phases import CheckFn, Observation, PhaseName, Reach, TargetFn, Tolerance
from dlgp_control.skills.grip import Grip
from dlgp_control.skills.scene import Scene

HeightFn = Callable[[Observation, Pose], float]
"""Target height (m) of the TCP, given this cycle's observation and the anchor pose."""

RISE_BELOW_TRANSIT = 0.03
"""An action starts with a rise when the TCP is more than this (m) below the transit height."""


def tcp_pose(obs: Observation) -> Pose:
    """The TCP's pose: the default anchor."""
    return obs.tcp


class StraightUp(Reach):
    """Reach the height ``height(obs, anchor)`` straight above ``anchor``, the pose that ``anchor_at``
    gives when the phase starts (the TCP's by default), in the anchor's orientation."""

    def __init__(
        self,
        name: PhaseName,
        height: HeightFn,
        opening: float,
        tolerance: Tolerance,
        timeout: float,
        check: CheckFn | None = None,
        anchor_at: TargetFn = tcp_pose,
    ) -> None:
        super().__init__(name, self._above_anchor, opening, tolerance, timeout, check=check)
        self.height = height
        self.anchor_at = anchor_at
        self.anchor: Pose | None = None
        """The pose recorded at the start (None before)."""

    def start(self, obs: Observation) -> None:
        super().start(obs)
        self.anchor = self.anchor_at(obs)

    def _above_anchor(self, obs: Observation) -> Pose:
        start = self.anchor
        assert start is not None, f"{self.name} has not started"
        z = self.height(obs, start)
        return Pose(np.array([start.position[0], start.position[1], z]), start.rotation)


def needs_rise(scene: Scene, obs: Observation) -> bool:
    """Whether the TCP is well below the transit height of an empty hand (an action then starts by
    rising where it is)."""
    return bool(obs.tcp.position[2] < scene.transit_z(obs, None) - RISE_BELOW_TRANSIT)


def rise(scene: Scene, grip: Grip, name: PhaseName = "retreat") -> StraightUp:
    """The ``retreat`` that starts an action from low down (or the first move of a park, ``name``
    ``park``): straight up to the transit height with what the hand holds (or stay, if already
    higher), gripper as it is."""

    def transit_or_anchor(obs: Observation, start: Pose) -> float:
        return max(float(start.position[2]), scene.transit_z(obs, grip))

    opening = 0.0 if grip.held is not None else scene.empty_opening
    cfg = scene.config
    return StraightUp(name, transit_or_anchor, opening, scene.tolerance(False), cfg.phase_timeout)
