"""sim_node as a process: topics and their sim-time rates, commands, disturbances, bad input, video.

Every test starts its own node (subprocess, own ROS domain) and listens from this process.
"""

from __future__ import annotations

import math
from pathlib import Path

import imageio.v3 as iio
import mujoco
import numpy as np
from dlgp_bench.sim.scripted_pick import (
    BiasModel,
    JointTrajectory,
    pd_torque,
    pick_and_carry,
    relative_position,
)
from dlgp_bringup.ros_graph import RosGraph, sim_rate, stamp_s
from dlgp_description.panda import ARM_JOINTS, JOINT_NAMES
from dlgp_interfaces.block_poses import from_marker_array
from dlgp_interfaces.camera import camera_from_problem, side_camera
from dlgp_interfaces.problem import resolve_problem
from dlgp_sim.kinematics import tcp_pose
from dlgp_sim.scene_builder import build_scene
from dlgp_sim.scene_index import SceneIndex
from geometry_msgs.msg import TransformStamped, WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Float64
from support.problems import DATA
from support.sim_process import SimProcess
from visualization_msgs.msg import MarkerArray

TOPICS = {
    "/clock": Clock,
    "/joint_states": JointState,
    "/camera/image_raw": Image,
    "/camera/camera_info": CameraInfo,
    "/sim/ground_truth": MarkerArray,
}


def _listen(domain: int) -> RosGraph:
    graph = RosGraph(domain)
    for topic, kind in TOPICS.items():
        graph.subscribe(topic, kind, depth=30 if kind is Image else 1000)
    return graph


def _wait_ready(graph: RosGraph, node: SimProcess) -> None:
    ready = graph.spin_until(lambda: bool(graph.messages["/sim/ground_truth"]) or not node.alive(), 60.0)
    assert ready and node.alive(), node.output()


def _truth(graph: RosGraph) -> dict[str, np.ndarray]:
    poses, errors = from_marker_array(graph.messages["/sim/ground_truth"][-1])
    assert errors == []
    return {p.name: np.array(p.position) for p in poses}


def test_topics_rates_and_holding_still(sim_process: type[SimProcess], ros_domain: int) -> None:
    node = sim_process("fig3")
    graph = _listen(ros_domain)
    try:
        _wait_ready(graph, node)
        for messages in graph.messages.values():
            messages.clear()
        graph.spin_for(4.0)
        rates = {topic: sim_rate(graph.messages[topic]) for topic in TOPICS}
        assert rates["/clock"] > 800.0, rates  # nominal 1000 Hz: one per physics step
        assert rates["/joint_states"] >= 500.0, rates  # the contract's lower bound; nominal 1000 Hz
        for topic in ("/camera/camera_info", "/sim/ground_truth"):
            assert 25.0 <= rates[topic] <= 35.0, rates  # nominal 30 Hz
        # published with each camera_info; a busy listener may lose some 0.9 MB images in transport
        assert 20.0 <= rates["/camera/image_raw"] <= 35.0, rates
        image = graph.messages["/camera/image_raw"][-1]
        assert (image.width, image.height, image.encoding, image.step) == (640, 480, "rgb8", 1920)
        assert len(image.data) == 640 * 480 * 3
        info = graph.messages["/camera/camera_info"][-1]
        camera = camera_from_problem(resolve_problem("fig3"))
        assert np.allclose(info.k, camera.k_matrix().ravel()) and np.allclose(
            info.p, camera.p_matrix().ravel()
        )
        assert info.header.frame_id == image.header.frame_id == "camera_optical_frame"
        states = graph.messages["/joint_states"]
        assert list(states[-1].name) == list(JOINT_NAMES)
        drift = np.abs(np.array(states[-1].position) - np.array(states[0].position)).max()
        assert drift < 1e-4, "no effort command: the arm holds still"
        truth = from_marker_array(graph.messages["/sim/ground_truth"][-1])[0]
        assert [p.name for p in truth] == ["A", "B", "C"]
        assert abs(truth[0].stamp - stamp_s(graph.messages["/sim/ground_truth"][-1].markers[0])) < 1e-9
    finally:
        graph.close()
    assert node.stop() == 0


def test_disturbances_and_bad_input(sim_process: type[SimProcess], ros_domain: int) -> None:
    node = sim_process(str(DATA / "tower_tool3.json"))
    graph = _listen(ros_domain)
    try:
        _wait_ready(graph, node)
        before = _truth(graph)
        teleport = graph.publisher("/sim/teleport", TransformStamped)
        wrench = graph.publisher("/sim/wrench", WrenchStamped)
        effort = graph.publisher("/sim/effort_command", JointState)
        gripper = graph.publisher("/sim/gripper_command", Float64)
        graph.spin_for(1.0)  # discovery

        def move(name: str, frame: str, x: float) -> None:
            msg = TransformStamped()
            msg.header.frame_id, msg.child_frame_id = frame, name
            msg.transform.translation.x, msg.transform.translation.y, msg.transform.translation.z = (
                x,
                -0.3,
                0.05,
            )
            msg.transform.rotation.w = 1.0
            teleport.publish(msg)

        def push(body: str, fy: float) -> None:
            msg = WrenchStamped()
            msg.header.frame_id = body
            msg.wrench.force.y = fy
            wrench.publish(msg)

        move("nope", "world", 0.6)  # unknown body
        move("A", "map", 0.6)  # wrong frame
        move("A", "world", math.nan)  # NaN
        push("nothing", 3.0)
        push("B", math.nan)
        effort.publish(JointState(name=["panda_joint1"], effort=[1.0]))
        effort.publish(JointState(name=list(ARM_JOINTS), effort=[math.nan] * 7))
        gripper.publish(Float64(data=math.nan))
        graph.spin_for(1.5)
        log = node.output()
        for reason in ("not a block", "frame 'map'", "teleport position is not finite", "no such body"):
            assert reason in log, log
        assert "wrench force is not finite" in log and "/sim/effort_command: ignored" in log
        assert "/sim/gripper_command: ignored" in log
        after = _truth(graph)
        for name, pos in before.items():
            assert np.linalg.norm(after[name] - pos) < 2e-3, f"{name} moved on bad input"

        move("A", "world", 0.6)  # a good teleport moves A, and only A
        push("B", 3.0)  # a good wrench pushes B (and C on it) along +y, nothing else
        graph.spin_for(2.0)
        after = _truth(graph)
        assert np.linalg.norm(after["A"] - [0.6, -0.3, 0.025]) < 3e-3, after["A"]
        assert after["B"][1] - before["B"][1] > 0.01, "B was pushed along +y"
        assert np.linalg.norm(after["hook"] - before["hook"]) < 2e-3, "the hook stays in its holder"
        assert node.alive()
    finally:
        graph.close()
    assert node.stop() == 0


def test_block_grasped_lifted_and_carried_through_the_node(
    sim_process: type[SimProcess], ros_domain: int
) -> None:
    """A joint-space PD in this process closes the loop over /joint_states -> /sim/effort_command."""
    problem_path = DATA / "carry1.json"
    problem = resolve_problem(str(problem_path))
    model = build_scene(problem)
    index = SceneIndex.of(model, problem)
    bias = BiasModel(model, index)
    fk = mujoco.MjData(model)
    # 500 Hz joint states in lock-step (the launcher's default): after each joint state the node waits
    # for the effort command answering it, so this Python controller in another process is never late,
    # however loaded the machine (the slip measured is the gripper's, not the controller's latency:
    # free-running at half real time, a loaded machine once made it 6.9 mm).
    node = sim_process(str(problem_path), real_time_factor=0.5, joint_state_rate=500.0, lockstep_timeout=0.5)
    graph = RosGraph(ros_domain)
    effort = graph.publisher("/sim/effort_command", JointState)
    gripper = graph.publisher("/sim/gripper_command", Float64)
    state: dict[str, object] = {}
    slip: dict[str, np.ndarray] = {}

    def block_in_hand(q: np.ndarray) -> np.ndarray:
        fk.qpos[np.concatenate([index.arm_qpos, index.finger_qpos])] = q
        truth = _truth(graph)
        return relative_position(*tcp_pose(model, fk, index), truth["T"])

    def control(msg: JointState) -> None:
        t = stamp_s(msg)
        order = [list(msg.name).index(name) for name in JOINT_NAMES]
        q, qd = np.array(msg.position)[order], np.array(msg.velocity)[order]
        if "trajectory" not in state:
            if not graph.messages["/sim/ground_truth"]:
                return
            centre = _truth(graph)["T"]
            waypoints = pick_and_carry(model, index, q[:7], centre, 0.3, 0.05, (0.0, -0.5))
            state.update(trajectory=JointTrajectory(q[:7], waypoints, t + 0.1), start=centre, clock=t, last=t)
        trajectory = state["trajectory"]
        assert isinstance(trajectory, JointTrajectory)
        # The reference advances with sim time, but by at most 4 ms per state handled: when this process
        # stalls (a loaded machine) the node holds the arm, and the motion resumes where it stopped
        # instead of jumping ahead.
        clock = float(state["clock"]) + min(max(t - float(state["last"]), 0.0), 0.004)
        state.update(clock=clock, last=t)
        q_ref, qd_ref, opening = trajectory.sample(clock)
        tau = pd_torque(q[:7], qd[:7], q_ref, qd_ref, bias.arm_bias(q, qd))
        command = JointState(name=list(ARM_JOINTS), effort=tau.tolist())
        command.header.stamp = msg.header.stamp
        effort.publish(command)
        if opening != state.get("opening"):
            gripper.publish(Float64(data=opening))
            state["opening"] = opening
        if "lifted" not in slip and clock >= trajectory.label_end("lifted"):
            slip["lifted"] = block_in_hand(q)
        if clock >= trajectory.end:
            slip["carried"] = block_in_hand(q)

    graph.subscribe("/sim/ground_truth", MarkerArray, depth=10)
    graph.subscribe("/joint_states", JointState, depth=1, callback=control)  # always the latest state
    try:
        assert graph.spin_until(lambda: "carried" in slip or not node.alive(), 120.0), node.output()
        assert "carried" in slip, node.output()
        end = _truth(graph)["T"]
        start = state["start"]
        assert isinstance(start, np.ndarray)
        moved = float(np.linalg.norm(slip["carried"] - slip["lifted"]))
        report = f"start {start}, end {end}, slip {moved * 1000:.2f} mm\n{node.output()[-3000:]}"
        assert np.linalg.norm(end[:2] - start[:2]) > 0.49, "carried 0.5 m: " + report
        assert end[2] - start[2] > 0.12, "still lifted: " + report
        assert moved < 0.005, report
    finally:
        graph.close()
    assert node.stop() == 0


def test_camera_recorded_to_mp4(sim_process: type[SimProcess], ros_domain: int, tmp_path: Path) -> None:
    video = tmp_path / "camera.mp4"
    node = sim_process("fig3", video_path=str(video), real_time_factor=0.0)
    graph = RosGraph(ros_domain)
    graph.subscribe("/clock", Clock, depth=10)
    try:
        assert graph.spin_until(
            lambda: bool(graph.messages["/clock"]) and stamp_s(graph.messages["/clock"][-1]) > 2.0, 60.0
        ), node.output()
    finally:
        graph.close()
    assert node.stop() == 0, node.output()
    frames = list(iio.imiter(video))
    assert len(frames) >= 60 and frames[0].shape == (480, 640, 3)
    assert f"video: {len(frames)} frames" in node.output()


def test_the_side_camera_at_its_rate_with_main_frames_of_the_same_stamp(
    sim_process: type[SimProcess], ros_domain: int
) -> None:
    node = sim_process("fig3", side_camera="true", real_time_factor=0.5)
    graph = _listen(ros_domain)
    graph.subscribe("/camera_side/image_raw", Image, depth=30)
    graph.subscribe("/camera_side/camera_info", CameraInfo, depth=100)
    try:
        _wait_ready(graph, node)
        for messages in graph.messages.values():
            messages.clear()
        graph.spin_for(4.0)
        side_info = graph.messages["/camera_side/camera_info"]
        assert 8.0 <= sim_rate(side_info) <= 12.0, sim_rate(side_info)  # side_camera_rate: 10 Hz
        main_stamps = {stamp_s(m) for m in graph.messages["/camera/camera_info"]}
        window = [stamp_s(m) for m in side_info if min(main_stamps) <= stamp_s(m) <= max(main_stamps)]
        assert window and all(t in main_stamps for t in window)  # taken with a main camera frame
        image = graph.messages["/camera_side/image_raw"][-1]
        assert image.header.frame_id == side_info[-1].header.frame_id == "side_camera_optical_frame"
        assert (image.width, image.height, image.encoding) == (640, 480, "rgb8")
        camera = side_camera(resolve_problem("fig3"))
        assert np.allclose(side_info[-1].k, camera.k_matrix().ravel())
        assert "side camera at" in node.output()
    finally:
        graph.close()
    assert node.stop() == 0
