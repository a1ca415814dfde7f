"""Small convex-polygon toolbox (planar, metres) used by the placement problem.

Polygons are (n, 2) arrays of vertices in counter-clockwise order. Half-planes are written
``normal . u <= offset`` (inside) unless said otherwise.
"""

from __future__ import annotations

import math

import numpy as np


def box_polygon(x: tuple[float, float], y: tuple[float, float]) -> np.ndarray:
    """The axis-aligned box x by y as a counter-clockwise polygon."""
    return np.array([[x[0], y[0]], [x[1], y[0]], [x[1], y[1]], [x[0], y[1]]], dtype=float)


def clip(poly: np.ndarray, normal: np.ndarray, offset: float) -> np.ndarray:
    """Sutherland-Hodgman: the part of ``poly`` where normal . u <= offset."""
    if len(poly) == 0:
        return poly
    out: list[np.ndarray] = []
    vals = poly @ normal - offset
    n = len(poly)
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        va, vb = vals[i], vals[(i + 1) % n]
        if va <= 0.0:
            out.append(a)
        if (va < 0.0 < vb) or (vb < 0.0 < va):
            t = va / (va - vb)
            out.append(a + t * (b - a))
    return np.array(out, dtype=float).reshape(-1, 2)


def regular_directions(count: int, phase: float = 0.0) -> np.ndarray:
    """``count`` unit vectors at angles phase + 2 pi k / count."""
    ang = phase + 2.0 * math.pi * np.arange(count) / count
    return np.stack([np.cos(ang), np.sin(ang)], axis=1)


def inscribed_disk_halfplanes(radius: float, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Half-planes n . u <= radius cos(pi/count) of the regular polygon inscribed in the disk.

    The polygon lies inside the disk (conservative for "r <= radius"); it loses at most
    radius (1 - cos(pi/count)) of radial reach.
    """
    normals = regular_directions(count, math.pi / count)
    return normals, np.full(count, radius * math.cos(math.pi / count))


def circumscribed_polygon(center: np.ndarray, radius: float, count: int) -> np.ndarray:
    """Vertices of the regular polygon whose edges are tangent to the circle (it contains the disk).

    Being outside it is conservative for "distance to center >= radius"; it forbids points up to
    radius (1/cos(pi/count) - 1) beyond the circle.
    """
    r_vertex = radius / math.cos(math.pi / count)
    return np.asarray(center, dtype=float) + r_vertex * regular_directions(count, 0.0)


def polygon_edges(poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edge start points and end points of a polygon."""
    return poly, np.concatenate((poly[1:], poly[:1]))


def outward_halfplanes(poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Normals n_j (unit, outward) and offsets o_j of the edges: the polygon is {n_j . u <= o_j}.
    Edges shorter than 1e-12 m are left out."""
    pts = np.asarray(poly, dtype=float).tolist()
    normals: list[tuple[float, float]] = []
    offsets: list[float] = []
    for (ax, ay), (bx, by) in zip(pts, pts[1:] + pts[:1], strict=True):
        nx, ny = by - ay, -(bx - ax)
        norm = math.sqrt(nx * nx + ny * ny)
        if norm > 1e-12:
            nx, ny = nx / norm, ny / norm
            normals.append((nx, ny))
            offsets.append(nx * ax + ny * ay)
    return np.array(normals, dtype=float).reshape(-1, 2), np.array(offsets, dtype=float)


def point_polygon_distance(p: np.ndarray, poly: np.ndarray) -> float:
    """Distance from p to the closed convex polygon (0 inside)."""
    normals, offsets = outward_halfplanes(poly)
    if np.all(normals @ p <= offsets):
        return 0.0
    a, b = polygon_edges(poly)
    ab = b - a
    denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / denom, 0.0, 1.0)
    d = p - (a + t[:, None] * ab)
    return float(np.sqrt(np.min(np.einsum("ij,ij->i", d, d))))


def rectangle_around_segment(a: np.ndarray, b: np.ndarray, margin: float) -> np.ndarray:
    """The rectangle containing every point within ``margin`` of the segment [a, b] (ccw vertices)."""
    d = b - a
    length = float(np.linalg.norm(d))
    t = d / length if length > 1e-12 else np.array([1.0, 0.0])
    n = np.array([-t[1], t[0]])
    p0 = a - margin * t
    p1 = b + margin * t
    return np.array([p0 - margin * n, p1 - margin * n, p1 + margin * n, p0 + margin * n])
