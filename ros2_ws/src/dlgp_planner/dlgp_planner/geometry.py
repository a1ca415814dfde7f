"""The geometric rules of the domain (docs/spec/geometry.md), in one module.

Everything is planar, in the world frame (x forward, y left), lengths in metres and angles in radians.
A block's footprint is a square of side ``size`` centred at (x, y) and rotated by ``yaw``; a column is a
table-level block with everything stacked on it, so its footprint is that block's footprint.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from dlgp_interfaces.transforms import rotation_2d

#: A table target of the tower's bottom block counts as "at the base" within this distance (m).
BASE_TOL = 0.005
#: A table target must keep the object's yaw within this tolerance (rad): top-down grasps keep yaw.
YAW_TOL = 1e-3
#: A pull target lies on the segment from the object toward the origin within this distance (m).
PULL_LINE_TOL = 1e-4
#: A pull must end at least this far (m) inside ``r_max``.
PULL_MARGIN = 0.02
#: Table targets keep at least this distance (m) from the tool holder.
HOLDER_CLEARANCE = 0.10
#: Numerical slack (m) of the validator's inequalities; planners keep a larger margin (PLANNER_MARGIN).
CHECK_TOL = 1e-9
#: Margin (m) that planners add to every constraint so that their output passes the validator exactly.
PLANNER_MARGIN = 1e-6

SQRT2 = math.sqrt(2.0)


def radius(p: Sequence[float] | np.ndarray) -> float:
    """r(p) = |(x, y)|: horizontal distance (m) of p from the robot base."""
    return math.hypot(float(p[0]), float(p[1]))


def is_reachable(p: Sequence[float] | np.ndarray, r_min: float, r_max: float, tol: float = CHECK_TOL) -> bool:
    """A point is reachable iff r_min <= r(p) <= r_max."""
    r = radius(p)
    return r_min - tol <= r <= r_max + tol


def square_corners(center: Sequence[float] | np.ndarray, yaw: float, size: float) -> np.ndarray:
    """The four corners (4x2, counter-clockwise) of a square footprint of side ``size``."""
    h = size / 2.0
    local = np.array([[h, h], [-h, h], [-h, -h], [h, -h]])
    return np.asarray(center[:2], dtype=float) + local @ rotation_2d(yaw).T


def _segment_point_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    denom = float(ab @ ab)
    t = 0.0 if denom == 0.0 else min(1.0, max(0.0, float((p - a) @ ab) / denom))
    return float(np.linalg.norm(p - (a + t * ab)))


def point_segment_distance(
    p: Sequence[float] | np.ndarray, a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray
) -> float:
    """Euclidean distance (m) from point p to the segment [a, b]."""
    return _segment_point_distance(
        np.asarray(p[:2], dtype=float), np.asarray(a[:2], dtype=float), np.asarray(b[:2], dtype=float)
    )


def _polygons_overlap(pa: np.ndarray, pb: np.ndarray) -> bool:
    """Separating-axis test for two convex polygons (closed sets: touching counts as overlap)."""
    for poly in (pa, pb):
        for i in range(len(poly)):
            edge = poly[(i + 1) % len(poly)] - poly[i]
            axis = np.array([-edge[1], edge[0]])
            proj_a = pa @ axis
            proj_b = pb @ axis
            if proj_a.max() < proj_b.min() or proj_b.max() < proj_a.min():
                return False
    return True


def polygon_distance(pa: np.ndarray, pb: np.ndarray) -> float:
    """Euclidean distance (m) between two convex polygons (0 when they overlap)."""
    if _polygons_overlap(pa, pb):
        return 0.0
    best = math.inf
    for poly, other in ((pa, pb), (pb, pa)):
        a = other
        e = np.concatenate((other[1:], other[:1])) - a
        denom = np.maximum(np.einsum("ij,ij->i", e, e), 1e-300)
        rel = poly[:, None, :] - a[None, :, :]
        t = np.clip(np.einsum("kij,ij->ki", rel, e) / denom, 0.0, 1.0)
        d = rel - t[..., None] * e[None, :, :]
        best = min(best, float(np.sqrt(np.min(np.einsum("kij,kij->ki", d, d)))))
    return best


def footprint_gap(
    c1: Sequence[float] | np.ndarray, yaw1: float, c2: Sequence[float] | np.ndarray, yaw2: float, size: float
) -> float:
    """gap(b, c): Euclidean distance (m) between two square footprints of side ``size``.

    :func:`polygon_distance` of the two :func:`square_corners`, computed in plain floats (the
    generators ask it tens of thousands of times per 50-block layout; numpy's per-call overhead made it
    5x slower). The two agree to within 1e-15 m (``tests/planner/test_geometry.py``)."""
    x1, y1, x2, y2 = float(c1[0]), float(c1[1]), float(c2[0]), float(c2[1])
    if math.hypot(x1 - x2, y1 - y2) <= size:
        # Inscribed circles (radius size/2) touch or overlap: the squares overlap.
        return 0.0
    pa, pb = _square_xy(x1, y1, yaw1, size), _square_xy(x2, y2, yaw2, size)
    if _squares_overlap(pa, pb):
        return 0.0
    best = math.inf
    for poly, other in ((pa, pb), (pb, pa)):
        for i in range(4):
            ax, ay = other[i]
            ex, ey = other[(i + 1) % 4][0] - ax, other[(i + 1) % 4][1] - ay
            denom = max(ex * ex + ey * ey, 1e-300)
            for px, py in poly:
                rx, ry = px - ax, py - ay
                t = min(1.0, max(0.0, (rx * ex + ry * ey) / denom))
                dx, dy = rx - t * ex, ry - t * ey
                best = min(best, dx * dx + dy * dy)
    return math.sqrt(best)


def _square_xy(x: float, y: float, yaw: float, size: float) -> list[tuple[float, float]]:
    """:func:`square_corners` as a list of (x, y) floats."""
    h = size / 2.0
    c, s = math.cos(yaw), math.sin(yaw)
    return [(x + (lx * c - ly * s), y + (lx * s + ly * c)) for lx, ly in ((h, h), (-h, h), (-h, -h), (h, -h))]


def _squares_overlap(pa: list[tuple[float, float]], pb: list[tuple[float, float]]) -> bool:
    """:func:`_polygons_overlap` of two squares given as :func:`_square_xy`."""
    for poly in (pa, pb):
        for i in range(4):
            (ax, ay), (bx, by) = poly[i], poly[(i + 1) % 4]
            nx, ny = ay - by, bx - ax
            proj_a = [px * nx + py * ny for px, py in pa]
            proj_b = [px * nx + py * ny for px, py in pb]
            if max(proj_a) < min(proj_b) or max(proj_b) < min(proj_a):
                return False
    return True


def keepout_half_side(size: float, clearance: float) -> float:
    """Half-side a = size/2 + size/sqrt(2) + clearance (m) of the keep-out square K(c, b)."""
    return size / 2.0 + size / SQRT2 + clearance


def keepout_depth(u: Sequence[float] | np.ndarray, center: Sequence[float] | np.ndarray, yaw: float) -> float:
    """max(|R(yaw)^T (u - c)|): the max-norm of u in the column's frame (m).

    u is clear of K(c, b) iff this is >= the keep-out half-side.
    """
    local = rotation_2d(yaw).T @ (np.asarray(u[:2], dtype=float) - np.asarray(center[:2], dtype=float))
    return float(np.max(np.abs(local)))


def clear_of_keepout(
    u: Sequence[float] | np.ndarray,
    center: Sequence[float] | np.ndarray,
    yaw: float,
    half_side: float,
    tol: float = CHECK_TOL,
) -> bool:
    """True iff the placement centre u is not inside the keep-out square K(c, b) of half-side ``half_side``."""
    return keepout_depth(u, center, yaw) >= half_side - tol


def shrunk_workspace(
    workspace_x: tuple[float, float], workspace_y: tuple[float, float], size: float
) -> tuple[tuple[float, float], tuple[float, float]]:
    """The workspace shrunk by size/sqrt(2) on every side: where a block's centre may be placed."""
    m = size / SQRT2
    return (workspace_x[0] + m, workspace_x[1] - m), (workspace_y[0] + m, workspace_y[1] - m)


def in_box(
    p: Sequence[float] | np.ndarray,
    box_x: tuple[float, float],
    box_y: tuple[float, float],
    tol: float = CHECK_TOL,
) -> bool:
    """True iff p lies in the axis-aligned box box_x x box_y."""
    return box_x[0] - tol <= float(p[0]) <= box_x[1] + tol and box_y[0] - tol <= float(p[1]) <= box_y[1] + tol


def pull_sweep_clearance(size: float, clearance: float) -> float:
    """Distance (m) that every other column's centre keeps from a pull's segment: 2*size/sqrt(2) + clearance."""
    return 2.0 * size / SQRT2 + clearance
