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


def test_a_tall_column_between_the_base_and_the_site_blocks_it_by_the_arm() -> None:
    """The pick of a block on the table at 0.65 m: a column 0.10 m nearer the base, tall (0.35 m), is
    under the wrist and the forearm; short (0.10 m), or as tall beside the radial line, it is not; the
    hand alone (palm and fingers) would not touch it at all."""
    site = hc.GraspSite(0.65, 0.0, 0.0, 0.03, 0.06)
    tall = hc.Neighbour(0.55, 0.0, 0.0, 0.05, 0.35)
    assert site.blocked_by(tall) and site.part_touching(tall) == "arm"
    assert site.hand_reach_of(tall.top) is not None and len(site.reach_of(tall.top)) == 2
    assert not site.blocked_by(hc.Neighbour(0.55, 0.0, 0.0, 0.05, 0.10))
    assert not site.blocked_by(hc.Neighbour(0.55, 0.25, 0.0, 0.05, 0.35))
    # 0.15 m beyond the site: the arm (link 7 turns up to 0.1 m beyond the TCP) is not there
    assert not site.blocked_by(hc.Neighbour(0.80, 0.0, 0.0, 0.05, 0.35))
    # the same, turned to another azimuth (joint 1 turns the whole arm)
    a = 0.9
    turned = hc.GraspSite(0.65 * math.cos(a), 0.65 * math.sin(a), a, 0.03, 0.06)
    assert turned.blocked_by(hc.Neighbour(0.55 * math.cos(a), 0.55 * math.sin(a), 0.3, 0.05, 0.35))
    assert not turned.blocked_by(hc.Neighbour(0.55 * math.cos(a), 0.55 * math.sin(a), 0.3, 0.05, 0.10))


def test_the_arm_blocks_from_the_height_of_its_underside_on() -> None:
    """Between the short and the tall column there is one height, the table's underside of the links
    above that TCP (less the clearance), from which the column blocks; it rises with the distance."""
    site = hc.GraspSite(0.65, 0.0, 0.0, 0.03, 0.06)
    tops = np.linspace(0.05, 0.5, 91)
    near = [site.blocked_by(hc.Neighbour(0.55, 0.0, 0.0, 0.05, float(t))) for t in tops]
    far = [site.blocked_by(hc.Neighbour(0.40, 0.0, 0.0, 0.05, float(t))) for t in tops]
    first_near, first_far = near.index(True), far.index(True)
    assert all(near[first_near:]) and all(far[first_far:])
    assert tops[first_near] < tops[first_far]


@pytest.mark.parametrize("azimuth", [0.0, 0.7, -1.1])
def test_the_arm_shadow_contains_every_site_the_arm_would_block(azimuth: float) -> None:
    """arm_shadow (the placement regions' polygon) holds every TCP position whose arm footprint meets
    the column, sampled on a grid around it; and it is not the whole table (points off the radial line
    and nearer the base than the column are outside)."""
    c, s = math.cos(azimuth), math.sin(azimuth)
    column = hc.Neighbour(0.5 * c, 0.5 * s, 0.2, 0.05, 0.30)
    tcp_z = 0.03
    shadow = hc.arm_shadow(column, tcp_z, hc.PLAN_SLACK)
    assert shadow is not None
    blocked = outside = 0
    for x in np.linspace(-0.8, 0.8, 65):
        for y in np.linspace(-0.8, 0.8, 65):
            site = hc.GraspSite(float(x), float(y), 0.0, tcp_z, 0.06, hc.PLAN_SLACK)
            arm = site.arm(column.top)
            square = hc.rectangle(column.x, column.y, column.yaw, column.size / 2, column.size / 2)
            if arm is not None and hc.rectangles_overlap(arm, square, hc.TOUCH_TOL):
                blocked += 1
                assert _inside(shadow, np.array([x, y])), (x, y)
            elif not _inside(shadow, np.array([x, y])):
                outside += 1
    assert blocked > 5 and outside > 0.9 * 65 * 65 - blocked
    assert not _inside(shadow, np.array([0.2 * c, 0.2 * s]))


def _inside(polygon: np.ndarray, point: np.ndarray) -> bool:
    n = len(polygon)
    for k in range(n):
        a, b = polygon[k], polygon[(k + 1) % n]
        if (b[0] - a[0]) * (point[1] - a[1]) - (b[1] - a[1]) * (point[0] - a[0]) < -1e-12:
            return False
    return True


def _touching_by_separating_axes(site: hc.GraspSite, n: hc.Neighbour) -> str | None:
    """``part_touching`` by its definition, without the circle tests that let it skip parts."""
    square = hc.rectangle(n.x, n.y, n.yaw, n.size / 2.0, n.size / 2.0)
    rect = site.hand_reach_of(n.top)
    if rect is not None and hc.rectangles_overlap(rect, square, hc.TOUCH_TOL):
        return "hand"
    arm = site.arm(n.top)
    if arm is not None and hc.rectangles_overlap(arm, square, hc.TOUCH_TOL):
        return "arm"
    return None


def test_the_circle_tests_skip_only_parts_that_cannot_touch() -> None:
    """The bounding-circle culls of ``part_touching`` change no answer: 6000 random sites and
    neighbours around the arm's workspace, at every height of the hand and the arm."""
    rng = np.random.default_rng(11)
    kinds: dict[str | None, int] = {}
    for _ in range(6000):
        r, phi = rng.uniform(0.3, 0.75), rng.uniform(-math.pi, math.pi)
        site = hc.GraspSite(
            r * math.cos(phi),
            r * math.sin(phi),
            rng.uniform(-math.pi, math.pi),
            rng.uniform(0.0, 0.25),
            0.062,
            rng.choice([0.0, hc.PLAN_SLACK]),
        )
        d, psi = rng.uniform(0.0, 0.4), rng.uniform(-math.pi, math.pi)
        n = hc.Neighbour(
            site.x + d * math.cos(psi),
            site.y + d * math.sin(psi),
            rng.uniform(-1.0, 1.0),
            rng.choice([0.05, 0.08]),
            rng.uniform(0.0, 0.35),
        )
        expected = _touching_by_separating_axes(site, n)
        assert site.part_touching(n) == expected
        kinds[expected] = kinds.get(expected, 0) + 1
    assert min(kinds.get(k, 0) for k in ("hand", "arm", None)) > 100, kinds


def _overlap_reference(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        for nx, ny in np.column_stack([-edges[:, 1], edges[:, 0]]):
            normal = np.array([nx, ny]) / math.hypot(nx, ny)
            pa, pb = a @ normal, b @ normal
            if pa.max() < pb.min() + tol or pb.max() < pa.min() + tol:
                return False
    return True


def test_rectangles_overlap_agrees_with_a_numpy_separating_axis_test() -> None:
    rng = np.random.default_rng(5)
    hits = 0
    for _ in range(3000):
        a = hc.rectangle(0.0, 0.0, rng.uniform(-3, 3), rng.uniform(0.01, 0.1), rng.uniform(0.01, 0.1))
        b = hc.rectangle(*rng.uniform(-0.2, 0.2, 2), rng.uniform(-3, 3), *rng.uniform(0.01, 0.1, 2))
        tol = float(rng.choice([0.0, 1e-4, 0.01]))
        expected = _overlap_reference(a, b, tol)
        assert hc.rectangles_overlap(a, b, tol) == expected
        hits += expected
    assert 300 < hits < 2700
