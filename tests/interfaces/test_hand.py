"""The hand's footprint over the neighbours of a grasped block (``dlgp_interfaces.hand``)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from dlgp_interfaces import hand as hc
from dlgp_interfaces.problem import resolve_problem
from dlgp_sim.simulation import Simulation


def test_footprint_constants_match_the_mujoco_hand() -> None:
    """The palm and finger extents in the TCP frame (x across the pads, y along them, z down)."""
    sim = Simulation(resolve_problem("fig3"))
    m, d = sim.model, sim.data
    mujoco.mj_forward(m, d)
    p, R = sim.tcp_pose()
    extents: dict[str, np.ndarray] = {}
    for g in range(m.ngeom):
        body = m.body(int(m.geom_bodyid[g])).name
        if body not in ("panda_hand", "panda_leftfinger") or (
            m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0
        ):
            continue
        half, centre = m.geom_aabb[g][3:], m.geom_aabb[g][:3]
        signs = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)])
        world = (signs * half + centre) @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g]
        local = (world - p) @ R
        extents[body] = np.vstack([extents.get(body, local), local])
    palm, finger = extents["panda_hand"], extents["panda_leftfinger"]
    assert np.abs(palm[:, 1]).max() == pytest.approx(hc.PALM_HALF_ALONG, abs=0.003)
    assert np.abs(palm[:, 0]).max() == pytest.approx(hc.PALM_HALF_ACROSS, abs=0.002)
    assert -palm[:, 2].max() == pytest.approx(hc.PALM_ABOVE_TCP, abs=0.002)
    assert finger[:, 2].max() == pytest.approx(hc.FINGER_BELOW_TCP, abs=0.002)
    assert np.abs(finger[:, 0]).max() == pytest.approx(hc.FINGER_HALF_ACROSS, abs=0.002)
    sim.close()


def test_overlap_of_rectangles() -> None:
    a = hc._corners(0.0, 0.0, 0.0, 0.1, 0.02)
    assert hc.rectangles_overlap(a, hc._corners(0.1, 0.0, 0.3, 0.02, 0.02))
    assert not hc.rectangles_overlap(a, hc._corners(0.0, 0.1, 0.0, 0.02, 0.02))
    # A square turned 45 deg reaches sqrt(2) x its half side: overlaps only with that reach.
    assert hc.rectangles_overlap(
        a, hc._corners(0.0, 0.02 + 0.02 * math.sqrt(2) - 1e-3, math.pi / 4, 0.02, 0.02)
    )
    assert not hc.rectangles_overlap(
        a, hc._corners(0.0, 0.02 + 0.02 * math.sqrt(2) + 1e-3, math.pi / 4, 0.02, 0.02)
    )


def test_lowest_tcp_over_neighbours() -> None:
    tall = hc.Neighbour(0.0, 0.09, 0.0, 0.05, 0.10)  # 9 cm along the closing axis at yaw 0 (TCP y = -world y)
    low = hc.Neighbour(0.0, 0.09, 0.0, 0.05, 0.02)
    assert hc.lowest_tcp(0.0, 0.0, 0.0, 0.06, []) == (-math.inf, False)
    z, in_fingers = hc.lowest_tcp(0.0, 0.0, 0.0, 0.06, [tall])
    assert z == pytest.approx(0.10 + hc.CLEARANCE - hc.PALM_ABOVE_TCP) and not in_fingers
    assert hc.lowest_tcp(0.0, 0.0, 0.0, 0.06, [low])[0] == pytest.approx(
        0.02 + hc.CLEARANCE - hc.PALM_ABOVE_TCP
    )
    # Turned a quarter, the hand's palm points away from it: nothing in the way.
    assert hc.lowest_tcp(0.0, 0.0, math.pi / 2, 0.06, [tall]) == (-math.inf, False)
    # Right next to the pads: in the fingers' way.
    z, in_fingers = hc.lowest_tcp(0.0, 0.0, 0.0, 0.06, [hc.Neighbour(0.0, 0.07, 0.0, 0.05, 0.05)])
    assert in_fingers and z == pytest.approx(0.05 + hc.CLEARANCE + hc.FINGER_BELOW_TCP)
