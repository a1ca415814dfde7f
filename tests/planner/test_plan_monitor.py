"""The plan monitor's verdicts and tolerances: keep under noise, advance on done, re-plan on failure and
on disagreement, and ignore what the current action moves while it runs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_interfaces.action_status import State
from dlgp_interfaces.actions import TableTarget
from dlgp_planner.controller_status import ControllerStatus
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.feasibility import Conflict
from dlgp_planner.plan_monitor import MonitorTolerances, PlanMonitor, Verdict, moved_by, state_differences
from dlgp_planner.state import WorldState
from dlgp_planner.task_graph import rule_conflicts
from support.problems import problem_of


def followed_fig3() -> tuple[PlanMonitor, WorldState]:
    problem = problem_of("fig3")
    start = WorldState.initial(problem)
    monitor = PlanMonitor(plan_ids=iter(f"p{i}" for i in range(100)).__next__)
    monitor.adopt(dynamic_tree_search(problem, initial=start), start)
    return monitor, start


def shifted(state: WorldState, block: str, dx: float = 0.0, dyaw_deg: float = 0.0) -> WorldState:
    out = state.copy()
    for b in out.column(out.column_base(block)) if out.support[block] == "table" else [block]:
        x, y, yaw = out.pose[b]
        out.pose[b] = (x + dx, y, yaw + math.radians(dyaw_deg))
    return out


def test_differences_respect_the_tolerances_and_quarter_turns() -> None:
    _, start = followed_fig3()
    tol = MonitorTolerances(position=0.02, yaw_deg=5.0)
    assert state_differences(shifted(start, "A", 0.019), start, tol) == []
    assert "'A' is 0.021 m from where the plan expects it" in state_differences(
        shifted(start, "A", 0.021), start, tol
    )
    assert state_differences(shifted(start, "A", dyaw_deg=4.9), start, tol) == []
    assert state_differences(shifted(start, "A", dyaw_deg=90.0 + 4.0), start, tol) == []  # square block
    assert state_differences(shifted(start, "A", dyaw_deg=45.0), start, tol) == [
        "'A' is turned 45.0 deg from the plan's yaw"
    ]
    moved = start.apply(next(a for a in dynamic_tree_search(start.problem).actions if a.object == "B"))
    assert any(
        "'B' is on 'table', the plan expects it on 'C'" in d for d in state_differences(moved, start, tol)
    )


def test_noise_of_a_few_mm_keeps_the_plan_every_time() -> None:
    monitor, start = followed_fig3()
    rng = np.random.default_rng(0)
    verdicts = set()
    for _ in range(500):
        noisy = start.copy()
        for b, (x, y, yaw) in start.pose.items():
            noisy.pose[b] = (
                x + rng.normal(0, 0.003),
                y + rng.normal(0, 0.003),
                yaw + math.radians(rng.normal(0, 1)),
            )
        for b, s in noisy.support.items():  # stacked blocks share their column's xy
            if s not in ("table", "hand"):
                base = noisy.column_base(b)
                noisy.pose[b] = (*noisy.pose[base][:2], noisy.pose[b][2])
        verdicts.add(monitor.assess(noisy, None).verdict)
    assert verdicts == {Verdict.KEEP}


def test_done_advances_only_when_the_world_shows_the_next_state() -> None:
    monitor, start = followed_fig3()
    plan = monitor.plan
    assert plan is not None
    done = ControllerStatus(2.0, State.DONE, plan.plan_id, 0)
    after = plan.states[1]
    assert monitor.assess(after, done).verdict == Verdict.ADVANCE
    not_done = monitor.assess(start, done)
    assert not_done.verdict == Verdict.REPLAN and "action 0 done, but" in not_done.reason
    monitor.advance()
    assert plan.seq == 1 and plan.plan_id == "p0"
    # the old done status (seq 0) is about an action already passed: it does not advance again
    assert monitor.assess(after, done).verdict == Verdict.KEEP


def test_a_failed_action_asks_for_a_new_plan() -> None:
    monitor, start = followed_fig3()
    assert monitor.plan is not None
    failed = ControllerStatus(2.0, State.FAILED, monitor.plan.plan_id, 0, reason="grasp of B missed")
    verdict = monitor.assess(start, failed)
    assert verdict.verdict == Verdict.REPLAN and "grasp of B missed" in verdict.reason
    # a failure of another plan's action is not this plan's
    other = ControllerStatus(2.0, State.FAILED, "someone-else", 0, reason="x")
    assert monitor.assess(start, other).verdict == Verdict.KEEP


def test_while_an_action_runs_its_object_is_free_and_the_rest_is_watched() -> None:
    monitor, start = followed_fig3()
    plan = monitor.plan
    assert plan is not None and plan.current is not None
    obj = plan.current.object
    assert moved_by(start, plan.current) == {obj}
    running = ControllerStatus(1.5, State.EXECUTING, plan.plan_id, 0, holds=obj)
    carried = start.apply(type(plan.current)("pick", obj))
    assert monitor.assess(carried, running).verdict == Verdict.KEEP
    # the same hand contents without the controller saying it runs: the world disagrees
    assert monitor.assess(carried, None).verdict == Verdict.REPLAN
    other = next(b for b in ("A", "B", "C") if b != obj and start.support[b] == "table" and start.is_clear(b))
    pushed = shifted(carried, other, 0.05)
    verdict = monitor.assess(pushed, running)
    assert verdict.verdict == Verdict.REPLAN and f"'{other}'" in verdict.reason


def test_a_new_plan_gets_a_new_plan_id() -> None:
    monitor, start = followed_fig3()
    first = monitor.plan
    assert first is not None
    second = monitor.adopt(dynamic_tree_search(start.problem, initial=start), start)
    assert (first.plan_id, second.plan_id) == ("p0", "p1") and second.seq == 0


def moved_to(state: WorldState, block: str, x: float, y: float) -> WorldState:
    """``state`` with the table column under ``block`` put at (x, y) (m), yaw kept."""
    out = state.copy()
    for b in out.column(out.column_base(block)):
        out.pose[b] = (x, y, out.pose[b][2])
    return out


def test_an_object_that_moves_where_its_own_action_cannot_take_it_asks_for_a_new_plan() -> None:
    """The controller follows the object of a running pick or move; moved out of the arm's reach (a
    pull is needed then), the plan is given up at once, not when the approach stalls."""
    problem = problem_of("tower")
    start = WorldState.initial(problem)
    monitor = PlanMonitor(plan_ids=iter(f"p{i}" for i in range(100)).__next__)
    plan = monitor.adopt(dynamic_tree_search(problem, initial=start), start)
    assert plan.current is not None and plan.current.kind in ("pick", "move")
    obj = plan.current.object
    monitor.conflicts = lambda state, action: rule_conflicts(state, action, "panda")
    running = ControllerStatus(1.5, State.EXECUTING, plan.plan_id, 0, phase="approach")
    assert rule_conflicts(start, plan.current) == []
    x, y, _ = start.pose[obj]
    r = math.hypot(x, y)
    far = moved_to(start, obj, x / r * (start.problem.r_max + 0.1), y / r * (start.problem.r_max + 0.1))
    verdict = monitor.assess(far, running)
    assert verdict.verdict == Verdict.REPLAN and f"{obj!r} moved" in verdict.reason, verdict
    assert "cannot be picked (too_far" in verdict.reason
    # after the release the object stands where the move put it, its yaw a perception-noise 1 mrad
    # off the plan's target: not judged (the check is for the way to the object, not for the place)
    assert plan.current.kind == "move" and isinstance(plan.current.to, TableTarget)
    tx, ty, tyaw = plan.current.to.pose
    placed = moved_to(start, obj, tx, ty)
    placed.pose[obj] = (tx, ty, tyaw + 1e-3)
    releasing = ControllerStatus(1.5, State.EXECUTING, plan.plan_id, 0, phase="release")
    assert monitor.assess(placed, releasing).verdict == Verdict.KEEP
    # moved 4 cm toward the base, still within reach and clear: followed, the plan kept
    near = moved_to(start, obj, x - 0.04 * x / r, y - 0.04 * y / r)
    assert rule_conflicts(near, plan.current) == []
    assert monitor.assess(near, running).verdict == Verdict.KEEP
    # in the hand, or without a rule, the object is not judged
    in_hand = start.apply(type(plan.current)("pick", obj))
    assert monitor.assess(
        in_hand, ControllerStatus(1.5, State.EXECUTING, plan.plan_id, 0, holds=obj)
    ).verdict == (Verdict.KEEP)
    monitor.conflicts = None
    assert monitor.assess(far, running).verdict == Verdict.KEEP


def landing_fig3() -> tuple[PlanMonitor, WorldState]:
    """fig3 followed under the Panda's rules: its action 0 puts B down on the table."""
    monitor, start = followed_fig3()
    monitor.conflicts = lambda state, action: rule_conflicts(state, action, "panda")
    plan = monitor.plan
    assert plan is not None and plan.current is not None and plan.current.object == "B"
    assert isinstance(plan.current.to, TableTarget)
    return monitor, start


def test_a_block_put_down_off_the_plans_place_keeps_the_plan_where_the_rest_holds() -> None:
    """A landing 3 cm off (beyond the 2 cm tolerance, a pull's drag does that) from which every later
    action still holds advances the plan under its plan_id, re-based on where B stands: later noise is
    judged around the landing, not around the plan's place."""
    monitor, _ = landing_fig3()
    plan = monitor.plan
    assert plan is not None
    done = ControllerStatus(2.0, State.DONE, plan.plan_id, 0)
    landed = shifted(plan.states[1], "B", 0.03)
    verdict = monitor.assess(landed, done)
    assert verdict.verdict == Verdict.ADVANCE and "re-based" in verdict.reason, verdict
    assert plan.rebased == 1 and plan.states[1].pose["B"] == landed.pose["B"]
    assert plan.states[2].pose["B"] == landed.pose["B"]  # the later states follow (B is moved at 2)
    monitor.advance()
    assert monitor.assess(shifted(landed, "B", 0.004), None).verdict == Verdict.KEEP
    assert plan.plan_id == "p0" and plan.seq == 1


def test_a_landing_seen_after_the_belief_is_judged_then() -> None:
    """The monitor advanced on the belief that B lies where the plan put it (the camera saw it only once
    the hand had gone); B's first true pose, 2.5 cm off, re-bases the plan, also while the next action
    runs; a block the last action did not move, as far off, asks for a new plan."""
    monitor, _ = landing_fig3()
    plan = monitor.plan
    assert plan is not None
    assert monitor.assess(plan.states[1], ControllerStatus(2.0, State.DONE, plan.plan_id, 0)).verdict == (
        Verdict.ADVANCE
    )
    monitor.advance()
    running = ControllerStatus(2.5, State.EXECUTING, plan.plan_id, 1, phase="approach")
    seen = shifted(plan.states[1], "B", -0.025)
    verdict = monitor.assess(seen, running)
    assert verdict.verdict == Verdict.KEEP and "re-based" in verdict.reason, verdict
    assert plan.rebased == 1
    other = next(
        b for b in ("A", "C") if b != plan.actions[1].object and plan.states[1].support[b] == "table"
    )
    pushed = shifted(seen, other, 0.025)
    assert monitor.assess(pushed, running).verdict == Verdict.REPLAN


def test_a_landing_too_far_or_from_which_the_plan_fails_asks_for_a_new_plan() -> None:
    monitor, _ = landing_fig3()
    plan = monitor.plan
    assert plan is not None
    done = ControllerStatus(2.0, State.DONE, plan.plan_id, 0)
    far = monitor.assess(shifted(plan.states[1], "B", 0.06), done)  # beyond the 5 cm landing tolerance
    assert far.verdict == Verdict.REPLAN and "0.060 m" in far.reason
    monitor.conflicts = lambda state, action: [Conflict("blocked", action.object)]
    assert monitor.assess(shifted(plan.states[1], "B", 0.03), done).verdict == Verdict.REPLAN
    monitor.conflicts = None  # without a rule nothing is re-based
    assert monitor.assess(shifted(plan.states[1], "B", 0.03), done).verdict == Verdict.REPLAN
    assert plan.rebased == 0


def test_the_tower_base_put_down_off_the_base_is_never_re_based() -> None:
    """The rest of the plan holds from there, but the goal does not: a new plan moves the base."""
    problem = problem_of("tower")
    start = WorldState.initial(problem)
    monitor = PlanMonitor(plan_ids=iter(f"p{i}" for i in range(100)).__next__)
    monitor.conflicts = lambda state, action: rule_conflicts(state, action, "panda")
    plan = monitor.adopt(dynamic_tree_search(problem, initial=start, rules="panda"), start)
    assert plan.current is not None and plan.current.object == problem.goal.order[0]  # type: ignore[union-attr]
    done = ControllerStatus(2.0, State.DONE, plan.plan_id, 0)
    verdict = monitor.assess(shifted(plan.states[1], plan.current.object, 0.025), done)
    assert verdict.verdict == Verdict.REPLAN and plan.rebased == 0


def test_a_landing_turned_keeps_the_blocks_own_yaw_and_is_grasped_as_seen() -> None:
    """A pull turns its block: re-based, the block keeps its own yaw (the rules' yaw, which a later table
    target of it must keep) and is turned where it is seen (its seated yaw, the one the hand grasps)."""
    monitor, _ = landing_fig3()
    plan = monitor.plan
    assert plan is not None
    own = plan.states[1].pose["B"][2]
    landed = shifted(plan.states[1], "B", 0.025, dyaw_deg=8.0)
    verdict = monitor.assess(landed, ControllerStatus(2.0, State.DONE, plan.plan_id, 0))
    assert verdict.verdict == Verdict.ADVANCE, verdict
    rebased = plan.states[1]
    assert rebased.pose["B"][:2] == landed.pose["B"][:2] and rebased.pose["B"][2] == own
    assert rebased.seated_yaw("B") == pytest.approx(own + math.radians(8.0))
