"""Actions executed in MuJoCo with ground-truth poses standing in for perception (issue 6 targets)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_bench.control.scenarios import SIZE, polar, problem_doc, run_moves
from dlgp_bench.control.sim_runner import ClosedLoop
from dlgp_control.executor_config import ExecutorConfig
from dlgp_interfaces.actions import Action, HolderTarget, TableTarget
from dlgp_interfaces.problem import Problem, parse_problem


def test_twenty_seeded_pick_and_place_moves() -> None:
    """5 seeded scenes x 4 consecutive moves (table or stacking) at 500 Hz; >= 19 of 20 must succeed."""
    successes, failures = 0, []
    for seed in range(5):
        done, failed, _ = run_moves(seed, 4, control_every=2)
        successes += done
        failures += failed
    print(f"pick-and-place: {successes}/20 succeeded; failures: {failures}")
    assert successes >= 19, failures


def one_block(x: float = 0.5, y: float = 0.1, yaw: float = 0.3, height: float = 0.05) -> Problem:
    return parse_problem(
        problem_doc(
            [
                {"name": "A", "marker_id": 0, "size": SIZE, "height": height, "pose": [x, y, yaw]},
                {"name": "B", "marker_id": 1, "size": SIZE, "height": 0.04, "pose": [0.45, -0.3, 0.0]},
            ]
        )
    )


def test_block_teleported_5_cm_during_the_approach_is_still_picked() -> None:
    loop = ClosedLoop(one_block())
    executor = loop.controller.executor
    loop.command(Action("pick", "A"))
    loop.run(0.25)
    assert executor.phase == "approach"
    x, y, z, yaw = loop.body_xyz_yaw("A")
    loop.sim.teleport("A", [x + 0.03, y + 0.04, z], [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
    loop.run(15.0, lambda: executor.state in ("done", "failed"))
    assert executor.state == "done", executor.reason
    assert executor.holds(loop.finger_width()) == "A"
    ax, ay, az, _ = loop.body_xyz_yaw("A")
    assert az > 0.1  # lifted, in the hand
    tcp = loop.tcp_position()
    assert math.hypot(ax - tcp[0], ay - tcp[1]) < 0.01


def test_grasp_of_a_block_that_vanished_fails_by_finger_width() -> None:
    loop = ClosedLoop(one_block())
    executor = loop.controller.executor
    loop.command(Action("pick", "A"))
    loop.run(10.0, lambda: executor.phase == "grasp")
    loop.poses_enabled = False  # the block disappears while the gripper closes; nobody sees it go
    loop.controller.poses_time = None
    loop.sim.teleport("A", [0.3, 0.45, 0.025], [1.0, 0.0, 0.0, 0.0])
    loop.poses_enabled = True
    loop.run(5.0, lambda: executor.state == "failed")
    status = loop.controller.status()
    assert status is not None and status["state"] == "failed"
    assert "missed" in status["reason"]
    assert status["hand"]["holds"] is None


def test_a_new_place_goal_mid_transit_is_taken_without_dropping_the_block() -> None:
    loop = ClosedLoop(one_block())
    executor = loop.controller.executor
    loop.command(Action("move", "A", TableTarget((0.55, -0.05, 0.3))))
    loop.run(15.0, lambda: executor.phase == "transit")
    loop.run(0.2)
    loop.command(Action("place", "A", TableTarget((0.35, 0.3, 0.3))))
    held_widths = []
    while executor.state not in ("done", "failed") and loop.time < 30.0:
        loop.step()
        if executor.phase in ("transit", "place"):
            held_widths.append(loop.finger_width())
    assert executor.state == "done", executor.reason
    assert min(held_widths) > 0.04  # closed on the block all the way, never let go mid-air
    x, y, _, _ = loop.body_xyz_yaw("A")
    assert math.hypot(x - 0.35, y - 0.3) < 0.01


def test_a_conflicting_action_fails_with_the_reason_and_the_block_stays_in_the_hand() -> None:
    loop = ClosedLoop(one_block())
    executor = loop.controller.executor
    status = loop.run_action(Action("pick", "A"))
    assert status["state"] == "done" and status["hand"]["holds"] == "A"
    loop.command(Action("pick", "B"))
    loop.run(1.0)
    status = loop.controller.status()
    assert status is not None
    assert status["state"] == "failed" and "holds A" in status["reason"]
    assert status["action"]["object"] == "B"
    assert executor.holds(loop.finger_width()) == "A"
    assert loop.body_xyz_yaw("A")[2] > 0.1  # still up in the hand


def test_stale_block_poses_pause_the_arm_and_fresh_ones_resume_it() -> None:
    loop = ClosedLoop(one_block())
    executor = loop.controller.executor
    loop.command(Action("move", "A", TableTarget((0.55, -0.1, 0.3))))
    loop.run(0.3)
    loop.poses_enabled = False
    loop.run(1.5)
    status = loop.controller.status()
    assert status is not None and status["state"] == "paused" and "stale" in status["reason"]
    before = loop.tcp_position()
    loop.run(0.5)
    assert np.linalg.norm(loop.tcp_position() - before) < 0.002  # holding still
    loop.poses_enabled = True
    loop.run(20.0, lambda: executor.state in ("done", "failed"))
    assert executor.state == "done", executor.reason
    x, y, _, _ = loop.body_xyz_yaw("A")
    assert math.hypot(x - 0.55, y + 0.1) < 0.01


@pytest.mark.parametrize("angle", [0.35, -0.5])
def test_pull_brings_a_block_from_085_m_to_within_reach(angle: float) -> None:
    x, y = polar(0.85, angle)
    blocks = [{"name": "P", "marker_id": 0, "size": SIZE, "height": 0.05, "pose": [x, y, angle + 0.1]}]
    problem = parse_problem(problem_doc(blocks, tool=True, name="pull"))
    loop = ClosedLoop(problem, control_every=2)
    gx, gy = polar(0.70, angle)
    for action in (
        Action("pick", "hook"),
        Action("pull", "P", TableTarget((gx, gy, angle + 0.1))),
        Action("place", "hook", HolderTarget()),
    ):
        status = loop.run_action(action, timeout=25.0)
        assert status["state"] == "done", (str(action), status.get("reason"))
    px, py, _, _ = loop.body_xyz_yaw("P")
    assert math.hypot(px, py) <= problem.r_max
    assert math.hypot(px - gx, py - gy) < 0.02
    hx, hy, _, hyaw = loop.body_xyz_yaw("hook")
    assert math.hypot(hx - 0.30, hy + 0.55) < 0.01 and abs(hyaw) < 0.05  # back in its holder


def test_a_block_that_does_not_end_at_its_goal_fails_the_move() -> None:
    loop = ClosedLoop(one_block())
    executor = loop.controller.executor
    loop.command(Action("move", "A", TableTarget((0.55, -0.05, 0.3))))
    assert loop.run(20.0, lambda: executor.phase == "retreat")
    loop.sim.teleport("A", [0.6, 0.1, 0.025], [1.0, 0.0, 0.0, 0.0])  # knocked away as the hand leaves
    loop.run(10.0, lambda: executor.state in ("done", "failed"))
    assert executor.state == "failed"
    assert executor.reason is not None and "from its goal" in executor.reason


def test_a_block_turned_45_deg_to_the_pull_is_pulled_to_its_goal() -> None:
    """The foot meets a corner, not a face: the hook must reach w/sqrt(2) past the centre (else it lands
    on the block and pushes it away), and come further in as the block turns toward the foot."""
    angle = -0.33
    x, y = polar(0.98, angle)
    blocks = [
        {"name": "P", "marker_id": 0, "size": 0.05, "height": 0.046, "pose": [x, y, angle + math.pi / 4]}
    ]
    loop = ClosedLoop(parse_problem(problem_doc(blocks, tool=True, name="pull45")), control_every=2)
    gx, gy = polar(0.70, angle)
    assert loop.run_action(Action("pick", "hook"), timeout=25.0)["state"] == "done"
    status = loop.run_action(Action("pull", "P", TableTarget((gx, gy, angle + math.pi / 4))), timeout=25.0)
    assert status["state"] == "done", status
    px, py, _, _ = loop.body_xyz_yaw("P")
    # turned flush with the foot, the block slides along it (ExecutorConfig.pull_slide): judged as the
    # controller judges a pull, along the pull's line and across it
    u = (math.cos(angle), math.sin(angle))
    along = (px - gx) * u[0] + (py - gy) * u[1]
    across = -(px - gx) * u[1] + (py - gy) * u[0]
    assert abs(along) < ExecutorConfig().goal_check, (along, across)
    assert abs(across) < ExecutorConfig().pull_slide, (along, across)
