"""Placement MIQP: exact planar solver and the big-M MIQP against an exhaustive fine-grid search."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_planner import geometry as geo
from dlgp_planner import polygons as pg
from dlgp_planner.miqp_solver import big_m, solve_miqp
from dlgp_planner.placement import ForbiddenRegion, PlacementProblem, keepout_square
from dlgp_planner.planar_solver import solve_planar

GRID_STEP = 0.001


def _random_case(rng: np.random.Generator) -> PlacementProblem:
    lo = rng.uniform([0.35, -0.1], [0.45, 0.0])
    region = pg.box_polygon((lo[0], lo[0] + 0.12), (lo[1], lo[1] + 0.12))
    a = geo.keepout_half_side(0.05, 0.02)
    forbidden = [
        ForbiddenRegion.from_polygon(
            f"K{i}", keepout_square(lo + rng.uniform(0, 0.12, 2), rng.uniform(-1, 1), a)
        )
        for i in range(rng.integers(1, 5))
    ]
    anchors = lo + rng.uniform(-0.05, 0.17, (2, 2))
    return PlacementProblem(
        anchors=anchors, weights=np.array([1.0, rng.uniform(0.5, 2.0)]), region=region, forbidden=forbidden
    )


def _grid_best(prob: PlacementProblem) -> tuple[float, np.ndarray | None]:
    lo, hi = prob.region.min(axis=0), prob.region.max(axis=0)
    xs = np.arange(lo[0], hi[0] + 1e-12, GRID_STEP)
    ys = np.arange(lo[1], hi[1] + 1e-12, GRID_STEP)
    pts = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    ok = np.ones(len(pts), dtype=bool)
    for r in prob.forbidden:
        ok &= r.depth(pts) >= 0.0
    if not ok.any():
        return math.inf, None
    d = np.linalg.norm(pts[ok] - prob.center, axis=1)
    k = int(np.argmin(d))
    return float(d[k]), pts[ok][k]


@pytest.mark.parametrize("seed", range(40))
def test_planar_matches_fine_grid(seed: int) -> None:
    prob = _random_case(np.random.default_rng(seed))
    res = solve_planar(prob)
    d_grid, _ = _grid_best(prob)
    if res.status == "infeasible":
        assert d_grid == math.inf
        return
    assert res.u is not None and prob.is_feasible(res.u)
    d_opt = float(np.linalg.norm(res.u - prob.center))
    assert d_grid == math.inf or d_grid >= d_opt - 1e-9  # the grid cannot beat the optimum
    assert d_grid != math.inf, "grid found no point but the solver did: only possible in slivers"
    assert d_grid - d_opt <= 3 * GRID_STEP


def test_some_cases_are_infeasible() -> None:
    statuses = {solve_planar(_random_case(np.random.default_rng(s))).status for s in range(40)}
    assert statuses == {"optimal", "infeasible"}


@pytest.mark.parametrize("seed", range(12))
def test_scip_miqp_matches_planar(seed: int) -> None:
    prob = _random_case(np.random.default_rng(seed))
    planar = solve_planar(prob)
    for prune in (True, False):
        miqp = solve_miqp(prob, solver="scip", prune=prune)
        assert miqp.status == planar.status
        if planar.ok:
            assert miqp.u is not None and prob.is_feasible(miqp.u, tol=1e-6)
            assert miqp.cost == pytest.approx(planar.cost, abs=1e-7)


def test_big_m_is_tight_and_valid() -> None:
    region = pg.box_polygon((0.0, 1.0), (0.0, 1.0))
    normals = np.array([[1.0, 0.0], [0.0, -1.0]])
    offsets = np.array([0.7, -0.2])
    m = big_m(region, normals, offsets)
    # n.u >= o - M must hold everywhere in P, with equality at a vertex
    vals = region @ normals.T
    assert np.all(vals >= offsets - m - 1e-12)
    assert np.allclose(vals.min(axis=0), offsets - m)


def test_reach_polygons_are_conservative() -> None:
    rng = np.random.default_rng(3)
    r_min = 0.25
    disk = ForbiddenRegion.from_polygon("r_min", pg.circumscribed_polygon(np.zeros(2), r_min, 32))
    pts = rng.uniform(-0.4, 0.4, (5000, 2))
    outside = disk.depth(pts) >= 0
    assert np.all(np.linalg.norm(pts[outside], axis=1) >= r_min - 1e-12)
    normals, offsets = pg.inscribed_disk_halfplanes(0.75, 64)
    pts = rng.uniform(-0.8, 0.8, (5000, 2))
    inside = np.all(pts @ normals.T <= offsets, axis=1)
    assert np.all(np.linalg.norm(pts[inside], axis=1) <= 0.75 + 1e-12)
    assert 0.75 * (1 - math.cos(math.pi / 64)) < 1e-3


def test_pull_on_a_segment() -> None:
    region = pg.box_polygon((0.2, 0.8), (-0.5, 0.5))
    sq = ForbiddenRegion.from_polygon("K", keepout_square((0.55, 0.0), 0.0, 0.08))
    p, d = np.array([0.8, 0.0]), np.array([-1.0, 0.0])
    prob = PlacementProblem(np.array([[0.57, 0.0]]), np.ones(1), region, [sq], line=(p, d, 0.05, 0.5))
    res = solve_planar(prob)
    assert res.u is not None
    assert res.u[0] == pytest.approx(0.63) and res.u[1] == pytest.approx(0.0)
    miqp = solve_miqp(prob)
    assert miqp.u is not None and miqp.u[0] == pytest.approx(0.63, abs=1e-6)
