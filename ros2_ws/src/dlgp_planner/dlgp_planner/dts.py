"""Dynamic Tree Search (the paper's Algorithm 2, level 1), as a tree search that stays target-centric.

A search node is a world state. Expanding it asks the TaskGraph (Algorithm 1) for the skeletons from
the state's goal action down to a feasible first action (:meth:`TaskGraph.chains`): the paper's chain
first (first sub-goal, optimal placement at every choice), then the alternatives at its choice points
(which column in the way goes first, which grasp option to clear, the next-best placements, a column
to park on). Each skeleton's feasible action leads to a child state. The tree is searched by limited
discrepancy search: taking a state's k-th skeleton costs k, and pass d allows plans whose costs add up
to at most d (d = 0, 1, 2, 4, ...). Pass 0 follows the first skeleton everywhere: the greedy chain, but
that a pull whose way holds the tower base comes before the base's block (``TaskGraph.chains``); later
passes find the plans that leave the preferred skeletons least, which keeps them short. A state met
before in a pass with as much budget left is not searched again (the search would loop). A solved
plan's consecutive moves of one block are merged into one where that move is feasible
(:mod:`dlgp_planner.plan_shortcuts`). ``search="greedy"`` is the paper's DTS: the first skeleton only,
never reconsidered.

Outcomes: ``solved``; ``infeasible`` only with a proof (a fact no action can change: a block beyond
every reach, the tower base outside the workspace, or a block the goal needs that can never be taken:
under the spec's rules, :mod:`dlgp_planner.spec_relaxation`, under the hand's too,
:mod:`dlgp_planner.hand_relaxation`; the proof is the reason); ``exhausted`` when every
alternative was tried without a plan and without a proof; ``timeout`` when the clock ran out (in both,
the spec's relaxation has found no proof either: on a problem with a hook it is tried before the
search, on one without after it). Because
every search restarts from the target at every state, it is the same computation that the closed loop
runs at 10 Hz on perceived states.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator

from dlgp_interfaces.actions import Action
from dlgp_interfaces.plan import PlanResult
from dlgp_interfaces.problem import Problem

from dlgp_planner.feasibility import goal_conflicts
from dlgp_planner.hand_relaxation import relaxation_proof
from dlgp_planner.metrics import ee_displacement
from dlgp_planner.placement import PlacementProblem, PlacementResult
from dlgp_planner.plan_shortcuts import merge_repeated_moves
from dlgp_planner.planar_solver import solve_planar
from dlgp_planner.spec_relaxation import spec_relaxation_proof
from dlgp_planner.state import WorldState
from dlgp_planner.task_graph import Expansion, Step, TaskGraph

MAX_STATES = 20_000
"""The default bound of the states a search expands (then it ends ``exhausted``, saying so)."""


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


SEARCHES = ("tree", "greedy")


class _Skeletons:
    """The first actions of a state's skeletons (:meth:`TaskGraph.chains`), preferred first, drawn from
    the lazy walk only as far as the search asks (at most ``limit``)."""

    def __init__(
        self, chains: Iterator[list[Step]], exp: Expansion, limit: int, counts: dict[str, int]
    ) -> None:
        self.chains, self.exp, self.limit, self.counts = chains, exp, limit, counts
        self.actions: list[Action] = []
        self.done = False

    def action(self, k: int) -> Action | None:
        """The k-th skeleton's feasible (last) action, or None when there are no more."""
        while len(self.actions) <= k and not self.done:
            nodes, placements = self.exp.nodes, len(self.exp.placements)
            chain = next(self.chains, None)
            self.counts["nodes"] += self.exp.nodes - nodes
            self.counts["placements"] += len(self.exp.placements) - placements
            if chain is None or len(self.actions) >= self.limit:
                self.done = True
            else:
                self.actions.append(chain[-1].action())
        return self.actions[k] if k < len(self.actions) else None


class _TimeoutError(Exception):
    pass


class _BoundError(Exception):
    pass


def dynamic_tree_search(
    problem: Problem,
    placement: str | Callable[[PlacementProblem], PlacementResult] = "planar",
    solver: str = "scip",
    timeout: float = 100.0,
    initial: WorldState | None = None,
    max_steps: int | None = None,
    clock: Callable[[], float] = time.perf_counter,
    search: str = "tree",
    branching: int = 3,
    placements: int = 3,
    rules: str = "panda",
    max_chains: int = 6,
    max_states: int = MAX_STATES,
) -> PlanResult:
    """Plan ``problem`` with DTS: a solved plan, a proof of infeasibility, ``exhausted`` or ``timeout``.

    ``rules`` (:data:`~dlgp_planner.task_graph.RULES`): ``panda`` for plans the robot carries out
    (the hand's and the arm's rules too), ``spec`` for the spec's abstract domain (the paper's tables).
    ``search`` is ``tree`` (a limited discrepancy search over the TaskGraph's alternatives, up to
    ``branching`` sub-goals and ``placements`` placements per choice) or ``greedy`` (the paper's: the
    first chain only). ``timeout`` (s) and the reported ``time_s`` are read from ``clock``: wall time by
    default; ``time.process_time`` makes both this process's CPU time (benchmarks on a shared machine).
    ``max_steps`` bounds the plan's length (default 6 per block + 20), ``max_chains`` the skeletons
    tried from one state, ``max_states`` the states expanded in all (then the search ends ``exhausted``,
    saying so: a bound, not a proof; ~20 KB of memory each, and at the search's 150-300 states a
    CPU second the default is met after about the default ``timeout``).
    """
    if search not in SEARCHES:
        raise ValueError(f"unknown search {search!r} ({', '.join(SEARCHES)})")
    start = clock()
    solve = placement_solver(placement, solver) if isinstance(placement, str) else placement
    graph = TaskGraph(solve, rules=rules)
    first = initial if initial is not None else WorldState.initial(problem)
    limit = max_steps if max_steps is not None else 6 * len(problem.blocks) + 20
    planner = "dts" if placement == "planar" else f"dts-{placement}"
    if search == "greedy":
        planner += "-greedy"
    if rules == "spec":
        planner += "-spec"
    counts = {"nodes": 0, "placements": 0, "states": 0, "backtracks": 0, "merged": 0}
    proof = ""
    last_reason = ""
    cut = False

    def result(status: str, actions: list[Action], reason: str = "") -> PlanResult:
        disp = ee_displacement(first, actions) if status == "solved" else None
        return PlanResult(
            status=status,
            actions=actions,
            planner=planner,
            time_s=clock() - start,
            nodes=counts["nodes"],
            ee_displacement=disp,
            reason=reason,
            extra={
                "placements_solved": counts["placements"],
                "states": counts["states"],
                "backtracks": counts["backtracks"],
                "merged": counts["merged"],
            },
        )

    # the skeletons from each state met, computed lazily and kept across the passes of the search
    expansions: dict[tuple[object, ...], _Skeletons] = {}

    def skeletons(state: WorldState, key: tuple[object, ...]) -> _Skeletons:
        known = expansions.get(key)
        if known is None:
            if len(expansions) >= max_states:
                raise _BoundError
            counts["states"] += 1
            exp = Expansion()
            chains = graph.chains(
                state,
                exp,
                branching=1 if search == "greedy" else branching,
                placements=1 if search == "greedy" else placements,
            )
            known = expansions[key] = _Skeletons(chains, exp, max_chains, counts)
        return known

    def plan_from(
        state: WorldState, depth: int, budget: int, best: dict[tuple[object, ...], int]
    ) -> list[Action] | None:
        """A plan from ``state`` that leaves the preferred skeleton at most ``budget`` times."""
        nonlocal proof, last_reason, cut
        if not goal_conflicts(state):
            return []
        key = _state_key(state)
        if best.get(key, -1) >= budget:
            # met before in this pass with as much budget left (on the path: the search would loop)
            last_reason = last_reason or f"the search comes back to a state after {depth} actions"
            return None
        if depth >= limit:
            last_reason = f"plan longer than {limit} actions"
            return None
        best[key] = budget
        known = skeletons(state, key)
        k = 0
        while True:
            if clock() - start > timeout:
                raise _TimeoutError
            if k > budget:
                cut = True
                break
            action = known.action(k)
            if action is None:
                break
            if k > 0:
                counts["backtracks"] += 1
            rest = plan_from(state.apply(action), depth + 1, budget - k, best)
            if rest is not None:
                return [action, *rest]
            if proof:
                return None
            k += 1
        if known.exp.proved_infeasible:
            proof = known.exp.reason
        elif known.exp.reason:
            last_reason = known.exp.reason
        return None

    def search_all() -> list[Action] | None:
        """Limited discrepancy search: pass d allows plans that leave the preferred skeleton (taking its
        k-th alternative costs k) by at most d in all; d = 0 (the greedy chain), 1, 2, 4, 8, ... The
        passes stop at a plan, at a proof, or when a pass cut no branch for want of budget (every
        alternative tried)."""
        nonlocal cut
        budget = 0
        while True:
            cut = False
            actions = plan_from(first, 0, budget, {})
            if actions is not None or proof or not cut or search == "greedy":
                return actions
            budget = max(1, 2 * budget)

    hand_proof = relaxation_proof(first) if rules == "panda" else None
    if hand_proof is not None:
        return result("infeasible", [], hand_proof)
    # The spec's relaxation holds under the Panda's rules too (they only add conditions). With a hook it
    # is tried first (pulls that block each other make a long search of a problem without a plan, ~1 ms
    # on Tower-Tool-8); without one only once the search has found no plan (it costs ~5 ms on OP-15, an
    # eighth of the search's median there, and without a hook the chain itself meets the blocks beyond
    # reach that a proof would name).
    early = problem.tool is not None

    def no_plan(status: str, reason: str) -> PlanResult:
        spec_proof = None if early else spec_relaxation_proof(first)
        return result("infeasible", [], spec_proof) if spec_proof else result(status, [], reason)

    spec_proof = spec_relaxation_proof(first) if early else None
    if spec_proof is not None:
        return result("infeasible", [], spec_proof)
    try:
        actions = search_all()
    except _TimeoutError:
        return no_plan("timeout", f"time limit {timeout} s reached ({counts['states']} states searched)")
    except _BoundError:
        return no_plan("exhausted", f"search bound reached: {max_states} states expanded without a plan")
    except RecursionError:
        return no_plan("exhausted", "the search went deeper than Python's recursion limit")
    if actions is not None:
        shorter = merge_repeated_moves(first, actions, graph.conflicts)
        counts["merged"] = len(actions) - len(shorter)
        return result("solved", shorter)
    if proof:
        return result("infeasible", [], proof)
    if search == "greedy":
        return no_plan("exhausted", f"the greedy chain stops: {last_reason}")
    return no_plan("exhausted", f"no alternative left after {counts['states']} states: {last_reason}")
