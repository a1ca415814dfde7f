"""The program over all keyframes of a skeleton, built from its slots and their boxes.

Variables: for every slot its position u = (x, y) (m, world xy) bounded by its box; a pull slot also
has its stop s in [s_lo, s_hi] with x = p0_x + d_x s, y = p0_y + d_y s. Each is hinted at its start
value (used or not by the backend: see :mod:`dlgp_planner.mip_backends`).

Constraints, at the time of each action (the skeleton fixes which columns stand where):

- every slot lies in P (its half-planes), outside the static regions (r_min, holder, tower base, and
  under the Panda's rules the resting hook's footprint, as DTS has them) and outside K(c) = the square of half-side keepout_half_side + PLANNER_MARGIN around every
  column c standing then; when c's position is itself a slot, the keep-out is the disjunction over the
  four half-planes of R(yaw_c)^T (u - u_c);
- at each pull, the variable columns standing then keep out of the rectangle of half-width
  pull_sweep_clearance + PLANNER_MARGIN around the longest allowed sweep (conservative; fixed columns
  already bound the pull's s_hi);
- a fixed table target (the tower base) lies outside K(c) of the variable columns, in c's frame;
- under the Panda's rules (``hand=True``), the hand's rules at every grasp (:mod:`.hand_rules`), and
  at each pull of a block at a fixed start the variable columns standing then keep out of what the
  hand and the hook sweep (:func:`.hand_rules.pull_hand_sweep`, for the pull's stop).

Since K-clearance guarantees gap >= clearance, no placement can create an obstruction, so every pick
of the skeleton stays feasible.

Each "outside a convex polygon" is a disjunction with one binary per half-plane that can hold on the
boxes, n . (u - c) >= o - M (1 - z), sum z >= 1, with M the smallest big-M that the boxes allow; a
half-plane that holds everywhere on the boxes drops the whole disjunction, one that cannot hold drops
its binary, and a disjunction with none left raises :class:`MipSolverError`.

Objective: sum over consecutive keyframes of ``norm_bound(k_{t+1} - k_t)`` with ``facets`` facets
(a MILP: facet lengths, each within a factor cos(pi / facets) below the exact one) plus the exact
length of the steps between two fixed keyframes; a step from a slot to itself (picking up the block
just placed) is 0 and has no term.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from dlgp_interfaces.actions import BlockTarget, TableTarget
from dlgp_interfaces.transforms import rotation_2d

from dlgp_planner import geometry as geo
from dlgp_planner import polygons as pg
from dlgp_planner.full_optimization.domains import Box, DomainBounds
from dlgp_planner.full_optimization.hand_rules import (
    arm_polygon,
    clearance_polygon,
    event_wedge,
    grasp_events,
    pull_hand_sweep,
    reach_disk,
)
from dlgp_planner.full_optimization.slots import Keyframe, Skeleton, Slot, event_positions
from dlgp_planner.mip_backends import MipBackend, MipOutcome, MipSolverError, make_backend
from dlgp_planner.placement import ForbiddenRegion, feasible_region, static_regions

#: The most extra facets :meth:`SkeletonProgram._sharpen` gives one norm term.
MAX_EXTRA_FACETS = 256

#: The keep-out square's outward normals in the column's frame (+x, -x, +y, -y).
SQUARE_NORMALS = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])


@dataclass
class SlotVariables:
    """A slot's variables in the backend's model: x, y (m) and, for a pull, its stop s (m)."""

    x: Any
    y: Any
    s: Any = None


def _min_dot(n: np.ndarray, box: Box) -> float:
    """min of n . v over the box."""
    lo, hi = box
    return float(sum(min(n[k] * lo[k], n[k] * hi[k]) for k in range(2)))


class SkeletonProgram:
    """The program of a skeleton with given slot boxes, built on construction; :meth:`solve` it once.

    ``boxes[slot.index]`` bounds each slot; ``start_values[slot.index]`` (m) are its hints; ``facets``
    the norm model (see :meth:`MipBackend.norm_bound`). ``n_binaries`` counts the disjunctions'
    binaries. Building raises :class:`MipSolverError` for an unknown or unavailable solver and for a
    disjunction that the boxes make unsatisfiable.
    """

    #: Whether each disjunction picks exactly one half-plane (sum z = 1) rather than at least one.
    exactly_one = False

    def __init__(
        self,
        skeleton: Skeleton,
        boxes: Sequence[Box],
        start_values: Sequence[np.ndarray],
        solver: str,
        facets: int,
        hand: bool = False,
        bounds: DomainBounds | None = None,
        active: frozenset[int] | None = None,
        norm_precision: float = 0.0,
    ) -> None:
        self.skeleton = skeleton
        self.boxes = list(boxes)
        self.backend: MipBackend = make_backend(solver)
        self.start_values = [np.asarray(u, dtype=float) for u in start_values]
        self.active = active
        self.hand = hand
        self.norm_precision = norm_precision
        #: The extra facets of :meth:`_sharpen` (all norm terms together).
        self.n_extra_facets = 0
        #: The pairs (i, j), i < j, of slot indices that a disjunction of the program links.
        self.pairs: set[tuple[int, int]] = set()
        #: Those disjunctions: (i, j, normals, offsets), slot i outside the polygon around slot j
        #: (some k with n_k . (u_i - u_j) >= o_k), each half-plane kept as written.
        self.pair_rules: list[tuple[int, int, np.ndarray, np.ndarray]] = []
        #: Step k (keyframes k -> k + 1) -> its norm variable, for the steps the objective has.
        self.step_terms: dict[int, Any] = {}
        self.n_binaries = 0
        self.variables = [self._slot_variables(slot, start_values[slot.index]) for slot in skeleton.slots]
        self._placement_rules()
        if hand:
            self._hand_rules()
        self.n_cuts = 0
        self._objective(facets, bounds)

    # --- building ----------------------------------------------------------------------------
    def _slot_variables(self, slot: Slot, start: np.ndarray) -> SlotVariables:
        m = self.backend
        lo, hi = self.boxes[slot.index]
        if slot.line is None:
            x = m.continuous(float(lo[0]), float(hi[0]))
            y = m.continuous(float(lo[1]), float(hi[1]))
            m.hint(x, float(start[0]))
            m.hint(y, float(start[1]))
            return SlotVariables(x, y)
        p0, d, s_lo, s_hi = slot.line
        s = m.continuous(s_lo, s_hi)
        x = m.continuous(float(lo[0]), float(hi[0]))
        y = m.continuous(float(lo[1]), float(hi[1]))
        m.add(x == float(p0[0]) + float(d[0]) * s)
        m.add(y == float(p0[1]) + float(d[1]) * s)
        m.hint(s, slot.stop_of(start))
        m.hint(x, float(start[0]))
        m.hint(y, float(start[1]))
        return SlotVariables(x, y, s)

    def _box_of(self, pos: Keyframe) -> Box:
        if isinstance(pos, Slot):
            return self.boxes[pos.index]
        return pos, pos

    def _expr(self, pos: Keyframe) -> tuple[Any, Any]:
        if isinstance(pos, Slot):
            v = self.variables[pos.index]
            return v.x, v.y
        return float(pos[0]), float(pos[1])

    def _start_of(self, pos: Keyframe) -> np.ndarray:
        """The keyframe (m) at the start values."""
        return self.start_values[pos.index] if isinstance(pos, Slot) else np.asarray(pos, dtype=float)

    def _is_active(self, pos: Keyframe | None) -> bool:
        """Whether ``pos`` is fixed, absent or a slot of the program's ``active`` group."""
        return not isinstance(pos, Slot) or self.active is None or pos.index in self.active

    def outside(self, u: Slot, normals: np.ndarray, offsets: np.ndarray, centre: Keyframe | None) -> None:
        """u outside the polygon {n_k . (u - centre) < o_k for all k} (centre None: absolute).

        Left out when u or the centre is a slot outside the ``active`` group."""
        if not (self._is_active(u) and self._is_active(centre)):
            return
        cbox = self._box_of(centre) if centre is not None else (np.zeros(2), np.zeros(2))
        ubox = self.boxes[u.index]
        holds = []
        for n, o in zip(normals, offsets, strict=True):
            lo = _min_dot(n, ubox) - (-_min_dot(-n, cbox))  # min of n.u - max of n.c
            hi = -_min_dot(-n, ubox) - _min_dot(n, cbox)  # max of n.u - min of n.c
            if lo >= o:
                return  # this half-plane holds everywhere on the domains: the disjunction is satisfied
            if hi >= o:
                holds.append((n, o, o - lo))
        if not holds:
            raise MipSolverError("a disjunction cannot be satisfied on the reduced domains")
        ux, uy = self._expr(u)
        cx, cy = self._expr(centre) if centre is not None else (0.0, 0.0)
        # the start's half-plane: the one with the largest slack at the start values
        d_start = self._start_of(u) - (self._start_of(centre) if centre is not None else np.zeros(2))
        chosen = int(np.argmax([float(n @ d_start) - o for n, o, _ in holds]))
        zs = []
        for k, (n, o, big_m) in enumerate(holds):
            z = self.backend.binary()
            self.n_binaries += 1
            self.backend.add(n[0] * (ux - cx) + n[1] * (uy - cy) >= o - big_m * (1 - z))
            self.backend.hint(z, 1.0 if k == chosen else 0.0)
            zs.append(z)
        if self.exactly_one:
            self.backend.add(sum(zs) == 1)
        else:
            self.backend.add(sum(zs) >= 1)
        if isinstance(centre, Slot):
            self.pairs.add((min(u.index, centre.index), max(u.index, centre.index)))
            self.pair_rules.append((u.index, centre.index, np.asarray(normals), np.asarray(offsets)))

    def _placement_rules(self) -> None:
        sk, m = self.skeleton, self.backend
        problem, init = sk.problem, sk.states[0]
        a_keep = geo.keepout_half_side(problem.size, problem.clearance) + geo.PLANNER_MARGIN
        d_pull = geo.pull_sweep_clearance(problem.size, problem.clearance) + geo.PLANNER_MARGIN
        pos: dict[str, Keyframe] = {bk: init.xy(bk) for bk in init.support}
        for i, a in enumerate(sk.actions):
            s = sk.states[i]
            here = sk.slot_of_action.get(i)
            if here is not None and self._is_active(here):
                hx, hy = self._expr(here)
                A, bb = pg.outward_halfplanes(feasible_region(s))
                for n, o in zip(A, bb, strict=True):
                    m.add(float(n[0]) * hx + float(n[1]) * hy <= float(o))
                for static in static_regions(s, a.object, resting_hook=self.hand):
                    self.outside(here, static.normals, static.offsets, None)
                for c in s.columns():
                    if c == a.object:
                        continue
                    normals = SQUARE_NORMALS @ rotation_2d(s.yaw(c)).T
                    self.outside(here, normals, np.full(4, a_keep), pos[c])
                if a.kind == "pull" and here.line is not None:
                    p0, d, _, s_hi = here.line
                    rect = ForbiddenRegion.from_polygon(
                        "sweep", pg.rectangle_around_segment(p0, p0 + s_hi * d, d_pull)
                    )
                    for c in s.columns():
                        other = pos[c]
                        if c != a.object and isinstance(other, Slot):
                            self.outside(other, rect.normals, rect.offsets, None)
            if here is None and isinstance(a.to, TableTarget):
                # a fixed table target (the tower base) must lie outside K(c) of variable columns, in c's frame
                target = np.asarray(a.to.pose[:2], dtype=float)
                for c in s.columns():
                    other = pos[c]
                    if c != a.object and isinstance(other, Slot):
                        normals = SQUARE_NORMALS @ rotation_2d(s.yaw(c)).T
                        self.outside(other, -normals, np.full(4, a_keep), target)
            if a.to is None:
                continue
            if s.is_block(a.object):
                if here is not None:
                    pos[a.object] = here
                elif isinstance(a.to, BlockTarget):
                    pos[a.object] = pos[a.to.block]
                else:
                    pos[a.object] = s.target_xy(a.to)

    def _hand_rules(self) -> None:
        """The hand's rules at every grasp event of the skeleton (:mod:`.hand_rules`), and the hand's
        sweep in every pull of an object at a fixed place: each variable column standing then, taller
        than a band's floor, keeps its centre out of that band's rectangle for the pull's longest stop
        (:func:`~.hand_rules.pull_hand_sweep`; fixed columns already bound the stop's range)."""
        sk = self.skeleton
        positions = event_positions(sk)
        for i, a in enumerate(sk.actions):
            s = sk.states[i]
            if (
                a.kind != "pull"
                or s.problem.tool is None
                or isinstance(positions.get(("column", i, a.object)), Slot)
            ):
                continue
            here = sk.slot_of_action.get(i)
            if here is not None and here.line is not None:
                s_stop = here.line[3]
            elif isinstance(a.to, TableTarget):
                s_stop = float(geo.radius(s.xy(a.object)) - geo.radius(np.asarray(a.to.pose[:2])))
            else:
                continue
            for band, floor in pull_hand_sweep(s, a.object, s_stop):
                normals, offsets = pg.outward_halfplanes(band)
                for c in s.columns():
                    other = positions.get(("column", i, c), s.xy(c))
                    if c != a.object and isinstance(other, Slot) and s.column_height(c) > floor:
                        self.outside(other, normals, offsets, None)
        for event in grasp_events(sk.actions, sk.states):
            scene = event.scene
            p: Keyframe = (
                scene.xy(event.object)
                if scene.is_tool(event.object)
                else positions[(event.action, event.kind)]
            )
            for c in scene.columns():
                if c in event.skip or c == event.object:
                    continue
                q = positions.get(("column", event.action, c), scene.xy(c))
                if not isinstance(p, Slot) and not isinstance(q, Slot):
                    continue  # both fixed: DTS's plan keeps the rule already
                if isinstance(p, Slot) != isinstance(q, Slot):
                    slot = p if isinstance(p, Slot) else q
                    assert isinstance(slot, Slot)
                    arm = arm_polygon(
                        event,
                        c,
                        None if isinstance(p, Slot) else np.asarray(p, dtype=float),
                        None if isinstance(q, Slot) else np.asarray(q, dtype=float),
                    )
                    if arm is not None:
                        arm_normals, arm_offsets = pg.outward_halfplanes(arm)
                        self.outside(slot, arm_normals, arm_offsets, None)
                polygon = clearance_polygon(event, c)
                if polygon is None:
                    continue
                normals, offsets = pg.outward_halfplanes(polygon)
                if isinstance(p, Slot):
                    self.outside(p, normals, offsets, q)
                else:
                    assert isinstance(q, Slot)
                    self.outside(q, -normals, offsets, p)
            if isinstance(p, Slot) and self._is_active(p):
                for polygon in (reach_disk(event), event_wedge(event)):
                    if polygon is not None:
                        normals, offsets = pg.outward_halfplanes(polygon)
                        self.outside(p, normals, offsets, None)

    def _objective(self, facets: int, bounds: DomainBounds | None) -> None:
        sk, m = self.skeleton, self.backend
        problem = sk.problem
        terms: list[Any] = []
        step_terms: dict[int, Any] = {}  # step k (frames k -> k + 1) -> its norm variable
        const = 0.0
        upper = 2.0 * (
            problem.workspace_x[1] - problem.workspace_x[0] + problem.workspace_y[1] - problem.workspace_y[0]
        )
        for k, (f0, f1) in enumerate(itertools.pairwise(sk.frames)):
            if not (self._is_active(f0) and self._is_active(f1)):
                continue  # a group's program: the steps of other slots are left out
            if not isinstance(f0, Slot) and not isinstance(f1, Slot):
                if self.active is None:
                    const += float(np.linalg.norm(f1 - f0))
                continue
            x0, y0 = self._expr(f0)
            x1, y1 = self._expr(f1)
            if isinstance(f0, Slot) and isinstance(f1, Slot) and f0 is f1:
                continue
            t = m.norm_bound(x1 - x0, y1 - y0, upper, facets)
            if self.norm_precision > 0.0 and facets > 0:
                self._sharpen(t, f0, f1)
            # the exact norm at the start: >= every facet, so the start point stays feasible
            m.hint(t, min(upper, float(np.linalg.norm(self._start_of(f1) - self._start_of(f0)))))
            terms.append(t)
            step_terms[k] = t
        m.minimize(sum(terms) + const)
        self.step_terms = step_terms
        if bounds is not None:
            self._detour_cuts(bounds, step_terms)

    def pair_holds(self, i: int, j: int, u_i: np.ndarray, u_j: np.ndarray, tol: float = 1e-9) -> bool:
        """Whether slots i at ``u_i`` and j at ``u_j`` (m) keep every disjunction that links them."""
        for a, b, normals, offsets in self.pair_rules:
            if {a, b} != {i, j}:
                continue
            d = (u_i - u_j) if a == i else (u_j - u_i)
            if not np.any(normals @ d >= offsets - tol):
                return False
        return True

    def _sharpen(self, t: Any, f0: Keyframe, f1: Keyframe) -> None:
        """Facets t >= c . (f1 - f0) in the directions the step can take on the boxes, so dense that
        there the norm is under-estimated by a factor >= 1 - ``norm_precision``.

        The step lies in the box difference D = box(f1) - box(f0); if D misses the origin its
        directions span an angle < pi, covered by facets ``delta`` = 2 acos(1 - precision) apart
        (at most MAX_EXTRA_FACETS); a D holding the origin keeps the uniform facets only.
        """
        lo0, hi0 = self._box_of(f0)
        lo1, hi1 = self._box_of(f1)
        dlo, dhi = np.asarray(lo1) - np.asarray(hi0), np.asarray(hi1) - np.asarray(lo0)
        if np.all(dlo <= 0.0) and np.all(dhi >= 0.0):
            return
        corners = np.array([[dlo[0], dlo[1]], [dlo[0], dhi[1]], [dhi[0], dlo[1]], [dhi[0], dhi[1]]])
        centre = 0.5 * (dlo + dhi)
        ang_c = math.atan2(float(centre[1]), float(centre[0]))
        rel = np.angle(np.exp(1j * (np.arctan2(corners[:, 1], corners[:, 0]) - ang_c)))
        lo_a, hi_a = float(rel.min()), float(rel.max())
        delta = 2.0 * math.acos(1.0 - self.norm_precision)
        n = min(MAX_EXTRA_FACETS, math.ceil((hi_a - lo_a) / delta) + 1)
        x0, y0 = self._expr(f0)
        x1, y1 = self._expr(f1)
        for a in np.linspace(ang_c + lo_a, ang_c + hi_a, n):
            self.backend.add(t >= math.cos(a) * (x1 - x0) + math.sin(a) * (y1 - y0))
        self.n_extra_facets += n

    def add_group_cut(self, steps: Sequence[int], bound: float) -> bool:
        """The norms of ``steps`` sum to at least ``bound`` (m): a group's cut (:mod:`.group_cuts`).
        Whether it was added (all its steps are terms of this program)."""
        if not steps or any(k not in self.step_terms for k in steps):
            return False
        self.backend.add(sum(self.step_terms[k] for k in steps) >= bound)
        self.n_cuts += 1
        return True

    def _detour_cuts(self, bounds: DomainBounds, step_terms: dict[int, Any]) -> None:
        """The detours' lower bounds of ``bounds`` as cuts on the norm variables (see the module docstring).

        For every gap between consecutive fixed keyframes (or after the last one) that holds slots, the
        norms of its steps sum to at least |next - prev| + that gap's lower bound; for a slot alone in its
        gaps, the norms of all its own gaps' steps together to at least sum |next - prev| + its ``lb``.
        """
        frames, m = self.skeleton.frames, self.backend
        fixed = [k for k, f in enumerate(frames) if not isinstance(f, Slot)]
        own: dict[int, tuple[list[Any], float]] = {}
        for n_fixed, j_prev in enumerate(fixed):
            j_next = fixed[n_fixed + 1] if n_fixed + 1 < len(fixed) else None
            end = len(frames) if j_next is None else j_next
            inner = [f for f in frames[j_prev + 1 : end] if isinstance(f, Slot)]
            if not inner or not all(self._is_active(f) for f in inner):
                continue
            steps = [step_terms[k] for k in range(j_prev, end) if k in step_terms]
            prev = np.asarray(frames[j_prev], dtype=float)
            base = 0.0 if j_next is None else float(np.linalg.norm(np.asarray(frames[j_next]) - prev))
            if len(inner) == 1:
                slot_steps, slot_base = own.setdefault(inner[0].index, ([], 0.0))
                own[inner[0].index] = (slot_steps + steps, slot_base + base)
            elif (j_prev, j_next) in bounds.gap_lower and bounds.gap_lower[(j_prev, j_next)] > 0.0:
                m.add(sum(steps) >= base + bounds.gap_lower[(j_prev, j_next)])
                self.n_cuts += 1
        for index, (steps, base) in own.items():
            lb = bounds.detours[index].lb
            if lb > 0.0 and steps:
                m.add(sum(steps) >= base + lb)
                self.n_cuts += 1

    # --- solving -----------------------------------------------------------------------------
    def solve(self, time_limit: float) -> MipOutcome:
        """Solve within ``time_limit`` s (solver failures raise :class:`MipSolverError`)."""
        return self.backend.solve(time_limit)

    def values(self) -> list[np.ndarray]:
        """The slots' positions u (m) in the incumbent, in slot order."""
        return [np.array([self.backend.value(v.x), self.backend.value(v.y)]) for v in self.variables]
