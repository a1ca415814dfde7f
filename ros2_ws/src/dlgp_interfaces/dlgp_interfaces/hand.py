"""Where the Panda hand goes when it grasps top-down: its footprint, and how high it must stay over
the blocks next to the one it grasps.

Measured from example-robot-data's collision geometry of ``panda_hand`` and the fingers, in the TCP
frame (x across the pads, y along the pads' closing axis, z down); ``tests/control`` checks the figures
against the MuJoCo model. The palm is 0.21 m long along the closing axis, 0.064 m across, and its
underside is 32 mm above the TCP; the fingers reach 10 mm below the TCP and 26 mm outward from the
pad faces. So a block 8 cm from the one grasped, taller than the TCP + 32 mm, is hit by the palm if it
lies along the closing axis, and the hand must either turn (grasp along the other axis) or grasp
higher. Lengths in m, world frame, angles in rad.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

PALM_HALF_ALONG = 0.106
"""Half length of the palm along the TCP's y (the axis the pads close along)."""
PALM_HALF_ACROSS = 0.032
"""Half width of the palm along the TCP's x."""
PALM_ABOVE_TCP = 0.032
"""Height of the palm's underside above the TCP."""
FINGER_BELOW_TCP = 0.010
"""How far the fingertips reach below the TCP."""
FINGER_HALF_ACROSS = 0.011
"""Half width of a finger along the TCP's x."""
FINGER_OUTSIDE = 0.026
"""How far a finger's outer face is beyond its pad face, along the closing axis."""
CLEARANCE = 0.008
"""Margin kept between the hand and a neighbour, sideways and vertically."""


@dataclass(frozen=True)
class Neighbour:
    """A block near the grasped one: centre (x, y), yaw, side ``size`` and top height."""

    x: float
    y: float
    yaw: float
    size: float
    top: float


def _corners(cx: float, cy: float, yaw: float, half_x: float, half_y: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[-half_x, -half_y], [half_x, -half_y], [half_x, half_y], [-half_x, half_y]])
    return local @ np.array([[c, s], [-s, c]]) + np.array([cx, cy])


def rectangles_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two convex quadrilaterals (4 x 2 corners, in order) overlap (separating axis test)."""
    for poly in (a, b):
        for k in range(4):
            edge = poly[(k + 1) % 4] - poly[k]
            normal = np.array([-edge[1], edge[0]])
            pa, pb = a @ normal, b @ normal
            if pa.max() < pb.min() or pb.max() < pa.min():
                return False
    return True


def lowest_tcp(
    x: float, y: float, hand_yaw: float, opening: float, neighbours: Iterable[Neighbour]
) -> tuple[float, bool]:
    """The lowest TCP height at which a top-down hand at (x, y), yaw ``hand_yaw`` (its TCP x axis at
    that angle), fingers ``opening`` apart, touches none of ``neighbours``; and whether a neighbour is
    in the fingers' own way (then no height above the grasped block's top helps much: turn the hand).

    Returns ``(-inf, False)`` when nothing is near."""
    # The TCP frame's x axis is at hand_yaw; its y axis (closing axis) at hand_yaw - pi/2.
    palm = _corners(x, y, hand_yaw, PALM_HALF_ACROSS + CLEARANCE, PALM_HALF_ALONG + CLEARANCE)
    along = opening / 2.0 + FINGER_OUTSIDE + CLEARANCE
    fingers = _corners(x, y, hand_yaw, FINGER_HALF_ACROSS + CLEARANCE, along)
    lowest, in_fingers = -math.inf, False
    for n in neighbours:
        square = _corners(n.x, n.y, n.yaw, n.size / 2.0, n.size / 2.0)
        if rectangles_overlap(fingers, square):
            lowest = max(lowest, n.top + CLEARANCE + FINGER_BELOW_TCP)
            in_fingers = True
        elif rectangles_overlap(palm, square):
            lowest = max(lowest, n.top + CLEARANCE - PALM_ABOVE_TCP)
    return lowest, in_fingers
