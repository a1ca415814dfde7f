"""The placement problem as the paper's big-M MIQP, modelled in cvxpy and solved by SCIP or Gurobi.

For each forbidden polygon n with edges j (outward normals n_j, offsets o_j), binaries z_nj select the
half-plane that the placement lies in:

    n_j . u >= o_j - M_nj (1 - z_nj),     sum_j z_nj >= 1,     z_nj in {0, 1}

with M_nj = o_j - min_{v in P} n_j . v, the smallest constant that makes the constraint inactive over
the whole feasible region P (computed from the workspace, never a magic number). Edges whose half-plane
misses P are fixed to 0 (dropped); a polygon with an edge that P lies entirely beyond is dropped.

Exact reduction before solving: with any feasible incumbent u_inc, every optimum lies in the disk
|u - u0| <= |u_inc - u0|; forbidden polygons that do not meet that disk cannot be active and are left
out. The reduced MIQP's optimum is then feasible for, and optimal in, the full problem. The incumbent
comes from a grid search of P (independent of the planar solver).

cvxpy problems are built once per structure (number of half-planes of P and of each polygon) and
re-solved with parameters, since building costs ~0.1 s.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np

from dlgp_planner import polygons as pg
from dlgp_planner.placement import ForbiddenRegion, PlacementProblem, PlacementResult

SOLVERS = {"scip": "SCIP", "gurobi": "GUROBI"}


class SolverUnavailableError(RuntimeError):
    """The requested MIQP solver is not installed or not licensed for this model."""


@dataclass
class _Model:
    problem: cp.Problem
    u: cp.Variable
    s: cp.Variable | None
    params: dict[str, Any]
    zs: list[cp.Variable]


_CACHE: dict[tuple[Any, ...], _Model] = {}


def big_m(region: np.ndarray, normals: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """M_j = o_j - min_{v in P} n_j . v for each half-plane n_j . u >= o_j (P given by its vertices)."""
    return offsets - np.min(region @ normals.T, axis=0)


def _grid_incumbent(prob: PlacementProblem, step: float = 0.01) -> np.ndarray | None:
    u0 = prob.center
    if prob.line is not None:
        p, d, s_lo, s_hi = prob.line
        if s_hi < s_lo:
            return None
        pts = p + np.linspace(s_lo, s_hi, max(2, int((s_hi - s_lo) / step) + 1))[:, None] * d
    else:
        lo, hi = prob.region.min(axis=0), prob.region.max(axis=0)
        xs = np.arange(lo[0], hi[0] + step, step)
        ys = np.arange(lo[1], hi[1] + step, step)
        pts = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    A, b = prob.region_halfplanes()
    ok = np.all(pts @ A.T <= b, axis=1)
    for r in prob.forbidden:
        ok &= r.depth(pts) >= 0.0
    if not ok.any():
        return None
    feas = pts[ok]
    return np.asarray(feas[int(np.argmin(np.linalg.norm(feas - u0, axis=1)))])


def domain_box(prob: PlacementProblem, incumbent: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Box that contains every optimum: P's bounding box, cut to |u - u0|_inf <= |u_inc - u0|."""
    lo, hi = prob.region.min(axis=0), prob.region.max(axis=0)
    if incumbent is not None:
        u0 = prob.center
        rho = float(np.linalg.norm(incumbent - u0)) + 1e-9
        lo, hi = np.maximum(lo, u0 - rho), np.minimum(hi, u0 + rho)
    return lo, hi


def _box_min(normals: np.ndarray, box: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    lo, hi = box
    return np.minimum(normals * lo, normals * hi).sum(axis=1)


def reduce(
    prob: PlacementProblem, incumbent: np.ndarray | None
) -> list[tuple[ForbiddenRegion, np.ndarray, np.ndarray]]:
    """Disjunctions that can be active at an optimum: (region, mask of the edges that can hold, big-M).

    The optimum lies in P and in the disk |u - u0| <= |u_inc - u0| (hence in ``domain_box``). A polygon
    that misses the disk, or whose one half-plane contains the whole domain, is left out; an edge whose
    half-plane misses P or the box is fixed off; big-Ms are the smallest over P and the box.
    """
    u0 = prob.center
    radius = np.inf if incumbent is None else float(np.linalg.norm(incumbent - u0)) + 1e-9
    box = domain_box(prob, incumbent)
    out = []
    for r in prob.forbidden:
        if pg.point_polygon_distance(u0, r.polygon) > radius:
            continue
        lower = np.maximum(r.offsets - big_m(prob.region, r.normals, r.offsets), _box_min(r.normals, box))
        if np.any(lower >= r.offsets):
            continue  # one half-plane holds on the whole domain: the disjunction always holds
        upper = np.minimum(np.max(prob.region @ r.normals.T, axis=0), -_box_min(-r.normals, box))
        can_hold = upper >= r.offsets
        out.append((r, can_hold, (r.offsets - lower)[can_hold]))
    return out


def _model(n_region: int, sizes: tuple[int, ...], with_line: bool, solver: str) -> _Model:
    key = (n_region, sizes, with_line, solver)
    if key in _CACHE:
        return _CACHE[key]
    u = cp.Variable(2)
    u0 = cp.Parameter(2)
    A = cp.Parameter((n_region, 2))
    b = cp.Parameter(n_region)
    box_lo = cp.Parameter(2)
    box_hi = cp.Parameter(2)
    cons = [A @ u <= b, u >= box_lo, u <= box_hi]
    params: dict[str, Any] = {"u0": u0, "A": A, "b": b, "box_lo": box_lo, "box_hi": box_hi}
    s = None
    if with_line:
        s = cp.Variable()
        p = cp.Parameter(2)
        d = cp.Parameter(2)
        lo = cp.Parameter()
        hi = cp.Parameter()
        cons += [u == p + s * d, s >= lo, s <= hi]
        params.update({"p": p, "d": d, "lo": lo, "hi": hi})
    zs = []
    for k, m in enumerate(sizes):
        z = cp.Variable(m, boolean=True)
        N = cp.Parameter((m, 2))
        o = cp.Parameter(m)
        M = cp.Parameter(m, nonneg=True)
        cons += [N @ u >= o - cp.multiply(M, 1 - z), cp.sum(z) >= 1]
        params[f"N{k}"], params[f"o{k}"], params[f"M{k}"] = N, o, M
        zs.append(z)
    problem = cp.Problem(cp.Minimize(cp.sum_squares(u - u0)), cons)
    model = _Model(problem, u, s, params, zs)
    _CACHE[key] = model
    return model


def solve_miqp(
    prob: PlacementProblem, solver: str = "scip", prune: bool = True, time_limit: float = 10.0
) -> PlacementResult:
    """Solve the placement MIQP with SCIP or Gurobi through cvxpy (global optimum or proof)."""
    if solver not in SOLVERS:
        raise ValueError(f"unknown MIQP solver {solver!r} (choose from {sorted(SOLVERS)})")
    if SOLVERS[solver] not in cp.installed_solvers():
        raise SolverUnavailableError(f"{solver} is not installed for cvxpy")
    start = time.perf_counter()
    name = f"miqp-{solver}"
    if len(prob.region) < 3:
        return PlacementResult("infeasible", None, float("inf"), name, time.perf_counter() - start, 0, 0)
    incumbent = _grid_incumbent(prob) if prune else None
    kept = reduce(prob, incumbent)
    A, b = prob.region_halfplanes()
    sizes = tuple(int(mask.sum()) for _, mask, _ in kept)
    if any(s == 0 for s in sizes):
        return PlacementResult("infeasible", None, float("inf"), name, time.perf_counter() - start, 0, 0)
    model = _model(len(A), sizes, prob.line is not None, solver)
    model.params["u0"].value = prob.center
    model.params["A"].value = A
    model.params["b"].value = b
    model.params["box_lo"].value, model.params["box_hi"].value = domain_box(prob, incumbent)
    if prob.line is not None:
        p, d, lo, hi = prob.line
        if hi < lo:
            return PlacementResult("infeasible", None, float("inf"), name, time.perf_counter() - start, 0, 0)
        model.params["p"].value, model.params["d"].value = p, d
        model.params["lo"].value, model.params["hi"].value = lo, hi
    for k, (region, mask, m_values) in enumerate(kept):
        model.params[f"N{k}"].value = region.normals[mask]
        model.params[f"o{k}"].value = region.offsets[mask]
        model.params[f"M{k}"].value = m_values
    opts: dict[str, Any] = {}
    if solver == "scip":
        opts["scip_params"] = {"limits/time": time_limit, "numerics/feastol": 1e-9}
    else:
        opts["TimeLimit"] = time_limit
        opts["OutputFlag"] = 0
    try:
        model.problem.solve(solver=SOLVERS[solver], **opts)
    except cp.error.SolverError as exc:
        raise SolverUnavailableError(f"{solver} failed on this model: {exc}") from exc
    elapsed = time.perf_counter() - start
    n_bin = sum(sizes)
    status = model.problem.status
    if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        return PlacementResult("infeasible", None, float("inf"), name, elapsed, len(kept), n_bin)
    if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or model.u.value is None:
        raise SolverUnavailableError(f"{solver} returned status {status}")
    u = np.asarray(model.u.value, dtype=float)
    return PlacementResult("optimal", u, prob.objective(u), name, elapsed, len(kept), n_bin)
