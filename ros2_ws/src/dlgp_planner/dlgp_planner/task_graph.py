"""Conflict-driven TaskGraph (the paper's Algorithm 1).

From the current state x(kT), s_k and the target configuration g_K:

1. ``succ_dagger`` infers the goal-oriented action a_{k+1} that connects s_k to s_K while ignoring every
   symbolic and geometric constraint (for a tower: put the lowest misplaced block where the target
   wants it; for holding: pick the target block).
2. While (x(kT), a) is infeasible, ``sub_goal`` reads the conflicts of the feasibility check and infers
   the sub-goal g* that must be reached first (clear a block, remove an obstructing neighbour, free the
   base, bring a block into reach, free the hand, hold the tool) and the action that reaches it,
   appended to the skeletons B_a and B_g.
3. The last action is feasible in x(kT): for actions that put a block on the table at a place not fixed
   by the goal, its feasibility check is the placement MIQP, which also returns the optimal placement.

Every feasibility evaluation of an action is one search node (the paper's node count).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
from dlgp_interfaces.actions import Action, BlockTarget, HolderTarget, TableTarget, Target
from dlgp_interfaces.problem import HoldingGoal, TowerGoal

from dlgp_planner import geometry as geo
from dlgp_planner.feasibility import (
    Conflict,
    action_conflicts,
    goal_conflicts,
    pick_conflicts,
    pull_conflicts,
)
from dlgp_planner.placement import (
    ForbiddenRegion,
    PlacementProblem,
    PlacementResult,
    pull_corridor,
    pull_placement_problem,
    table_placement_problem,
)
from dlgp_planner.state import TABLE, WorldState

PlacementSolver = Callable[[PlacementProblem], PlacementResult]


@dataclass
class Step:
    """An action of the skeleton with the sub-goal it serves.

    ``to`` is None for table placements and pull targets that the placement MIQP still has to choose;
    ``next_xy`` is where the end-effector goes after this step (the object of the action it serves).
    """

    kind: str
    object: str
    to: Target | None
    subgoal: str
    next_xy: np.ndarray | None = None
    fixed_by_goal: bool = False

    def action(self) -> Action:
        return Action(self.kind, self.object, self.to)  # type: ignore[arg-type]

    def __str__(self) -> str:
        return f"{self.action()} [{self.subgoal}]"


@dataclass
class Expansion:
    """Result of one TaskGraph call: skeleton (goal action first, feasible action last) or a failure."""

    steps: list[Step] = field(default_factory=list)
    feasible: bool = False
    proved_infeasible: bool = False
    reason: str = ""
    nodes: int = 0
    placements: list[PlacementResult] = field(default_factory=list)

    @property
    def action(self) -> Action:
        return self.steps[-1].action()


class TaskGraph:
    """Algorithm 1 over a problem, with a pluggable placement solver."""

    def __init__(self, solve_placement: PlacementSolver, max_depth: int = 64) -> None:
        self.solve_placement = solve_placement
        self.max_depth = max_depth

    # --- succ-dagger ---------------------------------------------------------------------------
    def succ_dagger(self, state: WorldState) -> Step | None:
        """The goal-oriented action from ``state`` toward the target configuration (None: goal reached)."""
        p = state.problem
        if not goal_conflicts(state):
            return None
        if isinstance(p.goal, TowerGoal):
            order = p.goal.order
            for i, block in enumerate(order):
                if i == 0:
                    ok = (
                        state.support[block] == TABLE
                        and float(np.linalg.norm(state.xy(block) - np.asarray(p.goal.base))) <= geo.BASE_TOL
                    )
                    target: Target = TableTarget((p.goal.base[0], p.goal.base[1], state.yaw(block)))
                    purpose = f"{block} at the tower base"
                else:
                    ok = state.support[block] == order[i - 1]
                    target = BlockTarget(order[i - 1])
                    purpose = f"{block} on {order[i - 1]}"
                if not ok:
                    kind = "place" if state.held == block else "move"
                    return Step(kind, block, target, purpose, fixed_by_goal=i == 0)
            return self._free_hand(state, "hand empty at the end")
        assert isinstance(p.goal, HoldingGoal)
        if state.held == p.goal.block:
            # holding the target but the tool is out: impossible to fix without putting the block down
            return Step("place", p.goal.block, None, "free the hand to return the tool")
        return Step("pick", p.goal.block, None, f"holding {p.goal.block}")

    def _free_hand(self, state: WorldState, purpose: str, next_xy: np.ndarray | None = None) -> Step:
        assert state.held is not None
        if state.is_tool(state.held):
            return Step("place", state.held, HolderTarget(), f"{purpose}: tool back in its holder", next_xy)
        return Step("place", state.held, None, f"{purpose}: put {state.held} down", next_xy)

    # --- feasibility of one node ----------------------------------------------------------------
    def evaluate(self, state: WorldState, step: Step, exp: Expansion) -> list[Conflict]:
        """Feasibility of ``step`` in ``state``; chooses the placement of open table targets (MIQP)."""
        exp.nodes += 1
        if step.to is not None or step.kind == "pick":
            return action_conflicts(state, step.action())
        if step.kind == "pull":
            pre = [c for c in pull_conflicts(state, step.object, None) if c.kind != "pull_needs_table_target"]
            if pre:
                return pre
            prob = pull_placement_problem(state, step.object, self._pull_anchors(state, step))
        else:
            pre = pick_conflicts(state, step.object) if step.kind == "move" else []
            if step.kind == "place" and state.held != step.object:
                pre = [Conflict("not_held", step.object, state.held)]
            if pre:
                return pre
            anchors = [state.xy(step.object)]
            if step.next_xy is not None:
                anchors.append(step.next_xy)
            prob = table_placement_problem(
                state, step.object, anchors, reserved=self._reserved(state, step.object)
            )
        result = self.solve_placement(prob)
        exp.placements.append(result)
        if not result.ok:
            return [Conflict("no_placement", step.object, detail=f"{prob.label}: {result.status}")]
        assert result.u is not None
        step.to = TableTarget((float(result.u[0]), float(result.u[1]), state.yaw(step.object)))
        return action_conflicts(state, step.action())

    def _pull_anchors(self, state: WorldState, step: Step) -> list[np.ndarray]:
        p = state.problem
        assert p.tool is not None
        holder = np.asarray(p.tool.holder[:2], dtype=float)
        anchors = [state.xy(step.object), holder, holder]
        if step.next_xy is not None:
            anchors.append(step.next_xy)
        return anchors

    def _reserved(self, state: WorldState, obj: str) -> list[ForbiddenRegion]:
        """Regions the goal reserves: corridors of future pulls of goal blocks now out of reach."""
        p = state.problem
        if p.tool is None:
            return []
        wanted = p.goal.order if isinstance(p.goal, TowerGoal) else (p.goal.block,)
        return [
            pull_corridor(state, b)
            for b in wanted
            if b != obj and state.support[b] == TABLE and geo.radius(state.xy(b)) > p.r_max + geo.CHECK_TOL
        ]

    # --- sub-goal reasoning ---------------------------------------------------------------------
    def sub_goal(self, state: WorldState, step: Step, conflicts: list[Conflict]) -> Step | str:
        """The step that achieves the sub-goal making ``step`` feasible, or a proof string ("proof: ...")
        or a dead-end string when no sub-goal can fix the conflicts."""
        p = state.problem
        here = (
            state.xy(step.object) if not (state.is_tool(step.object) and not state.tool_in_holder) else None
        )
        by_kind: dict[str, list[Conflict]] = {}
        for c in conflicts:
            by_kind.setdefault(c.kind, []).append(c)

        def clear_step(block: str, why: str) -> Step:
            return Step("move", block, None, why, here)

        for kind in ("too_close", "target_too_close", "pull_too_far"):
            if kind in by_kind:
                c = by_kind[kind][0]
                return f"proof: {c.object} can never be reached ({c.detail})"
        if (
            "target_unreachable" in by_kind
            or "target_outside_workspace" in by_kind
            or "target_near_holder" in by_kind
        ) and step.fixed_by_goal:
            c = (
                by_kind.get("target_unreachable")
                or by_kind.get("target_outside_workspace")
                or by_kind["target_near_holder"]
            )[0]
            return f"proof: the tower base is not a valid target ({c.kind} {c.detail})"
        if "not_clear" in by_kind:
            c = by_kind["not_clear"][0]
            assert c.blocker is not None
            return clear_step(c.blocker, f"clear {c.object}")
        if "too_far" in by_kind or "target_too_far" in by_kind:
            c = (by_kind.get("too_far") or by_kind["target_too_far"])[0]
            assert c.object is not None
            obj = c.object
            if p.tool is None:
                return f"proof: {obj} is beyond r_max and there is no tool ({c.detail})"
            if geo.radius(state.xy(obj)) > p.r_max + p.tool.hook_reach + geo.CHECK_TOL:
                return f"proof: {obj} is beyond the hook's reach ({c.detail})"
            return Step("pull", obj, None, f"{obj} into reach", here)
        if "obstructed" in by_kind:
            base_xy = state.xy(state.column_base(step.object))
            blockers = sorted(
                (c.blocker for c in by_kind["obstructed"] if c.blocker is not None),
                key=lambda b: (-state.column_height(b), float(np.linalg.norm(state.xy(b) - base_xy))),
            )
            top = state.top_of(blockers[0])
            return clear_step(top, f"{blockers[0]} no longer obstructs {step.object}")
        if "target_not_clear" in by_kind:
            c = by_kind["target_not_clear"][0]
            assert c.blocker is not None
            return clear_step(c.blocker, f"clear target {c.object}")
        if "target_in_keepout" in by_kind:
            c = by_kind["target_in_keepout"][0]
            assert c.blocker is not None
            return clear_step(state.top_of(c.blocker), f"free the target of {step.object}")
        if "pull_sweep_blocked" in by_kind:
            c = by_kind["pull_sweep_blocked"][0]
            assert c.blocker is not None
            return clear_step(state.top_of(c.blocker), f"free the pull corridor of {step.object}")
        if "not_holding_tool" in by_kind:
            assert p.tool is not None
            return Step("pick", p.tool.name, None, f"hold the tool to pull {step.object}", here)
        if "hand_not_empty" in by_kind:
            return self._free_hand(state, f"free the hand for {step.object}", here)
        return "dead end: " + "; ".join(str(c) for c in conflicts)

    # --- Algorithm 1 ------------------------------------------------------------------------------
    def expand(self, state: WorldState) -> Expansion:
        """B_a, B_g from ``state``: the chain from the goal action down to a feasible action."""
        exp = Expansion()
        step = self.succ_dagger(state)
        if step is None:
            exp.feasible = True
            return exp
        seen: set[tuple[str, str]] = set()
        while True:
            exp.steps.append(step)
            conflicts = self.evaluate(state, step, exp)
            if not conflicts:
                exp.feasible = True
                return exp
            nxt = self.sub_goal(state, step, conflicts)
            if isinstance(nxt, str):
                exp.proved_infeasible = nxt.startswith("proof:")
                exp.reason = nxt
                return exp
            key = (nxt.kind, nxt.object)
            if key in seen or len(exp.steps) >= self.max_depth:
                exp.reason = f"dead end: sub-goal cycle at {nxt}"
                return exp
            seen.add(key)
            step = replace(nxt)
