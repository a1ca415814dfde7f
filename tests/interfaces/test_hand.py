"""The hand model (``dlgp_interfaces.hand``): its dimensions against the MuJoCo hand, its footprint at
each height, and the geometry the planner builds on it (Minkowski sums, convex hulls)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from dlgp_control.panda import PandaModel
from dlgp_description.panda import ARM_UPPER, HOME_Q
from dlgp_interfaces import hand as hc
from dlgp_interfaces.hand import PICK_REL_MAX, PLACE_REL_MAX, REL_MIN, WRIST_MARGIN, wrist_allows
from dlgp_interfaces.problem import resolve_problem
from dlgp_interfaces.transforms import wrap_angle
from dlgp_sim.simulation import Simulation


def _hand_points() -> dict[str, np.ndarray]:
    """Vertices of the colliding geoms of the hand and the left finger, in the TCP frame (x across
    the pads, y along them, z down), with the fingers wide open."""
    sim = Simulation(resolve_problem("fig3"))
    m, d = sim.model, sim.data
    mujoco.mj_forward(m, d)
    p, R = sim.tcp_pose()
    out: dict[str, list[np.ndarray]] = {}
    for g in range(m.ngeom):
        body = m.body(int(m.geom_bodyid[g])).name
        if body not in ("panda_hand", "panda_leftfinger") or (
            m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0
        ):
            continue
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            mesh = m.geom_dataid[g]
            start = m.mesh_vertadr[mesh]
            local = m.mesh_vert[start : start + m.mesh_vertnum[mesh]]
        else:
            signs = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)])
            local = signs * m.geom_size[g]
        world = local @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g]
        out.setdefault(body, []).append((world - p) @ R)
    sim.close()
    return {k: np.vstack(v) for k, v in out.items()}


def test_footprint_constants_match_the_mujoco_hand() -> None:
    """The palm's underside, length and profile across, and the fingers' extents, from the collision
    mesh (whose convex hull MuJoCo collides) and the finger boxes."""
    points = _hand_points()
    palm, finger = points["panda_hand"], points["panda_leftfinger"]
    height = -palm[:, 2]  # above the TCP
    assert height.min() == pytest.approx(hc.PALM_ABOVE_TCP, abs=0.001)
    assert np.abs(palm[:, 1]).max() == pytest.approx(hc.PALM_HALF_ALONG, abs=0.004)
    # the profile bounds the mesh: at every height the vertices below it are within its half width
    for h in np.arange(height.min(), 0.13, 0.005):
        below = palm[height <= h + 1e-9]
        assert np.abs(below[:, 0]).max() <= hc.palm_half_across(h) + 1e-3, h
    # and it is tight at its two knots (the lowest and the widest part)
    low = palm[height <= hc.PALM_PROFILE[0][0] + 0.005]
    assert np.abs(low[:, 0]).max() == pytest.approx(hc.PALM_PROFILE[0][1], abs=0.0015)
    assert np.abs(palm[:, 0]).max() == pytest.approx(hc.PALM_PROFILE[-1][1], abs=0.0015)
    assert finger[:, 2].max() == pytest.approx(hc.FINGER_BELOW_TCP, abs=0.001)
    assert np.abs(finger[:, 0]).max() == pytest.approx(hc.FINGER_HALF_ACROSS, abs=0.001)


def test_overlap_of_rectangles() -> None:
    a = hc.rectangle(0.0, 0.0, 0.0, 0.1, 0.02)
    assert hc.rectangles_overlap(a, hc.rectangle(0.1, 0.0, 0.3, 0.02, 0.02))
    assert not hc.rectangles_overlap(a, hc.rectangle(0.0, 0.1, 0.0, 0.02, 0.02))
    # A square turned 45 deg reaches sqrt(2) x its half side: overlaps only with that reach.
    assert hc.rectangles_overlap(
        a, hc.rectangle(0.0, 0.02 + 0.02 * math.sqrt(2) - 1e-3, math.pi / 4, 0.02, 0.02)
    )
    assert not hc.rectangles_overlap(
        a, hc.rectangle(0.0, 0.02 + 0.02 * math.sqrt(2) + 1e-3, math.pi / 4, 0.02, 0.02)
    )
    # touching: an overlap of closed sets, not within a tolerance
    touching = hc.rectangle(0.0, 0.04, 0.0, 0.02, 0.02)
    assert hc.rectangles_overlap(a, touching) and not hc.rectangles_overlap(a, touching, tol=1e-9)


def test_a_site_is_blocked_by_the_palm_or_the_fingers_at_their_heights() -> None:
    site = hc.GraspSite(0.0, 0.0, 0.0, tcp_z=0.03, opening=0.062)
    along = 0.09  # centre 9 cm along the closing axis (TCP y = -world y at yaw 0)
    assert site.blocked_by(hc.Neighbour(0.0, -along, 0.0, 0.05, top=site.palm_floor + 1e-3))
    assert not site.blocked_by(hc.Neighbour(0.0, -along, 0.0, 0.05, top=site.palm_floor - 1e-3))
    # the same neighbour across the pads (world x) is clear of the palm's narrow lower part...
    assert not site.blocked_by(hc.Neighbour(0.057, 0.0, 0.0, 0.05, top=site.palm_floor + 0.005))
    # ...but not of its wider part higher up
    assert site.blocked_by(hc.Neighbour(0.057, 0.0, 0.0, 0.05, top=0.2))
    # next to the pads: the fingers, from their own floor up
    assert site.blocked_by(hc.Neighbour(0.0, 0.07, 0.0, 0.05, top=site.finger_floor + 1e-3))
    assert not site.blocked_by(hc.Neighbour(0.0, 0.07, 0.0, 0.05, top=site.finger_floor - 1e-3))
    # far away: nothing
    assert not site.blocked_by(hc.Neighbour(0.3, 0.3, 0.0, 0.05, top=1.0))


@pytest.mark.parametrize("yaw", [0.0, 0.3, 1.1])
def test_minkowski_sum_is_where_the_rectangles_meet(yaw: float) -> None:
    """A square centred at u meets the rectangle iff u lies in rectangle ⊕ square (both symmetric)."""
    rect = hc.rectangle(0.0, 0.0, yaw, 0.04, 0.11)
    square0 = hc.rectangle(0.0, 0.0, 0.4, 0.025, 0.025)
    region = hc.minkowski_sum(rect, square0)
    normals = np.array(
        [[-(b[1] - a[1]), b[0] - a[0]] for a, b in zip(region, np.roll(region, -1, axis=0), strict=True)]
    )
    rng = np.random.default_rng(3)
    for u in rng.uniform(-0.2, 0.2, size=(400, 2)):
        inside = bool(np.all(np.einsum("ij,ij->i", normals, u - region) >= 0.0))
        meets = hc.rectangles_overlap(rect, hc.rectangle(u[0], u[1], 0.4, 0.025, 0.025))
        assert inside == meets


def test_convex_hull_drops_inner_and_collinear_points() -> None:
    square = [(0, 0), (1, 0), (1, 1), (0, 1), (0.5, 0.5), (0.5, 0.0)]
    hull = hc.convex_hull(np.array(square, dtype=float))
    assert sorted(map(tuple, hull.tolist())) == [(0, 0), (0, 1), (1, 0), (1, 1)]


def test_lowest_tcp_over_neighbours() -> None:
    widest = hc.PALM_PROFILE[-1][1]
    tall = hc.Neighbour(0.0, 0.09, 0.0, 0.05, 0.10)  # 9 cm along the closing axis at yaw 0 (TCP y = -world y)
    low = hc.Neighbour(0.0, 0.09, 0.0, 0.05, 0.02)
    assert hc.lowest_tcp(0.0, 0.0, 0.0, 0.06, []) == (-math.inf, False)
    z, in_fingers = hc.lowest_tcp(0.0, 0.0, 0.0, 0.06, [tall])
    assert z == pytest.approx(0.10 + hc.CLEARANCE - hc.PALM_ABOVE_TCP) and not in_fingers
    assert hc.lowest_tcp(0.0, 0.0, 0.0, 0.06, [low])[0] == pytest.approx(
        0.02 + hc.CLEARANCE - hc.PALM_ABOVE_TCP
    )
    # Turned a quarter, the palm points away from it: nothing in the way.
    assert hc.lowest_tcp(0.0, 0.0, math.pi / 2, 0.06, [tall]) == (-math.inf, False)
    # Just beyond the widest palm across: nothing either.
    beside = hc.Neighbour(widest + hc.CLEARANCE + 0.025 + 1e-3, 0.0, 0.0, 0.05, 0.2)
    assert hc.lowest_tcp(0.0, 0.0, 0.0, 0.06, [beside]) == (-math.inf, False)
    # Right next to the pads: in the fingers' way.
    z, in_fingers = hc.lowest_tcp(0.0, 0.0, 0.0, 0.06, [hc.Neighbour(0.0, 0.07, 0.0, 0.05, 0.05)])
    assert in_fingers and z == pytest.approx(0.05 + hc.CLEARANCE + hc.FINGER_BELOW_TCP)


def test_grasp_conventions() -> None:
    assert hc.grasp_opening(0.05) == pytest.approx(0.05 + hc.OPEN_MARGIN)
    assert hc.grasp_opening(0.075) == pytest.approx(0.08)  # the hand opens no wider
    assert hc.grasp_depth(0.05) == hc.GRASP_DEPTH and hc.grasp_depth(0.03) == pytest.approx(0.015)


def test_the_wrist_window_stops_short_of_joint_7s_limit() -> None:
    """Turning the hand clockwise from the neutral wrist winds joint 7 up to its limit: the window's
    lower end keeps WRIST_MARGIN from it (checked on the URDF's kinematics); counter-clockwise the
    window is the pick's or place's own."""
    model = PandaModel()
    q = np.array(HOME_Q, dtype=float)
    q[6] = ARM_UPPER[6]
    p, R = model.tcp_pose(q)
    at_limit = wrap_angle(math.atan2(R[1, 0], R[0, 0]) - math.atan2(p[1], p[0]))
    assert pytest.approx(at_limit + WRIST_MARGIN, abs=1e-3) == REL_MIN
    assert not wrist_allows(at_limit, PLACE_REL_MAX)
    assert wrist_allows(REL_MIN, PLACE_REL_MAX) and not wrist_allows(REL_MIN - 1e-3, PLACE_REL_MAX)
    assert wrist_allows(PLACE_REL_MAX, PLACE_REL_MAX) and not wrist_allows(
        PLACE_REL_MAX + 1e-3, PLACE_REL_MAX
    )
    assert wrist_allows(-PICK_REL_MAX, PICK_REL_MAX) and not wrist_allows(-PICK_REL_MAX - 1e-3, PICK_REL_MAX)
