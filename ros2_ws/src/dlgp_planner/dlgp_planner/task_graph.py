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

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace

import numpy as np
from dlgp_interfaces.actions import Action, BlockTarget, HolderTarget, TableTarget, Target
from dlgp_interfaces.hand import AXES, GraspSite, grasp_reachable
from dlgp_interfaces.problem import HoldingGoal, TowerGoal

from dlgp_planner import geometry as geo
from dlgp_planner import polygons as pg
from dlgp_planner.feasibility import (
    Conflict,
    action_conflicts,
    goal_conflicts,
    pick_conflicts,
    pull_conflicts,
)
from dlgp_planner.grasps import (
    grasp_conflicts,
    option_checks,
    pick_options,
    pick_rel_max,
    pick_site,
    place_site,
)
from dlgp_planner.hand_regions import grasp_keep_regions, placement_options
from dlgp_planner.placement import (
    ForbiddenRegion,
    PlacementProblem,
    PlacementResult,
    pull_corridor,
    pull_placement_problem,
    table_placement_problem,
)
from dlgp_planner.pull_reach import pull_hand_conflicts, pull_reach, pull_sweep, restrict_pull, sweep_regions
from dlgp_planner.pull_stops import pull_stop_conflicts
from dlgp_planner.state import TABLE, WorldState
from dlgp_planner.tower_obstruction import obstruction_conflicts
from dlgp_planner.tower_shadow import shadow_conflicts, shadow_regions

PlacementSolver = Callable[[PlacementProblem], PlacementResult]


@dataclass
class Step:
    """An action of the skeleton with the sub-goal it serves.

    ``to`` is None for table placements and pull targets that the placement MIQP still has to choose;
    ``next_xy`` is where the end-effector goes after this step (the object of the action it serves);
    ``keep_free`` a table target (m) of that action that this step's placement must not cover with
    its own keep-out square (clearing a target must not leave it blocked, however the block is turned);
    ``keep_grasps`` the hand's sites (of the grasp option of that action this step clears) that this
    step's placement must not be in the way of; ``out_of_shadow``: this step moves a goal block out of
    the growing tower's arm shadow, and its placement keeps out of the shadow of the tower as it will
    stand at that block's turn (:func:`dlgp_planner.tower_shadow.shadow_regions`).
    """

    kind: str
    object: str
    to: Target | None
    subgoal: str
    next_xy: np.ndarray | None = None
    fixed_by_goal: bool = False
    keep_free: np.ndarray | None = None
    keep_grasps: tuple[GraspSite, ...] = ()
    out_of_shadow: bool = False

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


RULES = ("panda", "spec")
"""``panda``: the spec's rules and the hand's and arm's (:mod:`dlgp_planner.grasps`,
:mod:`dlgp_planner.pull_reach`), for plans the robot carries out; ``spec``: the spec's rules alone, the
paper's abstract domain (its benchmark tables)."""


def rule_conflicts(state: WorldState, action: Action, rules: str = "panda") -> list[Conflict]:
    """Why ``action`` cannot be taken in ``state`` under ``rules`` (:data:`RULES`; empty: it can): the
    spec's conflicts, then (when it has none, under the panda rules) the hand's and the pull's."""
    spec = action_conflicts(state, action)
    if spec or rules == "spec":
        return spec
    if action.kind == "pull":
        return pull_hand_conflicts(state, action.object, action.to)
    return grasp_conflicts(state, action) or shadow_conflicts(state, action)


class TaskGraph:
    """Algorithm 1 over a problem, with a pluggable placement solver, under ``rules`` (:data:`RULES`)."""

    def __init__(self, solve_placement: PlacementSolver, max_depth: int = 64, rules: str = "panda") -> None:
        if rules not in RULES:
            raise ValueError(f"unknown rules {rules!r} ({', '.join(RULES)})")
        self.solve_placement = solve_placement
        self.max_depth = max_depth
        self.hand = rules == "panda"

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
        """Feasibility of ``step`` in ``state``; an open table target gets its best placement (MIQP)."""
        variant, conflicts = next(self.candidates(state, step, exp, limit=1))
        step.to = variant.to
        return conflicts

    def candidates(
        self, state: WorldState, step: Step, exp: Expansion, limit: int = 1
    ) -> Iterator[tuple[Step, list[Conflict]]]:
        """``step`` made concrete, each with its conflicts under the spec's rules and the hand's
        (:mod:`dlgp_planner.grasps`), best first. A step whose target is fixed has one candidate; an
        open table target (a place or a pull's end) has up to ``limit``: the optimal placement for
        each grasp option usable at the pick (best first), then, while fewer than ``limit``, the optimum
        of the best option away from those found (a disk of two block sides around each is forbidden):
        the next-best placement regions, solved only when asked for (lazily). One evaluation is one
        search node."""
        exp.nodes += 1
        if step.to is not None or step.kind == "pick":
            yield step, self.conflicts(state, step.action())
            return
        reserved: list[ForbiddenRegion] = []
        if step.kind == "pull":
            pre = [c for c in pull_conflicts(state, step.object, None) if c.kind != "pull_needs_table_target"]
            if state.support[step.object] == TABLE:
                # columns that leave the pull no stop go first, before the hook is fetched (with the
                # hook in the hand it would have to go back before they can be moved: the search loops)
                pre = pull_stop_conflicts(state, step.object) + pre
            if self.hand:
                # the hand's sweep first: its columns are cleared before the hook is fetched
                hand = pull_hand_conflicts(state, step.object)
                pre = hand + pre if any(c.kind == "pull_hand_sweep_blocked" for c in hand) else pre or hand
            if pre and self.hand and all(c.kind == "not_holding_tool" for c in pre):
                # fetch the hook only for a pull that will have a stop once it is in the hand (the
                # same placement problems as then): else the search fetches it, finds no stop and puts
                # it back, and meets the state it left (Tower-Tool-8 seed 84: a future grasp's arm
                # footprint covered the whole pull line)
                tool = state.problem.tool
                assert tool is not None
                with_hook = state.apply(Action("pick", tool.name))
                stops = self._pull_problems(with_hook, step)
                results = [self.solve_placement(prob) for _, prob in stops]
                exp.placements += results
                if not any(r.ok for r in results):
                    detail = f"pull {step.object}: no stop once the hook is in the hand"
                    yield (
                        step,
                        self._stop_blockers(with_hook, step.object, stops, exp)
                        or [Conflict("no_placement", step.object, detail=detail)],
                    )
                    return
            if pre:
                yield step, pre
                return
            problems = self._pull_problems(state, step)
        else:
            pre = pick_conflicts(state, step.object) if step.kind == "move" else []
            if step.kind == "place" and state.held != step.object:
                pre = [Conflict("not_held", step.object, state.held)]
            if not pre and step.kind == "move" and self.hand:
                pre = grasp_conflicts(state, Action("pick", step.object))
            if pre:
                yield step, pre
                return
            anchors = [state.xy(step.object)]
            if step.next_xy is not None:
                anchors.append(step.next_xy)
            reserved += self._reserved(state, step.object)
            if step.keep_free is not None and state.is_block(step.object):
                a = geo.keepout_half_side(state.problem.size, state.problem.clearance) + geo.PLANNER_MARGIN
                reserved.append(
                    ForbiddenRegion.square("keep free", step.keep_free, state.yaw(step.object), a)
                )
            if step.keep_grasps and state.is_block(step.object):
                reserved += grasp_keep_regions(state, step.object, step.keep_grasps)
            if step.out_of_shadow:
                reserved += shadow_regions(state, step.object)
            base = table_placement_problem(
                state, step.object, anchors, reserved=reserved, resting_hook=self.hand
            )
            options: list[int] | None = None
            if not self.hand:
                problems = [(None, base)]
            else:
                if step.kind == "move":
                    checks = option_checks(state, step.object, None, pick_options(state, step.object))
                    options = [c.option for c in checks if c.usable]
                problems = placement_options(state, step.object, base, options)
        found: list[tuple[float, PlacementProblem, PlacementResult]] = []
        status = "infeasible"
        for _, prob in problems:
            result = self.solve_placement(prob)
            exp.placements.append(result)
            status = result.status
            if result.ok:
                found.append((result.cost, prob, result))
        found.sort(key=lambda item: item[0])
        park = limit > 1 and step.kind != "pull"  # other columns too, after the table (lazily)
        if not found:
            label = problems[0][1].label if problems else step.object
            blocked = self._stop_blockers(state, step.object, problems, exp) if step.kind == "pull" else []
            yield step, blocked or [Conflict("no_placement", step.object, detail=f"{label}: {status}")]
            for variant in self._column_variants(state, step, reserved) if park else []:
                yield variant, self.conflicts(state, variant.action())
            return
        for k in range(max(1, limit)):
            if k == len(found):
                # the next-best placement region: the best option's optimum away from those found
                _, best_prob, _ = found[0]
                away = [
                    ForbiddenRegion.from_polygon(
                        "elsewhere", pg.circumscribed_polygon(r.u, 2.0 * state.problem.size, 8)
                    )
                    for _, _, r in found
                    if r.u is not None
                ]
                prob = replace(best_prob, forbidden=best_prob.forbidden + away, _halfplanes=None)
                result = self.solve_placement(prob)
                exp.placements.append(result)
                if not result.ok:
                    break
                found.append((result.cost, prob, result))
            u = found[k][2].u
            assert u is not None
            variant = replace(step, to=TableTarget((float(u[0]), float(u[1]), state.yaw(step.object))))
            yield variant, self.conflicts(state, variant.action())
        for variant in self._column_variants(state, step, reserved) if park else []:
            yield variant, self.conflicts(state, variant.action())

    def _stop_blockers(
        self,
        state: WorldState,
        obj: str,
        problems: list[tuple[int | None, PlacementProblem]],
        exp: Expansion,
    ) -> list[Conflict]:
        """Under the hand's rules, for a pull of ``obj`` in ``state`` whose stop ``problems`` are all
        infeasible: the columns whose hand regions there (``hand(X)``, ``arm(X)``: the hand at the stop
        would touch column X, or the arm pass over it, :func:`~dlgp_planner.hand_regions.release_regions`)
        alone leave no stop, each as a ``pull_stop_hand_blocked`` conflict (move X's top), in the order
        the regions come; failing those, the nearest columns where the hand's and the hook's sweep
        ends before every stop (:meth:`_sweep_end_blocker`), if the pull has a stop once the sweep may
        go on past them. Empty when no column is to blame so (or the spec's rules):
        the pull is then a dead end. Tower-Tool-8 seed 84: the tall column of E and F stood where
        the arm would pass to take H at any stop of H's pull; outside Tower-Tool-8 seed 58: the sweep
        of A's pull met E after 0.12 m, where every stop left lay in the tower base's keep-out."""
        if not self.hand:
            return []
        columns: list[str] = []
        for _, prob in problems:
            for r in prob.forbidden:
                if r.name.startswith(("hand(", "arm(")) and r.name.endswith(")"):
                    column = r.name[r.name.index("(") + 1 : -1]
                    if column not in columns:
                        columns.append(column)
        out = []
        for column in columns:
            names = (f"hand({column})", f"arm({column})")
            for _, prob in problems:
                keep = [r for r in prob.forbidden if r.name not in names]
                if len(keep) == len(prob.forbidden):
                    continue
                result = self.solve_placement(replace(prob, forbidden=keep, _halfplanes=None))
                exp.placements.append(result)
                if result.ok:
                    out.append(Conflict("pull_stop_hand_blocked", obj, column, "the hand at every stop"))
                    break
        return out or self._sweep_end_blocker(state, obj, problems, exp)

    def _sweep_end_blocker(
        self,
        state: WorldState,
        obj: str,
        problems: list[tuple[int | None, PlacementProblem]],
        exp: Expansion,
    ) -> list[Conflict]:
        """The columns at which the sweep of ``obj``'s pull ends (a stop beyond one is refused), nearest
        first, as ``pull_stop_hand_blocked`` conflicts: the fewest nearest ones whose removal lets the
        pull's line reach on to a stop of the ``problems`` (up to the next column, a fixture, or where
        the hand can follow). Empty if even with all of them gone there is none."""
        p = state.problem
        if p.tool is None or not problems:
            return []
        sweep = pull_sweep(state, obj)
        ends = sorted((s, c) for c, s in sweep.reached_at(state, obj).items() if s > 0.0)
        if not ends:
            return []
        r0 = geo.radius(state.xy(obj))
        # the line no further than the spec's own sweep allows (its columns are not the hand's to blame)
        spec_line = pull_placement_problem(state, obj, [state.xy(obj)], resting_hook=True).line
        assert spec_line is not None
        limit = min(r0 - pull_reach(p).r_to_min, spec_line[3], sweep.fixture_stop(state))
        for k in range(1, len(ends) + 1):
            further = (ends[k][0] if k < len(ends) else limit) - geo.PLANNER_MARGIN
            further = min(further, limit - geo.PLANNER_MARGIN)
            for _, prob in problems:
                assert prob.line is not None
                start, direction, s_lo, s_hi = prob.line
                if further <= s_hi + geo.CHECK_TOL:
                    continue
                line = (start, direction, s_lo, further)
                result = self.solve_placement(replace(prob, line=line, _halfplanes=None))
                exp.placements.append(result)
                if result.ok:
                    return [
                        Conflict(
                            "pull_stop_hand_blocked", obj, c, f"the hand's sweep ends at it after {s:.3f} m"
                        )
                        for s, c in ends[:k]
                    ]
        return []

    def _pull_problems(self, state: WorldState, step: Step) -> list[tuple[int | None, PlacementProblem]]:
        """The placement problems of the stop of pull ``step`` in ``state`` (one per grasp option of the
        pulled block under the hand's rules, which keep its later grasps possible)."""
        base = pull_placement_problem(
            state, step.object, self._pull_anchors(state, step), resting_hook=self.hand
        )
        if not self.hand:
            return [(None, base)]
        base = restrict_pull(base, state.problem, state, step.object)
        return placement_options(state, step.object, base, list(AXES), held_yaw=False)

    def _column_variants(self, state: WorldState, step: Step, reserved: list[ForbiddenRegion]) -> list[Step]:
        """``step`` (a block to put somewhere not fixed by the goal) parked on another column instead of
        the table, the last alternatives: on each clear top that is neither part of the tower the goal
        has already built nor inside a region this step must keep free (``reserved``: pull corridors,
        the target to clear, the grasps to keep), nearest to the block first."""
        obj = step.object
        if not state.is_block(obj) or step.fixed_by_goal:
            return []
        goal = state.problem.goal
        built = set(goal.order[: state.settled_tower()]) if isinstance(goal, TowerGoal) else set()
        here = state.xy(obj)
        tops = [
            t
            for t in state.problem.block_names
            if t != obj and t not in built and state.is_clear(t) and state.held != t
        ]
        out = []
        for t in sorted(tops, key=lambda t: float(np.linalg.norm(state.xy(t) - here))):
            point = state.xy(t).reshape(1, 2)
            if reserved and any(float(r.depth(point)[0]) < 0.0 for r in reserved):
                continue
            out.append(replace(step, to=BlockTarget(t)))
        return out

    def conflicts(self, state: WorldState, action: Action) -> list[Conflict]:
        """:func:`rule_conflicts` under this graph's rules, then the look-ahead that keeps the tower from
        obstructing a goal block it still needs (:func:`~dlgp_planner.tower_obstruction.obstruction_conflicts`)."""
        return rule_conflicts(state, action, "panda" if self.hand else "spec") or obstruction_conflicts(
            state, action
        )

    @staticmethod
    def _cleared_sites(
        state: WorldState, step: Step, conflicts: list[Conflict], top: str
    ) -> tuple[GraspSite, ...]:
        """The hand's sites of ``step``'s grasp options that the column under ``top`` is in the way of
        (``hand_blocked``: at the pick, ``target_hand_blocked``: at the place)."""
        base = state.column_base(top)
        sites: list[GraspSite] = []
        lifted: WorldState | None = None
        for c in conflicts:
            if (
                c.blocker is None
                or not state.is_block(c.blocker)
                or state.column_base(c.blocker) != base
                or not c.detail.startswith("option ")
            ):
                continue
            k = int(c.detail.split()[1])
            if c.kind == "hand_blocked":
                sites.append(pick_site(state, step.object, k))
            elif c.kind == "target_hand_blocked" and isinstance(step.to, TableTarget | BlockTarget):
                if lifted is None:
                    lifted = state.apply(Action("pick", step.object))
                sites.append(place_site(lifted, step.object, step.to, k, state.seated_yaw(step.object)))
        return tuple(sites)

    def _pull_anchors(self, state: WorldState, step: Step) -> list[np.ndarray]:
        p = state.problem
        assert p.tool is not None
        holder = np.asarray(p.tool.holder[:2], dtype=float)
        anchors = [state.xy(step.object), holder, holder]
        if step.next_xy is not None:
            anchors.append(step.next_xy)
        return anchors

    def _reserved(self, state: WorldState, obj: str) -> list[ForbiddenRegion]:
        """Regions the goal reserves: corridors of future pulls of goal blocks now out of reach (under
        the panda rules, what the hand and the hook sweep in them too)."""
        p = state.problem
        if p.tool is None:
            return []
        wanted = p.goal.order if isinstance(p.goal, TowerGoal) else (p.goal.block,)
        pending = [
            b
            for b in wanted
            if b != obj and state.support[b] == TABLE and geo.radius(state.xy(b)) > p.r_max + geo.CHECK_TOL
        ]
        out = [pull_corridor(state, b) for b in pending]
        if self.hand and state.is_block(obj):
            height = p.block(obj).height
            for b in pending:
                out += _sweep_regions(state, b, height)
        return out

    # --- sub-goal reasoning ---------------------------------------------------------------------
    def sub_goal(self, state: WorldState, step: Step, conflicts: list[Conflict]) -> Step | str:
        """The first of :meth:`sub_goals`: the paper's single sub-goal."""
        options = self.sub_goals(state, step, conflicts)
        return options if isinstance(options, str) else options[0]

    def sub_goals(self, state: WorldState, step: Step, conflicts: list[Conflict]) -> list[Step] | str:
        """The steps that achieve a sub-goal making ``step`` feasible, the preferred first (the paper's
        choice), or a proof string ("proof: ...") or a dead-end string when no sub-goal can fix the
        conflicts. Alternatives: which of the columns in the way goes first (the tallest first), and
        for the hand, which grasp option to clear (the one with the fewest columns in its way first)."""
        p = state.problem
        here = (
            state.xy(step.object) if not (state.is_tool(step.object) and not state.tool_in_holder) else None
        )
        by_kind: dict[str, list[Conflict]] = {}
        for c in conflicts:
            by_kind.setdefault(c.kind, []).append(c)

        def clear_step(block: str, why: str) -> Step:
            return Step("move", block, None, why, here)

        def clear_steps(blockers: list[str], why: str) -> list[Step]:
            tops: list[str] = []
            for b in blockers:
                top = state.top_of(b)
                if top not in tops:
                    tops.append(top)
            return [clear_step(top, why.format(b=top)) for top in tops]

        for kind in ("too_close", "target_too_close", "pull_too_far", "pull_hand_unreachable"):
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
            return [clear_step(c.blocker, f"clear {c.object}")]
        if "too_far" in by_kind or "target_too_far" in by_kind:
            c = (by_kind.get("too_far") or by_kind["target_too_far"])[0]
            assert c.object is not None
            obj = c.object
            if p.tool is None:
                return f"proof: {obj} is beyond r_max and there is no tool ({c.detail})"
            if geo.radius(state.xy(obj)) > p.r_max + p.tool.hook_reach + geo.CHECK_TOL:
                return f"proof: {obj} is beyond the hook's reach ({c.detail})"
            return [Step("pull", obj, None, f"{obj} into reach", here)]
        if "obstructed" in by_kind or "hand_blocked" in by_kind or "target_hand_blocked" in by_kind:
            base_xy = state.xy(state.column_base(step.object)) if state.is_block(step.object) else np.zeros(2)

            def key(b: str) -> tuple[float, float]:
                return (-state.column_height(b), float(np.linalg.norm(state.xy(b) - base_xy)))

            # the spec's obstructions must all go; then one grasp option's columns, fewest first
            must = sorted({c.blocker for c in by_kind.get("obstructed", []) if c.blocker}, key=key)
            by_option: dict[str, list[str]] = {}
            for c in by_kind.get("hand_blocked", []) + by_kind.get("target_hand_blocked", []):
                if c.blocker:
                    by_option.setdefault(c.detail, []).append(c.blocker)
            order = list(must)
            for blockers in by_option.values():
                for b in sorted(blockers, key=key):
                    if b not in order:
                        order.append(b)
                        break
            for blockers in by_option.values():
                for b in sorted(blockers, key=key):
                    if b not in order:
                        order.append(b)
            steps = clear_steps(order, f"{{b}} out of the way of {step.object}")
            if state.is_block(step.object):
                for s in steps:
                    s.keep_grasps = self._cleared_sites(state, step, conflicts, s.object)
            if p.tool is not None:
                # with the hook, a column can also be pulled apart from its neighbours, last resort
                for b in [*order, step.object]:
                    if state.is_block(b) and state.support.get(b) == TABLE and state.is_clear(b):
                        steps.append(Step("pull", b, None, f"pull {b} apart for {step.object}", here))
            return steps
        if "tower_obstruction" in by_kind:
            # the goal blocks the raised tower would obstruct go first (off the base's keep-out square)
            return [
                clear_step(c.object, f"{c.object} out of the tower's way")
                for c in by_kind["tower_obstruction"]
                if c.object
            ]
        if "tower_shadow" in by_kind:
            # the goal block the grown tower would shadow goes first (out of the finished tower's shadow)
            steps = [
                clear_step(c.object, f"{c.object} out of the tower's shadow")
                for c in by_kind["tower_shadow"]
                if c.object
            ]
            for s in steps:
                s.out_of_shadow = True
            return steps
        if "target_not_clear" in by_kind:
            c = by_kind["target_not_clear"][0]
            assert c.blocker is not None
            return [clear_step(c.blocker, f"clear target {c.object}")]
        if "target_in_keepout" in by_kind:
            blockers = [c.blocker for c in by_kind["target_in_keepout"] if c.blocker]
            steps = clear_steps(blockers, f"{{b}} off the target of {step.object}")
            if isinstance(step.to, TableTarget):
                for s in steps:
                    s.keep_free = np.asarray(step.to.pose[:2], dtype=float)
            return steps
        if "pull_stops_blocked" in by_kind:
            # the columns that leave the pull no stop, the one that takes the most of its stops first
            blockers = [c.blocker for c in by_kind["pull_stops_blocked"] if c.blocker]
            return clear_steps(blockers, f"{{b}} out of the way of every pull of {step.object}")
        if "pull_stop_hand_blocked" in by_kind:
            blockers = [c.blocker for c in by_kind["pull_stop_hand_blocked"] if c.blocker]
            return clear_steps(blockers, f"{{b}} out of the hand's way at the stops of {step.object}")
        if "pull_sweep_blocked" in by_kind or "pull_hand_sweep_blocked" in by_kind:
            swept = by_kind.get("pull_sweep_blocked", []) + by_kind.get("pull_hand_sweep_blocked", [])
            blockers = [c.blocker for c in swept if c.blocker]
            return clear_steps(blockers, f"{{b}} out of the pull corridor of {step.object}")
        if "not_holding_tool" in by_kind:
            assert p.tool is not None
            return [Step("pick", p.tool.name, None, f"hold the tool to pull {step.object}", here)]
        if "hand_not_empty" in by_kind:
            free = self._free_hand(state, f"free the hand for {step.object}", here)
            if state.held is not None and state.is_tool(state.held):
                # one tool episode: the pulls the goal still needs come before the hook goes back
                pulls = [
                    Step("pull", b, None, f"{b} into reach while the hook is in the hand", here)
                    for b in self._pending_pulls(state)
                ]
                return [*pulls, free]
            return [free]
        if "grasp_unreachable" in by_kind and self._regrasp_helps(state, step):
            # the arm reaches the block where it stands, but no option it can take there reaches the
            # target: put it down on the way (another azimuth, all four options free) and take it again
            assert step.to is not None
            target_xy = state.xy(step.to.block) if isinstance(step.to, BlockTarget) else None
            if isinstance(step.to, TableTarget):
                target_xy = np.asarray(step.to.pose[:2], dtype=float)
            return [Step("move", step.object, None, f"{step.object} down to be grasped again", target_xy)]
        return "dead end: " + "; ".join(str(c) for c in conflicts)

    @staticmethod
    def _regrasp_helps(state: WorldState, step: Step) -> bool:
        """Whether ``step`` moves a block to a fixed target whose pick some option reaches where the
        block stands: then only the place is out of reach for the options taken there."""
        if step.kind != "move" or step.to is None or not state.is_block(step.object):
            return False
        if not isinstance(step.to, BlockTarget | TableTarget):
            return False
        max_rel = pick_rel_max(state, step.object)
        return any(
            grasp_reachable(pick_site(state, step.object, k), max_rel)
            for k in pick_options(state, step.object)
        )

    def _pending_pulls(self, state: WorldState) -> list[str]:
        """Goal blocks on the table beyond r_max (a plan must pull them), nearest to the hook's reach first."""
        p = state.problem
        if p.tool is None:
            return []
        wanted = p.goal.order if isinstance(p.goal, TowerGoal) else (p.goal.block,)
        far = [
            b
            for b in wanted
            if state.support.get(b) == TABLE and geo.radius(state.xy(b)) > p.r_max + geo.CHECK_TOL
        ]
        return sorted(far, key=lambda b: geo.radius(state.xy(b)))

    # --- Algorithm 1 ------------------------------------------------------------------------------
    def expand(self, state: WorldState) -> Expansion:
        """B_a, B_g from ``state``: the chain from the goal action down to a feasible action, taking the
        first sub-goal and the best placement at every choice (the paper's greedy Algorithm 1)."""
        exp = Expansion()
        for chain in self.chains(state, exp, branching=1, placements=1):
            exp.steps, exp.feasible = chain, True
            return exp
        return exp

    def chains(
        self, state: WorldState, exp: Expansion, branching: int = 3, placements: int = 3
    ) -> Iterator[list[Step]]:
        """Every skeleton from ``state``'s goal action down to a feasible action, preferred first: a
        depth-first walk of the sub-goal choices (up to ``branching`` sub-goals and ``placements``
        placements at each). Yields nothing when the goal holds. A walk that meets a proof records it
        in ``exp`` (``proved_infeasible``, ``reason``); dead ends are recorded as the reason too."""
        step = self.succ_dagger(state)
        if step is None:
            exp.feasible = True
            yield []
            return
        pending = self._pending_pulls(state) if branching > 1 else []
        # which block to pull when: a pull whose way the goal's fixed target lies in (the tower base
        # in the corridor of the pull, or in what the hand and the hook sweep) goes before the goal's
        # action, since the tower would then stand in the pull's way; the others after it
        first = [b for b in pending if self._target_in_pull_way(state, step, b)]
        for b in first:
            yield from self._pull_first(state, b, exp, branching, placements)
            if exp.proved_infeasible:
                return
        yield from self._walk(state, [step], {_chain_key(step)}, exp, branching, placements)
        for b in pending:
            if exp.proved_infeasible:
                return
            if b not in first:
                yield from self._pull_first(state, b, exp, branching, placements)

    def _pull_first(
        self, state: WorldState, block: str, exp: Expansion, branching: int, placements: int
    ) -> Iterator[list[Step]]:
        pull = Step("pull", block, None, f"{block} into reach first")
        yield from self._walk(state, [pull], {_chain_key(pull)}, exp, branching, placements)

    def _target_in_pull_way(self, state: WorldState, step: Step, block: str) -> bool:
        """Whether ``step`` (a goal action with a fixed table target, or under the hand's rules one that
        stacks a block on the tower) puts its block where a future pull of ``block`` sweeps (the regions
        :meth:`_reserved` keeps for that pull, for the column as tall as the step leaves it).

        The tower's later steps count under the hand's rules because the palm's band of a sweep meets
        only columns taller than its floor: a tower that grows into it blocks the pull although its base
        block did not (Tower-Tool-8 seed 84: C stacked on A took H's pull way, the pull took C off again,
        and the search met the state again, 209 CPU s for a plan)."""
        p = state.problem
        if not state.is_block(step.object):
            return False
        if step.fixed_by_goal and isinstance(step.to, TableTarget):
            xy, top = step.to.pose[:2], p.block(step.object).height
        elif (
            self.hand
            and isinstance(p.goal, TowerGoal)
            and isinstance(step.to, BlockTarget)
            and step.object in p.goal.order
        ):
            xy = tuple(state.xy(step.to.block))
            top = state.top_height(step.to.block) + p.block(step.object).height
        else:
            return False
        point = np.asarray(xy, dtype=float).reshape(1, 2)
        regions = [pull_corridor(state, block)]
        if self.hand:
            regions += _sweep_regions(state, block, top)
        return any(float(r.depth(point)[0]) < 0.0 for r in regions)

    def _walk(
        self,
        state: WorldState,
        chain: list[Step],
        seen: set[tuple[str, str, str]],
        exp: Expansion,
        branching: int,
        placements: int,
    ) -> Iterator[list[Step]]:
        step = chain[-1]
        for variant, conflicts in self.candidates(state, step, exp, placements):
            here = [*chain[:-1], variant]
            if not conflicts:
                yield here
                continue
            subs = self.sub_goals(state, variant, conflicts)
            if isinstance(subs, str):
                if subs.startswith("proof:"):
                    exp.proved_infeasible = True
                    exp.reason = subs
                    return
                exp.reason = exp.reason or subs
                continue
            for sub in subs[:branching]:
                key = _chain_key(sub)
                if key in seen or len(here) >= self.max_depth:
                    exp.reason = exp.reason or f"dead end: sub-goal cycle at {sub}"
                    continue
                yield from self._walk(state, [*here, replace(sub)], seen | {key}, exp, branching, placements)
                if exp.proved_infeasible:
                    return


def _sweep_regions(state: WorldState, block: str, height: float) -> list[ForbiddenRegion]:
    """What a future pull of ``block`` sweeps with the hand and the hook, for a block ``height`` tall
    put down now (:func:`~dlgp_planner.pull_reach.sweep_regions`), as regions to keep out of."""
    return [
        ForbiddenRegion.from_polygon(f"sweep({block})", poly) for poly in sweep_regions(state, block, height)
    ]


def _chain_key(step: Step) -> tuple[str, str, str]:
    """What makes a step of a chain the same as another: kind, object and target (an open target is
    one: a block may be parked on its way to the goal target, but not parked twice)."""
    return (step.kind, step.object, "" if step.to is None else str(step.to))
