"""Exact solver of the planar placement MIQP by boundary enumeration and constraint generation.

The objective sum_k w_k |u - a_k|^2 equals W |u - u0|^2 + const, so the problem is "the point of the
closed feasible set F = P minus the open forbidden polygons that is nearest to u0". If u0 is in F it is
the answer. Otherwise the nearest point lies on the boundary of F, which is made of pieces of polygon
edges; on each piece the nearest point is either the orthogonal projection of u0 onto the edge or an
end of the piece, i.e. a crossing of two edges or a polygon vertex. Enumerating these finitely many
candidates and keeping the feasible one nearest to u0 is therefore the global optimum, and if no
candidate is feasible, F is empty: a proof of infeasibility. The same argument on a segment (pulls)
reduces to intervals.

Constraint generation keeps the candidate set small: solve with the forbidden regions found violated so
far, add those the solution violates, repeat. A relaxation's optimum that satisfies every constraint is
optimal for the full problem; an infeasible relaxation proves the full problem infeasible.
"""

from __future__ import annotations

import math
import time

import numpy as np

from dlgp_planner import polygons as pg
from dlgp_planner.placement import ForbiddenRegion, PlacementProblem, PlacementResult, region_depths

_EPS = 1e-12


def _edges(polys: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    return np.concatenate(polys), np.concatenate([np.concatenate((p[1:], p[:1])) for p in polys])


def _feasible_mask(
    pts: np.ndarray, A: np.ndarray, b: np.ndarray, active: list[ForbiddenRegion], tol: float
) -> np.ndarray:
    ok = np.all(pts @ A.T <= b + tol, axis=1)
    if active and ok.any():
        ok &= np.all(region_depths(active, pts) >= -tol, axis=1)
    return np.asarray(ok)


def _candidates(u0: np.ndarray, region: np.ndarray, active: list[ForbiddenRegion]) -> np.ndarray:
    polys = [region] + [r.polygon for r in active]
    a, b = _edges(polys)
    owner = np.concatenate([np.full(len(p), k) for k, p in enumerate(polys)])
    e = b - a
    # projections of u0 onto every edge segment
    denom = np.maximum(np.einsum("ij,ij->i", e, e), _EPS)
    t = np.clip(np.einsum("ij,ij->i", u0 - a, e) / denom, 0.0, 1.0)
    proj = a + t[:, None] * e
    # crossings of edges of different polygons (a convex polygon's own edges meet only at its vertices)
    ii, jj = np.nonzero(np.triu(owner[:, None] != owner[None, :], 1))
    ei, ej = e[ii], e[jj]
    cross = ei[:, 0] * ej[:, 1] - ei[:, 1] * ej[:, 0]
    da = a[jj] - a[ii]
    with np.errstate(divide="ignore", invalid="ignore"):
        ti = (da[:, 0] * ej[:, 1] - da[:, 1] * ej[:, 0]) / cross
        tj = (da[:, 0] * ei[:, 1] - da[:, 1] * ei[:, 0]) / cross
    valid = (np.abs(cross) > _EPS) & (ti >= -1e-9) & (ti <= 1 + 1e-9) & (tj >= -1e-9) & (tj <= 1 + 1e-9)
    inter = a[ii[valid]] + ti[valid][:, None] * ei[valid]
    return np.concatenate([u0[None, :], proj, a, inter])


def _halfplanes(region: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return pg.outward_halfplanes(region)


def _nearest_in_plane(
    u0: np.ndarray, region: np.ndarray, active: list[ForbiddenRegion], tol: float
) -> np.ndarray | None:
    A, b = _halfplanes(region)
    cand = _candidates(u0, region, active)
    ok = _feasible_mask(cand, A, b, active, tol)
    if not ok.any():
        return None
    feas = cand[ok]
    d = np.einsum("ij,ij->i", feas - u0, feas - u0)
    return np.asarray(feas[int(np.argmin(d))])


def _line_span(
    p: np.ndarray, d: np.ndarray, normals: np.ndarray, offsets: np.ndarray, lo: float, hi: float, slack: float
) -> tuple[float, float]:
    """The interval of s in [lo, hi] where p + s d satisfies every n . u <= o (empty: lo > hi).

    A half-plane parallel to the line excludes it whole when n . p > o + slack."""
    for n, o in zip(normals, offsets, strict=True):
        nd, npv = float(n @ d), float(n @ p)
        if abs(nd) < _EPS:
            if npv > o + slack:
                return np.inf, -np.inf
            continue
        bound = (o - npv) / nd
        if nd > 0:
            hi = min(hi, bound)
        else:
            lo = max(lo, bound)
    return lo, hi


def free_intervals(
    p: np.ndarray,
    d: np.ndarray,
    s_lo: float,
    s_hi: float,
    A: np.ndarray,
    b: np.ndarray,
    forbidden: list[ForbiddenRegion],
    tol: float = 1e-10,
) -> list[tuple[float, float]]:
    """The closed sub-intervals of s in [s_lo, s_hi] where p + s d is in P = {A u <= b} and outside
    every forbidden (open) polygon."""
    lo, hi = _line_span(p, d, A, b, s_lo, s_hi, tol)
    if lo > hi + tol:
        return []
    blocked: list[tuple[float, float]] = []
    for region in forbidden:
        a_in, a_out = _line_span(p, d, region.normals, region.offsets, -np.inf, np.inf, -tol)
        if a_in + tol < a_out - tol:
            blocked.append((a_in + tol, a_out - tol))
    out = []
    cursor = lo
    for a_in, a_out in sorted(blocked):
        if a_out <= cursor:
            continue
        if a_in > cursor:
            out.append((cursor, min(a_in, hi)))
        cursor = max(cursor, a_out)
        if cursor >= hi:
            break
    if cursor <= hi:
        out.append((cursor, hi))
    return [(a, c) for a, c in out if c >= a]


def _nearest_on_line(prob: PlacementProblem, u0: np.ndarray, tol: float) -> np.ndarray | None:
    assert prob.line is not None
    p, d, s_lo, s_hi = prob.line
    A, b = prob.region_halfplanes()
    intervals = free_intervals(p, d, s_lo, s_hi, A, b, prob.forbidden, tol)
    if not intervals:
        return None
    s0 = float((u0 - p) @ d / float(d @ d))
    best = min((min(max(s0, a), c) for a, c in intervals), key=lambda s: abs(s - s0))
    return np.asarray(p + best * d)


def min_two_point_path(
    region: np.ndarray, forbidden: list[ForbiddenRegion], a: np.ndarray, b: np.ndarray, iters: int = 60
) -> float:
    """min over feasible u of |u - a| + |u - b| (m): the shortest path a -> u -> b through a feasible u.

    The function is convex; its minimisers without constraints are the segment [a, b]. If that segment
    meets the feasible set the answer is |a - b|; otherwise the minimum lies on the boundary of the
    feasible set, i.e. on a feasible piece of a polygon edge, where golden-section search finds it.
    Returns inf if nothing is feasible.
    """
    A, bb = pg.outward_halfplanes(region)
    ab = b - a
    if float(np.linalg.norm(ab)) > _EPS and free_intervals(a, ab, 0.0, 1.0, A, bb, forbidden):
        return float(np.linalg.norm(ab))

    def f(u: np.ndarray) -> float:
        return float(np.linalg.norm(u - a) + np.linalg.norm(u - b))

    best = np.inf
    starts, ends = _edges([region] + [r.polygon for r in forbidden])
    for p, q in zip(starts, ends, strict=True):
        d = q - p
        for lo, hi in free_intervals(p, d, 0.0, 1.0, A, bb, forbidden, tol=1e-12):
            x0, x1 = lo, hi
            g = (math.sqrt(5.0) - 1.0) / 2.0
            for _ in range(iters):
                m1, m2 = x1 - g * (x1 - x0), x0 + g * (x1 - x0)
                if f(p + m1 * d) <= f(p + m2 * d):
                    x1 = m2
                else:
                    x0 = m1
            best = min(best, f(p + lo * d), f(p + hi * d), f(p + 0.5 * (x0 + x1) * d))
    return float(best)


def solve_planar(prob: PlacementProblem, tol: float = 1e-10) -> PlacementResult:
    """Globally optimal placement (or proved infeasibility) by enumeration with constraint generation."""
    start = time.perf_counter()
    u0 = prob.center
    if len(prob.region) < 3:
        return PlacementResult("infeasible", None, float("inf"), "planar", time.perf_counter() - start, 0, 0)
    if prob.line is not None:
        u = _nearest_on_line(prob, u0, tol)
        n_act = len(prob.forbidden)
    else:
        active: list[ForbiddenRegion] = []
        taken = np.zeros(len(prob.forbidden), dtype=bool)
        while True:
            u = _nearest_in_plane(u0, prob.region, active, tol)
            if u is None or not prob.forbidden:
                break
            violated = (region_depths(prob.forbidden, u[None, :])[0] < -tol) & ~taken
            if not violated.any():
                break
            taken |= violated
            active += [prob.forbidden[k] for k in np.nonzero(violated)[0]]
        n_act = len(active)
    elapsed = time.perf_counter() - start
    if u is None:
        return PlacementResult("infeasible", None, float("inf"), "planar", elapsed, n_act, 0)
    return PlacementResult("optimal", u, prob.objective(u), "planar", elapsed, n_act, 0)
