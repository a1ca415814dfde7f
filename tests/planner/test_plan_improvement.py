"""The full optimisation behind the closed loop: a better plan's later placements are adopted under the
same plan_id, never the current action's, never a different skeleton, never when the world disagrees."""

from __future__ import annotations

from dataclasses import replace

from dlgp_bench.planner.scripted_world import ScriptedWorld, run
from dlgp_interfaces.action_status import State
from dlgp_interfaces.actions import Action, TableTarget
from dlgp_planner.closed_loop import ClosedLoopPlanner
from dlgp_planner.controller_status import ControllerStatus
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.feasibility import goal_conflicts
from dlgp_planner.grasps import hand_violations
from dlgp_planner.plan_improvement import PlanImprover, adopt_improvement, merge_improvement, problem_at
from dlgp_planner.plan_monitor import PlanMonitor, Verdict
from dlgp_planner.state import WorldState
from dlgp_planner.task_graph import rule_conflicts
from dlgp_planner.validate import validate_plan
from support.problems import problem_of


def test_problem_at_a_state_starts_in_that_state_and_refuses_a_held_block() -> None:
    problem = problem_of("fig3")
    start = WorldState.initial(problem)
    moved = start.apply(dynamic_tree_search(problem).actions[0])
    again = WorldState.initial(problem_at(moved))  # type: ignore[arg-type]
    assert again.support == moved.support and again.pose == moved.pose
    assert problem_at(start.apply(Action("pick", "A"))) is None


def test_later_placements_are_adopted_under_the_same_plan_id_and_the_goal_is_reached() -> None:
    problem = problem_of("tower")
    loop = ClosedLoopPlanner(problem, improver=PlanImprover(time_limit=20.0))
    world = ScriptedWorld(problem, cycles_per_action=5)
    first = run(loop, world, 1)[0]
    plan = loop.monitor.plan
    assert plan is not None and first.action is not None
    dts_actions, dts_length = list(plan.actions), plan.result.ee_displacement
    assert dts_length is not None
    assert loop.improver is not None
    loop.improver.close(timeout=60.0)  # let the background job finish
    out = run(loop, world, 1, t0=1.1)[0]
    assert loop.improvements == 1 and plan.revision == 1 and out.plan["revision"] == 1
    assert out.plan["plan_id"] == first.plan["plan_id"]
    assert plan.actions[: plan.seq + 1] == dts_actions[: plan.seq + 1]  # the started action is unchanged
    assert plan.actions != dts_actions
    assert plan.result.ee_displacement is not None and plan.result.ee_displacement < dts_length - 1e-6
    assert out.plan["planner"] == "dts+full-opt" and out.plan["full_optimization"]["status"] != "kept_dts"
    start = plan.states[0]
    assert validate_plan(problem, plan.actions, initial=start).ok
    assert not hand_violations(start, plan.actions)
    rest = run(loop, world, 300, t0=2.0)
    assert not goal_conflicts(world.state)
    assert {o.plan["plan_id"] for o in rest} == {first.plan["plan_id"]}


def test_a_different_skeleton_or_an_invalid_placement_is_refused() -> None:
    problem = problem_of("fig3")
    start = WorldState.initial(problem)
    monitor = PlanMonitor()
    plan = monitor.adopt(dynamic_tree_search(problem, initial=start), start)
    actions = list(plan.actions)
    assert merge_improvement(plan, actions[::-1]) is None  # another skeleton
    assert merge_improvement(plan, actions) is None  # nothing new
    i = next(k for k, a in enumerate(actions) if k > plan.seq and isinstance(a.to, TableTarget))
    bad = list(actions)
    target = bad[i].to
    assert isinstance(target, TableTarget)
    bad[i] = replace(bad[i], to=TableTarget((5.0, 5.0, target.pose[2])))  # off the table
    assert merge_improvement(plan, bad) is None


def test_an_improvement_keeps_the_states_re_based_on_a_landing() -> None:
    """After the monitor re-based the plan on where action 0 left B (3 cm off), placements are judged
    and replayed from that state, not from the plan's start: B stays where it was seen."""
    problem = problem_of("fig3")
    start = WorldState.initial(problem)
    monitor = PlanMonitor(conflicts=lambda state, action: rule_conflicts(state, action, "panda"))
    plan = monitor.adopt(dynamic_tree_search(problem, initial=start, rules="panda"), start)
    landed = plan.states[1].copy()
    x, y, yaw = landed.pose["B"]
    landed.pose["B"] = (x + 0.03, y, yaw)
    assert (
        monitor.assess(landed, ControllerStatus(2.0, State.DONE, plan.plan_id, 0)).verdict == Verdict.ADVANCE
    )
    monitor.advance()
    assert plan.rebased == 1
    adopt_improvement(plan, list(plan.actions), {})
    assert plan.states[1].pose["B"] == landed.pose["B"] and plan.states[0] is start
    assert merge_improvement(plan, list(plan.actions)) is None  # nothing new, judged from the landing
