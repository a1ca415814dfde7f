"""A slow search that is complete over a finite set of placements: the reference DTS is held to.

Best-first (A*: actions so far plus the goal's blocks not yet in place, a lower bound on the actions
left) over world states, from the problem's initial state, with every action that the rules
allow (the spec's, and under ``panda`` the hand's and the pull's, the very functions DTS checks):

- with the hand empty: move the top of any column onto the top of another, or to any *spot* on the
  table; pick the holding goal's block; pick the hook from its holder;
- with the hook in the hand: pull any clear table-level block to any *stop* on its ray (every
  ``stop_step`` m from the shortest pull that brings it into reach to the longest allowed); put the
  hook back;
- a block in the hand (only a holding goal ends so): nothing.

The spots are a few points spread over the free table (:func:`spots`: the tower base, then
farthest-point selection among the valid points away from the initial columns: where blocks can be
parked, not where they stand); a move is tried only to the spots that are valid for it where it is
taken. States are compared by their
symbolic part and positions rounded to 0.1 mm, so each is expanded once.

So: if a plan exists that only ever puts blocks on those spots and pulls to those stops, the search
finds a shortest one; if it finds none it says ``none`` when it has expanded every state reachable in
``max_depth`` actions (no such plan that short) and ``limit`` when a bound (``max_states``,
``timeout``) stopped it first. It is exponential; it is meant for
problems of 2-4 blocks, in tests and the bench (:mod:`dlgp_bench.dts_bench`).
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np
from dlgp_interfaces.actions import Action, BlockTarget, HolderTarget, TableTarget
from dlgp_interfaces.problem import HoldingGoal, Problem, TowerGoal

from dlgp_planner import geometry as geo
from dlgp_planner.feasibility import action_conflicts, goal_conflicts
from dlgp_planner.grasps import grasp_conflicts
from dlgp_planner.pull_reach import pull_hand_conflicts
from dlgp_planner.state import WorldState


@dataclass
class ReferenceResult:
    """``status``: ``solved`` (``actions`` is a shortest plan over the spots), ``none`` (no plan over
    them: the whole reachable state space was searched) or ``limit`` (a bound was reached first)."""

    status: str
    actions: list[Action] = field(default_factory=list)
    states: int = 0
    time_s: float = 0.0


def spots(
    problem: Problem, count: int = 8, grid: float = 0.03, spot_margin: float = 0.09
) -> list[tuple[float, float]]:
    """The table spots of the search: up to ``count`` points spread as far apart as they go
    (farthest-point selection) among the ``grid`` m lattice points that lie in the shrunk workspace and
    the reach annulus, at least ``spot_margin`` m from every block's initial column; the tower base
    first when the goal is a tower."""
    bx, by = geo.shrunk_workspace(problem.workspace_x, problem.workspace_y, problem.size)
    state = WorldState.initial(problem)
    columns = [state.xy(c) for c in state.columns()]
    lattice = [
        (x, y)
        for x in np.arange(bx[0], bx[1] + 1e-9, grid)
        for y in np.arange(by[0], by[1] + 1e-9, grid)
        if geo.is_reachable((x, y), problem.r_min, problem.r_max)
        and all(math.hypot(x - c[0], y - c[1]) >= spot_margin for c in columns)
    ]
    if not lattice:
        return []
    points = np.array(lattice)
    chosen: list[np.ndarray] = []
    if isinstance(problem.goal, TowerGoal):
        chosen.append(np.asarray(problem.goal.base, dtype=float))
    else:
        chosen.append(points[int(np.argmin(np.linalg.norm(points - np.asarray(problem.ee_home), axis=1)))])
    nearest = np.min([np.linalg.norm(points - c, axis=1) for c in chosen], axis=0)
    while len(chosen) < count:
        k = int(np.argmax(nearest))
        if nearest[k] < 1e-9:
            break
        chosen.append(points[k])
        nearest = np.minimum(nearest, np.linalg.norm(points - points[k], axis=1))
    return [(float(c[0]), float(c[1])) for c in chosen]


def _key(state: WorldState) -> tuple[object, ...]:
    poses = tuple(sorted((b, round(p[0], 4), round(p[1], 4)) for b, p in state.pose.items()))
    return (tuple(sorted(state.support.items())), poses, state.held, state.tool_in_holder)


def _allowed(state: WorldState, action: Action, hand: bool) -> bool:
    if action_conflicts(state, action):
        return False
    if not hand:
        return True
    if action.kind == "pull":
        return not pull_hand_conflicts(state, action.object, action.to)
    return not grasp_conflicts(state, action)


def successors(
    state: WorldState, table: list[tuple[float, float]], hand: bool, stop_step: float
) -> list[Action]:
    """Every action the search tries in ``state`` (module docstring), those the rules allow."""
    p = state.problem
    out: list[Action] = []
    if state.held is None:
        tops = [state.top_of(c) for c in state.columns()]
        for b in tops:
            for s in tops:
                if s != b:
                    out.append(Action("move", b, BlockTarget(s)))
            yaw = state.yaw(b)
            out += [Action("move", b, TableTarget((x, y, yaw))) for x, y in table]
        if isinstance(p.goal, HoldingGoal) and p.goal.block in tops:
            out.append(Action("pick", p.goal.block))
        if p.tool is not None and state.tool_in_holder:
            out.append(Action("pick", p.tool.name))
    elif state.is_tool(state.held):
        assert p.tool is not None
        for b in state.columns():
            if not state.is_clear(b):
                continue
            start = state.xy(b)
            r0 = geo.radius(start)
            if r0 > p.r_max + p.tool.hook_reach + geo.CHECK_TOL:
                continue
            s_lo = max(0.0, r0 - (p.r_max - geo.PULL_MARGIN)) + geo.PLANNER_MARGIN
            for stop in np.arange(s_lo, r0 - p.r_min, stop_step):
                to = start * (r0 - stop) / r0
                out.append(Action("pull", b, TableTarget((float(to[0]), float(to[1]), state.yaw(b)))))
        out.append(Action("place", p.tool.name, HolderTarget()))
    return [a for a in out if _allowed(state, a, hand)]


def _remaining(state: WorldState) -> int:
    """A lower bound on the actions left: the goal's blocks not in place (each needs one at least)."""
    p = state.problem
    if isinstance(p.goal, HoldingGoal):
        return 0 if state.held == p.goal.block else 1
    return len(p.goal.order) - state.settled_tower()


def reference_search(
    problem: Problem,
    rules: str = "spec",
    count: int = 8,
    stop_step: float = 0.04,
    max_depth: int | None = None,
    max_states: int = 100_000,
    timeout: float = 120.0,
) -> ReferenceResult:
    """Best-first search of ``problem`` over the spots (module docstring) under ``rules``."""
    start = time.perf_counter()
    hand = rules == "panda"
    table = spots(problem, count)
    depth_limit = max_depth if max_depth is not None else 2 * len(problem.blocks) + 4
    first = WorldState.initial(problem)
    tie = itertools.count()
    frontier: list[tuple[int, int, int, WorldState, list[Action]]] = [
        (_remaining(first), 0, next(tie), first, [])
    ]
    seen = {_key(first)}
    while frontier:
        _, g, _, state, path = heapq.heappop(frontier)
        if not goal_conflicts(state):
            return ReferenceResult("solved", path, len(seen), time.perf_counter() - start)
        if g >= depth_limit:
            continue
        if len(seen) > max_states or time.perf_counter() - start > timeout:
            return ReferenceResult("limit", [], len(seen), time.perf_counter() - start)
        for action in successors(state, table, hand, stop_step):
            nxt = state.apply(action)
            key = _key(nxt)
            if key in seen:
                continue
            seen.add(key)
            heapq.heappush(frontier, (g + 1 + _remaining(nxt), g + 1, next(tie), nxt, [*path, action]))
    return ReferenceResult("none", [], len(seen), time.perf_counter() - start)


__all__ = ["ReferenceResult", "reference_search", "spots", "successors"]
