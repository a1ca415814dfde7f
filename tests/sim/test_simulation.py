"""The ROS-free simulation core: commands, hold-still, disturbances, grasp, ground truth, camera."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from dlgp_bench.sim.example_problems import single_block
from dlgp_bench.sim.scripted_pick import run_pick_and_carry
from dlgp_description.panda import HOME_Q, JOINT_NAMES, TAU_MAX
from dlgp_sim.simulation import SimConfig, SimInputError, Simulation
from support.problems import problem_of


@pytest.fixture
def sim() -> Simulation:
    return Simulation(problem_of("tower_tool"))


def test_starts_at_rest_above_ee_home(sim: Simulation) -> None:
    names, _, qd, _ = sim.joint_state()
    assert names == JOINT_NAMES and np.allclose(qd, 0.0)
    p, r = sim.tcp_pose()
    assert np.allclose(p, [*sim.problem.ee_home, sim.config.home_height], atol=1e-4)
    assert r[:, 2] == pytest.approx([0.0, 0.0, -1.0], abs=1e-4)
    assert sim.gripper_opening() == pytest.approx(0.08)


def test_the_ready_start_is_home_q_at_rest_and_held_there() -> None:
    sim = Simulation(problem_of("tower_tool"), config=replace(SimConfig(), arm_start="ready"))
    q0 = sim.joint_state()[1][:7]
    assert q0 == pytest.approx(HOME_Q, abs=1e-12)
    p, r = sim.tcp_pose()
    assert p == pytest.approx([0.3069, 0.0, 0.4869], abs=1e-3)  # near the base and high
    assert r[:, 2] == pytest.approx([0.0, 0.0, -1.0], abs=1e-4)  # pointing down
    sim.step(500)  # no command: held still where it started
    assert np.abs(sim.joint_state()[1][:7] - q0).max() < 1e-3
    with pytest.raises(ValueError, match="arm_start"):
        Simulation(problem_of("tower_tool"), config=replace(SimConfig(), arm_start="nowhere"))  # type: ignore[arg-type]


def test_fresh_efforts_drive_the_arm_and_stale_ones_hold_it(sim: Simulation) -> None:
    q0 = sim.joint_state()[1][:7]
    for _ in range(100):  # fresh zero torques: the arm falls
        sim.set_effort(np.zeros(7), sim.time)
        sim.step()
    assert not sim.holding
    q1 = sim.joint_state()[1][:7]
    assert np.abs(q1 - q0).max() > 0.01
    while not sim.holding:  # commands stop: the last one is obeyed until stale, then the arm holds
        sim.step()
    assert sim.time == pytest.approx(0.1 + sim.config.effort_timeout, abs=2 * sim.timestep)
    q1 = sim.joint_state()[1][:7]
    sim.step(1000)
    q2 = sim.joint_state()[1][:7]
    sim.step(2000)
    assert np.abs(sim.joint_state()[1][:7] - q2).max() < 1e-3
    assert np.abs(sim.joint_state()[2][:7]).max() < 1e-3
    assert np.abs(q2 - q1).max() < 0.05, "it stopped near where the commands went stale"
    sim.set_effort(np.zeros(7), sim.time)  # fresh commands again: obeyed
    sim.step()
    assert not sim.holding


def test_efforts_are_clipped_to_the_motor_limits(sim: Simulation) -> None:
    sim.set_effort([500.0] * 7, sim.time)
    sim.step()
    assert np.allclose(sim.joint_state()[3][:7], TAU_MAX)


@pytest.mark.parametrize(
    ("effort", "stamp", "reason"),
    [
        ([0.0] * 6, 0.0, "7 values"),
        ([0.0] * 6 + [math.nan], 0.0, "not finite"),
        ([0.0] * 7, 5.0, "future"),
        ([0.0] * 7, math.inf, "not finite"),
    ],
)
def test_bad_efforts_are_rejected(sim: Simulation, effort: list[float], stamp: float, reason: str) -> None:
    with pytest.raises(SimInputError, match=reason):
        sim.set_effort(effort, stamp)
    sim.step(10)
    assert sim.holding


def test_teleport_moves_only_that_body(sim: Simulation) -> None:
    before = {name: sim.body_pose(name)[0] for name in sim.index.free_bodies()}
    quat = [math.cos(0.25), 0.0, 0.0, math.sin(0.25)]
    sim.teleport("A", [0.6, -0.2, 0.025], quat)
    pos, q = sim.body_pose("A")
    assert np.allclose(pos, [0.6, -0.2, 0.025]) and np.allclose(q, quat)
    sim.step(300)
    assert np.linalg.norm(sim.body_pose("A")[0] - [0.6, -0.2, 0.025]) < 2e-3
    for name, p in before.items():
        if name != "A":
            assert np.linalg.norm(sim.body_pose(name)[0] - p) < 1e-3, name
    sim.teleport("hook", [0.5, -0.4, 0.1], [2.0, 0.0, 0.0, 0.0])  # quaternions are normalised
    assert np.allclose(sim.body_pose("hook")[1], [1.0, 0.0, 0.0, 0.0])


@pytest.mark.parametrize(
    ("name", "position", "quat", "reason"),
    [
        ("Z", [0.5, 0.0, 0.1], [1.0, 0.0, 0.0, 0.0], "not a block"),
        ("panda_hand", [0.5, 0.0, 0.1], [1.0, 0.0, 0.0, 0.0], "not a block"),
        ("A", [0.5, math.nan, 0.1], [1.0, 0.0, 0.0, 0.0], "not finite"),
        ("A", [0.5, 0.0, 0.1], [0.0, 0.0, 0.0, 0.0], "zero quaternion"),
    ],
)
def test_bad_teleports_are_rejected(
    sim: Simulation, name: str, position: list[float], quat: list[float], reason: str
) -> None:
    before = sim.body_pose("A")[0]
    with pytest.raises(SimInputError, match=reason):
        sim.teleport(name, position, quat)
    assert np.allclose(sim.body_pose("A")[0], before)


def test_wrench_pushes_only_that_body_for_its_duration(sim: Simulation) -> None:
    before = {name: sim.body_pose(name)[0] for name in sim.index.free_bodies()}
    sim.apply_wrench("B", [0.0, 3.0, 0.0], [0.0, 0.0, 0.0], duration=0.2)
    sim.step(150)
    assert np.abs(sim.data.xfrc_applied[sim.index.blocks["B"].body_id, 1]) == 3.0
    sim.step(600)
    assert np.all(sim.data.xfrc_applied == 0.0), "the push ends after its duration"
    moved = sim.body_pose("B")[0] - before["B"]
    assert moved[1] > 0.01, "B is pushed along +y"
    for name, p in before.items():
        if name not in ("B", "C"):  # C rides on B
            assert np.linalg.norm(sim.body_pose(name)[0] - p) < 1e-3, name


@pytest.mark.parametrize(
    ("body", "force", "reason"),
    [
        ("nothing", [1.0, 0.0, 0.0], "no such body"),
        ("table", [1.0, 0.0, 0.0], "no such body"),
        ("tool_holder", [1.0, 0.0, 0.0], "fixed"),
        ("A", [math.inf, 0.0, 0.0], "not finite"),
    ],
)
def test_bad_wrenches_are_rejected(sim: Simulation, body: str, force: list[float], reason: str) -> None:
    with pytest.raises(SimInputError, match=reason):
        sim.apply_wrench(body, force, [0.0, 0.0, 0.0])


def test_gripper_command_is_clipped_and_nan_rejected(sim: Simulation) -> None:
    sim.set_gripper(0.5)
    sim.step(500)
    assert sim.gripper_opening() == pytest.approx(0.08, abs=1e-3)
    sim.set_gripper(0.03)
    sim.step(800)
    assert sim.gripper_opening() == pytest.approx(0.03, abs=1e-3)
    with pytest.raises(SimInputError):
        sim.set_gripper(math.nan)


@pytest.mark.parametrize(("size", "height"), [(0.03, 0.03), (0.05, 0.05), (0.08, 0.06)])
def test_block_grasped_lifted_and_carried_does_not_slip(size: float, height: float) -> None:
    result = run_pick_and_carry(Simulation(single_block(size, height)), "T", (0.0, -0.5))
    assert result.lift_m > 0.12, "the block was lifted with the hand"
    assert result.travel_m == pytest.approx(0.5, abs=0.01), "and carried 0.5 m"
    assert result.slip_mm < 5.0, f"slip {result.slip_mm:.2f} mm"
    assert result.finger_mismatch_mm < 0.1, "the fingers stay coupled under load"


def test_ground_truth_records(sim: Simulation) -> None:
    poses = sim.ground_truth()
    assert [p.name for p in poses] == [*sim.problem.block_names, "hook"]
    hook = poses[-1]
    assert hook.kind == "tool" and hook.marker_id == 1000
    a = poses[0]
    assert a.scale == (0.05, 0.05, 0.05) and a.stamp == sim.time
    assert np.allclose(a.position, [0.9, 0.1, 0.025])
    b = next(p for p in poses if p.name == "B")
    assert b.yaw == pytest.approx(0.4)


def test_render_gives_an_rgb_image(sim: Simulation) -> None:
    image = sim.render()
    assert image.shape == (480, 640, 3) and image.dtype == np.uint8 and image.std() > 5
    sim.close()


def test_the_side_camera_renders_its_own_view_of_the_same_instant(sim: Simulation) -> None:
    main, side = sim.render(), sim.render("side")
    assert side.shape == (480, 640, 3) and side.std() > 5
    assert np.abs(main.astype(int) - side.astype(int)).mean() > 10  # another viewpoint
    assert len(sim._renderers) == 1  # both 640 x 480: one renderer, one GL context
    # the side camera in the model is where dlgp_interfaces.camera.side_camera puts it
    cam = sim.model.camera(sim.index.side_camera)
    assert np.allclose(sim.data.cam_xpos[cam.id], sim.side_camera.position)
    assert np.allclose(sim.data.cam_xmat[cam.id].reshape(3, 3), sim.side_camera.camera_axes(), atol=1e-6)
    sim.close()
