"""The NLP placement baselines (SLSQP, IPOPT): sound smoothing, checked results, failures as results."""

from __future__ import annotations

import numpy as np
import pytest
from dlgp_interfaces.actions import Action, TableTarget
from dlgp_interfaces.problem import load_problem
from dlgp_planner import nlp_placement as nlp
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.feasibility import action_conflicts
from dlgp_planner.generators import generate
from dlgp_planner.placement import ForbiddenRegion, PlacementProblem, table_placement_problem
from dlgp_planner.planar_solver import solve_planar
from dlgp_planner.polygons import box_polygon
from dlgp_planner.state import WorldState
from dlgp_planner.validate import validate_plan

SOLVERS = {"slsqp": nlp.solve_slsqp, "ipopt": nlp.solve_ipopt}


def _box_problem(forbidden: list[ForbiddenRegion], anchor: tuple[float, float]) -> PlacementProblem:
    return PlacementProblem(
        anchors=np.array([anchor]),
        weights=np.ones(1),
        region=box_polygon((0.0, 1.0), (0.0, 1.0)),
        forbidden=forbidden,
    )


def test_smoothed_constraint_is_sound_and_its_jacobian_exact() -> None:
    rng = np.random.default_rng(0)
    sq = ForbiddenRegion.from_polygon("sq", box_polygon((0.4, 0.6), (0.3, 0.5)))
    prob = _box_problem([sq], (0.5, 0.4))
    pts = rng.uniform(0.0, 1.0, size=(4000, 2))
    g = np.array([nlp._lse_margin(prob, u, nlp.SHARPNESS)[0] for u in pts])
    depth = sq.depth(pts)
    assert np.all(depth[g >= 0.0] >= 0.0)  # accepted by the smooth constraint => outside the square
    assert np.any((depth > 0.0) & (g < 0.0))  # and it is conservative, not exact
    assert np.max(depth[g < 0.0]) <= np.log(4) / nlp.SHARPNESS + 1e-12  # by at most log(m)/k
    u, h = np.array([0.63, 0.41]), 1e-7
    num = [
        (nlp._lse_margin(prob, u + h * e, 500.0) - nlp._lse_margin(prob, u - h * e, 500.0)) / (2 * h)
        for e in np.eye(2)
    ]
    assert np.allclose(np.array(num).T, nlp._lse_jac(prob, u, 500.0), atol=1e-5)


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_unconstrained_optimum_is_found(name: str) -> None:
    prob = _box_problem([], (0.3, 0.7))
    res = SOLVERS[name](prob)
    assert res.status == "optimal" and res.u is not None
    assert np.allclose(res.u, [0.3, 0.7], atol=1e-5)


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_infeasible_instance_is_a_failure_not_a_proof_nor_an_exception(name: str) -> None:
    cover = ForbiddenRegion.from_polygon("all", box_polygon((-0.1, 1.1), (-0.1, 1.1)))
    res = SOLVERS[name](_box_problem([cover], (0.5, 0.5)))
    assert res.status == "failed" and res.u is None and not res.ok
    assert res.solver == name


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_results_on_generated_placements_are_checked_and_never_beat_the_global_optimum(name: str) -> None:
    found = 0
    for family, x, seed in [("op", 6, 0), ("tower", 8, 1), ("tower", 8, 2), ("op", 9, 0)]:
        problem = generate(family, x, seed)
        state = WorldState.initial(problem)
        for obj in state.columns():
            prob = table_placement_problem(state, obj, [state.xy(obj), np.array([0.5, 0.0])])
            exact = solve_planar(prob)
            res = SOLVERS[name](prob)
            assert res.status in ("optimal", "failed")
            if res.ok:
                assert res.u is not None and exact.ok
                found += 1
                assert prob.is_feasible(res.u)
                target = TableTarget((float(res.u[0]), float(res.u[1]), state.yaw(obj)))
                conflicts = action_conflicts(state, Action("move", obj, target))
                assert not [c for c in conflicts if c.kind.startswith("target_")]
                assert res.cost >= exact.cost - 1e-9
    assert found > 0


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_inside_dts_plans_are_valid(name: str, fig3_path) -> None:  # type: ignore[no-untyped-def]
    problem = load_problem(fig3_path)
    res = dynamic_tree_search(problem, placement=name)
    assert res.solved, res.reason
    assert validate_plan(problem, res.actions).ok
    assert res.planner == f"dts-{name}"


def test_a_failed_placement_ends_dts_as_a_dead_end_not_a_crash() -> None:
    # Tower-8 seed 0: u0 of a placement lies where the smooth NLP from the documented start stalls.
    problem = generate("tower", 8, 0)
    exact = dynamic_tree_search(problem, rules="spec")
    assert exact.solved
    res = dynamic_tree_search(problem, placement="slsqp", rules="spec", search="greedy")
    assert res.status == "exhausted" and res.to_dict(problem.name)["actions"] == []
    assert "no_placement" in res.reason and "failed" in res.reason
