"""Which way a top-down hand turns to a new yaw: the way joint 7 can go, a quarter turn at a time.

The OSC turns the TCP along the shortest rotation to its target. For a hand pointing down, a change of
yaw near half a turn makes that rotation ambiguous, and the way it takes may drive joint 7 (which turns
the hand: about ``-dyaw`` for a hand pointing down) into its limit, where the hand stops short of its
target for good (adversarial OP-6 seed 0: the hand at +84 deg, its grasp at -97 deg, turned 180.8 deg
the other way and stopped with joint 7 at -2.90 rad). :func:`turn_target` makes the way explicit:
of the two ways round, the one after which joint 7 (estimated as ``q7 - dyaw``) stays within its limits
less :data:`JOINT7_MARGIN`, the shorter if both do; and a target more than :data:`MAX_TURN` away is
replaced by the orientation :data:`MAX_TURN` along that way, so that the OSC's shortest rotation is
that way. Angles in rad, rotations world frame.
"""

from __future__ import annotations

import math

import numpy as np
from dlgp_description.panda import ARM_LOWER, ARM_UPPER
from dlgp_interfaces.transforms import wrap_angle
from numpy.typing import NDArray

MAX_TURN = math.pi / 2.0
"""Largest yaw change (rad) commanded at once."""
JOINT7_MARGIN = 0.2
"""Room (rad) kept from joint 7's limits when choosing the way round."""
DOWN = -0.9
"""A hand whose z axis has a world z component below this points down (top-down): the rule applies."""


def yaw_of(rotation: NDArray[np.float64]) -> float:
    """Yaw (rad) of a top-down hand: the heading of its x axis in the world's x-y plane."""
    return math.atan2(float(rotation[1, 0]), float(rotation[0, 0]))


def _rz(angle: float) -> NDArray[np.float64]:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def turn_needed(current_yaw: float, target_yaw: float, q7: float) -> float:
    """The signed yaw change (rad) from ``current_yaw`` to ``target_yaw`` the hand should make with joint
    7 at ``q7``: the shortest, unless it takes joint 7 within :data:`JOINT7_MARGIN` of a limit and the
    other way round does not."""
    short = wrap_angle(target_yaw - current_yaw)
    lo, hi = ARM_LOWER[6] + JOINT7_MARGIN, ARM_UPPER[6] - JOINT7_MARGIN
    if lo <= q7 - short <= hi:
        return short
    other = short - math.copysign(2.0 * math.pi, short)
    return other if lo <= q7 - other <= hi else short


def turn_target(current: NDArray[np.float64], target: NDArray[np.float64], q7: float) -> NDArray[np.float64]:
    """The orientation to command now toward ``target`` (3x3) from ``current`` (3x3), joint 7 at ``q7``:
    ``target`` itself unless both point down and the turn (:func:`turn_needed`) is more than
    :data:`MAX_TURN`; then ``target`` turned about the world z axis to :data:`MAX_TURN` along it."""
    if current[2, 2] > DOWN or target[2, 2] > DOWN:
        return target
    yaw_now, yaw_target = yaw_of(current), yaw_of(target)
    turn = turn_needed(yaw_now, yaw_target, q7)
    if abs(turn) <= MAX_TURN:
        return target
    step = math.copysign(MAX_TURN, turn)
    return _rz(yaw_now + step - yaw_target) @ target
