"""The planner's closed loop against a scripted world and controller: it reaches the goal, keeps its
plan_id under perception noise (no flip-flops), re-plans within two cycles when a block is moved or an
action fails, holds back actions when no state can be built, and resumes by itself."""

from __future__ import annotations

import itertools
from dataclasses import replace

import pytest
from dlgp_bench.planner.scripted_world import DT, ScriptedWorld, plan_ids, run
from dlgp_interfaces.action_status import State
from dlgp_interfaces.block_poses import BlockPose
from dlgp_interfaces.documents import check_schema
from dlgp_planner.closed_loop import ClosedLoopPlanner, CycleOutput, LoopConfig
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.feasibility import goal_conflicts
from dlgp_planner.perceived_state import perceive_state, poses_of_state
from dlgp_planner.plan_monitor import TrackedPlan
from dlgp_planner.validate import validate_plan
from support.problems import problem_of


@pytest.mark.parametrize("family", ["fig3", "tower", "tower_tool"])
def test_the_loop_reaches_the_goal_with_one_plan_and_advances_seq(family: str) -> None:
    problem = problem_of(family)
    loop = ClosedLoopPlanner(problem)
    world = ScriptedWorld(problem)
    outputs = run(loop, world, 200)
    assert not goal_conflicts(world.state)
    assert len(plan_ids(outputs)) == 1  # never re-planned: every action went as planned
    plan = outputs[0].plan
    assert plan["status"] == "solved" and world.done_actions == [a for a in loop.monitor.plan.actions]  # type: ignore[union-attr]
    seqs = [o.plan["seq"] for o in outputs]
    assert seqs == sorted(seqs) and seqs[-1] == plan["makespan"]
    assert outputs[-1].action is None and outputs[-1].plan["status"] == "solved"
    for out in outputs:
        check_schema(out.plan, "plan")
        if out.action is not None:
            check_schema(out.action.to_dict(), "action")
            assert out.action.seq == out.plan["seq"] and out.action.plan_id == out.plan["plan_id"]


def test_the_first_plan_is_dts_on_the_perceived_state_and_validates_from_it() -> None:
    problem = problem_of("fig3")
    world = ScriptedWorld(problem, noise_m=0.002, noise_deg=0.5, seed=3)
    loop = ClosedLoopPlanner(problem)
    poses = world.poses(1.0)
    loop.update_poses(poses.values())
    out = loop.cycle(1.0)
    state = perceive_state(problem, poses, 1.0).state
    assert state is not None
    dts = dynamic_tree_search(problem, initial=state)
    assert out.action is not None and out.action.action == dts.actions[0]
    report = validate_plan(problem, loop.monitor.plan.actions, initial=state)  # type: ignore[union-attr]
    assert report.ok, report.errors


@pytest.mark.parametrize("family", ["fig3", "tower"])
def test_perception_noise_never_flips_the_plan(family: str) -> None:
    """3 mm and 1 deg of noise on every pose, every cycle: one plan_id from start to goal."""
    problem = problem_of(family)
    loop = ClosedLoopPlanner(problem)
    world = ScriptedWorld(problem, noise_m=0.003, noise_deg=1.0, seed=7)
    outputs = run(loop, world, 250)
    assert not goal_conflicts(world.state)
    assert len(plan_ids(outputs)) == 1, [o.reason for o in outputs if o.verdict == "replan"]
    assert loop.replans == 1
    # and the still world, seen for a long time after the goal: not one re-plan
    more = run(loop, world, 100, t0=100.0)
    assert all(o.verdict == "keep" for o in more) and loop.replans == 1


def test_a_teleported_block_gives_a_new_plan_id_within_two_cycles() -> None:
    problem = problem_of("fig3")
    loop = ClosedLoopPlanner(problem)
    world = ScriptedWorld(problem, cycles_per_action=5, noise_m=0.002, seed=1)
    first = run(loop, world, 3)
    pid = first[-1].plan["plan_id"]
    assert world.state_name == State.EXECUTING and world.command is not None
    moving = world.command.action.object
    still = next(
        b
        for b in ("A", "B", "C")
        if b != moving and world.state.support[b] == "table" and world.state.is_clear(b)
    )
    x, y, _ = world.state.pose[still]
    world.teleport(still, x, y + 0.08)
    after = run(loop, world, 2, t0=2.0)
    assert any(o.plan["plan_id"] != pid for o in after), [o.reason for o in after]
    replan = next(o for o in after if o.verdict == "replan")
    assert f"'{still}'" in replan.reason and "changed" in replan.reason
    rest = run(loop, world, 300, t0=3.0)
    assert not goal_conflicts(world.state)
    assert rest[-1].plan["status"] == "solved"


def test_a_block_moved_by_2_mm_is_not_a_disturbance_but_3_cm_is() -> None:
    problem = problem_of("fig3")
    loop = ClosedLoopPlanner(problem)
    world = ScriptedWorld(problem, cycles_per_action=1000)  # the first action never ends
    run(loop, world, 2)
    pid = loop.monitor.plan.plan_id  # type: ignore[union-attr]
    world.teleport("A", world.state.pose["A"][0] + 0.002, world.state.pose["A"][1])
    assert all(o.verdict == "keep" for o in run(loop, world, 5, t0=2.0))
    assert loop.monitor.plan.plan_id == pid  # type: ignore[union-attr]
    world.teleport("A", world.state.pose["A"][0] + 0.03, world.state.pose["A"][1])
    out = run(loop, world, 1, t0=3.0)[0]
    assert out.verdict == "replan" and out.plan["plan_id"] != pid


def test_a_failed_action_is_planned_again_under_a_new_plan_id() -> None:
    problem = problem_of("fig3")
    loop = ClosedLoopPlanner(problem)
    world = ScriptedWorld(problem)
    world.fail_next = True
    outputs = run(loop, world, 120)
    replans = [o for o in outputs if o.verdict == "replan"]
    waits = [o for o in outputs if o.verdict == "wait"]
    assert len(replans) == 2 and "action 0 failed: scripted failure" in waits[0].reason
    assert "failed 1 time(s) in a row" in waits[0].reason and waits[0].action is None
    assert len(plan_ids(outputs)) == 2
    assert not goal_conflicts(world.state)


def test_an_action_that_keeps_failing_is_sent_again_after_a_growing_wait() -> None:
    """A controller that refuses an action at once is not sent it again at every cycle: the loop waits
    1, 2, 4 s (of sim time) before the next try, sends nothing meanwhile, and goes on once it works."""
    problem = problem_of("fig3")
    loop = ClosedLoopPlanner(problem)
    world = ScriptedWorld(problem)
    failures = {"left": 3}

    def fail_while_left(i: int) -> None:
        if failures["left"] and world.command is not None and not world.fail_next:
            world.fail_next = True
            failures["left"] -= 1

    outputs = run(loop, world, 200, before=fail_while_left)
    sent = [k for k, o in enumerate(outputs) if o.action is not None]
    starts = [k for k in sent if k == 0 or outputs[k - 1].action is None]
    gaps = [(b - a) * 0.1 for a, b in itertools.pairwise(starts)]
    # each try lasts 3 cycles (the scripted action), then the wait: 1, 2, 4 s
    assert gaps == pytest.approx([0.3 + 1.0, 0.3 + 2.0, 0.3 + 4.0], abs=0.15)
    assert len(plan_ids(outputs)) == 4  # the first plan and one per try after a failure, not one per cycle
    assert not goal_conflicts(world.state)


def test_a_clock_that_went_back_does_not_stretch_the_wait_after_a_failure() -> None:
    """A failure under a clock 1000 s ahead (a hostile /clock) would hold the action back until then: a
    wait longer than the longest back-off is taken for a clock that went back, and not waited."""
    problem = problem_of("fig3")
    loop = ClosedLoopPlanner(problem)
    world = ScriptedWorld(problem)
    world.fail_next = True
    ahead = run(loop, world, 8, t0=1000.0)
    assert any("failed 1 time(s) in a row" in o.reason for o in ahead if o.verdict == "wait")
    back = run(loop, world, 4, t0=1.0)
    assert back[0].verdict == "wait" and "no world state" in back[0].reason  # inputs from "the future"
    assert any(o.action is not None for o in back[1:]), [(o.verdict, o.reason) for o in back]


def test_without_a_world_state_no_action_is_sent_and_the_loop_resumes_by_itself() -> None:
    problem = problem_of("fig3")
    loop = ClosedLoopPlanner(problem)
    world = ScriptedWorld(problem)
    first = run(loop, world, 1)[0]
    assert first.action is not None
    pid = first.plan["plan_id"]
    # no poses for a while (perception stopped): stale after 0.5 s; the first action, done meanwhile
    # by the scripted controller, cannot be judged: wait, send nothing
    outputs = []
    for i in range(12):
        now = 1.1 + i * DT
        loop.update_status(world.status(now))
        out = loop.cycle(now)
        world.receive(out.action)
        world.step()
        outputs.append(out)
    waiting = [o for o in outputs if o.verdict == "wait"]
    assert waiting and all(o.action is None for o in waiting)
    assert (
        waiting[-1].plan["status"] == "exhausted" and "no world state: pose of" in waiting[-1].plan["reason"]
    )
    check_schema(waiting[-1].plan, "plan")
    resumed = run(loop, world, 100, t0=3.0)
    assert resumed[0].plan["plan_id"] == pid  # the plan is taken up again, unchanged
    assert not goal_conflicts(world.state)


def test_an_unreachable_goal_says_why_sends_nothing_and_plans_when_the_world_allows() -> None:
    problem = problem_of("fig3")
    world = ScriptedWorld(problem)
    loop = ClosedLoopPlanner(problem)
    x, y, _ = world.state.pose["A"]
    world.teleport("A", 0.95, 0.0)  # beyond every reach: infeasible, with a proof
    outputs = run(loop, world, 3)
    assert all(o.action is None for o in outputs)
    assert outputs[-1].plan["status"] == "infeasible" and outputs[-1].plan["reason"]
    assert outputs[-1].plan["plan_id"] is None
    world.teleport("A", x, y)
    resumed = run(loop, world, 100, t0=2.0)
    assert resumed[0].action is not None
    assert not goal_conflicts(world.state)


def test_the_goal_state_is_solved_with_no_actions() -> None:
    problem = problem_of("fig3")
    world = ScriptedWorld(problem)
    loop = ClosedLoopPlanner(problem)
    run(loop, world, 200)
    again = ClosedLoopPlanner(problem)  # a planner started on the finished tower
    out = run(again, world, 1, t0=50.0)[0]
    assert out.plan["status"] == "solved" and out.plan["actions"] == [] and out.action is None


def test_poses_of_unknown_names_are_ignored_with_a_reason() -> None:
    problem = problem_of("fig3")
    loop = ClosedLoopPlanner(problem)
    bogus = BlockPose("Z", 9, (0.5, 0.0, 0.025), (0.0, 0.0, 0.0, 1.0), (0.05, 0.05, 0.05), 1.0)
    assert loop.update_poses([bogus]) == ["unknown object 'Z'"]
    assert "Z" not in loop.poses


def test_an_input_stamped_far_ahead_of_the_clock_is_refused_and_cannot_hide_the_true_ones() -> None:
    """One pose or status stamped 63 years ahead, kept as "the newest", would hide every true one after
    it: refused when it comes with the clock known, dropped at the next cycle when it came before."""
    problem = problem_of("fig3")
    world = ScriptedWorld(problem)
    loop = ClosedLoopPlanner(problem)
    loop.update_poses(world.poses(1.0).values(), 1.0)
    loop.update_status(world.status(1.0), 1.0)
    true_a = loop.poses["A"]
    future = replace(true_a, position=(0.3, 0.3, 0.025), stamp=2.0e9)
    (reason,) = loop.update_poses([future], 1.5)
    assert reason == "pose of 'A' stamped 2000000000 s, 2e+09 s ahead of the clock"
    assert loop.poses["A"] == true_a
    assert loop.update_poses([replace(true_a, stamp=2.4)], 1.5) == []  # within the lead: taken
    refused = loop.update_status(replace(world.status(1.0), stamp=1e308), 1.5)
    assert refused == "status stamped 1e+308 s, 1e+308 s ahead of the clock"
    assert loop.status is not None and loop.status.stamp == 1.0
    # with the clock unknown (0: no /clock yet) it is taken, and dropped at the first cycle
    loop.update_poses([future], 0.0)
    loop.update_status(replace(world.status(1.0), stamp=2.0e9), None)
    assert loop.poses["A"].stamp == 2.0e9 and loop.status.stamp == 2.0e9
    loop.cycle(3.0)
    assert "A" not in loop.poses and loop.status is None
    loop.update_poses(world.poses(3.1).values(), 3.1)  # the true ones are taken again
    assert loop.poses["A"].position == true_a.position


def test_input_ages_are_those_of_the_newest_stamps() -> None:
    problem = problem_of("fig3")
    world = ScriptedWorld(problem)
    loop = ClosedLoopPlanner(problem)
    assert loop.input_ages(5.0) == (None, None)
    poses = world.poses(2.0)
    loop.update_poses([replace(poses["A"], stamp=1.5), replace(poses["B"], stamp=2.0)])
    loop.update_status(replace(world.status(1.0), stamp=1.0))
    assert loop.input_ages(5.0) == (3.0, 4.0)


def test_the_cycle_time_is_measured_and_published() -> None:
    problem = problem_of("tower")
    loop = ClosedLoopPlanner(problem)
    outputs = run(loop, ScriptedWorld(problem), 30)
    cycle = outputs[-1].plan["cycle"]
    assert cycle["count"] == 30 and 0.0 < cycle["p50_ms"] <= cycle["p95_ms"]
    assert (
        outputs[0].plan["cycle"]["last_ms"] >= outputs[1].plan["cycle"]["last_ms"]
    )  # the first one searched
    assert outputs[-1].plan["poses"] == {
        "stale": [],
        "unseen": [],
        "shadowed": [],
    }  # the scripted camera sees every block


def test_the_plan_document_names_the_blocks_whose_poses_went_stale() -> None:
    problem = problem_of("tower")
    loop = ClosedLoopPlanner(problem)
    world = ScriptedWorld(problem)
    run(loop, world, 3)  # sim time 1.0 .. 1.2 s
    now = 3.0
    poses = world.poses(now)
    name = max(poses, key=lambda b: poses[b].position[2])  # the top of a stack: the camera sees it
    loop.update_poses([p for b, p in poses.items() if b != name])  # name not seen since 1.2 s
    out = loop.cycle(now)
    assert out.plan["poses"]["stale"] == [name] and out.plan["poses"]["unseen"] in ([name], [])
    assert out.plan["poses"]["unseen"] + out.plan["poses"]["shadowed"] == [name]  # seen or under the arm


def _fig3_after_one_cycle() -> tuple[ClosedLoopPlanner, ScriptedWorld, TrackedPlan]:
    """fig3's loop and scripted world after one cycle, and the plan it made."""
    problem = problem_of("fig3")
    loop = ClosedLoopPlanner(problem)
    world = ScriptedWorld(problem)
    run(loop, world, 1)
    plan = loop.monitor.plan
    assert plan is not None
    return loop, world, plan


def _carry_out_unseen(
    loop: ClosedLoopPlanner, world: ScriptedWorld, obj: str, frozen: dict[str, BlockPose]
) -> CycleOutput:
    """Three cycles in which the plan's first action runs and is done with the hand hovering over
    where it puts ``obj`` (0.2 m up), the camera seeing ``obj`` only as in ``frozen``; the last output."""
    plan = loop.monitor.plan
    assert plan is not None
    for i in range(1, 4):
        now = 1.0 + i * DT
        poses = world.poses(now)
        poses[obj] = frozen[obj]
        loop.update_poses(poses.values())
        x, y, _ = plan.states[1].pose[obj]
        loop.update_status(replace(world.status(now), ee=(x, y, 0.2)))
        out = loop.cycle(now)
        world.receive(out.action)
        world.step()
    return out


def test_a_placed_block_hidden_under_the_hand_is_believed_where_the_plan_put_it() -> None:
    """A camera above cannot see the block the hand hovers over after placing it: done, not seen since,
    it is where the plan put it until a newer pose says otherwise."""
    loop, world, plan = _fig3_after_one_cycle()
    assert plan.current is not None
    obj = plan.current.object
    frozen = world.poses(1.0)  # what perception saw before the action
    out = _carry_out_unseen(loop, world, obj, frozen)
    assert plan.seq == 1 and out.verdict == "advance", out.reason
    assert obj in loop.beliefs
    # a real pose, newer than the belief, elsewhere: the belief goes, and the plan is judged on it
    now_poses = world.poses(2.0)
    seen = now_poses[obj]
    moved = BlockPose(
        obj, seen.marker_id, (seen.position[0] + 0.05, *seen.position[1:]), seen.orientation, seen.scale, 2.0
    )
    loop.update_poses([*now_poses.values(), moved])
    loop.update_status(replace(world.status(2.0), ee=None))
    out = loop.cycle(2.0)
    assert obj not in loop.beliefs and out.verdict == "replan" and f"'{obj}'" in out.reason


def test_a_block_moved_again_before_it_is_seen_is_believed_where_the_last_move_put_it() -> None:
    """The same block placed twice in a row with the hand over it each time (closed loop, Tower-4 s1
    with a block dropped on the base: 15 re-plans of the same move): the second place's belief
    replaces the first's, or the plan just carried out looks wrong and is planned again for ever."""
    loop, world, plan = _fig3_after_one_cycle()
    assert plan.current is not None
    obj = plan.current.object
    frozen = world.poses(1.0)
    before = frozen[obj]
    # the belief an earlier place left: on the table elsewhere, newer than the last sighting
    on_table = (0.35, -0.3, loop.problem.block(obj).height / 2.0)
    loop.beliefs[obj] = replace(before, position=on_table, stamp=1.001)
    out = _carry_out_unseen(loop, world, obj, frozen)
    assert plan.seq == 1 and out.verdict == "advance", out.reason
    belief = loop.beliefs[obj]
    assert belief.position[:2] == pytest.approx(plan.states[1].pose[obj][:2])


def test_a_plan_made_during_a_grasp_starts_with_the_grasped_block_in_the_hand() -> None:
    """The controller finishes a grasp before it takes a new action: a re-plan while it grasps X (the
    fingers closing, the hand not yet holding X, X seen where it stood) must put X down first, not send
    a pick that the hand holding X will refuse (closed loop, Tower-4 s1)."""
    problem = problem_of("fig3")
    loop = ClosedLoopPlanner(problem)
    world = ScriptedWorld(problem, cycles_per_action=5)
    run(loop, world, 2)
    assert world.state_name == State.EXECUTING and world.command is not None and world.before is not None
    action = world.command.action
    assert action.kind == "move"
    scene = world.before.copy()  # the world as the camera sees it during the grasp
    still = next(
        b for b in ("A", "B", "C") if b != action.object and scene.support[b] == "table" and scene.is_clear(b)
    )
    x, y, yaw = scene.pose[still]
    scene.pose[still] = (x, y + 0.08, yaw)  # and a block pushed meanwhile: the world changed
    now = 2.0
    loop.update_poses(poses_of_state(scene, now).values())
    grasping = replace(world.status(now), holds=None, phase="grasp", kind=action.kind, object=action.object)
    loop.update_status(grasping)
    out = loop.cycle(now)
    assert out.verdict == "replan" and out.action is not None, out.reason
    first = out.action.action
    assert (first.kind, first.object) == ("place", action.object), first
    assert replace(grasping, phase="lift").holds_after_gripper is None


@pytest.mark.parametrize("camera_occlusion", [True, False])
def test_a_stale_pose_the_arm_hides_from_the_camera_keeps_the_world_state(camera_occlusion: bool) -> None:
    """fig3's A not seen for 2 s while the TCP, 0.3 m up at (0.5, 0.05), keeps the wrist and forearm
    between the camera and A (0.2 m from the arm seen from above): with ``camera_occlusion`` the loop
    keeps A's pose and names it shadowed; without, A is unseen and there is no world state."""
    problem = problem_of("fig3")
    loop = ClosedLoopPlanner(problem, LoopConfig(camera_occlusion=camera_occlusion))
    world = ScriptedWorld(problem)
    run(loop, world, 1)
    frozen = world.poses(1.0)["A"]
    now = 3.0
    poses = world.poses(now)
    poses["A"] = frozen
    loop.update_poses(poses.values())
    loop.update_status(replace(world.status(now), ee=(0.5, 0.05, 0.3)))
    out = loop.cycle(now)
    if camera_occlusion:
        assert out.plan["poses"]["shadowed"] == ["A"] and out.plan["poses"]["unseen"] == []
        assert "unknown" not in out.reason, out.reason
    else:
        assert out.plan["poses"]["unseen"] == ["A"] and out.plan["poses"]["shadowed"] == []
        assert "pose of 'A' is 2.00 s old" in out.reason, out.reason
