"""Parking (dlgp_control.skills.park, through the executor): after an action, with the action topic
stale, the arm goes to the park pose with what it holds, over what lies under the path, and holds
still there; never before any action, never during one, and a new action takes over at once."""

from __future__ import annotations

import numpy as np
from dlgp_control.executor import ActionExecutor
from dlgp_control.executor_config import ExecutorConfig
from dlgp_interfaces.action_status import State
from dlgp_interfaces.actions import Action, TableTarget
from dlgp_interfaces.documents import check_schema
from dlgp_interfaces.transforms import Pose, top_down_hand
from support.scripted_arm import Driver, ScriptedWorld, scripted_problem

GOAL = TableTarget((0.6, -0.25, 0.0))
PARK = Pose(np.array([0.307, 0.0, 0.487]), top_down_hand(0.0))
"""About the Panda's ready pose (the controller's default park pose)."""


def world_with_a_tall_block() -> ScriptedWorld:
    """A (5 cm) at (0.55, 0.25); T, a 0.2 m column, at (0.395, -0.075), between the goal :data:`GOAL`
    and the park pose."""
    problem = scripted_problem([("A", 0.55, 0.25, 0.3, 0.05), ("T", 0.395, -0.075, 0.0, 0.2)])
    return ScriptedWorld(problem, speed=1.0)


def parking_driver(world: ScriptedWorld, park: Pose | None = PARK) -> Driver:
    return Driver(world, ActionExecutor(world.problem, ExecutorConfig(), park=park))


def stale_for(driver: Driver, seconds: float) -> None:
    """Run ``seconds`` with the action topic stale (as the node reports it each cycle); every status
    on the way is a valid ``dlgp-action-status/1`` document."""
    end = driver.world.t + seconds
    while driver.world.t < end - 1e-9:
        driver.executor.set_stale_action(1.5)
        driver.step()
        check_schema(driver.executor.report(driver.world.observation()), "status")


def test_after_an_action_with_no_action_coming_the_arm_parks_and_holds_still_there() -> None:
    world = world_with_a_tall_block()
    driver = parking_driver(world)
    driver.command(Action("move", "A", GOAL))
    assert driver.run_until_finished() and driver.executor.state == State.DONE, driver.executor.reason
    left_at = world.tcp.position.copy()
    stale_for(driver, 3.0)
    assert driver.executor.park_outcome == "parked"
    assert driver.executor.state == State.DONE and driver.executor.reason is None
    assert float(np.linalg.norm(world.tcp.position - PARK.position)) < 0.015
    assert float(np.linalg.norm(left_at - PARK.position)) > 0.2
    assert "park" in [c.phase for c in driver.cycles] and driver.executor.phase == "hold"
    status = driver.executor.report(world.observation())
    assert status["state"] == "done" and status["phase"] == "hold"
    # over what lies under the path: T is 0.2 m tall, the TCP passes over it higher
    t = world.objects["T"].position
    over_t = [c.obs.tcp.position for c in driver.cycles if c.phase == "park"]
    near_t = [p for p in over_t if np.hypot(p[0] - t[0], p[1] - t[1]) < 0.05]
    assert near_t and min(p[2] for p in near_t) > 0.2 + 0.06
    before = world.tcp.position.copy()
    stale_for(driver, 1.0)  # parked once: it stays
    assert float(np.linalg.norm(world.tcp.position - before)) < 1e-3


def test_parking_with_a_block_in_the_hand_keeps_it_and_the_next_action_places_it() -> None:
    world = world_with_a_tall_block()
    driver = parking_driver(world)
    driver.command(Action("pick", "A"))
    assert driver.run_until_finished() and driver.executor.state == State.DONE
    stale_for(driver, 3.0)
    assert driver.executor.park_outcome == "parked"
    assert driver.executor.holds(world.finger_width) == "A" and world.held == "A"
    assert all(c.setpoint.opening == 0.0 for c in driver.cycles if c.phase == "park")
    driver.command(Action("place", "A", GOAL))
    assert driver.run_until_finished() and driver.executor.state == State.DONE, driver.executor.reason
    a = world.objects["A"].position
    assert np.hypot(a[0] - 0.6, a[1] + 0.25) < 0.01


def test_a_new_action_takes_over_from_a_park_under_way() -> None:
    world = world_with_a_tall_block()
    driver = parking_driver(world)
    driver.command(Action("move", "A", GOAL))
    assert driver.run_until_finished()
    stale_for(driver, 0.15)
    assert driver.executor.phase == "park"
    driver.command(Action("move", "A", TableTarget((0.6, 0.15, 0.0))))
    driver.step()
    assert driver.executor.state == State.EXECUTING and driver.executor.phase != "park"
    assert driver.executor.park_outcome is None
    assert driver.run_until_finished() and driver.executor.state == State.DONE, driver.executor.reason


def test_no_park_before_any_action_during_one_or_without_a_park_pose() -> None:
    world = world_with_a_tall_block()
    driver = parking_driver(world)
    start = world.tcp.position.copy()
    stale_for(driver, 1.0)  # no action yet: the planner has not started
    assert driver.executor.state == State.IDLE and float(np.linalg.norm(world.tcp.position - start)) < 1e-12
    driver.command(Action("move", "A", GOAL))
    assert driver.run(10.0, lambda: driver.executor.phase == "transit")
    stale_for(driver, 0.5)  # during an action: it pauses
    assert driver.executor.state == State.PAUSED and driver.executor.phase == "transit"
    still = parking_driver(world_with_a_tall_block(), park=None)
    still.command(Action("move", "A", GOAL))
    assert still.run_until_finished()
    left_at = still.world.tcp.position.copy()
    stale_for(still, 2.0)
    assert float(np.linalg.norm(still.world.tcp.position - left_at)) < 1e-9
    assert still.executor.park_outcome is None


def test_a_failed_action_parks_too() -> None:
    world = world_with_a_tall_block()
    driver = parking_driver(world)
    driver.command(Action("pick", "A"))
    assert driver.run(10.0, lambda: driver.executor.phase == "descend")
    world.objects["A"] = world.objects["A"].translated(np.array([0.0, 0.3, 0.0]))
    world.hidden = {"A"}  # gone from under the hand, unseen: the grasp misses
    assert driver.run_until_finished() and driver.executor.state == State.FAILED
    stale_for(driver, 3.0)
    assert driver.executor.park_outcome == "parked" and driver.executor.state == State.FAILED
    assert float(np.linalg.norm(world.tcp.position - PARK.position)) < 0.015
