"""Where a pull can start and end: the hand holding the hook must stand where the arm reaches.

The controller drags a block toward the robot with the hook's foot behind the block's far face: the hand
(the hook's grasp point) stands ``cx`` inward of the block's centre along the pull and ``ay`` to its
side, where ``cx = hook_reach - width/2 - e`` (``e``: the block's half extent along the pull, between
size/2 and size/√2 with its yaw) and ``ay`` puts the foot across the block's middle (see
:mod:`dlgp_interfaces.hook`). The hand's TCP is at the hook's drag height, pointing down, turned by
:func:`~dlgp_interfaces.hook.tool_grasp_delta` from the pull's direction. So a pull that ends at radius
``r_to`` puts the hand at ``sqrt((r_to - cx)^2 + ay^2)`` from the base, and one that starts at ``r0``
at ``sqrt((r0 - cx + gap)^2 + ay^2)``; both must lie in the arm's reach annulus from that height up
(the hook comes down there and is lifted off there, :func:`dlgp_interfaces.hand.reach_annulus`)
whatever the block's yaw. And the hand (palm and open fingers) and the hook's handle sweep along the
pull beside the block, from where the hand comes down to where it stops (:class:`PullSweep`): no
other column may be in their way, the palm's only when it is taller than the palm's floor. The spec
only asks ``r_to <= r_max - 0.02``, ``r0 <= r_max + hook_reach`` and the block's own corridor clear:
these rules are the project's, stricter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cache

import numpy as np
from dlgp_interfaces.actions import TableTarget, Target
from dlgp_interfaces.hand import (
    CLEARANCE,
    PALM_ABOVE_TCP,
    PALM_HALF_ALONG,
    PLAN_SLACK,
    REACH_MARGIN,
    TOUCH_TOL,
    finger_half_extents,
    grasp_opening,
    palm_half_across,
    reach_annulus,
    rectangle,
    rectangles_overlap,
)
from dlgp_interfaces.hook import DRAG_HEIGHT, HOOK_GAP, HookGeometry, holder_rails, tool_grasp_delta
from dlgp_interfaces.problem import Problem

from dlgp_planner import geometry as geo
from dlgp_planner.feasibility import Conflict
from dlgp_planner.placement import PlacementProblem
from dlgp_planner.state import WorldState

HAND_REL_SPREAD = 0.4
"""The hand's yaw to its own radial direction differs from the pull's by up to this (rad): the hand
stands ``ay`` to the side of the pull line."""


@dataclass(frozen=True)
class PullReach:
    """``r_to_min``: a pull ends at least this far from the base (m); ``r_start_max``: a block further
    than this cannot be pulled (m)."""

    r_to_min: float
    r_start_max: float


@cache
def pull_reach(problem: Problem) -> PullReach:
    """The pull limits of ``problem``'s hook and blocks on this arm."""
    tool = problem.tool
    if tool is None:
        return PullReach(math.inf, -math.inf)
    hook = HookGeometry()
    cx_max = tool.hook_reach - hook.width / 2.0 - problem.size / 2.0
    cx_min = tool.hook_reach - hook.width / 2.0 - problem.size / math.sqrt(2.0)
    ay = (hook.pad / 2.0 + hook.foot) / 2.0
    # the hand drags at the hook's drag height and then lifts the hook straight up: the whole segment
    lo, hi = reach_annulus(
        hook.height / 2.0 + DRAG_HEIGHT, HAND_REL_SPREAD, REACH_MARGIN, tool_grasp_delta(tool)
    )
    r_to_min = cx_max + math.sqrt(max(0.0, lo * lo - ay * ay))
    r_start_max = cx_min - HOOK_GAP + math.sqrt(max(0.0, hi * hi - ay * ay))
    return PullReach(r_to_min, r_start_max)


def pull_hand_conflicts(state: WorldState, obj: str, to: Target | None = None) -> list[Conflict]:
    """Why the hand holding the hook cannot pull ``obj`` (to ``to``, if given) in ``state``:
    ``pull_hand_unreachable`` (the block is further than the hand reaches behind it, a proof that it can
    never be pulled), ``pull_hand_sweep_blocked`` (a column where the hand or the hook comes down, or
    one its sweep meets before ``to``) or ``pull_end_unreachable`` (``to`` is nearer the base than the
    hand can follow)."""
    limits = pull_reach(state.problem)
    r0 = geo.radius(state.xy(obj))
    out = []
    if r0 > limits.r_start_max + geo.CHECK_TOL:
        out.append(
            Conflict(
                "pull_hand_unreachable",
                obj,
                detail=f"r={r0:.4f} > {limits.r_start_max:.4f}, where the hand holding the hook reaches behind it",
            )
        )
    sweep = pull_sweep(state, obj)
    reached = sweep.reached_at(state, obj)
    # the pull must at least bring the block into reach: every column the sweep meets before must go
    s_need = max(0.0, r0 - (state.problem.r_max - geo.PULL_MARGIN))
    blocked = sorted(c for c, s in reached.items() if s <= s_need)
    s_max = min((s for s in reached.values() if s > s_need), default=math.inf)
    out += [
        Conflict("pull_hand_sweep_blocked", obj, c, "the hand or the hook would meet it") for c in blocked
    ]
    fixed = sweep.fixture_stop(state)
    if fixed <= s_need:
        out.append(
            Conflict(
                "pull_hand_sweep_blocked",
                obj,
                detail=f"the hook would meet its holder's rails after {max(fixed, 0.0):.3f} m of the pull",
            )
        )
    s_max = min(s_max, fixed)
    if isinstance(to, TableTarget) and not blocked:
        s_to = r0 - geo.radius(to.pose)
        if s_to > s_max + geo.CHECK_TOL:
            out.append(
                Conflict(
                    "pull_hand_sweep_blocked",
                    obj,
                    detail=f"the hand's sweep meets a column after {s_max:.3f} m",
                )
            )
    if isinstance(to, TableTarget) and geo.radius(to.pose) < limits.r_to_min - geo.CHECK_TOL:
        out.append(
            Conflict(
                "pull_end_unreachable",
                obj,
                detail=f"r(to)={geo.radius(to.pose):.4f} < {limits.r_to_min:.4f}, where the hand with the hook reaches",
            )
        )
    return out


def restrict_pull(
    prob: PlacementProblem, problem: Problem, state: WorldState | None = None, obj: str | None = None
) -> PlacementProblem:
    """``prob`` (a pull's placement problem) with its end no nearer the base than ``r_to_min`` and, given
    the ``state`` and the pulled ``obj``, stopping before the hand's and the hook's sweep meets a column."""
    assert prob.line is not None
    start, direction, s_lo, s_hi = prob.line
    r0 = geo.radius(start)
    s_max = r0 - pull_reach(problem).r_to_min - geo.PLANNER_MARGIN
    if state is not None and obj is not None:
        s_max = min(s_max, pull_sweep(state, obj).stop_limit(state, obj)[1] - geo.PLANNER_MARGIN)
    return replace(prob, line=(start, direction, s_lo, min(s_hi, s_max)), _halfplanes=None)


@dataclass(frozen=True)
class PullSweep:
    """What the hand and the hook sweep in a pull of one block, in the pull's frame: ``t`` along the
    outward unit vector ``u`` (m from the base), ``e`` along ``v`` (``u`` turned a quarter left).

    The hand stands at ``e = -ay``, ``t = r0 - cx + gap`` when it comes down behind the block and at
    ``t = r0 - s - cx`` when the pull stops at ``s``; ``bands`` are the parts that sweep with it, each
    (e half-width, t extent below the hand, t extent above the hand, the lowest top it meets): the palm
    (above its floor), the open fingers and the handle (every column: they reach the table)."""

    u: tuple[float, float]
    r0: float
    cx: float
    ay: float
    bands: tuple[tuple[float, float, float, float], ...]
    low_parts: tuple[tuple[float, float, float, float], ...] = ()
    """The parts that come down to the table, as rectangles relative to the hand (t from, t to, e from,
    e to; m, grown by the clearance and the slack): the handle, the open fingers, the elbow pad with the
    foot (which spans the block, toward +e). A fixture on the table (the holder's rails) must keep out
    of their sweep (:meth:`fixture_stop`)."""

    def landing(self) -> tuple[float, float, float, float]:
        """Where the elbow pad and the foot come down behind the block (t from, t to, e from, e to; m,
        in the pull's frame, grown by the clearance and the slack): the drag then moves them toward
        the base, behind the block, so only a column here meets them."""
        t_lo, t_hi, e_lo, e_hi = self.low_parts[2]
        start = self.r0 - self.cx + HOOK_GAP
        return start + t_lo, start + t_hi, -self.ay + e_lo, -self.ay + e_hi

    def reached_at(self, state: WorldState, obj: str) -> dict[str, float]:
        """For every other column in the sweep's way, the stop s (m) at which the sweep reaches it
        (<= 0: in the way already where the drag begins, or where the pad and the foot come down behind
        the block, :meth:`landing`)."""
        u = np.array(self.u)
        v = np.array([-u[1], u[0]])
        rho = state.problem.size / math.sqrt(2.0)
        start = self.r0 - self.cx + HOOK_GAP
        land = self.landing() if len(self.low_parts) > 2 else None
        out: dict[str, float] = {}
        for c in state.columns():
            if c == obj:
                continue
            xy = state.xy(c)
            t_c, e_c = float(xy @ u), float(xy @ v)
            top = state.column_height(c)
            for half_e, below, above, floor in self.bands:
                if top <= floor or abs(e_c + self.ay) > half_e + rho or t_c - rho > start + above:
                    continue
                s_c = self.r0 - self.cx - below - t_c - rho
                out[c] = min(out.get(c, math.inf), s_c)
            if land is not None and self._lands_on(state, c, land, u, v, t_c, e_c, rho):
                out[c] = min(out.get(c, math.inf), 0.0)
        return out

    @staticmethod
    def _lands_on(
        state: WorldState,
        column: str,
        land: tuple[float, float, float, float],
        u: np.ndarray,
        v: np.ndarray,
        t_c: float,
        e_c: float,
        rho: float,
    ) -> bool:
        """Whether ``column``'s footprint (its base's square, centre at ``t_c``, ``e_c``) meets the
        :meth:`landing` rectangle ``land`` (circumscribed circles first, then the separating axis test)."""
        t0, t1, e0, e1 = land
        if not (t0 - rho <= t_c <= t1 + rho and e0 - rho <= e_c <= e1 + rho):
            return False
        rect = np.array([t * u + e * v for t, e in ((t0, e0), (t1, e0), (t1, e1), (t0, e1))])
        x, y = state.xy(column)
        half = state.problem.size / 2.0
        square = rectangle(float(x), float(y), state.seated_yaw(column), half, half)
        return rectangles_overlap(rect, square, TOUCH_TOL)

    def fixture_stop(self, state: WorldState) -> float:
        """The stop s (m) at which the parts that come down to the table meet a fixture of the scene (the
        holder's rails, :func:`~dlgp_interfaces.hook.holder_rails`, which stay when the hook is taken):
        inf if never, <= 0 if where the drag begins. A fixture cannot be moved, so no pull may stop
        beyond it (adversarial Tower-Tool-4 seed 4: the hook's handle and pad rode onto the left rail
        and the drag stalled 117 mm short)."""
        tool = state.problem.tool
        if tool is None:
            return math.inf
        u = np.array(self.u)
        v = np.array([-u[1], u[0]])
        start = self.r0 - self.cx + HOOK_GAP
        out = math.inf
        for rail in holder_rails(tool):
            t, e = rail @ u, rail @ v
            for t_lo, t_hi, e_lo, e_hi in self.low_parts:
                if e.max() < -self.ay + e_lo or e.min() > -self.ay + e_hi or t.min() > start + t_hi:
                    continue
                out = min(out, self.r0 - self.cx + t_lo - float(t.max()))
        return out

    def stop_limit(self, state: WorldState, obj: str) -> tuple[list[str], float]:
        """The columns in the way where the hand comes down (the pull cannot start), and the largest
        stop s (m) before the sweep meets another column (inf if none) or a fixture (whatever its sign:
        a fixture cannot be moved out of the way)."""
        reached = self.reached_at(state, obj)
        blocked = sorted(c for c, s in reached.items() if s <= 0.0)
        s_max = min((s for s in reached.values() if s > 0.0), default=math.inf)
        return blocked, min(s_max, self.fixture_stop(state))


def pull_sweep(state: WorldState, obj: str) -> PullSweep:
    """The sweep of a pull of ``obj`` from where it stands (its yaw sets how far behind it the hand is)."""
    p = state.problem
    assert p.tool is not None
    hook = HookGeometry()
    xy = state.xy(obj)
    r0 = geo.radius(xy)
    u = xy / r0
    turn = state.seated_yaw(obj) - math.atan2(u[1], u[0])
    half = p.size / 2.0 * (abs(math.cos(turn)) + abs(math.sin(turn)))
    cx = p.tool.hook_reach - hook.width / 2.0 - half
    ay = (hook.pad / 2.0 + hook.foot) / 2.0
    tcp_z = hook.height / 2.0 + DRAG_HEIGHT
    room = CLEARANCE + PLAN_SLACK
    palm_across = palm_half_across(math.inf) + room
    fingers_across, fingers_along = finger_half_extents(grasp_opening(hook.width))
    bands = (
        (PALM_HALF_ALONG + room, palm_across, palm_across, tcp_z + PALM_ABOVE_TCP - CLEARANCE),
        (fingers_along + PLAN_SLACK, fingers_across + PLAN_SLACK, fingers_across + PLAN_SLACK, 0.0),
        (hook.width / 2.0 + room, hook.rear + room, p.tool.hook_reach - hook.pad / 2.0, 0.0),
    )
    reach = p.tool.hook_reach
    low_parts = (
        (-hook.rear - room, reach - hook.pad / 2.0, -hook.width / 2.0 - room, hook.width / 2.0 + room),
        (-fingers_across - room, fingers_across + room, -fingers_along - room, fingers_along + room),
        (
            reach - hook.pad / 2.0 - room,
            reach + hook.pad / 2.0 + room,
            -hook.pad / 2.0 - room,
            hook.foot + room,
        ),
    )
    return PullSweep((float(u[0]), float(u[1])), r0, cx, ay, bands, low_parts)


def sweep_regions(state: WorldState, obj: str, placed_height: float) -> list[np.ndarray]:
    """World polygons (ccw, m) that a future pull of ``obj`` as far as ``r_to_min`` sweeps with the hand
    and the hook, for the centre of a block ``placed_height`` tall put down now: the handle's and
    fingers' bands always, the palm's when the block is taller than the palm's floor, where the pad and
    the foot come down behind the block (:meth:`PullSweep.landing`), each grown by
    the block's circumscribed radius (``size / sqrt 2``, whatever its yaw) and
    :data:`~dlgp_planner.geometry.PLANNER_MARGIN`, as :meth:`PullSweep.reached_at` judges a column in
    the way. A placement whose centre keeps out of them leaves that pull possible.

    (Until 2026-12-24 the bands were not grown: a block parked to clear a pull's way could be set down
    with its centre on a band's edge and its body in the band, still in the way; Tower-Tool-8 seed 75
    parked C so three times over before the search moved on, 13 CPU s for a 36-action plan.)"""
    sweep = pull_sweep(state, obj)
    u = np.array(sweep.u)
    v = np.array([-u[1], u[0]])
    s_far = max(0.0, sweep.r0 - pull_reach(state.problem).r_to_min)
    grow = state.problem.size / math.sqrt(2.0) + geo.PLANNER_MARGIN
    out = []
    for half_e, below, above, floor in sweep.bands:
        if placed_height <= floor:
            continue
        t_in = sweep.r0 - s_far - sweep.cx - below - grow
        t_out = sweep.r0 - sweep.cx + HOOK_GAP + above + grow
        e0, e1 = -sweep.ay - half_e - grow, -sweep.ay + half_e + grow
        corners = [(t_in, e0), (t_out, e0), (t_out, e1), (t_in, e1)]
        out.append(np.array([t * u + e * v for t, e in corners]))
    t0, t1, e0, e1 = sweep.landing()
    corners = [(t0 - grow, e0 - grow), (t1 + grow, e0 - grow), (t1 + grow, e1 + grow), (t0 - grow, e1 + grow)]
    out.append(np.array([t * u + e * v for t, e in corners]))
    return out
