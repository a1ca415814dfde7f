"""The program over all keyframes of a skeleton, built from its slots and their boxes.

Variables: for every slot its position u = (x, y) (m, world xy) bounded by its box; a pull slot also
has its stop s in [s_lo, s_hi] with x = p0_x + d_x s, y = p0_y + d_y s. Each is hinted at its start
value (used or not by the backend: see :mod:`dlgp_planner.mip_backends`).

Constraints, at the time of each action (the skeleton fixes which columns stand where):

- every slot lies in P (its half-planes), outside the static regions (r_min, holder, hook, tower
  base) and outside K(c) = the square of half-side keepout_half_side + PLANNER_MARGIN around every
  column c standing then; when c's position is itself a slot, the keep-out is the disjunction over the
  four half-planes of R(yaw_c)^T (u - u_c);
- at each pull, the variable columns standing then keep out of the rectangle of half-width
  pull_sweep_clearance + PLANNER_MARGIN around the longest allowed sweep (conservative; fixed columns
  already bound the pull's s_hi);
- a fixed table target (the tower base) lies outside K(c) of the variable columns, in c's frame;
- under the Panda's rules (``hand=True``), the hand's rules at every grasp (:mod:`.hand_rules`), and
  at each pull of a block at a fixed start the variable columns standing then keep out of what the
  hand and the hook sweep (:func:`dlgp_planner.pull_reach.sweep_regions`).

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
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from dlgp_interfaces.actions import BlockTarget, TableTarget
from dlgp_interfaces.transforms import rotation_2d

from dlgp_planner import geometry as geo
from dlgp_planner import polygons as pg
from dlgp_planner.full_optimization.domains import Box
from dlgp_planner.full_optimization.hand_rules import (
    arm_polygon,
    clearance_polygon,
    event_wedge,
    grasp_events,
    reach_disk,
)
from dlgp_planner.full_optimization.slots import Keyframe, Skeleton, Slot, event_positions
from dlgp_planner.mip_backends import MipBackend, MipOutcome, MipSolverError, make_backend
from dlgp_planner.placement import ForbiddenRegion, feasible_region, static_regions
from dlgp_planner.pull_reach import sweep_regions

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

    def __init__(
        self,
        skeleton: Skeleton,
        boxes: Sequence[Box],
        start_values: Sequence[np.ndarray],
        solver: str,
        facets: int,
        hand: bool = False,
    ) -> None:
        self.skeleton = skeleton
        self.boxes = list(boxes)
        self.backend: MipBackend = make_backend(solver)
        self.n_binaries = 0
        self.variables = [self._slot_variables(slot, start_values[slot.index]) for slot in skeleton.slots]
        self._placement_rules()
        if hand:
            self._hand_rules()
        self._objective(facets)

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

    def outside(self, u: Slot, normals: np.ndarray, offsets: np.ndarray, centre: Keyframe | None) -> None:
        """u outside the polygon {n_k . (u - centre) < o_k for all k} (centre None: absolute)."""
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
        zs = []
        for n, o, big_m in holds:
            z = self.backend.binary()
            self.n_binaries += 1
            self.backend.add(n[0] * (ux - cx) + n[1] * (uy - cy) >= o - big_m * (1 - z))
            zs.append(z)
        self.backend.add(sum(zs) >= 1)

    def _placement_rules(self) -> None:
        sk, m = self.skeleton, self.backend
        problem, init = sk.problem, sk.states[0]
        a_keep = geo.keepout_half_side(problem.size, problem.clearance) + geo.PLANNER_MARGIN
        d_pull = geo.pull_sweep_clearance(problem.size, problem.clearance) + geo.PLANNER_MARGIN
        pos: dict[str, Keyframe] = {bk: init.xy(bk) for bk in init.support}
        for i, a in enumerate(sk.actions):
            s = sk.states[i]
            here = sk.slot_of_action.get(i)
            if here is not None:
                hx, hy = self._expr(here)
                A, bb = pg.outward_halfplanes(feasible_region(s))
                for n, o in zip(A, bb, strict=True):
                    m.add(float(n[0]) * hx + float(n[1]) * hy <= float(o))
                for static in static_regions(s, a.object):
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
        """The hand's rules at every grasp event of the skeleton (:mod:`.hand_rules`)."""
        sk = self.skeleton
        positions = event_positions(sk)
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
            if isinstance(p, Slot):
                for polygon in (reach_disk(event), event_wedge(event)):
                    if polygon is not None:
                        normals, offsets = pg.outward_halfplanes(polygon)
                        self.outside(p, normals, offsets, None)
        self._pull_sweep_rules(positions)

    def _pull_sweep_rules(self, positions: dict[tuple[object, ...], Keyframe]) -> None:
        """At each pull, the variable columns standing then keep out of what the hand and the hook sweep
        (:func:`dlgp_planner.pull_reach.sweep_regions`, for the column's height, as far as the nearest
        stop the hand follows to). A pull of a block that the skeleton moved before (its start a slot)
        sweeps along a ray that turns with it: not a linear rule, left to the validator's replay."""
        sk = self.skeleton
        for i, a in enumerate(sk.actions):
            if a.kind != "pull":
                continue
            s = sk.states[i]
            if isinstance(positions.get(("column", i, a.object)), Slot):
                continue
            for c in s.columns():
                q = positions.get(("column", i, c))
                if c == a.object or not isinstance(q, Slot):
                    continue
                for polygon in sweep_regions(s, a.object, s.column_height(c)):
                    normals, offsets = pg.outward_halfplanes(polygon)
                    self.outside(q, normals, offsets, None)

    def _objective(self, facets: int) -> None:
        sk, m = self.skeleton, self.backend
        problem = sk.problem
        terms: list[Any] = []
        const = 0.0
        upper = 2.0 * (
            problem.workspace_x[1] - problem.workspace_x[0] + problem.workspace_y[1] - problem.workspace_y[0]
        )
        for f0, f1 in itertools.pairwise(sk.frames):
            if not isinstance(f0, Slot) and not isinstance(f1, Slot):
                const += float(np.linalg.norm(f1 - f0))
                continue
            x0, y0 = self._expr(f0)
            x1, y1 = self._expr(f1)
            if isinstance(f0, Slot) and isinstance(f1, Slot) and f0 is f1:
                continue
            terms.append(m.norm_bound(x1 - x0, y1 - y0, upper, facets))
        m.minimize(sum(terms) + const)

    # --- solving -----------------------------------------------------------------------------
    def solve(self, time_limit: float) -> MipOutcome:
        """Solve within ``time_limit`` s (solver failures raise :class:`MipSolverError`)."""
        return self.backend.solve(time_limit)

    def values(self) -> list[np.ndarray]:
        """The slots' positions u (m) in the incumbent, in slot order."""
        return [np.array([self.backend.value(v.x), self.backend.value(v.y)]) for v in self.variables]
