"""Multi-bound tree search (the Table I baseline): valid plans, node counts, exploration constants."""

from __future__ import annotations

from pathlib import Path

import pytest
from dlgp_interfaces.actions import HolderTarget
from dlgp_interfaces.problem import load_problem
from dlgp_planner.generators import generate
from dlgp_planner.mbts import MBTS, VARIANTS, multi_bound_tree_search, symbolic_steps
from dlgp_planner.planar_solver import solve_planar
from dlgp_planner.state import WorldState
from dlgp_planner.validate import validate_plan


@pytest.mark.parametrize("variant", sorted(VARIANTS))
@pytest.mark.parametrize(("family", "x", "seed"), [("op", 3, 0), ("tower", 3, 1), ("tower_tool", 3, 0)])
def test_each_variant_solves_small_problems_with_valid_plans(
    variant: str, family: str, x: int, seed: int
) -> None:
    problem = generate(family, x, seed)
    res = multi_bound_tree_search(problem, variant, seed=seed, timeout=60.0)
    assert res.solved, res.reason
    assert validate_plan(problem, res.actions).ok
    assert res.planner == variant
    # every action of the plan was evaluated, and the search evaluated more than the plan
    assert res.nodes >= res.makespan > 0
    assert res.ee_displacement is not None and res.ee_displacement > 0


def test_fig3(fig3_path: Path) -> None:
    problem = load_problem(fig3_path)
    res = multi_bound_tree_search(problem, "mbts0", timeout=60.0)
    assert res.solved and validate_plan(problem, res.actions).ok


def test_deterministic_in_the_seed_and_the_seed_matters() -> None:
    problem = generate("tower", 3, 1)
    a = multi_bound_tree_search(problem, "mbts1", seed=3, timeout=60.0)
    b = multi_bound_tree_search(problem, "mbts1", seed=3, timeout=60.0)
    assert a.solved and (a.nodes, a.actions) == (b.nodes, b.actions)
    others = {multi_bound_tree_search(problem, "mbts1", seed=s, timeout=60.0).nodes for s in range(4, 8)}
    assert len(others | {a.nodes}) > 1


def test_exploration_constant_spreads_the_root_visits_as_documented() -> None:
    # Tower-8 seed 0 is not solved within the budget by any variant: compare the trees after it.
    problem = generate("tower", 8, 0)
    share = {}
    for variant in ("mbts0", "mbts2"):
        res = multi_bound_tree_search(problem, variant, seed=1, max_nodes=1500)
        assert res.status == "timeout" and "node budget" in res.reason
        visits = res.extra["mbts"]["root_visits"]
        share[variant] = visits[0] / sum(visits)
    # greedy (c = 0) commits to its best root action; lazy (c = 2) keeps visiting the others
    assert share["mbts0"] > 2 * share["mbts2"]


def test_explicit_exploration_overrides_the_variant() -> None:
    problem = generate("op", 3, 0)
    res = multi_bound_tree_search(problem, "mbts0", exploration=0.25, timeout=60.0)
    assert res.solved and res.extra["mbts"]["exploration"] == 0.25 and res.planner.startswith("mbts(c=")
    with pytest.raises(ValueError, match="unknown MBTS variant"):
        multi_bound_tree_search(problem, "mbts9")


def test_symbolic_actions_follow_the_hand() -> None:
    problem = generate("tower_tool", 3, 0)
    state = WorldState.initial(problem)
    empty = symbolic_steps(state)
    assert problem.tool is not None
    assert any(s.kind == "pick" and s.object == problem.tool.name for s in empty)
    assert all(s.kind in ("move", "pick") for s in empty)
    run = MBTS(problem, 0.0, solve_planar)
    pick = next(s for s in empty if s.kind == "pick")
    action = run.check(state, pick)
    assert action is not None and run.nodes == 1
    holding = symbolic_steps(state.apply(action))
    kinds = {s.kind for s in holding}
    assert kinds == {"pull", "place"}
    assert any(isinstance(s.to, HolderTarget) for s in holding)


def test_time_limit_is_a_timeout_result() -> None:
    problem = generate("tower", 8, 0)
    res = multi_bound_tree_search(problem, "mbts1", timeout=0.5)
    assert res.status == "timeout" and "time limit" in res.reason
    assert res.to_dict(problem.name)["actions"] == []
