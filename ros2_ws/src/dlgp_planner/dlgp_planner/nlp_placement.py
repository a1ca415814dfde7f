"""NLP baselines of the placement problem (the paper's Table II): SciPy SLSQP and IPOPT (via casadi).

The instance is the same :class:`~dlgp_planner.placement.PlacementProblem` that the MIQP solves; only
the non-convex part is written differently. "u outside the convex polygon O_n" is
``max_j (n_j . u - o_j) >= 0``, which is not differentiable; the NLPs get its smooth, sound
under-estimate (log-sum-exp with sharpness ``k``, 1/m):

    g_n(u) = (1/k) log sum_j exp(k (n_j . u - o_j)) - log(m_n)/k  >=  0       (m_n edges)

Since ``max <= LSE <= max + log(m_n)/k``, g_n(u) >= 0 implies the exact constraint: every point the NLP
accepts is outside O_n. The price is conservatism: g_n forbids at most ``log(m_n)/k`` more than O_n
(k = 500 1/m: 2.8 mm beyond a keep-out square, 6.9 mm beyond the 32-gon about the r_min disk). The
convex part (region P, half-planes) is linear. For a pull the variable is the scalar s of
u = p + s d with bounds [s_lo, s_hi], so the line constraint holds exactly.

Initial guess (one start, no restarts, as a plain NLP call inside a planner would do): u0, the
unconstrained minimiser of the objective (the weighted mean of the anchors), moved into P's bounding
box; for a pull, the s of the projection of u0 on the line, clipped to [s_lo, s_hi]. u0 often lies
in a keep-out square (the block's neighbours are near where it is): at a square's centre the gradient
of g_n vanishes by symmetry, so a point there is nudged by ``NUDGE`` (m) along +x, +y.

Success = the solver returns within the time limit (10 s, the paper's) a point that
``PlacementProblem.is_feasible`` accepts (the exact constraints with the planner margin), whatever the
solver's own convergence flag says (``status="optimal"`` then means: a local solution, checked); the
TaskGraph then checks the action with the spec's rules. Anything else (solver failure, local
infeasibility, an infeasible returned point, time limit) is ``status="failed"``: a result, never an
exception, and never a proof of infeasibility.
"""

from __future__ import annotations

import math
import time
import warnings
from typing import Any

import numpy as np

from dlgp_planner.placement import PlacementProblem, PlacementResult

#: Sharpness (1/m) of the log-sum-exp smoothing of each polygon's max.
SHARPNESS = 500.0
#: The paper's success criterion: a feasible placement within this time (s).
TIME_LIMIT = 10.0
#: Nudge (m) of an initial guess that sits at a forbidden polygon's centre (zero gradient there).
NUDGE = 1e-3
#: Iteration caps (the time limit binds first only for pathological instances).
SLSQP_MAXITER = 200
IPOPT_MAXITER = 500


def _n_binaries(prob: PlacementProblem) -> tuple[int, int]:
    return len(prob.forbidden), sum(len(r.offsets) for r in prob.forbidden)


def initial_guess(prob: PlacementProblem) -> np.ndarray:
    """The documented start: u0 moved into P's bounding box, nudged off polygon centres (m)."""
    u = prob.center.copy()
    lo, hi = prob.region.min(axis=0), prob.region.max(axis=0)
    u = np.clip(u, lo, hi)
    for r in prob.forbidden:
        if float(np.linalg.norm(u - r.polygon.mean(axis=0))) < NUDGE:
            u = u + NUDGE
    return u


def initial_s(prob: PlacementProblem) -> float:
    """The documented start of a pull: s of u0's projection on the line, clipped to its bounds."""
    assert prob.line is not None
    p, d, s_lo, s_hi = prob.line
    s = float((prob.center - p) @ d / (d @ d))
    return min(max(s, s_lo), s_hi)


def _lse_margin(prob: PlacementProblem, u: np.ndarray, k: float) -> np.ndarray:
    """g_n(u) for every forbidden polygon (numpy, stable)."""
    out = np.empty(len(prob.forbidden))
    for i, r in enumerate(prob.forbidden):
        x = r.normals @ u - r.offsets
        m = float(x.max())
        out[i] = m + math.log(float(np.exp(k * (x - m)).sum())) / k - math.log(len(x)) / k
    return out


def _lse_jac(prob: PlacementProblem, u: np.ndarray, k: float) -> np.ndarray:
    """d g_n / d u (softmax-weighted normals), one row per polygon."""
    rows = []
    for r in prob.forbidden:
        x = r.normals @ u - r.offsets
        w = np.exp(k * (x - x.max()))
        rows.append((w / w.sum()) @ r.normals)
    return np.array(rows).reshape(-1, 2)


def _result(
    prob: PlacementProblem, u: np.ndarray | None, solver: str, start: float, limit: float
) -> PlacementResult:
    elapsed = time.perf_counter() - start
    n_dis, n_bin = _n_binaries(prob)
    ok = u is not None and bool(np.all(np.isfinite(u))) and prob.is_feasible(u) and elapsed <= limit
    if not ok:
        return PlacementResult("failed", None, math.inf, solver, elapsed, n_dis, n_bin)
    assert u is not None
    return PlacementResult("optimal", u, prob.objective(u), solver, elapsed, n_dis, n_bin)


def solve_slsqp(
    prob: PlacementProblem, time_limit: float = TIME_LIMIT, sharpness: float = SHARPNESS
) -> PlacementResult:
    """The placement NLP by SciPy's SLSQP from :func:`initial_guess` (``status`` optimal or failed)."""
    from scipy.optimize import minimize

    start = time.perf_counter()
    A, b = prob.region_halfplanes()
    W = float(prob.weights.sum())
    if prob.line is not None:
        p, d, s_lo, s_hi = prob.line
        if s_hi < s_lo:
            return _result(prob, None, "slsqp", start, time_limit)

        def u_of(z: np.ndarray) -> np.ndarray:
            return np.asarray(p + z[0] * d)

        dudz = d.reshape(2, 1)
        z0 = np.array([initial_s(prob)])
        bounds: list[tuple[float, float]] | None = [(s_lo, s_hi)]
    else:

        def u_of(z: np.ndarray) -> np.ndarray:
            return z

        dudz = np.eye(2)
        z0 = initial_guess(prob)
        bounds = None

    def fun(z: np.ndarray) -> float:
        return prob.objective(u_of(z))

    def grad(z: np.ndarray) -> np.ndarray:
        u = u_of(z)
        return np.asarray((2.0 * (W * u - prob.weights @ prob.anchors)) @ dudz)

    cons: list[dict[str, Any]] = [
        {"type": "ineq", "fun": lambda z: b - A @ u_of(z), "jac": lambda z: -(A @ dudz)}
    ]
    if prob.forbidden:
        cons.append(
            {
                "type": "ineq",
                "fun": lambda z: _lse_margin(prob, u_of(z), sharpness),
                "jac": lambda z: _lse_jac(prob, u_of(z), sharpness) @ dudz,
            }
        )
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = minimize(
                fun,
                z0,
                jac=grad,
                method="SLSQP",
                bounds=bounds,
                constraints=cons,
                options={"maxiter": SLSQP_MAXITER, "ftol": 1e-10},
            )
        u = u_of(np.asarray(res.x, dtype=float))
    except (ValueError, ArithmeticError, np.linalg.LinAlgError):
        u = None
    return _result(prob, u, "slsqp", start, time_limit)


def solve_ipopt(
    prob: PlacementProblem, time_limit: float = TIME_LIMIT, sharpness: float = SHARPNESS
) -> PlacementResult:
    """The placement NLP by IPOPT (casadi's bundled build) from :func:`initial_guess`."""
    import casadi as ca

    start = time.perf_counter()
    A, b = prob.region_halfplanes()
    if prob.line is not None:
        p, d, s_lo, s_hi = prob.line
        if s_hi < s_lo:
            return _result(prob, None, "ipopt", start, time_limit)
        z = ca.SX.sym("s", 1)
        u = ca.DM(p) + z[0] * ca.DM(d)
        lbx, ubx, x0 = [s_lo], [s_hi], [initial_s(prob)]
    else:
        z = ca.SX.sym("u", 2)
        u = z
        lbx, ubx, x0 = [-ca.inf, -ca.inf], [ca.inf, ca.inf], list(initial_guess(prob))
    f: Any = 0
    for w, a in zip(prob.weights, prob.anchors, strict=True):
        f += float(w) * ca.sumsqr(u - ca.DM(a))
    g = [ca.mtimes(ca.DM(A), u) - ca.DM(b)]  # <= 0
    lbg: list[float] = [-ca.inf] * len(b)
    ubg: list[float] = [0.0] * len(b)
    k = sharpness
    for r in prob.forbidden:
        x = ca.mtimes(ca.DM(r.normals), u) - ca.DM(r.offsets)
        m = ca.mmax(x)
        g.append(m + ca.log(ca.sum1(ca.exp(k * (x - m)))) / k - math.log(len(r.offsets)) / k)
        lbg.append(0.0)
        ubg.append(ca.inf)
    nlp: dict[str, Any] = {"x": z, "f": f, "g": ca.vertcat(*g)}
    opts: dict[str, Any] = {
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.max_iter": IPOPT_MAXITER,
        "ipopt.max_wall_time": max(1e-3, time_limit - (time.perf_counter() - start)),
        "ipopt.tol": 1e-9,
    }
    try:
        solver = ca.nlpsol("placement", "ipopt", nlp, opts)
        sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        zz = np.asarray(sol["x"], dtype=float).ravel()
        uu: np.ndarray | None = zz if prob.line is None else np.asarray(prob.line[0] + zz[0] * prob.line[1])
    except RuntimeError:
        uu = None
    return _result(prob, uu, "ipopt", start, time_limit)
