"""The geometric rules of the spec, checked against brute force and known cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_interfaces.transforms import angle_difference, rotation_2d
from dlgp_planner import geometry as geo


def _sampled_gap(c1, y1, c2, y2, size, n=120):
    """Brute-force footprint distance from points sampled on both boundaries."""

    def boundary(c, yaw):
        corners = geo.square_corners(c, yaw, size)
        pts = []
        for i in range(4):
            a, b = corners[i], corners[(i + 1) % 4]
            for t in np.linspace(0, 1, n):
                pts.append(a + t * (b - a))
        return np.array(pts)

    p, q = boundary(c1, y1), boundary(c2, y2)
    return float(np.min(np.linalg.norm(p[:, None, :] - q[None, :, :], axis=2)))


def test_gap_axis_aligned_known() -> None:
    assert geo.footprint_gap((0, 0), 0.0, (0.07, 0), 0.0, 0.05) == pytest.approx(0.02)
    assert geo.footprint_gap((0, 0), 0.0, (0.04, 0.01), 0.0, 0.05) == 0.0


def test_gap_corner_to_corner_known() -> None:
    # two 45-degree squares touching corner to corner along x: centres 2 * size/sqrt(2) apart
    size = 0.05
    d = 2 * size / math.sqrt(2)
    assert geo.footprint_gap((0, 0), math.pi / 4, (d + 0.01, 0), math.pi / 4, size) == pytest.approx(0.01)


def test_gap_matches_brute_force() -> None:
    rng = np.random.default_rng(1)
    for _ in range(30):
        c1 = rng.uniform(-0.05, 0.05, 2)
        c2 = rng.uniform(-0.05, 0.05, 2) + np.array([0.08, 0.0])
        y1, y2 = rng.uniform(-1, 1, 2)
        exact = geo.footprint_gap(c1, y1, c2, y2, 0.05)
        sampled = _sampled_gap(c1, y1, c2, y2, 0.05)
        if exact > 0:
            assert exact == pytest.approx(sampled, abs=5e-4)
        else:
            assert sampled < 1e-3


def test_gap_equals_the_polygon_distance_of_the_squares() -> None:
    """The plain-float gap is the numpy polygon distance of the two squares, overlaps included."""
    rng = np.random.default_rng(7)
    overlaps = 0
    for _ in range(2000):
        c1 = rng.uniform(-0.5, 0.5, 2)
        c2 = c1 + rng.uniform(-0.12, 0.12, 2)
        y1, y2 = rng.uniform(-4, 4, 2)
        fast = geo.footprint_gap(c1, y1, c2, y2, 0.05)
        slow = geo.polygon_distance(geo.square_corners(c1, y1, 0.05), geo.square_corners(c2, y2, 0.05))
        assert fast == pytest.approx(slow, abs=1e-15)
        overlaps += slow == 0.0
    assert 100 < overlaps < 1900  # both branches met


def test_keepout_guarantees_clearance_for_any_yaw() -> None:
    """u on the boundary of K(c, b) leaves gap >= clearance whatever both yaws are (the spec's claim)."""
    rng = np.random.default_rng(2)
    size, clearance = 0.05, 0.02
    a = geo.keepout_half_side(size, clearance)
    for _ in range(300):
        yaw_c, yaw_b = rng.uniform(-math.pi, math.pi, 2)
        t = rng.uniform(-a, a)
        side = rng.integers(4)
        local = [np.array([a, t]), np.array([-a, t]), np.array([t, a]), np.array([t, -a])][side]
        c = rng.uniform(0.3, 0.6, 2)
        u = c + rotation_2d(yaw_c) @ local
        assert geo.clear_of_keepout(u, c, yaw_c, a)
        assert geo.footprint_gap(u, yaw_b, c, yaw_c, size) >= clearance - 1e-9
        inside = c + rotation_2d(yaw_c) @ (0.99 * local)
        assert not geo.clear_of_keepout(inside, c, yaw_c, a)


def test_reach_and_workspace() -> None:
    assert geo.is_reachable((0.5, 0.0), 0.25, 0.75)
    assert not geo.is_reachable((0.2, 0.0), 0.25, 0.75)
    assert not geo.is_reachable((0.6, 0.6), 0.25, 0.75)
    bx, by = geo.shrunk_workspace((0.15, 0.85), (-0.6, 0.6), 0.05)
    assert bx[0] == pytest.approx(0.15 + 0.05 / math.sqrt(2))
    assert by[1] == pytest.approx(0.6 - 0.05 / math.sqrt(2))


def test_point_segment_distance() -> None:
    assert geo.point_segment_distance((0, 1), (-1, 0), (1, 0)) == pytest.approx(1.0)
    assert geo.point_segment_distance((2, 0), (-1, 0), (1, 0)) == pytest.approx(1.0)
    assert geo.pull_sweep_clearance(0.05, 0.02) == pytest.approx(2 * 0.05 / math.sqrt(2) + 0.02)


def test_yaw_difference_wraps() -> None:
    assert angle_difference(math.pi - 0.01, -math.pi + 0.01) == pytest.approx(0.02)
