"""The Panda hand as planner and controller both see it: its footprint at each height, and the
top-down grasp convention (how deep the pads close, how wide the fingers open).

Dimensions are measured from example-robot-data's collision mesh of ``panda_hand`` and the finger
boxes, in the TCP frame (x across the pads, y along the pads' closing axis, z down);
``tests/interfaces/test_hand.py`` checks them against the MuJoCo model. The hand is 0.20 m long along
the closing axis; its underside is 37 mm above the TCP, where it is 36 mm wide across, widening to
63 mm at 90 mm above the TCP (the mesh's convex hull, which is what MuJoCo collides, tapers linearly
in between); the fingers reach 10 mm below the TCP and 26 mm outward from the pad faces. So a block 9
cm from the one grasped, taller than the TCP + 37 mm, is hit by the hand if it lies along the closing
axis: the hand must grasp along the other axis, or that neighbour must go first.

A *grasp site* is where the hand goes down: the TCP at (x, y) pointing down with its x axis at the hand
yaw ψ, at height ``tcp_z``, the fingers ``opening`` apart. What it occupies:

- the **palm** (the hand's body): from ``tcp_z + PALM_ABOVE_TCP`` upward, at height h the rectangle
  ``±palm_half_across(h)`` (TCP x) by ``±PALM_HALF_ALONG`` (TCP y), widest at its top (the arm
  above it is narrower than the hand);
- the **fingers**: ``±FINGER_HALF_ACROSS`` by ``±(opening / 2 + FINGER_OUTSIDE)``, from
  ``tcp_z - FINGER_BELOW_TCP`` up to the palm;
- the **arm** (links 3-7 above the hand: the wrist sits toward the base, the forearm rises from it to
  the elbow): at height h above the TCP, the footprint of its parts below that height, a rectangle
  along the radial direction (from the robot's base to the TCP) from ``rho_lo`` to ``rho_hi`` by
  ``±half_width`` across, read from the robot model's table (:mod:`dlgp_description.arm_clearance`);
  it does not turn with the hand's yaw (the table is the union over the yaws the wrist allows). So a
  tall column between the base and a grasp (a tower under construction) is hit by the wrist or the
  forearm while the hand goes down, even far from the palm.

A neighbour (a column: square footprint, top height) *blocks* the site when its footprint comes within
:data:`CLEARANCE` of the palm's cross-section at the neighbour's top (plus :data:`CLEARANCE`), its top
being within :data:`CLEARANCE` of the palm's underside or higher, or the same for the fingers, or the
same for the arm's footprint below the neighbour's top plus :data:`CLEARANCE`
(:meth:`GraspSite.reach_of` gives every convex polygon a neighbour of a given height can meet). The
hand's rectangles are symmetric under a half turn, so a square block has two distinct grasp *axes*:
ψ = yaw and ψ = yaw + π/2 (:func:`axis_yaw`); the arm's footprint is the same for both.

Lengths in m, angles in rad, world frame (x forward, y left, z up, table at z = 0).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from dlgp_description.arm_clearance import arm_clearance_table
from dlgp_description.panda import ARM_UPPER, HOME_Q, MAX_OPENING
from dlgp_description.reach import reach_table

from dlgp_interfaces.transforms import wrap_angle

PALM_HALF_ALONG = 0.101
"""Half length of the palm along the TCP's y (the axis the pads close along)."""
PALM_ABOVE_TCP = 0.037
"""Height of the palm's underside above the TCP."""
PALM_PROFILE: tuple[tuple[float, float], ...] = ((0.037, 0.018), (0.090, 0.032))
"""Half width of the palm across (TCP x, m) at heights above the TCP (m): linear in between, constant
above the last."""
FINGER_BELOW_TCP = 0.010
"""How far the fingertips reach below the TCP."""
FINGER_HALF_ACROSS = 0.011
"""Half width of a finger along the TCP's x."""
FINGER_OUTSIDE = 0.026
"""How far a finger's outer face is beyond its pad face, along the closing axis."""
CLEARANCE = 0.008
"""Margin kept between the hand and a neighbour, sideways and vertically."""

GRASP_DEPTH = 0.02
"""The pads close this far below a block's top face (at most half its height)."""
MIN_GRASP_DEPTH = 0.012
"""A grasp raised to clear the neighbours keeps the TCP at least this far below the block's top."""
OPEN_MARGIN = 0.012
"""Opening beyond the object's width while approaching and after releasing."""
TOUCH_TOL = 1e-6
"""A neighbour that only touches the hand's clearance-grown rectangle (within this, m) does not block
it: the clearance is already there, and the planner places blocks on those boundaries."""
PICK_REL_MAX = math.pi / 2.0
"""Largest angle (rad) between the hand's x axis and the radial direction (from the robot's base to
the grasp) at a pick: of a square block's four hand yaws, those within it (two or three)."""
PLACE_REL_MAX = 3.0 * math.pi / 4.0
"""Largest angle (rad) between the hand's x axis and the radial direction at a place: the hand keeps
the yaw it picked with, and the place may lie at another azimuth."""
WRIST_MARGIN = 0.2
"""Room (rad) kept from joint 7's limit when the hand turns clockwise from the neutral wrist."""
REL_MIN = -(ARM_UPPER[6] - HOME_Q[6] - WRIST_MARGIN)
"""Most negative angle (rad, about -1.91) between the hand's x axis and radial, at a pick or a place.
Turning the hand by ``rel`` from the neutral wrist takes joint 7 from its home value to about
``HOME_Q[6] - rel``: clockwise (``rel`` < 0) it meets its upper limit 2.8973 rad at rel = -2.11, while
counter-clockwise it has more than π. The controller's null space keeps the other joints near home, so
the arm does not make up the rest (Tower-Tool-8 seed 5: a place at rel = -2.1 stopped with joint 7 at
its limit, 3 degrees short)."""


def wrist_allows(rel: float, max_rel: float) -> bool:
    """Whether a hand turned by ``rel`` (rad, wrapped) from radial is within the window of a pick
    (``max_rel`` = :data:`PICK_REL_MAX`) or a place (:data:`PLACE_REL_MAX`): from
    ``max(-max_rel, REL_MIN)`` to ``max_rel``."""
    return max(-max_rel, REL_MIN) - 1e-9 <= rel <= max_rel + 1e-9


REACH_MARGIN = 0.005
"""The planner keeps a grasp's TCP this far (m) inside the arm's reachable radii
(:mod:`dlgp_description.reach`); the controller checks with none, so that a block a few mm off its
planned place is still within reach."""
PLAN_SLACK = 0.005
"""The planner's grasp sites keep this much room (m) sideways beyond :data:`CLEARANCE`
(:attr:`GraspSite.slack`); the controller's keep none."""
PULL_END_SLACK = 0.015
"""Room (m) the planner adds, beyond :data:`PLAN_SLACK`, around a block that a pull has left where it
is (until the hand next takes it): the hook's drag stops within 1 cm of its target along the pull's
line, but pushes the block sideways, by up to 2 cm in the execute bench's pulls (the controller accepts
3.5 cm, ``pull_slide``). As a neighbour its square grows by this on every side; grasped, its site keeps
this much more room. Tower-Tool-8 seed 13 failed so: E was to be put down 9 cm from a pulled H that
ended nearer than the plan said, and the controller, checking the hand with no slack, found no grasp."""
PULL_YAW_MARGIN = 0.1
"""Angle (rad) the planner keeps inside :data:`PICK_REL_MAX` when picking a block where a pull left it.
A pull turns the block flush with its heading, which is radial, so two of its four hand yaws lie at
exactly ±90 degrees from radial, on the window's edge; the block ends up to 2 cm sideways (2.5 degrees
of azimuth at r = 0.45 m) and a few degrees turned, and the controller, checking the window at the
block's real pose, may find the planned yaw just outside (adversarial Tower-Tool-4 seed 3: 92 degrees)."""
AXES = (0, 1)
"""The two grasp axes of a square block: 0 = hand yaw along the block's yaw, 1 = a quarter turn."""


@dataclass(frozen=True)
class Neighbour:
    """A column near a grasp site: centre (x, y), yaw, side ``size`` and top height (m, rad)."""

    x: float
    y: float
    yaw: float
    size: float
    top: float


@dataclass(frozen=True)
class GraspSite:
    """Where the hand goes down: TCP at (``x``, ``y``, ``tcp_z``), its x axis at ``hand_yaw``, the fingers
    ``opening`` apart (m, rad)."""

    x: float
    y: float
    hand_yaw: float
    tcp_z: float
    opening: float
    slack: float = 0.0
    """Room (m) kept sideways beyond :data:`CLEARANCE`: the planner's :data:`PLAN_SLACK`, so that a block
    put down a few mm off where the plan says still passes the controller's check (slack 0)."""

    def palm(self, top: float) -> np.ndarray:
        """The palm's rectangle that a neighbour whose top is at ``top`` (m) can meet: its cross-section
        :data:`CLEARANCE` above that top, grown by :data:`CLEARANCE` (4 x 2 corners, ccw)."""
        half = palm_half_across(top + CLEARANCE - self.tcp_z) + CLEARANCE + self.slack
        return rectangle(self.x, self.y, self.hand_yaw, half, PALM_HALF_ALONG + CLEARANCE + self.slack)

    def fingers(self) -> np.ndarray:
        """The open fingers' rectangle grown by :data:`CLEARANCE` (4 x 2 corners, ccw)."""
        across, along = finger_half_extents(self.opening)
        return rectangle(self.x, self.y, self.hand_yaw, across + self.slack, along + self.slack)

    @property
    def palm_floor(self) -> float:
        """A neighbour whose top is above this height (m) and that comes near the palm's rectangle is hit."""
        return self.tcp_z + PALM_ABOVE_TCP - CLEARANCE

    @property
    def finger_floor(self) -> float:
        """A neighbour whose top is above this height (m) and that comes near the fingers is hit."""
        return self.tcp_z - FINGER_BELOW_TCP - CLEARANCE

    def arm(self, top: float) -> np.ndarray | None:
        """The arm's footprint that a neighbour whose top is at ``top`` (m) can meet: the parts of its
        links below ``top + CLEARANCE`` (:func:`arm_footprint`), grown by :data:`CLEARANCE` and the
        slack (4 x 2 corners, ccw, along the radial direction at the site), or None when the arm is
        higher than that everywhere (or the site is at the base's axis)."""
        return arm_footprint(self.x, self.y, self.tcp_z, top + CLEARANCE - self.tcp_z, CLEARANCE + self.slack)

    def blocked_by(self, neighbour: Neighbour) -> bool:
        """Whether the palm, the fingers or the arm at this site would touch ``neighbour``."""
        return self.part_touching(neighbour) is not None

    def part_touching(self, neighbour: Neighbour) -> str | None:
        """Which part at this site would touch ``neighbour``: "hand" (the palm or the fingers), else
        "arm" (:meth:`arm`), else None.

        Each part is first tested by its circumscribed circle against the neighbour's (a part whose
        circle misses the square's cannot overlap it), and only then by the separating axis test."""
        square: np.ndarray | None = None
        circle = neighbour.size / math.sqrt(2.0)
        reach = math.hypot(PALM_HALF_ALONG, PALM_PROFILE[-1][1]) + math.sqrt(2.0) * (CLEARANCE + self.slack)
        if math.hypot(neighbour.x - self.x, neighbour.y - self.y) <= reach + circle:
            rect = self.hand_reach_of(neighbour.top)
            if rect is not None:
                square = _neighbour_square(neighbour)
                if rectangles_overlap(rect, square, TOUCH_TOL):
                    return "hand"
        box = _arm_box(
            self.x, self.y, self.tcp_z, neighbour.top + CLEARANCE - self.tcp_z, CLEARANCE + self.slack
        )
        if box is None:
            return None
        cx, cy, yaw, half_x, half_y = box
        if math.hypot(neighbour.x - cx, neighbour.y - cy) > math.hypot(half_x, half_y) + circle + 1e-9:
            return None
        if square is None:
            square = _neighbour_square(neighbour)
        if rectangles_overlap(rectangle(cx, cy, yaw, half_x, half_y), square, TOUCH_TOL):
            return "arm"
        return None

    def hand_reach_of(self, top: float) -> np.ndarray | None:
        """The part of the hand that a neighbour whose top is at ``top`` (m) can meet: the palm's
        cross-section (:meth:`palm`) if the top is above the palm's floor, else the fingers' rectangle if
        above theirs, else None (it passes under the hand)."""
        if top > self.palm_floor:
            return self.palm(top)
        if top > self.finger_floor:
            return self.fingers()
        return None

    def reach_of(self, top: float) -> list[np.ndarray]:
        """Every convex polygon (k x 2 corners, ccw) that a neighbour whose top is at ``top`` (m) can
        meet: the hand's part (:meth:`hand_reach_of`) and the arm's footprint (:meth:`arm`), those that
        come that low (empty: it passes under the hand and the arm)."""
        return [rect for rect in (self.hand_reach_of(top), self.arm(top)) if rect is not None]


def arm_footprint(x: float, y: float, tcp_z: float, above: float, grow: float) -> np.ndarray | None:
    """The footprint (4 x 2 corners, ccw, world m) of the arm's parts below ``tcp_z + above`` for a
    top-down TCP at (``x``, ``y``, ``tcp_z``) (:meth:`~dlgp_description.arm_clearance.ArmClearanceTable.footprint`:
    along the radial direction, from ``rho_lo`` to ``rho_hi`` beyond the TCP, ``±half_width`` across),
    grown by ``grow`` (m) on every side; None when no part is that low or (x, y) is at the base's axis."""
    box = _arm_box(x, y, tcp_z, above, grow)
    return None if box is None else rectangle(*box)


def _arm_box(
    x: float, y: float, tcp_z: float, above: float, grow: float
) -> tuple[float, float, float, float, float] | None:
    """:func:`arm_footprint` as the arguments of :func:`rectangle`: centre (m), yaw (rad), half extents (m)."""
    radius = math.hypot(x, y)
    if radius < 1e-9:
        return None
    f = _footprint(round(tcp_z, 6), round(radius, 6), round(above, 6))
    if f is None:
        return None
    lo, hi, half = f
    ux, uy = x / radius, y / radius
    mid = (lo + hi) / 2.0
    return x + mid * ux, y + mid * uy, math.atan2(uy, ux), (hi - lo) / 2.0 + grow, half + grow


def _neighbour_square(neighbour: Neighbour) -> np.ndarray:
    """The neighbour's footprint square (4 x 2 corners, ccw)."""
    half = neighbour.size / 2.0
    return rectangle(neighbour.x, neighbour.y, neighbour.yaw, half, half)


@functools.lru_cache(maxsize=65536)
def _footprint(tcp_z: float, radius: float, above: float) -> tuple[float, float, float] | None:
    table = arm_clearance_table()
    if above <= table.lowest_near(tcp_z):
        return None
    f = table.footprint(tcp_z, radius, above)
    return None if f is None else (f.rho_lo, f.rho_hi, f.half_width)


SHADOW_ARC_SEGMENTS = 4
"""Edges of the polygon that circumscribes the outer arc of an arm shadow (:func:`arm_shadow`)."""


def arm_shadow(neighbour: Neighbour, tcp_z: float, slack: float = 0.0) -> np.ndarray | None:
    """The TCP positions (x, y) at height ``tcp_z`` (m) at which the arm's footprint
    (:meth:`GraspSite.arm`, grown by :data:`CLEARANCE` + ``slack``) meets ``neighbour``: a convex
    polygon (ccw corners, world m) that contains them, or None when the arm passes over the neighbour
    at every radius.

    The footprint lies along the radial line through the TCP, so the neighbour (centre at radius
    ``rho_n``, azimuth ``phi_n``, circumradius ``s``) can be met only from azimuths within
    ``alpha = asin((half_width + grow + s) / rho_n)`` of ``phi_n`` and TCP radii from
    ``rho_n cos(alpha) - rho_hi - grow - s`` to ``rho_n - rho_lo + grow + s``: an annular sector, taken
    with its inner arc cut by the chord and its outer arc circumscribed (conservative). The footprint is
    the union over the TCP radii of that band (:meth:`~dlgp_description.arm_clearance.ArmClearanceTable.envelope`,
    the band recomputed from it until it no longer grows)."""
    polygon = _arm_shadow(neighbour, round(tcp_z, 7), slack)
    return None if polygon is None else polygon.copy()


@functools.lru_cache(maxsize=16384)
def _arm_shadow(neighbour: Neighbour, tcp_z: float, slack: float) -> np.ndarray | None:
    table = arm_clearance_table()
    above = neighbour.top + CLEARANCE - tcp_z
    if above <= table.lowest_near(tcp_z):
        return None
    grow = CLEARANCE + slack
    s = neighbour.size / math.sqrt(2.0)
    rho_n = math.hypot(neighbour.x, neighbour.y)
    phi_n = math.atan2(neighbour.y, neighbour.x)
    r_from, r_to = table.radii[0], table.radii[-1]
    band: tuple[float, float] | None = None
    f = None
    for _ in range(4):
        f = table.envelope(tcp_z, r_from, r_to, above)
        if f is None:
            return None
        ratio = (f.half_width + grow + s) / max(rho_n, 1e-9)
        alpha = math.asin(ratio) if ratio < math.sin(math.radians(80.0)) else math.radians(80.0)
        new = (max(0.0, rho_n * math.cos(alpha) - f.rho_hi - grow - s), rho_n - f.rho_lo + grow + s)
        if band is not None and new[0] >= band[0] - 1e-9 and new[1] <= band[1] + 1e-9:
            break
        band = new if band is None else (min(band[0], new[0]), max(band[1], new[1]))
        r_from, r_to = band
    assert band is not None
    f = table.envelope(tcp_z, band[0], band[1], above)  # over the final band (it contains every earlier one)
    if f is None:
        return None
    ratio = (f.half_width + grow + s) / max(rho_n, 1e-9)
    if ratio >= math.sin(math.radians(80.0)):
        # a neighbour near the base's axis: every azimuth around it, the whole disk of the band's radius
        return convex_hull(_arc(0.0, math.pi, band[1], 4 * SHADOW_ARC_SEGMENTS))
    alpha = math.asin(ratio)
    inner = band[0] * np.array(
        [
            [math.cos(phi_n - alpha), math.sin(phi_n - alpha)],
            [math.cos(phi_n + alpha), math.sin(phi_n + alpha)],
        ]
    )
    return convex_hull(np.vstack([inner, _arc(phi_n, alpha, band[1], SHADOW_ARC_SEGMENTS)]))


def _arc(centre: float, half_angle: float, radius: float, segments: int) -> np.ndarray:
    """Corners of a polygonal line outside the arc of ``radius`` from ``centre - half_angle`` to
    ``centre + half_angle`` (rad): its edges are tangent to the arc at ``segments`` points."""
    step = 2.0 * half_angle / segments
    angles = centre - half_angle + step * np.arange(segments + 1)
    far = radius / math.cos(step / 2.0)
    return far * np.column_stack([np.cos(angles), np.sin(angles)])


def palm_half_across(height: float) -> float:
    """Half width (m) of the palm across the pads at ``height`` (m) above the TCP (:data:`PALM_PROFILE`)."""
    heights = [h for h, _ in PALM_PROFILE]
    halves = [w for _, w in PALM_PROFILE]
    return float(np.interp(height, heights, halves))


def finger_half_extents(opening: float) -> tuple[float, float]:
    """Half extents (across, along) of the open fingers' rectangle, grown by :data:`CLEARANCE` (m)."""
    return FINGER_HALF_ACROSS + CLEARANCE, opening / 2.0 + FINGER_OUTSIDE + CLEARANCE


def grasp_opening(width: float) -> float:
    """The opening (m) of the fingers around an object ``width`` wide while approaching and releasing."""
    return min(MAX_OPENING, width + OPEN_MARGIN)


def grasp_depth(height: float) -> float:
    """How far below a block's top face (m) the TCP goes to grasp a block ``height`` tall."""
    return min(GRASP_DEPTH, height / 2.0)


def axis_yaw(object_yaw: float, axis: int) -> float:
    """Hand yaw (rad) of grasp ``axis`` (0 or 1) on a square object turned by ``object_yaw``."""
    return object_yaw + axis * math.pi / 2.0


def radial_angle(site: GraspSite) -> float:
    """Angle (rad, wrapped) between the site's hand yaw and the radial direction at the site."""
    return wrap_angle(site.hand_yaw - math.atan2(site.y, site.x))


APPROACH_RISE = 0.10
"""The hand comes down to a grasp, and leaves it, straight up and down over at least this height (m:
the controller transits 0.06 m above the objects under its path with what it holds below the TCP,
which puts it 0.06-0.09 m above a place on the tallest column there; a tall column elsewhere does not
raise it: :mod:`dlgp_control.transit_path`)
and up to :data:`APPROACH_CEILING`: the arm must reach the whole vertical segment, not its end only
(the Panda's inner reach is widest about 0.1 m above the table)."""
APPROACH_CEILING = 0.30
"""Height (m) up to which a grasp's vertical approach is checked (transit heights start at 0.15 m)."""


def reach_annulus(
    tcp_z: float, max_rel: float = PLACE_REL_MAX, margin: float = REACH_MARGIN, centre: float = 0.0
) -> tuple[float, float]:
    """Radii (m) at which the arm reaches a TCP pointing down anywhere on the vertical segment from
    ``tcp_z`` (m) up to ``max(tcp_z + APPROACH_RISE, APPROACH_CEILING)``, for every hand yaw within
    ``centre ± max_rel`` of radial, ``margin`` inside (empty: lo > hi)."""
    return _annulus(round(tcp_z, 7), max_rel, margin, centre)


@functools.lru_cache(maxsize=4096)
def _annulus(tcp_z: float, max_rel: float, margin: float, centre: float) -> tuple[float, float]:
    table = reach_table()
    top = max(tcp_z + APPROACH_RISE, APPROACH_CEILING)
    heights = [tcp_z, *(h for h in table.heights if tcp_z < h < top), top]
    bounds = [table.annulus(z, max_rel, centre) for z in heights]
    return max(lo for lo, _ in bounds) + margin, min(hi for _, hi in bounds) - margin


def grasp_reachable(site: GraspSite, max_rel: float, margin: float = REACH_MARGIN) -> bool:
    """Whether the arm reaches the TCP of ``site``: its hand yaw within ``max_rel`` of radial and its
    radius within the reach annulus at its height, ``margin`` inside (:func:`reach_annulus`)."""
    if not wrist_allows(radial_angle(site), max_rel):
        return False
    lo, hi = reach_annulus(site.tcp_z, PLACE_REL_MAX, margin)
    return lo <= math.hypot(site.x, site.y) <= hi


def site_usable(site: GraspSite, neighbours: Sequence[Neighbour], max_rel: float) -> bool:
    """Whether the hand can go down at ``site``: within reach and touching none of ``neighbours``."""
    return grasp_reachable(site, max_rel) and not any(site.blocked_by(n) for n in neighbours)


def blockers(site: GraspSite, neighbours: Sequence[Neighbour]) -> list[int]:
    """Indices of the ``neighbours`` that the hand at ``site`` would touch."""
    return [i for i, n in enumerate(neighbours) if site.blocked_by(n)]


def rectangle(cx: float, cy: float, yaw: float, half_x: float, half_y: float) -> np.ndarray:
    """Corners (4 x 2, ccw) of the rectangle centred at (cx, cy) with half extents ``half_x`` along the
    direction ``yaw`` and ``half_y`` across it."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [lx * c - ly * s + cx, lx * s + ly * c + cy]
            for lx, ly in ((-half_x, -half_y), (half_x, -half_y), (half_x, half_y), (-half_x, half_y))
        ]
    )


def rectangles_overlap(a: np.ndarray, b: np.ndarray, tol: float = 0.0) -> bool:
    """Whether two convex polygons (k x 2 corners, in order) overlap (separating axis test). With
    ``tol`` = 0 they are closed sets (touching counts as overlap); with ``tol`` > 0 (m) polygons that
    overlap by less than ``tol`` along some axis do not count (touching, within rounding)."""
    pa = a.tolist()
    pb = b.tolist()
    for poly in (pa, pb):
        k = len(poly)
        for i in range(k):
            (x0, y0), (x1, y1) = poly[i], poly[(i + 1) % k]
            nx, ny = y0 - y1, x1 - x0
            norm = max(math.hypot(nx, ny), 1e-300)
            nx, ny = nx / norm, ny / norm
            da = [x * nx + y * ny for x, y in pa]
            db = [x * nx + y * ny for x, y in pb]
            if max(da) < min(db) + tol or max(db) < min(da) + tol:
                return False
    return True


def minkowski_sum(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The Minkowski sum of two convex polygons (ccw corners), as a ccw convex polygon.

    The set of centres c at which a copy of ``b`` centred at c overlaps ``a`` is ``a ⊕ (-b)``: for the
    hand's rectangles and squares, which are symmetric about their centres, ``a ⊕ b`` (translated)."""
    points = (a[:, None, :] + b[None, :, :]).reshape(-1, 2)
    return convex_hull(points)


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (ccw, no collinear points) of a set of planar points (Andrew's monotone chain)."""
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(points, dtype=float).tolist()})
    if len(pts) < 3:
        return np.array(pts, dtype=float)

    def hull_half(points: Iterable[tuple[float, float]]) -> list[tuple[float, float]]:
        # keeps left turns only (cross product of the last two edges > 1e-15)
        half: list[tuple[float, float]] = []
        for p in points:
            while len(half) >= 2:
                (ox, oy), (ax, ay) = half[-2], half[-1]
                if (ax - ox) * (p[1] - oy) - (ay - oy) * (p[0] - ox) > 1e-15:
                    break
                half.pop()
            half.append(p)
        return half

    lower = hull_half(pts)
    upper = hull_half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def lowest_tcp(
    x: float, y: float, hand_yaw: float, opening: float, neighbours: Iterable[Neighbour]
) -> tuple[float, bool]:
    """The lowest TCP height at which a top-down hand at (x, y), yaw ``hand_yaw`` (its TCP x axis at
    that angle), fingers ``opening`` apart, touches none of ``neighbours``; and whether a neighbour is
    in the fingers' own way (then no height above the grasped block's top helps much: turn the hand).

    Returns ``(-inf, False)`` when nothing is near. The palm's cross-section is taken at its widest
    (conservative: a raised hand meets a neighbour lower on its body)."""
    site = GraspSite(x, y, hand_yaw, 0.0, opening)
    palm, fingers = site.palm(math.inf), site.fingers()
    lowest, in_fingers = -math.inf, False
    for n in neighbours:
        square = rectangle(n.x, n.y, n.yaw, n.size / 2.0, n.size / 2.0)
        if rectangles_overlap(fingers, square):
            lowest = max(lowest, n.top + CLEARANCE + FINGER_BELOW_TCP)
            in_fingers = True
        elif rectangles_overlap(palm, square):
            lowest = max(lowest, n.top + CLEARANCE - PALM_ABOVE_TCP)
    return lowest, in_fingers
