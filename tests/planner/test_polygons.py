"""The convex-polygon toolbox (``dlgp_planner.polygons``): half-planes, clipping, distances."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_planner import polygons as pg


def _random_convex(rng: np.random.Generator) -> np.ndarray:
    angles = np.sort(rng.uniform(0.0, 2.0 * math.pi, rng.integers(3, 10)))
    return rng.normal(size=2) + rng.uniform(0.01, 1.0) * np.column_stack([np.cos(angles), np.sin(angles)])


def test_outward_halfplanes_describe_the_polygon() -> None:
    """Unit normals, every vertex on or inside every half-plane and on its own two edges' lines, and
    points outside the polygon violate one (checked against the polygon's distance)."""
    rng = np.random.default_rng(2)
    for _ in range(500):
        poly = _random_convex(rng)
        normals, offsets = pg.outward_halfplanes(poly)
        assert normals.shape == (len(poly), 2) and offsets.shape == (len(poly),)
        assert np.allclose(np.linalg.norm(normals, axis=1), 1.0)
        slack = poly @ normals.T - offsets  # vertex i against edge j
        assert slack.max() <= 1e-12
        for j in range(len(poly)):
            assert abs(slack[j, j]) <= 1e-12 and abs(slack[(j + 1) % len(poly), j]) <= 1e-12
        for u in rng.normal(size=(20, 2)):
            inside = bool(np.all(normals @ u <= offsets))
            assert inside == (pg.point_polygon_distance(u, poly) == 0.0)


def test_outward_halfplanes_leave_out_degenerate_edges() -> None:
    square = pg.box_polygon((0.0, 1.0), (0.0, 1.0))
    doubled = np.vstack([square[:2], square[1:2], square[2:]])
    normals, offsets = pg.outward_halfplanes(doubled)
    assert len(normals) == 4
    assert np.allclose(normals, [[0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    assert offsets.tolist() == pytest.approx([0.0, 1.0, 1.0, 0.0])


def test_clip_keeps_the_inner_side() -> None:
    square = pg.box_polygon((0.0, 2.0), (0.0, 2.0))
    half = pg.clip(square, np.array([1.0, 0.0]), 1.0)
    assert sorted(map(tuple, half.tolist())) == [(0.0, 0.0), (0.0, 2.0), (1.0, 0.0), (1.0, 2.0)]
    assert len(pg.clip(square, np.array([1.0, 0.0]), -1.0)) == 0
