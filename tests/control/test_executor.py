"""The executor's state machine on scripted observations (no MuJoCo): republished and replaced tasks,
pauses on stale or rejected input with the paused time left out of phase limits, failures that the
hand's contents cause, and the status it reports (docs/action-format.md, "Rules of the controller")."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_control.executor import ActionExecutor
from dlgp_control.executor_config import ExecutorConfig
from dlgp_interfaces.action_status import State
from dlgp_interfaces.actions import Action, TableTarget
from dlgp_interfaces.documents import check_schema
from support.scripted_arm import Driver, ScriptedWorld, distance_xy, scripted_problem

MOVE_A = Action("move", "A", TableTarget((0.55, -0.05, 0.3)))


def two_blocks(speed: float = 1.0) -> ScriptedWorld:
    """A at (0.5, 0.1), B at (0.45, -0.3); the scripted TCP moves at ``speed`` (m/s)."""
    problem = scripted_problem([("A", 0.5, 0.1, 0.3, 0.05), ("B", 0.45, -0.3, 0.0, 0.04)])
    return ScriptedWorld(problem, speed=speed)


def driver_for(world: ScriptedWorld, **config: float) -> Driver:
    return Driver(world, ActionExecutor(world.problem, ExecutorConfig(**config)))


def holding_a(driver: Driver) -> None:
    driver.command(Action("pick", "A"))
    assert driver.run_until_finished() and driver.executor.state == State.DONE, driver.executor.reason
    assert driver.executor.holds(driver.world.finger_width) == "A"


def held_still(driver: Driver, seconds: float) -> float:
    """Run ``seconds`` and return how far (m) the TCP moved meanwhile."""
    before = driver.world.tcp.position.copy()
    driver.run(seconds)
    return float(np.linalg.norm(driver.world.tcp.position - before))


def test_before_any_action_it_is_idle_and_without_block_poses_it_says_why() -> None:
    world = two_blocks()
    world.poses_age = None
    driver = Driver(world)
    driver.step()
    assert driver.executor.state == State.PAUSED and driver.executor.reason == "no block poses received yet"
    assert driver.executor.phase is None and driver.executor.command is None
    world.poses_age = 0.0
    driver.step()
    status = driver.executor.report(world.observation())
    assert status["state"] == "idle" and status["phase"] is None and status["action"] is None
    assert "reason" not in status


def test_the_same_task_republished_never_restarts_it() -> None:
    world = two_blocks()
    driver = Driver(world)
    first = driver.command(MOVE_A, seq=0)
    republished = 0
    while (driver.executor.state == State.EXECUTING or republished == 0) and republished < 200:
        # the planner republishes at 10 Hz; from the transit on under a new plan (same first action)
        replanned = driver.executor.phase in ("transit", "place", "release", "retreat")
        driver.command(MOVE_A, plan_id="replanned" if replanned else "test", seq=0)
        republished += 1
        driver.run(0.1)
    assert republished > 20
    assert driver.executor.state == State.DONE, driver.executor.reason
    assert driver.phases() == [
        "approach",
        "descend",
        "grasp",
        "lift",
        "transit",
        "place",
        "release",
        "retreat",
    ]
    command = driver.executor.command
    assert command is not None and command.same_task(first) and command.plan_id == "replanned"  # the latest
    driver.command(MOVE_A, plan_id="replanned", seq=0)  # the same document once done: nothing to do
    driver.run(0.5)
    assert driver.executor.state == State.DONE and driver.executor.phase == "hold"
    assert len(driver.phases()) == 8


def test_the_same_task_under_a_new_seq_after_it_is_done_runs_again() -> None:
    world = two_blocks()
    driver = Driver(world)
    driver.command(MOVE_A, seq=0)
    assert driver.run_until_finished() and driver.executor.state == State.DONE
    world.move("A", dx=-0.1)  # someone put it back elsewhere; the planner asks again
    driver.command(MOVE_A, seq=1)
    driver.step()
    assert driver.executor.state == State.EXECUTING and driver.executor.phase == "approach"
    assert driver.run_until_finished() and driver.executor.state == State.DONE, driver.executor.reason
    assert driver.phases().count("approach") == 2
    assert distance_xy(world.objects["A"].position, (0.55, -0.05)) < 1e-9


def test_a_new_action_waits_for_the_gripper_phase_to_finish() -> None:
    world = two_blocks()
    driver = Driver(world)
    driver.command(Action("pick", "A"))
    assert driver.run(10.0, lambda: driver.executor.phase == "grasp")
    driver.run(0.1)
    driver.command(MOVE_A)  # replaces the pick, but not while the fingers close
    assert driver.run(5.0, lambda: driver.executor.phase != "grasp")
    grasping = driver.cycles_in("grasp")
    assert grasping[-1].t - grasping[0].t >= ExecutorConfig().grasp_time - 1e-9
    assert world.held == "A"
    driver.step()
    assert driver.executor.command is not None and driver.executor.command.action == MOVE_A
    assert driver.executor.holds(world.finger_width) == "A"
    assert driver.run_until_finished() and driver.executor.state == State.DONE, driver.executor.reason
    # the move goes on from the grasp with A in the hand: up from the grasp height, then the place
    after_grasp = driver.phases()[driver.phases().index("grasp") + 1 :]
    assert after_grasp == ["retreat", "transit", "place", "release", "retreat"]


def test_a_new_goal_mid_transit_is_taken_without_letting_go() -> None:
    world = two_blocks(speed=0.3)
    driver = Driver(world)
    driver.command(MOVE_A)
    assert driver.run(10.0, lambda: driver.executor.phase == "transit")
    driver.run(0.2)
    driver.command(Action("place", "A", TableTarget((0.35, 0.3, 0.3))))
    start = len(driver.cycles)
    assert driver.run_until_finished() and driver.executor.state == State.DONE, driver.executor.reason
    carrying = [c for c in driver.cycles[start:] if c.running in ("transit", "place")]
    assert carrying and all(c.setpoint.opening == 0.0 and c.obs.finger_width == 0.05 for c in carrying)
    assert distance_xy(world.objects["A"].position, (0.35, 0.3)) < 1e-9


def test_an_action_the_hand_forbids_fails_at_once_and_the_arm_holds_still() -> None:
    world = two_blocks()
    driver = Driver(world)
    holding_a(driver)
    for action, reason in [
        (Action("pick", "B"), "hand holds A: cannot pick B"),
        (Action("place", "B", TableTarget((0.4, 0.2, 0.0))), "hand holds A, not B: cannot place it"),
        (Action("pull", "B", TableTarget((0.4, 0.2, 0.0))), "a pull needs the tool in the hand (holds A)"),
    ]:
        driver.command(action)
        driver.step()
        assert driver.executor.state == State.FAILED and driver.executor.reason == reason
        assert driver.cycles[-1].setpoint.opening == 0.0  # still closed on A
        assert held_still(driver, 0.5) < 1e-12
        assert world.held == "A" and driver.executor.holds(world.finger_width) == "A"
    driver.command(Action("pick", "A"))  # what the hand already holds: nothing to do
    driver.step()
    assert driver.executor.state == State.DONE and driver.executor.phase == "hold"


def test_a_place_with_an_empty_hand_fails_with_the_reason() -> None:
    driver = Driver(two_blocks())
    driver.command(Action("place", "A", TableTarget((0.4, 0.2, 0.0))))
    driver.step()
    assert driver.executor.state == State.FAILED and driver.executor.reason == "hand is empty"
    status = driver.executor.report(driver.world.observation())
    assert status["reason"] == "hand is empty" and status["action"]["kind"] == "place"


def test_stale_block_poses_pause_the_arm_and_the_paused_time_does_not_count_toward_the_limit() -> None:
    """A transit of about 2.5 s under a 3 s limit, paused 4 s halfway: it still ends in time."""
    world = two_blocks(speed=0.1)
    driver = driver_for(world, phase_timeout=3.0)
    driver.command(MOVE_A)
    assert driver.run(30.0, lambda: driver.executor.phase == "transit")
    driver.run(1.0)
    world.poses_age = 0.9
    driver.step()
    assert driver.executor.state == State.PAUSED
    assert driver.executor.reason == "block poses stale (0.90 s old)"
    assert driver.executor.phase == "transit"  # the phase it will resume
    assert held_still(driver, 4.0) < 1e-12
    assert all(c.setpoint.opening == 0.0 for c in driver.cycles[-400:])  # still gripping A
    world.poses_age = 0.0
    driver.step()
    assert driver.executor.state == State.EXECUTING and driver.executor.reason is None
    assert driver.run_until_finished() and driver.executor.state == State.DONE, driver.executor.reason
    transit = driver.cycles_in("transit")
    assert transit[-1].t - transit[0].t > 3.0  # longer than the limit, paused time included


def test_a_phase_that_does_not_finish_in_time_fails_the_action() -> None:
    world = two_blocks(speed=0.05)
    driver = driver_for(world, phase_timeout=3.0)
    driver.command(MOVE_A)
    assert driver.run_until_finished(60.0)
    assert driver.executor.state == State.FAILED
    reason = driver.executor.reason
    assert reason is not None and "did not finish within 3.0 s: the TCP " in reason
    # it says how far the reach got: the world's hand moves at 0.05 m/s, so it was still on its way
    assert "mm from its target" in reason and "moving at" in reason and "moving at 0 mm/s" not in reason
    assert held_still(driver, 0.5) < 1e-12


def test_a_rejected_document_pauses_until_a_valid_one_arrives() -> None:
    world = two_blocks()
    driver = Driver(world)
    driver.command(MOVE_A, seq=0)
    assert driver.run(10.0, lambda: driver.executor.phase == "lift")
    driver.executor.reject("rejected /dlgp/action: not JSON")
    driver.step()
    assert driver.executor.state == State.PAUSED
    assert driver.executor.reason == "rejected /dlgp/action: not JSON"
    assert held_still(driver, 0.5) < 1e-12
    assert driver.executor.holds(world.finger_width) == "A"
    driver.executor.clear_stale_action()  # a rejection is not cleared by fresh timing alone
    driver.step()
    assert driver.executor.state == State.PAUSED
    driver.command(MOVE_A, seq=0)
    driver.step()
    assert driver.executor.state == State.EXECUTING and driver.executor.phase == "lift"
    assert driver.run_until_finished() and driver.executor.state == State.DONE, driver.executor.reason
    assert driver.phases().count("approach") == 1


def test_a_stale_action_topic_pauses_only_a_running_action_and_clears_by_itself() -> None:
    world = two_blocks()
    driver = Driver(world)
    driver.command(MOVE_A)
    assert driver.run(10.0, lambda: driver.executor.phase == "descend")
    driver.executor.set_stale_action(1.46)
    driver.step()
    assert (
        driver.executor.state == State.PAUSED and driver.executor.reason == "/dlgp/action stale (1.5 s old)"
    )
    assert held_still(driver, 0.3) < 1e-12
    driver.executor.clear_stale_action()
    driver.step()
    assert driver.executor.state == State.EXECUTING and driver.executor.phase == "descend"
    assert driver.run_until_finished() and driver.executor.state == State.DONE
    driver.executor.set_stale_action(5.0)  # nothing runs: nothing waits on the planner
    driver.step()
    assert driver.executor.state == State.DONE and driver.executor.reason is None


def test_a_grasp_on_a_block_that_vanished_fails_and_the_hand_holds_nothing() -> None:
    world = two_blocks()
    driver = Driver(world)
    driver.command(Action("pick", "A"))
    assert driver.run(10.0, lambda: driver.executor.phase == "descend")
    driver.run(0.02)
    world.objects["A"] = world.objects["A"].translated(np.array([0.0, 0.3, 0.0]))
    world.hidden = {"A"}  # gone from under the hand, unseen: the arm still goes down and closes
    assert driver.run_until_finished()
    assert driver.executor.state == State.FAILED
    assert driver.executor.reason == "grasp of A missed (finger width 0.000 m, expected 0.050)"
    assert driver.executor.held is None and driver.executor.holds(world.finger_width) is None
    assert driver.cycles[-1].setpoint.opening > 0.05  # holding nothing: the hand opens again


def test_a_block_dropped_in_transit_fails_the_move() -> None:
    world = two_blocks()
    driver = Driver(world)
    driver.command(MOVE_A)
    assert driver.run(10.0, lambda: driver.executor.phase == "transit")
    world.held, world.held_in_tcp, world.finger_width = None, None, 0.0  # it slipped out
    driver.step()
    assert (
        driver.executor.state == State.FAILED and driver.executor.reason == "dropped A (finger width 0.000 m)"
    )
    assert driver.executor.held is None


def test_an_object_never_seen_fails_the_action_with_the_reason() -> None:
    world = two_blocks()
    world.hidden = {"A"}
    world.seen.pop("A")
    world.reported.pop("A")
    driver = Driver(world)
    driver.command(Action("pick", "A"))
    driver.step()
    assert driver.executor.state == State.FAILED and driver.executor.reason == "no pose known for 'A'"
    driver.command(Action("pick", "Q"))  # a name the problem does not have
    driver.step()
    assert driver.executor.reason == "unknown object 'Q'"


def test_the_status_key_changes_with_what_the_status_says_and_the_report_is_a_valid_document() -> None:
    world = two_blocks()
    driver = Driver(world)
    driver.step()
    obs = world.observation()
    idle = driver.executor.status_key(obs)
    assert idle == (State.IDLE, None, None, None, None)
    driver.command(MOVE_A, plan_id="p-1", seq=4)
    driver.step()
    obs = world.observation()
    assert driver.executor.status_key(obs) == (State.EXECUTING, "approach", None, None, ("p-1", 4))
    keys = set()
    for _ in range(3):
        driver.step()
        keys.add(driver.executor.status_key(world.observation()))
    assert len(keys) == 1  # nothing it reports changed while the TCP moved
    assert driver.run_until_finished() and driver.executor.finished
    status = driver.executor.report(world.observation())
    check_schema(status, "status")
    assert status["state"] == "done" and status["phase"] == "hold" and status["hand"]["holds"] is None
    assert status["action"] == {"plan_id": "p-1", "seq": 4, **MOVE_A.to_dict()}
    assert status["ee"] == pytest.approx(list(world.tcp.position), abs=1e-5)
    paused = driver.executor.report(world.observation(), paused_reason="/joint_states stale (1.0 s)")
    assert paused["state"] == "paused" and paused["reason"] == "/joint_states stale (1.0 s)"
    assert driver.executor.state == State.DONE  # the executor itself is not paused by that
    assert math.isfinite(status["stamp"])


def test_an_object_lost_between_actions_is_forgotten_when_the_next_one_begins() -> None:
    world = two_blocks()
    driver = Driver(world)
    holding_a(driver)
    world.held, world.held_in_tcp, world.finger_width = None, None, 0.0  # it slipped out after the pick
    world.objects["A"] = world.objects["A"].translated(np.array([0.0, 0.0, -0.1]))
    driver.run(0.1)
    assert driver.executor.held == "A" and driver.executor.holds(world.finger_width) is None
    driver.command(Action("pick", "B"))  # allowed now: the hand holds nothing
    driver.step()
    assert driver.executor.held is None and driver.executor.state == State.EXECUTING
    assert driver.executor.phase == "approach"
    assert driver.cycles[-1].setpoint.opening == pytest.approx(0.05 + ExecutorConfig().open_margin)
    assert driver.run_until_finished() and driver.executor.state == State.DONE, driver.executor.reason
    assert driver.executor.holds(world.finger_width) == "B"
