"""Multi-bound tree search (Toussaint & Lopes 2017) as the D-LGP paper ran it: the Table I baseline.

Monte-Carlo tree search *forward* over symbolic actions from the initial state; every action that the
search tries is checked with the pose bound P_pose, which is the same check as DTS's:
:meth:`TaskGraph.evaluate` (the spec's rules from ``feasibility.py``, and for open table targets and
pull stops the same placement solver as DTS). One evaluation = one node, as in DTS.

Symbolic actions (the STRIPS layer: only logical preconditions, no geometry, so it costs no node):
with the hand empty, ``move X -> table`` (placement chosen by the pose bound, anchored at X),
``move X -> Y`` for every other clear block Y, ``move X -> base`` for the tower's bottom block,
``pick T`` for the holding goal's target, ``pick tool``; holding the tool, ``pull X`` for every clear
table-level block (stop chosen by the placement solver) and ``place tool -> holder``; holding a block,
``place X -> table`` and ``place X -> Y``. X ranges over clear blocks.

One iteration:

1. **Selection** from the root: at a node with untried actions, stop; otherwise go to the live child of
   largest UCB1 score ``Q + c sqrt(ln N_parent / N_child)`` (Q = mean reward in [0, 1]). A node whose
   actions are all tried and whose children are all dead is dead (pruned), recursively.
2. **Expansion**: pop an untried action (uniformly random order, seeded), evaluate it (one node). An
   infeasible action is discarded (the bound prunes it); a feasible one whose successor state is new
   (states are hashed: no transpositions, no loops) becomes a child.
3. **Rollout** (default policy): up to ``rollout_depth`` uniformly random symbolic actions from the
   child, each evaluated (one node each; an infeasible pick is re-drawn, at most ``rollout_tries``
   per step).
4. **Reward** of the last rollout state: ``1 / (1 + h)``, ``h`` = number of goal conflicts plus
   number of conflicts of the goal-oriented action (``TaskGraph.succ_dagger``, checked without a
   placement solve: a relaxed heuristic, not counted as a node); 1 at the goal. Back-propagated to the
   root.

The search stops at the first goal state (tree or rollout): the plan is the action path to it. It
reports ``timeout`` at the time limit (100 s default, the paper's) or the node budget, and when the
tree is exhausted (every reachable state tried: the bound proved nothing, so this is a dead end, not a
proof of infeasibility).

Variants (the paper's "greedy, medium, lazy", constants ours; the paper does not give them):
MBTS-0 ``c = 0`` (pure exploitation once a node's actions are tried), MBTS-1 ``c = 1/sqrt(2)`` (the
UCT constant for rewards in [0, 1]), MBTS-2 ``c = 2`` (explores broadly, commits late).
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from dlgp_interfaces.actions import Action, BlockTarget, HolderTarget, TableTarget
from dlgp_interfaces.plan import PlanResult
from dlgp_interfaces.problem import HoldingGoal, Problem, TowerGoal

from dlgp_planner.dts import _state_key, placement_solver
from dlgp_planner.feasibility import action_conflicts, goal_conflicts
from dlgp_planner.metrics import ee_displacement
from dlgp_planner.placement import PlacementProblem, PlacementResult
from dlgp_planner.state import HAND, TABLE, WorldState
from dlgp_planner.task_graph import Expansion, Step, TaskGraph

#: Exploration constants of the three variants (UCB1, rewards in [0, 1]).
VARIANTS: dict[str, float] = {"mbts0": 0.0, "mbts1": 1.0 / math.sqrt(2.0), "mbts2": 2.0}
#: Rollout length (actions) of the default policy.
ROLLOUT_DEPTH = 3
#: Random draws per rollout step before the rollout stops (infeasible draws are re-drawn).
ROLLOUT_TRIES = 3


@dataclass
class _Node:
    state: WorldState
    parent: _Node | None
    action: Action | None
    untried: list[Step]
    children: list[_Node] = field(default_factory=list)
    visits: int = 0
    value: float = 0.0
    dead: bool = False

    def path(self) -> list[Action]:
        out: list[Action] = []
        node: _Node | None = self
        while node is not None and node.action is not None:
            out.append(node.action)
            node = node.parent
        return out[::-1]


def symbolic_steps(state: WorldState) -> list[Step]:
    """The symbolically applicable actions of ``state`` (open table targets left to the pose bound)."""
    p = state.problem
    clear = [b for b in state.support if state.support[b] != HAND and state.is_clear(b)]
    out: list[Step] = []

    def puts(kind: str, x: str) -> None:
        out.append(Step(kind, x, None, "mbts"))
        out.extend(Step(kind, x, BlockTarget(y), "mbts") for y in clear if y != x)
        if isinstance(p.goal, TowerGoal) and x == p.goal.order[0]:
            base = TableTarget((p.goal.base[0], p.goal.base[1], state.yaw(x)))
            out.append(Step(kind, x, base, "mbts", fixed_by_goal=True))

    if state.held is None:
        for x in clear:
            puts("move", x)
            if isinstance(p.goal, HoldingGoal) and x == p.goal.block:
                out.append(Step("pick", x, None, "mbts"))
        if p.tool is not None and state.tool_in_holder:
            out.append(Step("pick", p.tool.name, None, "mbts"))
    elif state.is_tool(state.held):
        out.extend(Step("pull", x, None, "mbts") for x in clear if state.support[x] == TABLE)
        out.append(Step("place", state.held, HolderTarget(), "mbts"))
    else:
        puts("place", state.held)
    return out


@dataclass
class MBTS:
    """One MBTS run over ``problem`` (see module docstring); ``exploration`` is UCB1's c."""

    problem: Problem
    exploration: float
    solve: Callable[[PlacementProblem], PlacementResult]
    seed: int = 0
    rollout_depth: int = ROLLOUT_DEPTH
    rollout_tries: int = ROLLOUT_TRIES
    nodes: int = 0
    iterations: int = 0
    rules: str = "spec"

    def __post_init__(self) -> None:
        self.graph = TaskGraph(self.solve, rules=self.rules)
        self.rng = random.Random(self.seed)
        self.seen: set[tuple[object, ...]] = set()

    # --- the pose bound (one node per call) ----------------------------------------------------
    def check(self, state: WorldState, step: Step) -> Action | None:
        """Evaluate ``step`` in ``state`` with DTS's feasibility check; the grounded action or None."""
        exp = Expansion()
        step = Step(step.kind, step.object, step.to, step.subgoal, step.next_xy, step.fixed_by_goal)
        conflicts = self.graph.evaluate(state, step, exp)
        self.nodes += exp.nodes
        return None if conflicts else step.action()

    def reward(self, state: WorldState) -> float:
        """1 / (1 + goal conflicts + conflicts of the goal-oriented action); 1 at the goal."""
        h = len(goal_conflicts(state))
        if h == 0:
            return 1.0
        step = self.graph.succ_dagger(state)
        if step is not None and (step.to is not None or step.kind == "pick"):
            h += len(action_conflicts(state, step.action()))
        return 1.0 / (1.0 + h)

    def _new_node(self, state: WorldState, parent: _Node | None, action: Action | None) -> _Node:
        steps = symbolic_steps(state)
        self.rng.shuffle(steps)
        return _Node(state, parent, action, steps)

    # --- MCTS ------------------------------------------------------------------------------------
    def _select(self, root: _Node) -> _Node | None:
        node = root
        while not node.untried:
            live = [c for c in node.children if not c.dead]
            if not live:
                node.dead = True
                if node.parent is None:
                    return None
                node = root  # restart from the root with the dead branch pruned
                continue
            log_n = math.log(max(node.visits, 1))

            def ucb(c: _Node, log_n: float = log_n) -> float:
                if c.visits == 0:
                    return math.inf
                return c.value / c.visits + self.exploration * math.sqrt(log_n / c.visits)

            node = max(live, key=ucb)
        return node

    def _rollout(self, state: WorldState) -> tuple[WorldState, list[Action]]:
        actions: list[Action] = []
        for _ in range(self.rollout_depth):
            if not goal_conflicts(state):
                break
            steps = symbolic_steps(state)
            action = None
            for _try in range(min(self.rollout_tries, len(steps))):
                action = self.check(state, self.rng.choice(steps))
                if action is not None:
                    break
            if action is None:
                break
            state = state.apply(action)
            actions.append(action)
        return state, actions

    @staticmethod
    def _backprop(node: _Node | None, reward: float) -> None:
        while node is not None:
            node.visits += 1
            node.value += reward
            node = node.parent

    def search(
        self,
        timeout: float = 100.0,
        max_nodes: int | None = None,
        clock: Callable[[], float] = time.perf_counter,
    ) -> PlanResult:
        """Search until the goal, ``timeout`` (s, read from ``clock``) or ``max_nodes``."""
        start = clock()
        first = WorldState.initial(self.problem)
        root = self._new_node(first, None, None)
        self.seen.add(_state_key(first))
        name = f"mbts(c={self.exploration:.3g})"

        def result(status: str, actions: list[Action], reason: str = "") -> PlanResult:
            return PlanResult(
                status=status,
                actions=actions,
                planner=name,
                time_s=clock() - start,
                nodes=self.nodes,
                ee_displacement=ee_displacement(first, actions) if status == "solved" else None,
                reason=reason,
                extra={
                    "mbts": {
                        "exploration": self.exploration,
                        "iterations": self.iterations,
                        "rollout_depth": self.rollout_depth,
                        "seed": self.seed,
                        "root_visits": sorted((c.visits for c in root.children), reverse=True),
                    }
                },
            )

        if not goal_conflicts(first):
            return result("solved", [])
        while True:
            if clock() - start > timeout:
                return result("timeout", [], f"time limit {timeout} s reached after {self.nodes} nodes")
            if max_nodes is not None and self.nodes >= max_nodes:
                return result("timeout", [], f"node budget {max_nodes} reached")
            node = self._select(root)
            if node is None:
                return result("timeout", [], f"search tree exhausted after {self.nodes} nodes")
            self.iterations += 1
            step = node.untried.pop()
            action = self.check(node.state, step)
            if action is None:
                continue
            state = node.state.apply(action)
            key = _state_key(state)
            if key in self.seen:
                continue
            self.seen.add(key)
            child = self._new_node(state, node, action)
            node.children.append(child)
            if not goal_conflicts(state):
                return result("solved", child.path())
            end, tail = self._rollout(state)
            if not goal_conflicts(end):
                return result("solved", child.path() + tail)
            self._backprop(child, self.reward(end))


def multi_bound_tree_search(
    problem: Problem,
    variant: str = "mbts1",
    placement: str | Callable[[PlacementProblem], PlacementResult] = "planar",
    solver: str = "scip",
    timeout: float = 100.0,
    seed: int = 0,
    max_nodes: int | None = None,
    exploration: float | None = None,
    rollout_depth: int = ROLLOUT_DEPTH,
    clock: Callable[[], float] = time.perf_counter,
    rules: str = "spec",
) -> PlanResult:
    """Plan ``problem`` with MBTS-0/1/2 (``variant`` mbts0|mbts1|mbts2, or an explicit ``exploration``).

    ``timeout`` (s) is read from ``clock`` (wall time by default), as in :func:`dynamic_tree_search`;
    ``rules`` as there (the spec's by default: MBTS is the baseline of the paper's abstract tables).
    """
    if variant not in VARIANTS:
        raise ValueError(f"unknown MBTS variant {variant!r} ({', '.join(VARIANTS)})")
    c = VARIANTS[variant] if exploration is None else exploration
    solve = placement_solver(placement, solver) if isinstance(placement, str) else placement
    run = MBTS(problem, c, solve, seed=seed, rollout_depth=rollout_depth, rules=rules)
    res = run.search(timeout=timeout, max_nodes=max_nodes, clock=clock)
    res.planner = variant if exploration is None else res.planner
    return res
