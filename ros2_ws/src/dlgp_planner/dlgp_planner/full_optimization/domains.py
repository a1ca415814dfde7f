"""Exact domain reduction: boxes that every slot value of a short enough plan lies in.

The plan's exact length (sum_t |k_{t+1} - k_t|, m) is the chain through its fixed keyframes,
L_fixed, plus the detours of the gaps between consecutive fixed keyframes that hold variable ones
(triangle inequality: every detour is >= 0). A slot that is alone in each of its gaps (its *own*
occurrences, each between a fixed ``prev`` and a fixed ``next`` or the end of the plan) contributes

    detour(u) = sum_own |u - prev| + |u - next| - |next - prev|        (|u - prev| at the end),

bounded below by ``lb`` on grids of its relaxed feasible set (P and the regions fixed at its time,
see :class:`~dlgp_planner.full_optimization.slots.Slot`); a gap shared by several slots contributes
at least its best two-point path through the relaxed set of one of them. So for a plan of length
<= B, every slot satisfies

    detour(u) <= B - L_fixed - (total_lower - lb),     total_lower = sum of all those lower bounds,

and :func:`slot_boxes` returns the bounding boxes of those sets (grown by the grids' resolution). The
grids are exact bounds, not samples: a grid point is kept if it is within h / sqrt(2) of the relaxed
set (h the step), and a cell's value can exceed the set's minimum within that distance by at most the
Lipschitz error 2 n h / sqrt(2) (n own occurrences), which is subtracted from lower bounds and added
to budgets. The full optimisation uses B = f / cos(pi / facets) for an incumbent of exact length f
that the program allows: the facet program's optimum then has facet length <= f (facets never
overestimate a norm), hence exact length <= B.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from dlgp_planner import polygons as pg
from dlgp_planner.full_optimization.slots import Skeleton, Slot
from dlgp_planner.placement import feasible_region, region_depths
from dlgp_planner.planar_solver import min_two_point_path

#: Resolution (m) of the grids that bound each slot's detour (coarse pass, then fine pass).
COARSE_GRID_STEP = 0.02
GRID_STEP = 0.004

Box = tuple[np.ndarray, np.ndarray]  # (lower corner, upper corner), m, world xy
#: An own occurrence of a slot: the fixed keyframes (m) before and after it (None at the plan's end).
Occurrence = tuple[np.ndarray, np.ndarray | None]


@dataclass
class DetourBound:
    """A slot's own detour on its relaxed feasible set: the grid of values and their lower bound.

    ``grid`` (None if the slot has no own occurrence or the relaxed set holds no grid point) are the
    coarse points (m), ``grid_values`` the detours there (m), ``grid_error`` their Lipschitz error (m),
    ``lb`` (m) a lower bound of the detour over the relaxed set (0 without a grid).
    """

    own: list[Occurrence]
    region: np.ndarray
    grid: np.ndarray | None = None
    grid_values: np.ndarray = field(default_factory=lambda: np.zeros(0))
    grid_error: float = 0.0
    lb: float = 0.0


@dataclass
class DomainBounds:
    """The lower bounds that domain reduction needs, per skeleton (independent of the budget).

    ``l_fixed`` (m): length of the chain through the fixed keyframes; ``gap_lower``: lower bounds of the
    detours of gaps shared by several slots, keyed by (index of the fixed keyframe before, after);
    ``detours[slot.index]``: each slot's own detour bound; ``total_lower`` (m): the sum of all lower
    bounds, so that l_fixed + total_lower <= the exact length of every plan the program allows.
    """

    l_fixed: float
    gap_lower: dict[tuple[int, int | None], float]
    detours: list[DetourBound]
    total_lower: float


def detour_grid(
    slot: Slot,
    region: np.ndarray,
    own: list[Occurrence],
    step: float,
    cells: tuple[np.ndarray, float] | None = None,
) -> tuple[np.ndarray, np.ndarray, float] | None:
    """sum_own detour(u) on a grid of the slot's relaxed feasible set: (points, values, error), in m.

    The grid covers P (``region``), or only the squares ``cells`` = (centres, side) of a coarser pass;
    a pull slot's grid is its ray sampled every ``step``. Points kept are within step/sqrt(2) of the
    relaxed set; ``error`` bounds (Lipschitz) how far a point's value can exceed the smallest value in
    the relaxed set within that distance. None if there is no own occurrence or no point is kept.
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


def bound_detour(slot: Slot, region: np.ndarray, own: list[Occurrence]) -> DetourBound:
    """The lower bound of the slot's own detour and the coarse grid its domains come from.

    A coarse grid (COARSE_GRID_STEP) bounds the detour everywhere; for a table placement its minimiser
    lies in the cells of the coarse points within twice the coarse error of the coarse minimum, where
    a fine grid (GRID_STEP) sharpens the bound.
    """
    bound = DetourBound(own, region)
    coarse = detour_grid(slot, region, own, COARSE_GRID_STEP)
    if coarse is None:
        return bound
    pts, values, err = coarse
    bound.grid, bound.grid_values, bound.grid_error = pts, values, err
    bound.lb = max(0.0, float(values.min()) - err)
    if slot.line is None:
        near = pts[values <= values.min() + 2.0 * err]
        fine = detour_grid(slot, region, own, GRID_STEP, (near, COARSE_GRID_STEP))
        if fine is not None:
            bound.lb = max(bound.lb, float(fine[1].min()) - fine[2])
    return bound


def grid_box(slot: Slot, bound: DetourBound, budget: float) -> Box | None:
    """Bounding box of every point whose detour fits in ``budget`` (m), or None if the grid has none.

    Coarse cells that can hold such a point are refined by a fine grid in them (each grid's values
    taken down by its Lipschitz error, the box grown by its step); a pull slot keeps its coarse points.
    """
    if bound.grid is None:
        return None
    keep = bound.grid_values <= budget + bound.grid_error
    if not keep.any():
        return None
    if slot.line is not None:
        pts = bound.grid[keep]
        return pts.min(axis=0) - COARSE_GRID_STEP, pts.max(axis=0) + COARSE_GRID_STEP
    fine = detour_grid(slot, bound.region, bound.own, GRID_STEP, (bound.grid[keep], COARSE_GRID_STEP))
    if fine is None:
        return None
    pts, values, err = fine
    inside = values <= budget + err
    if not inside.any():
        return None
    return pts[inside].min(axis=0) - GRID_STEP, pts[inside].max(axis=0) + GRID_STEP


def domain_bounds(skeleton: Skeleton) -> DomainBounds:
    """L_fixed and the lower bounds of every detour of ``skeleton`` (see the module docstring)."""
    frames, states, slots = skeleton.frames, skeleton.states, skeleton.slots
    fixed = [(k, f) for k, f in enumerate(frames) if not isinstance(f, Slot)]
    l_fixed = sum(float(np.linalg.norm(b[1] - a[1])) for a, b in itertools.pairwise(fixed))
    occurrences: list[tuple[Slot, tuple[int, int | None], np.ndarray, np.ndarray | None]] = []
    for k, f in enumerate(frames):
        if isinstance(f, Slot):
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
    detours = [bound_detour(slot, feasible_region(states[slot.action]), own[slot.index]) for slot in slots]
    total_lower = sum(lower.values()) + sum(d.lb for d in detours)
    return DomainBounds(l_fixed, lower, detours, total_lower)


def slot_boxes(
    skeleton: Skeleton,
    bounds: DomainBounds,
    budget_total: float,
    start_values: Sequence[np.ndarray],
    radius: float | None,
) -> list[Box]:
    """Each slot's box (m, world xy) for plans of exact length <= ``budget_total`` (m).

    The box of :func:`grid_box` for the slot's budget (unbounded if it finds none), cut to the bounding
    box of P and, for a pull, of its ray's segment; cut to the trust region of half-side ``radius``
    around the start value if given; then grown to contain the start value (by 1e-7 m) so that the
    start stays inside its box.
    """
    boxes = []
    for slot in skeleton.slots:
        found = grid_box(
            slot,
            bounds.detours[slot.index],
            budget_total - bounds.l_fixed - (bounds.total_lower - bounds.detours[slot.index].lb),
        )
        lo, hi = found if found is not None else (np.full(2, -np.inf), np.full(2, np.inf))
        region = feasible_region(skeleton.states[slot.action])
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
        boxes.append((lo, hi))
    return boxes
