"""Plan monitor: keep the current plan while the world agrees with it, advance it when an action is done,
re-plan when an action failed or the world went its own way. Plain Python, no ROS.

A tracked plan is a solved DTS plan a_0..a_{K-1} made from a state s_0 (the perceived state at the
time), its expected states s_k = succ(s_{k-1}, a_{k-1}) and the index ``seq`` of its current action
(:class:`TrackedPlan`). Every cycle, the perceived state is compared with the expected one
(:func:`state_differences`): the same support for every block, the same hand contents and tool place,
every block's centre within ``position`` (2 cm) in xy and its yaw within ``yaw_deg`` (5 deg, modulo a
quarter turn: the blocks are square) of where the plan expects it. With the controller's status
(:class:`~dlgp_planner.controller_status.ControllerStatus`) the verdict (:meth:`PlanMonitor.assess`) is:

- the status says the current action (``plan_id``, ``seq``) is **done**: ADVANCE (``seq + 1``, same
  ``plan_id``) if the world matches s_{seq+1}, else REPLAN;
- it says the current action **failed**: REPLAN;
- it says the current action is **executing** or **paused**: KEEP while the world matches s_seq on
  everything the action does not move (its object, what stands on it, the hand, and the tool for
  tool actions and pulls), else REPLAN (a block moved or fell). The object of a pick or a move may
  move before the hand has it (the controller follows it: its targets are in the object's frame), but
  not to where it cannot be picked: with a ``conflicts`` rule (the planner's rules,
  :func:`~dlgp_planner.task_graph.rule_conflicts`), an object more than ``position`` from s_seq,
  while the hand goes to it (``approach``, ``descend``), that a pick of it has a conflict for in the
  perceived state means REPLAN at once (Tower-Tool-4 s1 of the closed-loop bench: C teleported out of
  reach during its own ``move C`` was followed until the approach stalled 4 s later; a pull is
  needed there);
- otherwise (the controller has not taken the action up yet): KEEP while the world matches s_seq, else
  REPLAN.

**Where the robot's own action put things** (its *landing*): the objects an action moved (see
:func:`moved_by`) end near, not at, where the plan puts them (a pull drags its block up to 2 cm across
its line and turns it by up to ~12 deg, docs/control.md). When the only disagreements are the poses of
the objects the last action done moved, on the supports the plan expects, within ``landing_position``
(5 cm) and ``landing_yaw_deg`` (20 deg) of where the plan put them, the plan is kept (ADVANCE or KEEP,
same ``plan_id``) if its remaining actions, replayed from the state with those objects where they are
seen, have no conflict under the ``conflicts`` rule and reach the goal; the plan's expected states are
then *re-based* on that state (``TrackedPlan.rebased`` counts it), so that later noise is judged
around the landing rather than around the plan's place. Otherwise REPLAN, as before. The landing is
judged when the action is reported done and for as long as the next action has not been done: the
camera often sees a block put down only after the hand has left it, when the monitor has already
advanced on the belief that it lies where the plan put it. Without a ``conflicts`` rule nothing is
re-based.

Perception noise of a few mm and a degree stays far inside the tolerances, so an unchanged world
never flips between equivalent plans: ``plan_id`` changes only on a re-plan.
"""

from __future__ import annotations

import itertools
import math
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum

from dlgp_interfaces.action_status import State
from dlgp_interfaces.actions import Action
from dlgp_interfaces.plan import PlanResult
from dlgp_interfaces.transforms import angle_difference, nearest_equivalent

from dlgp_planner.controller_status import ControllerStatus
from dlgp_planner.feasibility import Conflict, goal_conflicts
from dlgp_planner.state import HAND, TABLE, WorldState

ConflictRule = Callable[[WorldState, Action], list[Conflict]]
"""Why an action cannot be taken in a state (empty: it can)."""

BEFORE_GRASP = ("approach", "descend")
"""The controller's phases of a pick or move in which the hand goes to its object (docs/control.md)."""

QUARTER_TURN = math.pi / 2.0


@dataclass(frozen=True)
class MonitorTolerances:
    """How far the world may be from the plan's expected state and still agree with it."""

    position: float = 0.02
    """Largest xy distance (m) of a block's centre from where the plan expects it."""
    yaw_deg: float = 5.0
    """Largest yaw difference (deg, modulo a quarter turn) of a block from the plan's."""
    landing_position: float = 0.05
    """Largest xy distance (m) from where the plan put them at which the objects of the last action done
    may be found and the plan kept, re-based, if it still holds from there (module docstring)."""
    landing_yaw_deg: float = 20.0
    """... and their largest yaw difference (deg, modulo a quarter turn) from the plan's."""


class Verdict(StrEnum):
    """What the monitor says to do with the current plan."""

    KEEP = "keep"
    ADVANCE = "advance"
    REPLAN = "replan"


@dataclass(frozen=True)
class Assessment:
    """A verdict and why."""

    verdict: Verdict
    reason: str


@dataclass
class TrackedPlan:
    """A solved plan (``result``), its identity, the states it expects (``states[k]`` before action k,
    ``states[K]`` after the last) and the index ``seq`` of its current action."""

    plan_id: str
    result: PlanResult
    states: list[WorldState]
    seq: int = 0
    revision: int = 0
    """How often the plan's later placements were improved (full optimisation) under this plan_id."""
    rebased: int = 0
    """How often the expected states were re-based on where the last action done left its objects."""
    landing: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    """The table blocks the last action done moved (and left on the table) and where the plan put them:
    (x, y, seated yaw) in m and rad; empty before the first action is done."""

    @property
    def actions(self) -> list[Action]:
        return self.result.actions

    @property
    def finished(self) -> bool:
        """Every action is done."""
        return self.seq >= len(self.result.actions)

    @property
    def current(self) -> Action | None:
        """The action to carry out now (None when finished)."""
        return None if self.finished else self.result.actions[self.seq]

    @property
    def expected(self) -> WorldState:
        """The state the plan expects before its current action (after the last when finished)."""
        return self.states[self.seq]


def expected_states(start: WorldState, actions: list[Action]) -> list[WorldState]:
    """The states before each action and after the last (K + 1), from ``start``."""
    states = [start]
    for action in actions:
        states.append(states[-1].apply(action))
    return states


def moved_by(state: WorldState, action: Action) -> set[str]:
    """What ``action`` taken in ``state`` moves: its object, the blocks standing on it, and the tool for
    the tool's own actions and for pulls (the hook is in the hand)."""
    moving = {action.object}
    if state.is_block(action.object) and state.support[action.object] != HAND:
        moving.update(
            state.column(state.column_base(action.object))[_index_in_column(state, action.object) :]
        )
    if action.kind == "pull" and state.problem.tool is not None:
        moving.add(state.problem.tool.name)
    return moving


def _index_in_column(state: WorldState, block: str) -> int:
    return state.column(state.column_base(block)).index(block)


@dataclass(frozen=True)
class Difference:
    """One way the perceived state disagrees with the expected one."""

    name: str
    """The block or tool concerned ("hand" for the hand's contents)."""
    text: str
    pose_only: bool
    """The block is on the support the plan expects; only its xy or yaw is off."""


def differences(
    perceived: WorldState, expected: WorldState, tolerances: MonitorTolerances, ignore: set[str] | None = None
) -> list[Difference]:
    """How ``perceived`` disagrees with ``expected`` beyond ``tolerances`` (empty: they agree); names
    in ``ignore`` (blocks or the tool, and then the hand too) are not compared."""
    skip = ignore or set()
    out: list[Difference] = []
    if not skip and perceived.held != expected.held:
        out.append(
            Difference(
                "hand", f"the hand holds {perceived.held!r}, the plan expects {expected.held!r}", False
            )
        )
    tool = expected.problem.tool
    if tool is not None and tool.name not in skip and perceived.tool_in_holder != expected.tool_in_holder:
        where = "in its holder" if perceived.tool_in_holder else "out of its holder"
        out.append(Difference(tool.name, f"the tool is {where}, the plan expects otherwise", False))
    max_yaw = math.radians(tolerances.yaw_deg)
    for b in expected.problem.block_names:
        if b in skip:
            continue
        got, want = perceived.support[b], expected.support[b]
        if got != want:
            out.append(Difference(b, f"{b!r} is on {got!r}, the plan expects it on {want!r}", False))
            continue
        if want == HAND:
            continue
        dist, turn = _offset(perceived, expected, b)
        if dist > tolerances.position:
            out.append(Difference(b, f"{b!r} is {dist:.3f} m from where the plan expects it", True))
        elif turn > max_yaw:
            out.append(
                Difference(b, f"{b!r} is turned {math.degrees(turn):.1f} deg from the plan's yaw", True)
            )
    return out


def state_differences(
    perceived: WorldState, expected: WorldState, tolerances: MonitorTolerances, ignore: set[str] | None = None
) -> list[str]:
    """The texts of :func:`differences` (empty: the states agree)."""
    return [d.text for d in differences(perceived, expected, tolerances, ignore)]


def _turn(yaw: float, want: float) -> float:
    """How far (rad) a square block at ``yaw`` is turned from ``want``, modulo a quarter turn."""
    return angle_difference(nearest_equivalent(yaw, want, QUARTER_TURN), want)


def _offset(perceived: WorldState, expected: WorldState, block: str) -> tuple[float, float]:
    """xy distance (m) and seated-yaw difference (rad, modulo a quarter turn) of ``block``."""
    (x, y, _), (ex, ey, _) = perceived.pose[block], expected.pose[block]
    return math.hypot(x - ex, y - ey), _turn(perceived.seated_yaw(block), expected.seated_yaw(block))


def _landing(plan: TrackedPlan) -> dict[str, tuple[float, float, float]]:
    """The table blocks the current action moves and leaves on the table, and where the plan puts them
    ((x, y, seated yaw): m, rad)."""
    before, after = plan.states[plan.seq], plan.states[plan.seq + 1]
    current = plan.current
    assert current is not None
    return {
        name: (*after.pose[name][:2], after.seated_yaw(name))
        for name in sorted(moved_by(before, current))
        if after.is_block(name) and after.support[name] == TABLE
    }


def _landed(diffs: list[Difference]) -> str:
    """The reason of a verdict that kept the plan over a landing."""
    return (
        f"{diffs[0].text} where the last action left it, and the rest of the plan holds from there (re-based)"
    )


def default_plan_ids() -> Callable[[], str]:
    """``p-XXXXXX-1``, ``p-XXXXXX-2``, ...: a random prefix per planner, so that a restarted planner never
    reuses an id the controller still reports as done."""
    prefix = uuid.uuid4().hex[:6]
    counter = itertools.count(1)
    return lambda: f"p-{prefix}-{next(counter)}"


@dataclass
class PlanMonitor:
    """Keeps the current plan (``plan``) and judges it against the world (see the module docstring)."""

    tolerances: MonitorTolerances = field(default_factory=MonitorTolerances)
    plan_ids: Callable[[], str] = field(default_factory=default_plan_ids)
    plan: TrackedPlan | None = None
    conflicts: ConflictRule | None = None
    """The rule that judges whether the current pick or move can still be taken when its object has
    moved during it (None: not judged, the object is followed wherever it goes)."""

    def adopt(self, result: PlanResult, start: WorldState) -> TrackedPlan:
        """Make the solved ``result`` (planned from ``start``) the current plan, under a new plan_id."""
        if not result.solved:
            raise ValueError(f"only a solved plan can be followed, not {result.status!r}")
        self.plan = TrackedPlan(self.plan_ids(), result, expected_states(start, result.actions))
        return self.plan

    def drop(self) -> None:
        """No current plan (the next assessment asks for one)."""
        self.plan = None

    def in_progress(self, status: ControllerStatus | None) -> bool:
        """Whether the controller reports the current action as executing or paused."""
        plan = self.plan
        return (
            plan is not None
            and not plan.finished
            and status is not None
            and status.refers_to(plan.plan_id, plan.seq)
            and status.state in (State.EXECUTING, State.PAUSED)
        )

    def assess(self, perceived: WorldState, status: ControllerStatus | None) -> Assessment:
        """The verdict on the current plan given the perceived state and the controller's status. A
        verdict that keeps the plan over a landing re-bases its expected states (module docstring)."""
        plan = self.plan
        if plan is None:
            return Assessment(Verdict.REPLAN, "no plan")
        tol = self.tolerances
        ours = status is not None and not plan.finished and status.refers_to(plan.plan_id, plan.seq)
        if ours and status is not None and status.state == State.FAILED:
            return Assessment(Verdict.REPLAN, f"action {plan.seq} failed: {status.reason}")
        if ours and status is not None and status.state == State.DONE:
            plan.landing = _landing(plan)
            diffs = differences(perceived, plan.states[plan.seq + 1], tol)
            if not diffs:
                return Assessment(Verdict.ADVANCE, f"action {plan.seq} done")
            if self._rebase(perceived, plan, plan.seq + 1, diffs):
                return Assessment(Verdict.ADVANCE, f"action {plan.seq} done, {_landed(diffs)}")
            return Assessment(Verdict.REPLAN, f"action {plan.seq} done, but {diffs[0].text}")
        if self.in_progress(status):
            current = plan.current
            assert current is not None
            diffs = differences(perceived, plan.expected, tol, moved_by(plan.expected, current))
            if diffs and not self._rebase(perceived, plan, plan.seq, diffs):
                return Assessment(
                    Verdict.REPLAN, f"the world changed during action {plan.seq}: {diffs[0].text}"
                )
            moved = self._unpickable_after_moving(perceived, plan, current, status)
            if moved:
                return Assessment(Verdict.REPLAN, f"during action {plan.seq}: {moved}")
            if diffs:
                return Assessment(Verdict.KEEP, f"action {plan.seq} in progress, {_landed(diffs)}")
            return Assessment(Verdict.KEEP, f"action {plan.seq} in progress")
        diffs = differences(perceived, plan.expected, tol)
        if diffs and not self._rebase(perceived, plan, plan.seq, diffs):
            return Assessment(Verdict.REPLAN, f"the world changed: {diffs[0].text}")
        if diffs:
            return Assessment(Verdict.KEEP, _landed(diffs))
        return Assessment(Verdict.KEEP, "the world agrees with the plan")

    def _rebase(self, perceived: WorldState, plan: TrackedPlan, at: int, diffs: list[Difference]) -> bool:
        """Re-base ``plan.states[at:]`` on ``plan.states[at]`` with the columns of ``diffs`` where
        ``perceived`` has them, if every one of ``diffs`` is a pose in the column of a landing block
        that is within the landing tolerances of where the plan put it, and the actions from ``at`` on
        hold from there under :attr:`conflicts` and reach the goal. Whether it did."""
        if self.conflicts is None or not plan.landing or not all(d.pose_only for d in diffs):
            return False
        tol = self.tolerances
        base = plan.states[at]
        bases = {base.column_base(d.name) for d in diffs}
        if not bases <= plan.landing.keys():
            return False
        state = base.copy()
        for name in sorted(bases):
            x, y, yaw = plan.landing[name]
            if base.support[name] != TABLE or perceived.support[name] != TABLE:
                return False
            px, py, _ = perceived.pose[name]
            seated = perceived.seated_yaw(name)
            turn = _turn(seated, yaw)
            if math.hypot(px - x, py - y) > tol.landing_position or turn > math.radians(tol.landing_yaw_deg):
                return False
            for block in base.column(name):
                if perceived.support[block] != base.support[block]:
                    return False
                # where it is seen, its own yaw kept (the rules' yaw, which a table target of it keeps)
                state.pose[block] = (px, py, base.pose[block][2])
            if _turn(seated, base.pose[name][2]) > 1e-9:
                state.turned[name] = seated  # turned on the table: the hand grasps it as seen
            else:
                state.turned.pop(name, None)
        states = [state]
        for action in plan.actions[at:]:
            if self.conflicts(states[-1], action):
                return False
            states.append(states[-1].apply(action))
        if goal_conflicts(states[-1]):
            return False
        plan.states[at:] = states
        plan.rebased += 1
        return True

    def _unpickable_after_moving(
        self, perceived: WorldState, plan: TrackedPlan, current: Action, status: ControllerStatus | None
    ) -> str:
        """Why the object of the current pick or move, which has moved more than ``position`` from where
        the plan had it while the hand goes to it (phases :data:`BEFORE_GRASP`), can no longer be
        picked: the conflicts of a pick of it in the perceived state ("" if it can be, if it did not
        move, once the hand has it, or without a :attr:`conflicts` rule). Only the pick is judged: where
        the object goes is the plan's, and its yaw there follows the grasp (a move's table target keeps
        the yaw the plan saw, which perception noise alone puts 1 mrad off)."""
        name = current.object
        if self.conflicts is None or current.kind not in ("pick", "move") or not perceived.is_block(name):
            return ""
        if status is None or status.phase not in BEFORE_GRASP or perceived.support[name] == HAND:
            return ""
        (x, y, _), (ex, ey, _) = perceived.pose[name], plan.expected.pose[name]
        distance = math.hypot(x - ex, y - ey)
        if distance <= self.tolerances.position:
            return ""
        found = self.conflicts(perceived, Action("pick", name))
        if not found:
            return ""
        return f"{name!r} moved {distance:.3f} m, to where it cannot be picked ({found[0]})"

    def advance(self) -> None:
        """The current action is done: the next one becomes current (same plan_id)."""
        assert self.plan is not None and not self.plan.finished
        self.plan.seq += 1
