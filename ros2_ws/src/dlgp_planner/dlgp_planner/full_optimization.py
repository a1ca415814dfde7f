"""Full optimisation (the paper's Algorithm 2, level 2): given the skeleton a_1..a_K, one
mixed-integer program over all keyframes that minimises the total end-effector displacement.

Variables: the centre u_i (m, world frame) of every table placement that the goal does not fix, and the
stop s_j (m along the ray toward the origin) of every pull. Keyframes are affine in them (a stacked
block sits at its column's position, a held object is where the hand is), and the objective is the
exact metric of the spec, sum_t |k_{t+1} - k_t|, through second-order cones t >= |k_{t+1} - k_t|.

Constraints, at the time of each action (the skeleton fixes which columns stand where):
- every placement / pull end lies in P and outside r_min, the holder disk and the base keep-out;
- it lies outside K(c, b) for every column c standing then; when c's position is itself a variable,
  the keep-out is the disjunction over the four half-planes of R(yaw_c)^T (u - u_c) (big-M from the
  variables' domains);
- at each pull, the columns standing then keep their centres pull_sweep_clearance away from the swept
  segment: fixed columns bound s, variable ones stay outside the rectangle around the longest allowed
  sweep (conservative).
Since K-clearance guarantees gap >= clearance, no placement can create an obstruction, so every pick of
the skeleton stays feasible.

Exact domain reduction: an incumbent of exact length f (DTS's plan, then the trust-region solve's)
bounds the program's optimum by f / cos(pi / facets). The path is the chain through the fixed keyframes
(length L_fixed) plus the detours through the variable ones (triangle inequality); each variable's own
detour is bounded below on grids of its relaxed feasible set, so each variable lies where its detour
fits in what f leaves over the others' lower bounds. Those regions' bounding boxes become the
variables' bounds, disjunctions that cannot be violated inside the boxes are left out, and big-Ms are
computed from the boxes. The incumbent is the start solution. The result is replayed by the validator;
if it were invalid or not better, the DTS plan is kept.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from dlgp_interfaces.actions import Action, BlockTarget, TableTarget
from dlgp_interfaces.problem import Problem, TowerGoal
from dlgp_interfaces.transforms import rotation_2d

from dlgp_planner import geometry as geo
from dlgp_planner import polygons as pg
from dlgp_planner.metrics import ee_displacement
from dlgp_planner.mip_backends import MipOutcome, MipSolverError, make_backend
from dlgp_planner.placement import (
    PULL_CORRIDOR_EXTRA,
    ForbiddenRegion,
    feasible_region,
    keepout_square,
    pull_placement_problem,
    region_depths,
    static_regions,
)
from dlgp_planner.planar_solver import min_two_point_path
from dlgp_planner.state import WorldState
from dlgp_planner.validate import validate_plan

Box = tuple[np.ndarray, np.ndarray]  # (lower corner, upper corner)


@dataclass
class FullOptResult:
    """Outcome of the full optimisation; ``actions`` is the improved plan (or the DTS plan if kept)."""

    actions: list[Action]
    ee_displacement: float
    dts_ee_displacement: float
    status: str
    gap: float
    time_s: float
    solver: str
    n_binaries: int = 0
    n_variables: int = 0
    notes: list[str] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        return {
            "status": self.status,
            "solver": self.solver,
            "time_s": round(self.time_s, 6),
            "gap": None if not math.isfinite(self.gap) else round(self.gap, 6),
            "ee_displacement": round(self.ee_displacement, 6),
            "dts_ee_displacement": round(self.dts_ee_displacement, 6),
            "binaries": self.n_binaries,
            "placement_variables": self.n_variables,
        }


@dataclass
class _Slot:
    """A variable keyframe: a table placement (2 free coordinates) or a pull stop (1 along a ray)."""

    index: int
    action: int
    dts: np.ndarray
    line: tuple[np.ndarray, np.ndarray, float, float] | None = None
    box: Box = field(default_factory=lambda: (np.zeros(2), np.zeros(2)))
    x: Any = None
    y: Any = None
    s: Any = None
    relaxation: list[ForbiddenRegion] = field(default_factory=list)
    grid: np.ndarray | None = None
    grid_values: np.ndarray = field(default_factory=lambda: np.zeros(0))
    grid_error: float = 0.0
    lb: float = 0.0
    own: list[tuple[np.ndarray, np.ndarray | None]] = field(default_factory=list)
    region: np.ndarray | None = None


_Pos = np.ndarray | _Slot


def _is_goal_fixed(problem: Problem, action: Action) -> bool:
    if not isinstance(action.to, TableTarget) or action.kind == "pull":
        return False
    goal = problem.goal
    return (
        isinstance(goal, TowerGoal)
        and action.object == goal.order[0]
        and float(np.linalg.norm(np.asarray(action.to.pose[:2]) - np.asarray(goal.base))) <= geo.BASE_TOL
    )


#: Resolution (m) of the grids that bound each slot's detour (coarse pass, then fine pass).
COARSE_GRID_STEP = 0.02
GRID_STEP = 0.004


def _detour_grid(
    slot: _Slot,
    region: np.ndarray,
    own: list[tuple[np.ndarray, np.ndarray | None]],
    step: float,
    cells: tuple[np.ndarray, float] | None = None,
) -> tuple[np.ndarray, np.ndarray, float] | None:
    """sum_occ detour(u) on a grid of the slot's relaxed feasible set: (points, values, error).

    The grid covers P, or only the squares ``cells`` = (centres, side) of a coarser pass. Points kept
    are within step/sqrt(2) of the relaxed set; ``error`` bounds (Lipschitz) how far a point's value
    can exceed the smallest value in the relaxed set within that distance.
    """
    if not own:
        return None
    if slot.line is None and cells is not None:
        centres, side = cells
        k = np.arange(-side / 2.0, side / 2.0 + 1e-12, step)
        offsets = np.stack(np.meshgrid(k, k), axis=-1).reshape(-1, 2)
        pts = (centres[:, None, :] + offsets[None, :, :]).reshape(-1, 2)
    elif slot.line is None:
        lo, hi = region.min(axis=0), region.max(axis=0)
        xs = np.arange(lo[0], hi[0] + step, step)
        ys = np.arange(lo[1], hi[1] + step, step)
        pts = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    else:
        p0, d, s_lo, s_hi = slot.line
        pts = p0 + np.arange(s_lo, s_hi + step, step)[:, None] * d
    delta = step / math.sqrt(2.0)
    A, b = pg.outward_halfplanes(region)
    pts = pts[np.all(pts @ A.T <= b + delta, axis=1)]
    if slot.relaxation and len(pts):
        pts = pts[np.all(region_depths(slot.relaxation, pts) >= -delta, axis=1)]
    if len(pts) == 0:
        return None
    values = np.zeros(len(pts))
    for prev, nxt in own:
        values += np.linalg.norm(pts - prev, axis=1)
        if nxt is not None:
            values += np.linalg.norm(pts - nxt, axis=1) - float(np.linalg.norm(nxt - prev))
    return pts, values, 2.0 * len(own) * delta


def _bound_slot(slot: _Slot, region: np.ndarray, own: list[tuple[np.ndarray, np.ndarray | None]]) -> None:
    """Lower bound ``slot.lb`` of the slot's own detour and the coarse grid its domains come from.

    A coarse grid bounds the detour everywhere; its minimiser lies in the cells of the coarse points
    within twice the coarse error of the coarse minimum, where a fine grid sharpens the bound.
    """
    slot.own, slot.region = own, region
    coarse = _detour_grid(slot, region, own, COARSE_GRID_STEP)
    if coarse is None:
        return
    pts, values, err = coarse
    slot.grid, slot.grid_values, slot.grid_error = pts, values, err
    slot.lb = max(0.0, float(values.min()) - err)
    if slot.line is None:
        near = pts[values <= values.min() + 2.0 * err]
        fine = _detour_grid(slot, region, own, GRID_STEP, (near, COARSE_GRID_STEP))
        if fine is not None:
            slot.lb = max(slot.lb, float(fine[1].min()) - fine[2])


def _grid_box(slot: _Slot, budget: float) -> tuple[np.ndarray, np.ndarray] | None:
    """Bounding box of every point whose detour fits in ``budget``: coarse cells that can hold such a
    point, refined by a fine grid in them (each grid grown by its Lipschitz error and its step)."""
    if slot.grid is None or slot.region is None:
        return None
    keep = slot.grid_values <= budget + slot.grid_error
    if not keep.any():
        return None
    if slot.line is not None:
        pts = slot.grid[keep]
        return pts.min(axis=0) - COARSE_GRID_STEP, pts.max(axis=0) + COARSE_GRID_STEP
    fine = _detour_grid(slot, slot.region, slot.own, GRID_STEP, (slot.grid[keep], COARSE_GRID_STEP))
    if fine is None:
        return None
    pts, values, err = fine
    inside = values <= budget + err
    if not inside.any():
        return None
    return pts[inside].min(axis=0) - GRID_STEP, pts[inside].max(axis=0) + GRID_STEP


def _box_of(pos: _Pos) -> Box:
    if isinstance(pos, _Slot):
        return pos.box
    return pos, pos


def _expr(pos: _Pos) -> tuple[Any, Any]:
    if isinstance(pos, _Slot):
        return pos.x, pos.y
    return float(pos[0]), float(pos[1])


def _min_dot(n: np.ndarray, box: Box) -> float:
    lo, hi = box
    return float(sum(min(n[k] * lo[k], n[k] * hi[k]) for k in range(2)))


class _Builder:
    def __init__(self, problem: Problem, actions: list[Action], solver: str) -> None:
        self.problem = problem
        self.actions = actions
        self.m = make_backend(solver)
        self.n_bin = 0

    def outside(self, u: _Slot, normals: np.ndarray, offsets: np.ndarray, centre: _Pos | None) -> None:
        """u outside the polygon {n_k . (u - centre) < o_k for all k} (centre None: absolute)."""
        cbox = _box_of(centre) if centre is not None else (np.zeros(2), np.zeros(2))
        holds, rows = [], []
        for n, o in zip(normals, offsets, strict=True):
            lo = _min_dot(n, u.box) - (-_min_dot(-n, cbox))  # min of n.u - max of n.c
            hi = -_min_dot(-n, u.box) - _min_dot(n, cbox)  # max of n.u - min of n.c
            if lo >= o:
                return  # this half-plane holds everywhere on the domains: the disjunction is satisfied
            if hi >= o:
                holds.append((n, o, o - lo))
            rows.append(hi)
        if not holds:
            raise MipSolverError("a disjunction cannot be satisfied on the reduced domains")
        ux, uy = _expr(u)
        cx, cy = _expr(centre) if centre is not None else (0.0, 0.0)
        zs = []
        for n, o, big_m in holds:
            z = self.m.binary()
            self.n_bin += 1
            self.m.add(n[0] * (ux - cx) + n[1] * (uy - cy) >= o - big_m * (1 - z))
            zs.append(z)
        self.m.add(sum(zs) >= 1)


TRUST_RADIUS = 0.12


@dataclass
class _Context:
    problem: Problem
    actions: list[Action]
    states: list[WorldState]
    frames: list[_Pos]
    slots: list[_Slot]
    slot_of_action: dict[int, _Slot]
    l_fixed: float


def _with_values(actions: list[Action], slots: list[_Slot], values: list[np.ndarray]) -> list[Action]:
    out = list(actions)
    for slot, u in zip(slots, values, strict=True):
        a = actions[slot.action]
        assert isinstance(a.to, TableTarget)
        out[slot.action] = Action(a.kind, a.object, TableTarget((float(u[0]), float(u[1]), a.to.pose[2])))
    return out


def _replay_disp(
    problem: Problem, actions: list[Action], slots: list[_Slot], values: list[np.ndarray]
) -> float | None:
    report = validate_plan(problem, _with_values(actions, slots, values))
    return report.ee_displacement if report.ok else None


def _solve_phase(
    ctx: _Context,
    solver: str,
    facets: int,
    budget_total: float,
    total_lower: float,
    start_values: list[np.ndarray],
    radius: float | None,
    time_limit: float,
) -> tuple[MipOutcome, list[np.ndarray], int] | None:
    """Build and solve the program once, with domains from ``budget_total`` (and a trust region)."""
    problem, actions, states, frames, slots = ctx.problem, ctx.actions, ctx.states, ctx.frames, ctx.slots
    l_fixed, slot_of_action = ctx.l_fixed, ctx.slot_of_action
    init = states[0]
    for slot in slots:
        found = _grid_box(slot, budget_total - l_fixed - (total_lower - slot.lb))
        lo, hi = found if found is not None else (np.full(2, -np.inf), np.full(2, np.inf))
        region = feasible_region(states[slot.action])
        lo = np.maximum(lo, region.min(axis=0))
        hi = np.minimum(hi, region.max(axis=0))
        if slot.line is not None:
            p0, d, s_lo, s_hi = slot.line
            ends = np.stack([p0 + s_lo * d, p0 + s_hi * d])
            lo = np.maximum(lo, ends.min(axis=0) - 1e-9)
            hi = np.minimum(hi, ends.max(axis=0) + 1e-9)
        start_u = start_values[slot.index]
        if radius is not None:
            lo = np.maximum(lo, start_u - radius)
            hi = np.minimum(hi, start_u + radius)
        lo = np.minimum(lo, start_u - 1e-7)
        hi = np.maximum(hi, start_u + 1e-7)
        slot.box = (lo, hi)

    b = _Builder(problem, actions, solver)
    m = b.m
    for slot in slots:
        lo, hi = slot.box
        if slot.line is None:
            slot.x = m.continuous(float(lo[0]), float(hi[0]))
            slot.y = m.continuous(float(lo[1]), float(hi[1]))
            m.hint(slot.x, float(start_values[slot.index][0]))
            m.hint(slot.y, float(start_values[slot.index][1]))
        else:
            p0, d, s_lo, s_hi = slot.line
            slot.s = m.continuous(s_lo, s_hi)
            slot.x = m.continuous(float(lo[0]), float(hi[0]))
            slot.y = m.continuous(float(lo[1]), float(hi[1]))
            m.add(slot.x == float(p0[0]) + float(d[0]) * slot.s)
            m.add(slot.y == float(p0[1]) + float(d[1]) * slot.s)
            s_dts = float((start_values[slot.index] - p0) @ d)
            m.hint(slot.s, s_dts)
            m.hint(slot.x, float(start_values[slot.index][0]))
            m.hint(slot.y, float(start_values[slot.index][1]))

    # --- pass 2: constraints at the time of each action ----------------------------------------
    a_keep = geo.keepout_half_side(problem.size, problem.clearance) + geo.PLANNER_MARGIN
    square = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    d_pull = geo.pull_sweep_clearance(problem.size, problem.clearance) + geo.PLANNER_MARGIN
    pos: dict[str, _Pos] = {bk: init.xy(bk) for bk in init.support}
    for i, a in enumerate(actions):
        s = states[i]
        here = slot_of_action.get(i)
        if here is not None:
            A, bb = pg.outward_halfplanes(feasible_region(s))
            for n, o in zip(A, bb, strict=True):
                m.add(float(n[0]) * here.x + float(n[1]) * here.y <= float(o))
            for static in static_regions(s, a.object):
                b.outside(here, static.normals, static.offsets, None)
            for c in s.columns():
                if c == a.object:
                    continue
                yaw = s.yaw(c)
                normals = square @ rotation_2d(yaw).T
                b.outside(here, normals, np.full(4, a_keep), pos[c])
            if a.kind == "pull" and here.line is not None:
                p0, d, s_lo, s_hi = here.line
                rect = ForbiddenRegion.from_polygon(
                    "sweep", pg.rectangle_around_segment(p0, p0 + s_hi * d, d_pull)
                )
                for c in s.columns():
                    other = pos[c]
                    if c != a.object and isinstance(other, _Slot):
                        b.outside(other, rect.normals, rect.offsets, None)
        if here is None and isinstance(a.to, TableTarget):
            # a fixed table target (the tower base) must lie outside K(c) of variable columns, in c's frame
            target = np.asarray(a.to.pose[:2], dtype=float)
            for c in s.columns():
                other = pos[c]
                if c != a.object and isinstance(other, _Slot):
                    normals = square @ rotation_2d(s.yaw(c)).T
                    b.outside(other, -normals, np.full(4, a_keep), target)
        if a.to is None:
            continue
        if s.is_block(a.object):
            if here is not None:
                pos[a.object] = here
            elif isinstance(a.to, BlockTarget):
                pos[a.object] = pos[a.to.block]
            else:
                pos[a.object] = s.target_xy(a.to)

    # --- objective: exact EE displacement --------------------------------------------------------
    terms: list[Any] = []
    const = 0.0
    upper = 2.0 * (
        problem.workspace_x[1] - problem.workspace_x[0] + problem.workspace_y[1] - problem.workspace_y[0]
    )
    for f0, f1 in itertools.pairwise(frames):
        if not isinstance(f0, _Slot) and not isinstance(f1, _Slot):
            const += float(np.linalg.norm(f1 - f0))
            continue
        x0, y0 = _expr(f0)
        x1, y1 = _expr(f1)
        if isinstance(f0, _Slot) and isinstance(f1, _Slot) and f0 is f1:
            continue
        terms.append(m.norm_bound(x1 - x0, y1 - y0, upper, facets))
    m.minimize(sum(terms) + const)
    try:
        outcome = m.solve(time_limit)
    except MipSolverError:
        if solver != "scip" or radius is None:
            raise
        return None
    if outcome.status in ("infeasible", "no_solution"):
        return None
    return outcome, [np.array([m.value(slot.x), m.value(slot.y)]) for slot in slots], b.n_bin


def full_optimization(
    problem: Problem,
    actions: list[Action],
    solver: str = "highs",
    time_limit: float = 30.0,
    facets: int = 32,
) -> FullOptResult:
    """Improve the placements of a feasible skeleton ``actions`` (from DTS) globally."""
    start = time.perf_counter()
    init = WorldState.initial(problem)
    dts_disp = ee_displacement(init, actions)
    states = [init]
    for a in actions:
        states.append(states[-1].apply(a))

    def kept(status: str, note: str, gap: float = math.inf, n_bin: int = 0, n_var: int = 0) -> FullOptResult:
        return FullOptResult(
            list(actions),
            dts_disp,
            dts_disp,
            status,
            gap,
            time.perf_counter() - start,
            solver,
            n_bin,
            n_var,
            [note],
        )

    a_plain = geo.keepout_half_side(problem.size, problem.clearance)
    # --- pass 1: slots, keyframe sequence (fixed points or slots) ------------------------------
    slots: list[_Slot] = []
    slot_of_action: dict[int, _Slot] = {}
    pos: dict[str, _Pos] = {b: init.xy(b) for b in init.support}
    frames: list[_Pos] = [np.asarray(problem.ee_home, dtype=float)]
    for i, a in enumerate(actions):
        s = states[i]
        obj_pos: _Pos = (
            frames[-1] if s.held == a.object else (pos[a.object] if s.is_block(a.object) else s.xy(a.object))
        )
        frames.append(obj_pos)
        if a.to is None:
            continue
        target: _Pos
        if isinstance(a.to, TableTarget) and not _is_goal_fixed(problem, a):
            line = None
            if a.kind == "pull":
                if isinstance(pos[a.object], _Slot):
                    target = np.asarray(a.to.pose[:2], dtype=float)
                    pos[a.object] = target
                    frames.append(target)
                    continue
                prob = pull_placement_problem(s, a.object, [s.xy(a.object)])
                assert prob.line is not None
                p0, d, s_lo, s_hi = prob.line
                r0 = geo.radius(p0)
                corridor = r0 - (problem.r_max - geo.PULL_MARGIN - PULL_CORRIDOR_EXTRA)
                s_dts = float((np.asarray(a.to.pose[:2]) - p0) @ d)
                line = (p0, d, min(s_lo, s_dts), max(min(s_hi, corridor), s_dts))
            slot = _Slot(len(slots), i, np.asarray(a.to.pose[:2], dtype=float), line)
            slot.relaxation = static_regions(s, a.object) + [
                ForbiddenRegion.from_polygon(c, keepout_square(xy, s.yaw(c), a_plain))
                for c in s.columns()
                if c != a.object and not isinstance(xy := pos[c], _Slot)
            ]
            slots.append(slot)
            slot_of_action[i] = slot
            target = slot
        elif isinstance(a.to, BlockTarget):
            target = pos[a.to.block]
        else:
            target = s.target_xy(a.to)
        frames.append(target)
        if s.is_block(a.object):
            pos[a.object] = target
    if not slots:
        return kept("kept_dts", "no free placement in the skeleton", 0.0)

    # --- domains from the DTS bound ------------------------------------------------------------
    # The path is L_fixed (the chain through the fixed keyframes) plus the detours of the gaps between
    # them that hold variable keyframes. A slot whose gaps hold it alone contributes sum_occ detour(u),
    # bounded below on a grid of its relaxed feasible set (fixed obstacles of its time only; grid points
    # within h/sqrt(2) of that set kept; Lipschitz error subtracted); a gap shared by several slots
    # contributes at least its best two-point shortest path. Each slot's domain is the set where its own
    # detour fits in what the incumbent leaves over the others' lower bounds.
    fixed = [(k, f) for k, f in enumerate(frames) if not isinstance(f, _Slot)]
    l_fixed = sum(float(np.linalg.norm(b[1] - a[1])) for a, b in itertools.pairwise(fixed))
    occurrences: list[tuple[_Slot, tuple[int, int | None], np.ndarray, np.ndarray | None]] = []
    for k, f in enumerate(frames):
        if isinstance(f, _Slot):
            j_prev, f_prev = next((j, g) for j, g in reversed(fixed) if j < k)
            j_next, f_next = next(((j, g) for j, g in fixed if j > k), (None, None))
            occurrences.append((f, (j_prev, j_next), f_prev, f_next))
    per_gap: dict[tuple[int, int | None], int] = {}
    for _, gap, _, _ in occurrences:
        per_gap[gap] = per_gap.get(gap, 0) + 1
    lower: dict[tuple[int, int | None], float] = {}
    for f, gap, f_prev, f_next in occurrences:
        if per_gap[gap] > 1 and f_next is not None and f.line is None:
            shortest = min_two_point_path(feasible_region(states[f.action]), f.relaxation, f_prev, f_next)
            lb = (
                max(0.0, shortest - float(np.linalg.norm(f_next - f_prev)) - 1e-5)
                if np.isfinite(shortest)
                else 0.0
            )
            lower[gap] = max(lower.get(gap, 0.0), lb)
    own = {s.index: [(p, n) for f, gap, p, n in occurrences if f is s and per_gap[gap] == 1] for s in slots}
    for slot in slots:
        _bound_slot(slot, feasible_region(states[slot.action]), own[slot.index])
    total_lower = sum(lower.values()) + sum(slot.lb for slot in slots)
    ctx = _Context(problem, actions, states, frames, slots, slot_of_action, l_fixed)
    total_time = time_limit
    incumbent = [slot.dts for slot in slots]
    best_disp = dts_disp
    outcome, values, n_bin = None, incumbent, 0
    # phase A: a trust region of TRUST_RADIUS around DTS finds a good incumbent quickly;
    # phase B: the global program, its domains bounded by that incumbent.
    for radius in (TRUST_RADIUS, None):
        budget = best_disp / (math.cos(math.pi / facets) if facets > 0 else 1.0) + 1e-6
        limit = max(0.1, total_time - (time.perf_counter() - start))
        res = _solve_phase(ctx, solver, facets, budget, total_lower, incumbent, radius, limit)
        if res is None:
            continue
        outcome, cand, n_bin = res
        disp = _replay_disp(problem, actions, slots, cand)
        if disp is not None and disp <= best_disp:
            best_disp, incumbent, values = disp, cand, cand
    n_var = len(slots)
    if outcome is None:
        return kept("kept_dts", "solver returned no solution", n_var=n_var)

    new_actions = _with_values(actions, slots, values)
    report = validate_plan(problem, new_actions)
    if not report.ok:
        return kept(
            "kept_dts", "optimised plan failed validation: " + report.errors[0], outcome.gap, n_bin, n_var
        )
    assert report.ee_displacement is not None
    if report.ee_displacement > dts_disp:
        return kept("kept_dts", "optimised plan not better than DTS", outcome.gap, n_bin, n_var)
    return FullOptResult(
        new_actions,
        report.ee_displacement,
        dts_disp,
        outcome.status,
        outcome.gap,
        time.perf_counter() - start,
        solver,
        n_bin,
        n_var,
    )
