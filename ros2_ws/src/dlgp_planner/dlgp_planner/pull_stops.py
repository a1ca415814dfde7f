"""Where along its ray a pull may stop under the spec's rules, and which columns leave it no stop.

A pull of a block at distance ``r0`` from the base moves its centre to ``u(s) = start + s·dir``
(``dir`` the unit vector toward the origin, ``s`` in m: ``r(u) = r0 - s``). The spec allows the stop
``s`` when it is in the window ``r_min <= r(u) <= r_max - 0.02``, ``u`` lies in the shrunk workspace,
0.10 m or more from the holder and outside the tower base's keep-out square (unless the block is the
tower's bottom block), and, for every other column ``c``, ``u`` is outside ``K(c)`` and ``c``'s centre
keeps ``2·size/√2 + clearance`` from the swept segment ``[start, u(s)]``. Along the ray each of these
is an interval of ``s`` (the sweep's: every ``s`` past the one where the growing segment first comes
that near to ``c``), so the allowed stops are a union of intervals, computed here exactly with the
spec's circles and squares (no polygons).

:func:`pull_stop_conflicts` is the TaskGraph's check of a pull before the hook is fetched: when the
columns leave no stop at all, it names every column that takes part of the window, the one that takes
the most first (the sub-goal clears them; the hook in the hand would have to go back first). The
placement solver still chooses the stop (with its margins) once a stop is left.
"""

from __future__ import annotations

import math

import numpy as np
from dlgp_interfaces.problem import TowerGoal
from dlgp_interfaces.transforms import rotation_2d

from dlgp_planner import geometry as geo
from dlgp_planner.feasibility import Conflict
from dlgp_planner.state import WorldState

Intervals = list[tuple[float, float]]
"""Closed intervals of stops (m along the pull), ascending."""

MIN_WINDOW = 4.0 * geo.PLANNER_MARGIN
"""Allowed stops shorter than this (m) in all count as none: the placement keeps PLANNER_MARGIN from
every bound."""


def _subtract(have: Intervals, lo: float, hi: float) -> Intervals:
    """``have`` without the open interval (lo, hi)."""
    out: Intervals = []
    for a, b in have:
        if hi <= a or lo >= b:
            out.append((a, b))
            continue
        if a < lo:
            out.append((a, lo))
        if hi < b:
            out.append((hi, b))
    return out


def _intersect(have: Intervals, lo: float, hi: float) -> Intervals:
    return [(max(a, lo), min(b, hi)) for a, b in have if min(b, hi) > max(a, lo)]


def _length(have: Intervals) -> float:
    return sum(b - a for a, b in have)


def _slab(p: float, d: float, lo: float, hi: float) -> tuple[float, float]:
    """The s with ``lo < p + s·d < hi`` (an open interval; empty as (inf, -inf))."""
    if abs(d) < 1e-15:
        return (-math.inf, math.inf) if lo < p < hi else (math.inf, -math.inf)
    a, b = (lo - p) / d, (hi - p) / d
    return (min(a, b), max(a, b))


def _square(
    start: np.ndarray, direction: np.ndarray, center: np.ndarray, yaw: float, half: float
) -> tuple[float, float]:
    """The s for which u(s) is inside the open square of half-side ``half`` (m) about ``center``."""
    R = rotation_2d(yaw)
    p = R.T @ (start - center)
    d = R.T @ direction
    ax, bx = _slab(float(p[0]), float(d[0]), -half, half)
    ay, by = _slab(float(p[1]), float(d[1]), -half, half)
    return (max(ax, ay), min(bx, by))


def _disk(start: np.ndarray, direction: np.ndarray, center: np.ndarray, radius: float) -> tuple[float, float]:
    """The s for which u(s) is inside the open disk of ``radius`` (m) about ``center``."""
    q = start - center
    b = float(q @ direction)
    disc = b * b - (float(q @ q) - radius * radius)
    if disc <= 0.0:
        return (math.inf, -math.inf)
    root = math.sqrt(disc)
    return (-b - root, -b + root)


def _sweep(start: np.ndarray, direction: np.ndarray, center: np.ndarray, d: float) -> tuple[float, float]:
    """The s whose swept segment [start, u(s)] comes nearer than ``d`` (m) to ``center``."""
    rel = center - start
    t_c = float(rel @ direction)
    e_c = abs(float(rel[0] * direction[1] - rel[1] * direction[0]))
    if math.hypot(t_c, e_c) < d:
        return (-math.inf, math.inf)
    if e_c < d and t_c > 0.0:
        return (t_c - math.sqrt(d * d - e_c * e_c), math.inf)
    return (math.inf, -math.inf)


def static_stops(state: WorldState, obj: str) -> Intervals:
    """The stops (m along the pull) that the spec allows whatever the other columns do: the window, the
    shrunk workspace, the holder's disk and the tower base's keep-out square."""
    p = state.problem
    start = state.xy(obj)
    r0 = geo.radius(start)
    if r0 <= 0.0:
        return []
    direction = -start / r0
    window: Intervals = [(max(0.0, r0 - (p.r_max - geo.PULL_MARGIN)), r0 - p.r_min)]
    if window[0][1] < window[0][0]:
        return []
    bx, by = geo.shrunk_workspace(p.workspace_x, p.workspace_y, p.size)
    for axis, (lo, hi) in enumerate((bx, by)):
        a, b = _slab(float(start[axis]), float(direction[axis]), lo, hi)
        window = _intersect(window, a, b)
    if p.tool is not None:
        window = _subtract(
            window, *_disk(start, direction, np.asarray(p.tool.holder[:2]), geo.HOLDER_CLEARANCE)
        )
    if isinstance(p.goal, TowerGoal):
        base = np.asarray(p.goal.base, dtype=float)
        half = geo.keepout_half_side(p.size, p.clearance)
        outside = _subtract(window, *_square(start, direction, base, 0.0, half))
        if obj == p.goal.order[0]:
            # the tower's bottom block may go to the base itself (within BASE_TOL of it)
            lo, hi = _disk(start, direction, base, geo.BASE_TOL)
            outside = sorted(outside + _intersect(window, lo, hi))
        window = outside
    return window


def column_takes(state: WorldState, obj: str) -> dict[str, tuple[tuple[float, float], ...]]:
    """For every other column, the stops (m along the pull of ``obj``) it forbids: its keep-out square's
    and its sweep's (open intervals)."""
    p = state.problem
    start = state.xy(obj)
    r0 = geo.radius(start)
    direction = -start / r0
    half = geo.keepout_half_side(p.size, p.clearance)
    d = geo.pull_sweep_clearance(p.size, p.clearance)
    out: dict[str, tuple[tuple[float, float], ...]] = {}
    for c in state.columns():
        if c == obj:
            continue
        xy = state.xy(c)
        out[c] = (_square(start, direction, xy, state.yaw(c), half), _sweep(start, direction, xy, d))
    return out


def _without(have: Intervals, taken: tuple[tuple[float, float], ...]) -> Intervals:
    """``have`` less every non-empty open interval of ``taken`` (one column's, :func:`column_takes`)."""
    for lo, hi in taken:
        if hi > lo:
            have = _subtract(have, lo, hi)
    return have


def stops_left(state: WorldState, obj: str) -> float:
    """Total length (m) of the stops a pull of the table-level block ``obj`` may end at with the other
    columns where they stand: :func:`static_stops` less what :func:`column_takes` forbids. Fewer columns
    never leave less (a column only takes stops away)."""
    left = static_stops(state, obj)
    for intervals in column_takes(state, obj).values():
        left = _without(left, intervals)
    return _length(left)


def pull_stop_conflicts(state: WorldState, obj: str) -> list[Conflict]:
    """``pull_stops_blocked`` naming each column that forbids part of the allowed stops of a pull of the
    table-level block ``obj``, when together they leave none (the one that forbids the most first);
    empty when a stop is left or no column is to blame (the window itself is empty)."""
    window = static_stops(state, obj)
    if _length(window) < MIN_WINDOW:
        return []
    left = window
    share: dict[str, float] = {}
    for c, intervals in column_takes(state, obj).items():
        left = _without(left, intervals)
        taken = _length(window) - _length(_without(window, intervals))
        if taken > 0.0:
            share[c] = taken
    if _length(left) >= MIN_WINDOW:
        return []
    return [
        Conflict("pull_stops_blocked", obj, c, f"takes {taken:.3f} m of the pull's stops")
        for c, taken in sorted(share.items(), key=lambda item: -item[1])
    ]


__all__ = ["column_takes", "pull_stop_conflicts", "static_stops", "stops_left"]
