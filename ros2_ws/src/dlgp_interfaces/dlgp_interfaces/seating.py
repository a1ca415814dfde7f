"""How a perceived block pose is read against the table and the other blocks: the one rule that the
planner (which builds its world state from the poses) and the controller (which aims at them) share.

A camera's depth is its least precise coordinate, and rigid blocks can neither float a little above
their support nor stand inside each other. So a block whose bottom lies within :data:`SEAT_TOLERANCE`
of a surface rests on it, and two blocks whose centres are closer than :func:`inside_each_other`
allows cannot both stand on the table: one of them is on the other (or a pose is wrong). Lengths in m,
world frame (the table top at z = 0).
"""

from __future__ import annotations

import math

SEAT_TOLERANCE = 0.015
"""Largest gap (m) between a block's bottom, as perceived, and the surface under it (the table or a
column's top) for the block to rest on that surface (the closed loop's perceived z is off by up to
about 1 cm; a block on a 3 cm block is 3 cm higher)."""

STACK_XY_TOLERANCE = 0.02
"""Largest xy distance (m) between a stacked block's centre and its support's; also the slack of
:func:`inside_each_other` (two footprints that overlap by less are two blocks side by side, seen a
little off)."""


def inside_each_other(
    a_xy: tuple[float, float],
    a_size: float,
    b_xy: tuple[float, float],
    b_size: float,
    slack: float = STACK_XY_TOLERANCE,
) -> bool:
    """Whether two square blocks of sides ``a_size`` and ``b_size`` (m) with centres at ``a_xy`` and
    ``b_xy`` (m) are so close that their inscribed discs overlap by more than ``slack`` (m): their
    squares then intersect whatever their yaws, which two blocks standing side by side cannot."""
    apart = math.hypot(a_xy[0] - b_xy[0], a_xy[1] - b_xy[1])
    return apart < (a_size + b_size) / 2.0 - slack
