"""The null-space posture the OSC pulls the arm toward: the home posture turned to face the target.

The Panda has one redundant degree of freedom; the OSC settles it with a joint-space PD toward a
posture in the task's null space (:mod:`dlgp_control.osc`). A fixed posture (``HOME_Q``, joint 1 at 0)
leaves the redundancy to be settled by the way the arm came: a target 53 deg to the side, reached from
home, was reached with joint 1 at 0.16 rad and the elbow twisted (joint 3 at 0.9 rad), a branch on
which going down near the base folds joint 4 to -2.9 rad; the descent then drifted 15 mm sideways at
8 cm above the table and never arrived (Tower-Tool-4 s4 of the closed-loop bench, after a park).
Turning joint 1 of the posture to the target's azimuth about the base's z axis keeps the arm on the
branch it has at azimuth 0 (elbow up, joint 3 near 0) at every azimuth: the Panda is symmetric about
joint 1, so a target at azimuth a is reached as the one at azimuth 0, turned by a.

World frame = robot base frame (z up, through joint 1). Angles in rad, lengths in m.
"""

from __future__ import annotations

import math

import numpy as np
from dlgp_description.panda import ARM_LOWER, ARM_UPPER, HOME_Q

from dlgp_control.panda import Vec

MIN_RADIUS = 0.05
"""Closer than this (m) to joint 1's axis the azimuth is ill-defined: the posture keeps ``previous``."""


def facing_posture(position: Vec, previous: Vec | None = None, home: Vec | None = None) -> Vec:
    """``home`` (default ``HOME_Q``) with joint 1 at the azimuth of ``position`` (world, m), within
    joint 1's limits; ``previous`` (or ``home``) where ``position`` is within :data:`MIN_RADIUS` of
    the base's axis."""
    base = np.array(HOME_Q if home is None else home, dtype=float)
    x, y = float(position[0]), float(position[1])
    if math.hypot(x, y) < MIN_RADIUS:
        return base if previous is None else np.array(previous, dtype=float)
    base[0] = min(max(math.atan2(y, x), ARM_LOWER[0]), ARM_UPPER[0])
    return base
