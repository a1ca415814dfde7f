"""perception_node in a real ROS graph: sim_node and perception_node as subprocesses, measured here."""

from __future__ import annotations

import contextlib
import itertools
import math
from collections.abc import Iterator
from pathlib import Path

import pytest
from dlgp_bringup.node_process import NodeProcess, params
from dlgp_bringup.ros_graph import DomainPool, RosGraph
from dlgp_interfaces.block_poses import TOOL_ID, BlockPose, from_marker_array, stamp_to_seconds
from dlgp_interfaces.problem import save_problem
from dlgp_planner.generators.families import generate
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import CameraInfo, Image
from visualization_msgs.msg import MarkerArray

_DOMAINS = DomainPool(100, 30, stride=3)


@pytest.fixture
def graph(tmp_path: Path) -> Iterator[tuple[RosGraph, NodeProcess, NodeProcess]]:
    domain = _DOMAINS()
    problem = tmp_path / "tower_tool-4-s1.json"
    save_problem(generate("tower_tool", 4, seed=1), problem)
    common = {"problem": str(problem), "use_sim_time": "true"}
    # A third of real time, so that the measurement does not depend on how busy this machine's two cores are
    # (the bench measures the node at full speed).
    sim_params = {**common, "stats_period": 0.0, "real_time_factor": 0.3}
    sim = NodeProcess("dlgp_sim.sim_node", domain, tmp_path / "sim.log", params(**sim_params))
    perception = NodeProcess(
        "dlgp_perception.perception_node", domain, tmp_path / "perception.log", params(**common)
    )
    listener = RosGraph(domain, "perception_test")
    listener.subscribe("/dlgp/block_poses", MarkerArray)
    listener.subscribe("/sim/ground_truth", MarkerArray)
    listener.subscribe("/camera/camera_info", CameraInfo)
    yield listener, sim, perception
    listener.close()
    perception.stop()
    sim.stop()


def _records(msg: MarkerArray) -> dict[str, BlockPose]:
    poses, errors = from_marker_array(msg)
    assert errors == []
    return {p.name: p for p in poses}


def _frame_time(msg: MarkerArray) -> float:
    """The image time of a block_poses message: the newest of its stamps."""
    return max(stamp_to_seconds(m.header.stamp) for m in msg.markers)


def test_block_poses_at_the_camera_rate_match_the_ground_truth(
    graph: tuple[RosGraph, NodeProcess, NodeProcess],
) -> None:
    listener, sim, perception = graph
    poses = listener.messages["/dlgp/block_poses"]
    truth = listener.messages["/sim/ground_truth"]
    assert listener.spin_until(lambda: len(poses) >= 60, timeout=120.0), (
        f"{len(poses)} block_poses\n{perception.output()}\n{sim.output()}"
    )
    # One marker per block and for the tool, the contract's fields.
    first = _records(poses[-1])
    true_now = _records(truth[-1])
    assert set(first) == set(true_now)
    assert first["hook"].kind == "tool" and first["hook"].marker_id == TOOL_ID
    # The camera rate, in sim time, from the image stamps carried by the messages.
    times = [_frame_time(m) for m in poses[10:]]
    assert all(b > a for a, b in itertools.pairwise(times))
    rate = (len(times) - 1) / (times[-1] - times[0])
    assert 27.0 <= rate <= 33.0, rate
    # Every image is answered, stamped with its own time.
    image_times = {stamp_to_seconds(m.header.stamp) for m in listener.messages["/camera/camera_info"]}
    window = [t for t in image_times if times[0] <= t <= times[-1]]
    answered = set(times)
    assert sum(t in answered for t in window) >= 0.95 * len(window)
    # Static scene: everything seen in a frame is within 2 mm / 1 deg of the truth (tool frame included).
    true_now = _records(truth[-1])
    checked = 0
    for msg in poses[10:]:
        t = _frame_time(msg)
        for name, rec in _records(msg).items():
            if rec.stamp != t:
                continue  # not seen in this frame (stacked below, under the arm)
            ref = true_now[name]
            assert math.dist(rec.position, ref.position) < 0.002, (name, rec, ref)
            assert abs(math.remainder(rec.yaw - ref.yaw, 2 * math.pi)) < math.radians(1.0)
            checked += 1
    assert checked >= 3 * 40

    # A teleported block is published at its new place within two camera frames.
    tf = TransformStamped()
    tf.header.frame_id = "world"
    tf.child_frame_id = "A"
    height = true_now["A"].scale[2]
    tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z = 0.62, 0.3, height / 2
    tf.transform.rotation.z, tf.transform.rotation.w = math.sin(0.25), math.cos(0.25)
    target = (0.62, 0.3, height / 2)
    listener.publish("/sim/teleport", tf)

    def moved_in_truth() -> bool:
        return any(math.dist(_records(m)["A"].position, target) < 0.003 for m in truth[-30:])

    assert listener.spin_until(moved_in_truth, timeout=30.0), sim.output()
    t_move = min(
        stamp_to_seconds(m.markers[0].header.stamp)
        for m in truth
        if math.dist(_records(m)["A"].position, target) < 0.003
    )
    n_before = len(poses)
    assert listener.spin_until(lambda: len(poses) >= n_before + 10, timeout=60.0)
    after = [m for m in poses if _frame_time(m) >= t_move - 1e-6]
    frames_to_see = next(
        i for i, m in enumerate(after) if math.dist(_records(m)["A"].position, target) < 0.003
    )
    assert frames_to_see <= 1, f"seen at the new place on frame {frames_to_see + 1} after the teleport"

    # Garbage on the image topic is dropped with a logged reason; the node goes on.
    bad = Image()
    bad.width, bad.height, bad.encoding, bad.step = 640, 480, "yuv422", 1280
    bad.data = bytes(100)
    for _ in range(3):
        listener.publish("/camera/image_raw", bad)
    n_before = len(poses)
    assert listener.spin_until(lambda: len(poses) >= n_before + 15, timeout=60.0)
    assert perception.alive()
    assert listener.spin_until(lambda: "image dropped" in perception.output(), timeout=10.0)
    assert perception.stop() == 0


@contextlib.contextmanager
def _two_nodes(
    tmp_path: Path, name: str, sim_params: dict[str, object], perception_params: dict[str, object]
) -> Iterator[tuple[RosGraph, NodeProcess, NodeProcess, list[MarkerArray], list[MarkerArray]]]:
    """sim_node and perception_node with these parameters, a listener of /dlgp/block_poses and
    /sim/ground_truth; yields them once both topics have flowed (20 poses, 5 truths), stops all."""
    domain = _DOMAINS()
    sim = NodeProcess("dlgp_sim.sim_node", domain, tmp_path / "sim.log", params(**sim_params))
    perception = NodeProcess(
        "dlgp_perception.perception_node", domain, tmp_path / "perception.log", params(**perception_params)
    )
    listener = RosGraph(domain, name)
    listener.subscribe("/dlgp/block_poses", MarkerArray)
    listener.subscribe("/sim/ground_truth", MarkerArray)
    try:
        poses, truths = listener.messages["/dlgp/block_poses"], listener.messages["/sim/ground_truth"]
        # Both topics: discovery of the two publishers may complete at different times.
        assert listener.spin_until(lambda: len(poses) >= 20 and len(truths) >= 5, timeout=120.0), (
            perception.output()
        )
        yield listener, sim, perception, poses, truths
    finally:
        listener.close()
        perception.stop()
        sim.stop()


def test_extrinsics_from_the_board_when_the_camera_is_not_where_the_problem_says(tmp_path: Path) -> None:
    """sim_node's camera 4 cm off and tilted from the problem's, the board printed on the table;
    perception_node with ``extrinsics:=board`` measures the real pose and its block poses are right."""
    problem = tmp_path / "op-6-s0.json"
    save_problem(generate("op", 6, seed=0), problem)
    common = {"problem": str(problem), "use_sim_time": "true"}
    sim_params = {
        **common,
        "stats_period": 0.0,
        "real_time_factor": 0.3,
        "marker_board": "true",
        "camera_position": "[0.54, 0.03, 1.15]",
        "camera_lookat": "[0.52, -0.02, 0.0]",
    }
    board = {**common, "extrinsics": "board", "board_frames": 3}
    with _two_nodes(tmp_path, "perception_board_test", sim_params, board) as (
        _,
        _,
        perception,
        poses,
        truths,
    ):
        log = perception.output()
        assert "camera pose from the board" in log and "camera_pose:=[" in log, log
        moved_mm = float(log.split(" mm and ")[0].rsplit(" ", 1)[-1])
        assert moved_mm > 30.0  # the problem's camera would have been this far off
        truth = _records(truths[-1])
        checked = 0
        for msg in poses[5:]:
            t = _frame_time(msg)
            for name, rec in _records(msg).items():
                if rec.stamp == t:
                    assert math.dist(rec.position, truth[name].position) < 0.003, (name, rec, truth[name])
                    checked += 1
        assert checked >= 5 * 15


def test_the_side_camera_measures_what_the_main_camera_cannot_see(tmp_path: Path) -> None:
    """The main camera turned away from the table (sim and perception told alike) sees no block; with
    ``side_camera:=true`` on both nodes the blocks are published from the side camera's frames, fresh
    and within 3 mm of the ground truth, and the node's log names both cameras."""
    problem = tmp_path / "op-6-s1.json"
    save_problem(generate("op", 6, seed=1), problem)
    common = {"problem": str(problem), "use_sim_time": "true", "side_camera": "true"}
    away = {"camera_position": "[-1.5, 0.0, 1.0]", "camera_lookat": "[-3.0, 0.0, 1.0]"}
    sim_params = {**common, **away, "stats_period": 0.0, "real_time_factor": 0.3}
    nodes = _two_nodes(tmp_path, "perception_side_test", sim_params, {**common, **away})
    with nodes as (listener, _, perception, poses, truths):
        assert listener.spin_until(lambda: len(poses) >= 30, timeout=120.0), perception.output()
        log = perception.output()
        assert "side camera at" in log and "estimating from it too" in log, log
        truth = _records(truths[-1])
        last = poses[-1]
        newest = _frame_time(last)
        fresh = {n: r for n, r in _records(last).items() if newest - r.stamp < 0.2 and r.stamp > 0.0}
        blocks = {n for n, r in truth.items() if r.kind == "block"}
        assert len(fresh.keys() & blocks) >= 4, (sorted(fresh), log)
        for name, rec in fresh.items():
            assert math.dist(rec.position, truth[name].position) < 0.003, (name, rec, truth[name])

        # Hostile input on the side camera's topics: dropped with a logged reason, the node goes on.
        bad = Image()
        bad.width, bad.height, bad.encoding, bad.step = 640, 480, "rgb8", 1920
        bad.data = bytes(100)  # short data
        zero = CameraInfo()
        zero.width, zero.height = 640, 480
        for _ in range(3):
            listener.publish("/camera_side/image_raw", bad)
            listener.publish("/camera_side/camera_info", zero)
        n_before = len(poses)
        assert listener.spin_until(lambda: len(poses) >= n_before + 15, timeout=60.0)
        assert perception.alive()
        assert listener.spin_until(
            lambda: (
                "image dropped (/camera_side/image_raw)" in perception.output()
                and "side camera_info rejected" in perception.output()
            ),
            timeout=10.0,
        ), perception.output()
        assert perception.stop() == 0
