"""``dlgp_interfaces.seating``: when two square footprints are inside each other, whatever their yaws."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_interfaces.seating import SEAT_TOLERANCE, STACK_XY_TOLERANCE, inside_each_other


def _squares_intersect(a: tuple[float, float, float], b: tuple[float, float, float], size: float) -> bool:
    """Separating-axis test of two squares (x, y, yaw) of side ``size``: the reference."""
    corners = []
    for x, y, yaw in (a, b):
        c, s = math.cos(yaw), math.sin(yaw)
        h = size / 2.0
        corners.append(
            [(x + c * u - s * v, y + s * u + c * v) for u, v in ((h, h), (-h, h), (-h, -h), (h, -h))]
        )
    for yaw in (a[2], a[2] + math.pi / 2, b[2], b[2] + math.pi / 2):
        axis = (math.cos(yaw), math.sin(yaw))
        pa = [p[0] * axis[0] + p[1] * axis[1] for p in corners[0]]
        pb = [p[0] * axis[0] + p[1] * axis[1] for p in corners[1]]
        if max(pa) < min(pb) or max(pb) < min(pa):
            return False
    return True


def test_the_threshold_is_the_discs_overlap_less_the_slack() -> None:
    size = 0.05
    edge = size - STACK_XY_TOLERANCE
    assert inside_each_other((0.0, 0.0), size, (edge - 1e-6, 0.0), size)
    assert not inside_each_other((0.0, 0.0), size, (edge + 1e-6, 0.0), size)
    assert inside_each_other((0.1, 0.2), 0.04, (0.1, 0.2), 0.06, slack=0.0)
    assert not inside_each_other((0.0, 0.0), 0.04, (0.0, 0.05), 0.06, slack=0.0)


@pytest.mark.parametrize("seed", range(3))
def test_inside_each_other_means_the_squares_intersect_at_every_yaw(seed: int) -> None:
    """The property the planner and the controller rely on: a pair it names cannot stand side by side."""
    rng = np.random.default_rng(seed)
    size = 0.05
    named = 0
    for _ in range(2000):
        b = (float(rng.uniform(-0.06, 0.06)), float(rng.uniform(-0.06, 0.06)))
        if inside_each_other((0.0, 0.0), size, b, size, slack=0.0):
            named += 1
            yaws = rng.uniform(-math.pi, math.pi, size=2)
            assert _squares_intersect((0.0, 0.0, float(yaws[0])), (b[0], b[1], float(yaws[1])), size)
    assert named > 100


def test_the_tolerances_are_a_height_noise_and_less_than_a_block() -> None:
    assert 0.0 < SEAT_TOLERANCE < 0.03  # a block on a 3 cm block must not read as on the table
    assert 0.0 < STACK_XY_TOLERANCE < 0.05
