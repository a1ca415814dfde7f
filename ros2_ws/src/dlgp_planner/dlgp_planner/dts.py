"""Dynamic Tree Search (the paper's Algorithm 2, level 1).

Starting from x(0), s_0: call the TaskGraph, execute the feasible action at the end of its skeleton
(with the placement its MIQP chose), update the state with succ, and call the TaskGraph again from the
new state, until the target configuration holds. Because the search restarts from the target at every
step, it is the same computation that the closed loop runs at 10 Hz on perceived states.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from dlgp_interfaces.actions import Action
from dlgp_interfaces.plan import PlanResult
from dlgp_interfaces.problem import Problem

from dlgp_planner.feasibility import goal_conflicts
from dlgp_planner.metrics import ee_displacement
from dlgp_planner.placement import PlacementProblem, PlacementResult
from dlgp_planner.planar_solver import solve_planar
from dlgp_planner.state import WorldState
from dlgp_planner.task_graph import TaskGraph


def placement_solver(
    placement: str = "planar", solver: str = "scip"
) -> Callable[[PlacementProblem], PlacementResult]:
    """The placement solver by name: ``planar`` (exact enumeration), ``miqp`` (big-M MIQP with ``solver``),
    or the NLP baselines ``slsqp`` and ``ipopt`` (``nlp_placement``: local, may fail without a proof)."""
    if placement == "planar":
        return solve_planar
    if placement in ("slsqp", "ipopt"):
        from dlgp_planner import nlp_placement

        return nlp_placement.solve_slsqp if placement == "slsqp" else nlp_placement.solve_ipopt
    if placement == "miqp":
        from dlgp_planner.miqp_solver import solve_miqp

        return lambda prob: solve_miqp(prob, solver=solver)
    raise ValueError(f"unknown placement solver {placement!r} (planar, miqp, slsqp, ipopt)")


def _state_key(state: WorldState) -> tuple[object, ...]:
    poses = tuple(sorted((b, round(p[0], 6), round(p[1], 6)) for b, p in state.pose.items()))
    return (tuple(sorted(state.support.items())), poses, state.held, state.tool_in_holder)


def dynamic_tree_search(
    problem: Problem,
    placement: str | Callable[[PlacementProblem], PlacementResult] = "planar",
    solver: str = "scip",
    timeout: float = 100.0,
    initial: WorldState | None = None,
    max_steps: int | None = None,
    clock: Callable[[], float] = time.perf_counter,
) -> PlanResult:
    """Plan ``problem`` with DTS. Returns a solved plan, a proof of infeasibility, or a timeout.

    ``timeout`` (s) and the reported ``time_s`` are read from ``clock``: wall time by default;
    ``time.process_time`` makes both this process's CPU time (benchmarks on a shared machine).
    """
    start = clock()
    solve = placement_solver(placement, solver) if isinstance(placement, str) else placement
    graph = TaskGraph(solve)
    state = initial if initial is not None else WorldState.initial(problem)
    first = state
    actions: list[Action] = []
    nodes = 0
    placements = 0
    seen = {_state_key(state)}
    limit = max_steps if max_steps is not None else 6 * len(problem.blocks) + 20
    planner = "dts" if placement == "planar" else f"dts-{placement}"

    def result(status: str, reason: str = "") -> PlanResult:
        disp = ee_displacement(first, actions) if status == "solved" else None
        return PlanResult(
            status=status,
            actions=actions,
            planner=planner,
            time_s=clock() - start,
            nodes=nodes,
            ee_displacement=disp,
            reason=reason,
            extra={"placements_solved": placements},
        )

    while goal_conflicts(state):
        if clock() - start > timeout:
            return result("timeout", f"time limit {timeout} s reached after {len(actions)} actions")
        exp = graph.expand(state)
        nodes += exp.nodes
        placements += len(exp.placements)
        if not exp.feasible:
            return result("infeasible" if exp.proved_infeasible else "timeout", exp.reason)
        action = exp.action
        state = state.apply(action)
        actions.append(action)
        key = _state_key(state)
        if key in seen or len(actions) > limit:
            return result("timeout", f"search loops after {len(actions)} actions (last {action})")
        seen.add(key)
    return result("solved")
