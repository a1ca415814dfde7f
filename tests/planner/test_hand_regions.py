"""The hand's rules as placement regions: the yaw wedge is exactly the wrist's window."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_interfaces.hand import PLACE_REL_MAX, REL_MIN, wrist_allows
from dlgp_interfaces.transforms import wrap_angle
from dlgp_planner.hand_regions import wedge_region


@pytest.mark.parametrize("hand_yaw", [0.0, 1.2, -2.5, 3.0])
def test_the_wedge_forbids_exactly_the_azimuths_outside_the_wrists_window(hand_yaw: float) -> None:
    polygon = wedge_region(hand_yaw).polygon
    low = max(-PLACE_REL_MAX, REL_MIN)
    checked = 0
    for azimuth in np.linspace(-math.pi, math.pi, 721):
        point = 0.5 * np.array([math.cos(azimuth), math.sin(azimuth)])
        rel = wrap_angle(hand_yaw - azimuth)
        inside = _strictly_inside(polygon, point)
        if min(abs(rel - PLACE_REL_MAX), abs(rel - low)) > 1e-2:  # away from the window's edges
            assert inside == (not wrist_allows(rel, PLACE_REL_MAX)), (azimuth, rel)
            checked += 1
    assert checked > 700


def _strictly_inside(polygon: np.ndarray, point: np.ndarray) -> bool:
    """Whether ``point`` is inside the convex ccw ``polygon`` (strictly)."""
    n = len(polygon)
    for k in range(n):
        a, b = polygon[k], polygon[(k + 1) % n]
        if (b[0] - a[0]) * (point[1] - a[1]) - (b[1] - a[1]) * (point[0] - a[0]) <= 0.0:
            return False
    return True
