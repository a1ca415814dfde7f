"""MILP backends: every solver's backend solves the same tiny programs to the optimum computed by
hand, and the facet norm bound stays within a factor cos(pi / facets) of the exact norm."""

from __future__ import annotations

import math

import pytest
from dlgp_planner.mip_backends import (
    BACKENDS,
    MipBackend,
    MipOutcome,
    MipSolverError,
    facet_directions,
    make_backend,
)

SOLVERS = sorted(BACKENDS)


def _backend(solver: str) -> MipBackend:
    """A new model; Gurobi is skipped when gurobipy or its licence is missing."""
    try:
        return make_backend(solver)
    except MipSolverError as exc:
        if solver == "gurobi":
            pytest.skip(f"gurobi unavailable: {exc}")
        raise


def _solve(backend: MipBackend, time_limit: float = 10.0) -> MipOutcome:
    try:
        return backend.solve(time_limit)
    except MipSolverError as exc:
        if backend.name == "gurobi" and "licen" in str(exc).lower():
            pytest.skip(f"gurobi licence: {exc}")
        raise


def test_make_backend_picks_the_class_by_name_and_refuses_unknown_ones() -> None:
    for solver in SOLVERS:
        assert _backend(solver).name == solver
    with pytest.raises(MipSolverError, match="unknown solver 'cplex'"):
        make_backend("cplex")


@pytest.mark.parametrize("solver", SOLVERS)
def test_disjunction_milp_has_the_optimum_computed_by_hand(solver: str) -> None:
    """min 3x + 2y on [0, 4]^2 with x + y >= 1 and (x >= 2 or y >= 2.5), by big-M with two binaries.

    Branch x >= 2: 3 * 2 + 2 * 0 = 6 at (2, 0); branch y >= 2.5: 3 * 0 + 2 * 2.5 = 5 at (0, 2.5).
    The optimum is the second branch, 5, even when started from the first branch's point.
    """
    m = _backend(solver)
    x, y = m.continuous(0.0, 4.0), m.continuous(0.0, 4.0)
    z1, z2 = m.binary(), m.binary()
    m.add(x + y >= 1.0)
    m.add(x >= 2.0 - 2.0 * (1 - z1))  # big-M = 2: x >= 0 when z1 = 0
    m.add(y >= 2.5 - 2.5 * (1 - z2))
    m.add(z1 + z2 >= 1)
    m.minimize(3.0 * x + 2.0 * y)
    for var, value in ((x, 2.0), (y, 0.0), (z1, 1.0), (z2, 0.0)):
        m.hint(var, value)
    out = _solve(m)
    assert out.status == "optimal"
    assert out.objective == pytest.approx(5.0, abs=1e-6)
    assert out.bound == pytest.approx(5.0, abs=1e-4)
    assert 0.0 <= out.gap <= 1e-4
    assert m.value(x) == pytest.approx(0.0, abs=1e-6)
    assert m.value(y) == pytest.approx(2.5, abs=1e-6)
    assert m.value(z2) == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("solver", SOLVERS)
def test_an_infeasible_milp_is_reported_without_a_solution(solver: str) -> None:
    m = _backend(solver)
    x, z = m.continuous(0.0, 1.0), m.binary()
    m.add(x + z >= 2.5)
    m.minimize(x + z)
    out = _solve(m)
    assert out.status in ("infeasible", "no_solution")
    assert out.objective == math.inf and out.gap == math.inf


def _facet_length(vx: float, vy: float, facets: int) -> float:
    return max(c * vx + s * vy for c, s in facet_directions(facets))


#: Two candidate vectors (the binary picks one): lengths and directions with the worst facet angle.
PAIRS = [
    ((0.3, 0.4), (-0.6, 0.1)),
    ((math.cos(math.pi / 32), math.sin(math.pi / 32)), (0.0, -1.2)),
    ((0.2 * math.cos(1.0), 0.2 * math.sin(1.0)), (-0.15, -0.12)),
]


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("facets", [8, 32])
def test_facet_norm_bound_is_within_cos_pi_over_facets_of_the_norm(solver: str, facets: int) -> None:
    """min t >= |(a, b)| over (a, b) = z v1 + (1 - z) v2: the smaller facet length of v1 and v2."""
    for v1, v2 in PAIRS:
        m = _backend(solver)
        z = m.binary()
        t = m.norm_bound(v1[0] * z + v2[0] * (1 - z), v1[1] * z + v2[1] * (1 - z), 10.0, facets)
        m.minimize(t)
        out = _solve(m)
        assert out.status == "optimal"
        lengths = [_facet_length(*v, facets) for v in (v1, v2)]
        assert out.objective == pytest.approx(min(lengths), abs=1e-7)
        chosen = v1 if m.value(z) > 0.5 else v2
        norm = math.hypot(*chosen)
        assert norm * math.cos(math.pi / facets) - 1e-9 <= m.value(t) <= norm + 1e-7


def test_the_facet_bound_is_tight_halfway_between_two_facets() -> None:
    for facets in (8, 32):
        ang = math.pi / facets  # the worst direction, between the facets at 0 and 2 pi / facets
        assert _facet_length(math.cos(ang), math.sin(ang), facets) == pytest.approx(math.cos(ang))
        assert _facet_length(1.0, 0.0, facets) == pytest.approx(1.0)


@pytest.mark.parametrize(("solver", "takes_cones"), [("gurobi", True), ("highs", False), ("scip", True)])
def test_exact_cone_where_the_solver_takes_it(solver: str, takes_cones: bool) -> None:
    """facets = 0: SCIP and Gurobi minimise the exact norm; HiGHS refuses."""
    m = _backend(solver)
    assert m.takes_cones is takes_cones
    z = m.binary()
    (v1, v2) = PAIRS[0]
    if not takes_cones:
        with pytest.raises(MipSolverError, match="MILPs only"):
            m.norm_bound(v1[0] * z + v2[0] * (1 - z), v1[1] * z + v2[1] * (1 - z), 10.0, 0)
        return
    t = m.norm_bound(v1[0] * z + v2[0] * (1 - z), v1[1] * z + v2[1] * (1 - z), 10.0, 0)
    m.minimize(t)
    out = _solve(m)
    assert out.status == "optimal"
    assert out.objective == pytest.approx(min(math.hypot(*v1), math.hypot(*v2)), abs=1e-5)


def test_highs_solves_on_the_thread_count_its_backend_asks_for() -> None:
    """Every HiGHS model asks for :attr:`HighsBackend.threads` (one by default: the closed loop's
    background optimisation leaves a core to the nodes); HiGHS refuses a count other than the one its
    scheduler started with in a thread, so the solves after the first must still succeed."""
    from dlgp_planner.mip_backends.highs import HighsBackend

    assert HighsBackend.threads == 1
    for _ in range(2):
        m = _backend("highs")
        assert isinstance(m, HighsBackend)
        assert m.m.getOptionValue("threads")[-1] == 1
        x, z = m.continuous(0.0, 4.0), m.binary()
        m.add(x >= 1.5 - 1.5 * z)
        m.minimize(x + 2.0 * z)
        out = _solve(m)
        assert out.status == "optimal" and out.objective == pytest.approx(1.5, abs=1e-6)
