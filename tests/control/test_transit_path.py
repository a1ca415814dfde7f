"""The transit funnel (dlgp_control.transit_path): followed cycle by cycle from random starts among
random columns, the TCP never passes over a column below its clearance (beyond the documented
tolerance), and it arrives over the goal at the goal's height."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_control.transit_path import CLIMB_TOLERANCE, Column, transit_point


def follow(tcp: np.ndarray, goal: np.ndarray, least: float, columns: list[Column], step: float = 0.002):
    """Move the TCP ``step`` (m) toward each cycle's target until it stops moving; the path."""
    path = [tcp.copy()]
    for _ in range(20000):
        target = transit_point(tcp, goal, least, columns).position
        d = target - tcp
        n = float(np.linalg.norm(d))
        if n < 1e-9:
            break
        tcp = tcp + d * min(1.0, step / n)
        path.append(tcp.copy())
    return np.array(path)


def test_a_far_goal_beyond_a_tall_tower_is_approached_low_once_the_tower_is_behind() -> None:
    # Tower-Tool-8 seed 10: a 7-block tower at r = 0.54 m, the next block parked at r = 0.75 m
    tower = Column((0.538, 0.038), 0.16, 0.48)
    tcp = np.array([0.538, 0.038, 0.49])
    goal = np.array([0.670, -0.336])
    first = transit_point(tcp, goal, 0.15, [tower])
    assert not first.last_leg and first.position[2] > 0.45  # the line is held up by the tower
    path = follow(tcp, goal, 0.15, [tower])
    end = path[-1]
    assert np.allclose(end[:2], goal, atol=1e-6) and end[2] == pytest.approx(0.15)
    out = np.array([math.hypot(p[0] - 0.538, p[1] - 0.038) >= 0.16 for p in path])
    # it stays level over the tower and comes down from the moment it has left it: it is never high
    # far out (at r = 0.75 m the arm reaches a TCP pointing down up to about 0.40 m only)
    assert out[-1] and not out[0]
    first_out = int(np.argmax(out))
    assert path[first_out][2] >= 0.48 - CLIMB_TOLERANCE
    assert np.all(np.diff(path[first_out:, 2]) <= 1e-9)
    far = path[np.hypot(path[:, 0], path[:, 1]) > 0.74]
    assert far.size and far[:, 2].max() < 0.25


def test_a_column_ahead_is_climbed_before_the_hand_reaches_it() -> None:
    tall = Column((0.5, 0.0), 0.15, 0.40)
    tcp = np.array([0.5, -0.4, 0.20])
    path = follow(tcp, np.array([0.5, 0.0]), 0.30, [tall])
    inside = [p for p in path if math.hypot(p[0] - 0.5, p[1]) < 0.15]
    assert inside and min(p[2] for p in inside) >= 0.40 - CLIMB_TOLERANCE
    assert path[-1][2] == pytest.approx(0.40)


@pytest.mark.parametrize("seed", range(40))
def test_random_scenes_the_tcp_never_passes_low_over_a_column(seed: int) -> None:
    rng = np.random.default_rng(seed)
    columns = [
        Column(tuple(rng.uniform(-0.5, 0.5, 2)), float(rng.uniform(0.1, 0.25)), float(rng.uniform(0.1, 0.6)))
        for _ in range(int(rng.integers(1, 7)))
    ]
    # start above whatever is under the TCP (a transit starts after a rise to the local height)
    xy = rng.uniform(-0.6, 0.6, 2)
    under = [c.clear_z for c in columns if math.hypot(*(xy - c.xy)) < c.radius]
    tcp = np.array([xy[0], xy[1], max([0.15, *under]) + float(rng.uniform(0.0, 0.1))])
    goal = rng.uniform(-0.6, 0.6, 2)
    least = float(rng.uniform(0.1, 0.3))
    path = follow(tcp, goal, least, columns)
    for p in path:
        for c in columns:
            if math.hypot(p[0] - c.xy[0], p[1] - c.xy[1]) < c.radius - 1e-6:
                assert p[2] >= c.clear_z - CLIMB_TOLERANCE - 1e-6, (p, c)
    end = path[-1]
    at_goal = max([least, *(c.clear_z for c in columns if math.hypot(*(goal - c.xy)) < c.radius)])
    assert np.allclose(end[:2], goal, atol=1e-6)
    assert at_goal - 1e-6 <= end[2] <= at_goal + 1e-6
    assert transit_point(end, goal, least, columns).last_leg
