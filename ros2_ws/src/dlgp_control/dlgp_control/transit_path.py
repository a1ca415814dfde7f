"""Transit over what lies under the path, not over the tallest object in the scene.

A transit used to fly at one height that cleared the tallest object anywhere. With a tower of seven
blocks that is 0.47 m for the TCP, where the Panda pointing down reaches no further than r = 0.72 m:
a block parked at r = 0.75 m by an earlier action could no longer be approached (Tower-Tool-8 seed 10,
the approach stalled 31 mm short, "the hand is held"), although nothing near it was tall.

Here an obstacle counts only where the hand (and what it holds) passes over it. Seen from above, each
object is a disc: a :class:`Column` of ``radius`` around its centre (its own half-diagonal plus the
hand's reach sideways plus a margin) and ``clear_z``, the lowest TCP height that clears it.
:func:`transit_point` gives the TCP's next target on the straight line (in x, y) from where it is to
over the goal, recomputed at every control cycle from the current TCP (a funnel: each cycle's
target is safe from the TCP of that cycle):

- columns the path meets while the TCP is below their ``clear_z`` come first: the target is the point
  where the path enters the first of them, at the greatest such ``clear_z`` plus :data:`CLIMB_MARGIN`
  (straight up where the TCP already is inside one);
- otherwise the target is over the goal, at the least height that keeps the straight line from the
  TCP above every column it still meets (the line descends only once the tall ones are behind), and at
  ``least_z`` at least (the goal's own clearance).

Columns are discs and the path is a straight segment in x, y: the line between two cycles' TCPs stays
above a column over the whole stretch where the segment meets its disc because heights along the line
are linear in the path parameter (checked at the stretch's two ends). Lengths in m, world frame (z up).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

CLIMB_MARGIN = 0.02
"""A climb targets this much (m) above the height it needs, so that the TCP passes that height (and
the target moves on over the goal) before the climb would count as reached."""


CLIMB_TOLERANCE = 0.01
"""A column counts as ahead and higher (a climb first) only when it needs more than this (m) above the
TCP; within it, the line rises to its height by the end of the stretch instead (no target flapping
between a climb and the line when the TCP tracks the line a few mm low)."""


@dataclass(frozen=True)
class TransitPoint:
    """The TCP's target (x, y, z; m, world) and whether it is over the goal at the goal's own height
    (``last_leg``: no climb ahead and no column behind that holds the line up)."""

    position: NDArray[np.float64]
    last_leg: bool


@dataclass(frozen=True)
class Column:
    """An obstacle seen from above: the hand must keep its TCP at ``clear_z`` (m) or higher while the
    TCP is within ``radius`` (m) of ``xy`` (m, world)."""

    xy: tuple[float, float]
    radius: float
    clear_z: float


def _stretch(
    start: NDArray[np.float64], goal: NDArray[np.float64], column: Column
) -> tuple[float, float] | None:
    """The parameters ``u0 <= u1`` in [0, 1] between which ``start + u (goal - start)`` lies within the
    column's disc, or None if the segment misses it."""
    d = goal - start
    f = start - np.asarray(column.xy, dtype=float)
    a = float(d @ d)
    c = float(f @ f) - column.radius**2
    if a < 1e-12:
        return (0.0, 1.0) if c < 0.0 else None
    b = 2.0 * float(f @ d)
    disc = b * b - 4.0 * a * c
    if disc <= 0.0:
        return None
    root = math.sqrt(disc)
    u0, u1 = (-b - root) / (2.0 * a), (-b + root) / (2.0 * a)
    u0, u1 = max(u0, 0.0), min(u1, 1.0)
    return (u0, u1) if u0 < u1 else None


def transit_point(
    tcp: Sequence[float] | NDArray[np.float64],
    goal_xy: Sequence[float] | NDArray[np.float64],
    least_z: float,
    columns: Sequence[Column],
) -> TransitPoint:
    """The TCP's next target on the way from ``tcp`` (x, y, z; m, world) to over ``goal_xy``, arriving
    at ``least_z`` or higher (see the module's docstring)."""
    start = np.asarray(tcp, dtype=float)[:2]
    z0 = float(np.asarray(tcp, dtype=float)[2])
    goal = np.asarray(goal_xy, dtype=float)[:2]
    met = [(s, c) for c in columns if (s := _stretch(start, goal, c)) is not None]
    higher = [(s, c) for s, c in met if c.clear_z > z0 + CLIMB_TOLERANCE]
    if higher:
        u_entry = min(s[0] for s, _ in higher)
        z = max(c.clear_z for _, c in higher) + CLIMB_MARGIN
        xy = start + u_entry * (goal - start)
        return TransitPoint(np.array([xy[0], xy[1], z]), False)
    at_goal = max([least_z, *(c.clear_z for (_, u1), c in met if u1 >= 1.0)])
    z_end = at_goal
    for (_, u1), c in met:
        if u1 < 1.0:
            # the line z0 + u (z_end - z0) must be at clear_z or above at u1 (at u0 it is z0: see above)
            z_end = max(z_end, z0 - (z0 - c.clear_z) / u1)
    return TransitPoint(np.array([goal[0], goal[1], z_end]), z_end <= at_goal)
