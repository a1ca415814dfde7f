"""kill -9 of a node mid-task: the others hold the arm still, and the task goes on when it is back.

The graph is sim, perception and control on the fault bench's two-block problem
(:class:`dlgp_bench.faults.graph.FaultGraph`), each a subprocess in its own ROS domain; the move is
A onto B, published at 10 Hz as the planner would. For the planner's kill, planner_node runs too and
the task is its own: the problem's goal, A at (0.5, 0) on the table.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
from dlgp_bench.faults.graph import FaultGraph
from dlgp_bringup.ros_graph import DomainPool, stamp_s
from dlgp_description.panda import JOINT_NAMES
from dlgp_interfaces.actions import Action, BlockTarget
from dlgp_interfaces.block_poses import from_marker_array
from dlgp_sim.kinematics import tcp_pose
from dlgp_sim.scene_builder import build_scene
from dlgp_sim.scene_index import SceneIndex
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState

#: ROS domains of these tests (160-189 hold the fault bench's too).
domains = DomainPool(190, 20, stride=5)
#: Largest drift (m) of the hand allowed while a node is down.
HOLD_TOLERANCE = 0.002
#: Sim time (s) over which the hold is measured while perception is down.
HOLD_S = 1.5
MOVE = Action("move", "A", BlockTarget("B"))
#: Where the planner's test puts A (x, y in m): 0.43 m from the goal, in the camera's view and reach.
FAR_SPOT = np.array([0.25, 0.35])


def _carrying(graph: FaultGraph) -> bool:
    status = graph.status()
    return status.get("phase") == "transit" and (status.get("hand") or {}).get("holds") == "A"


def _holds(graph: FaultGraph) -> str | None:
    holds: str | None = (graph.status().get("hand") or {}).get("holds")
    return holds


def _start_carrying(graph: FaultGraph) -> None:
    assert graph.wait_ready(), {n: p.output()[-2000:] for n, p in graph.nodes.items()}
    publish = graph.publisher_of(MOVE, 0)
    assert graph.listener.spin_until(lambda: _carrying(graph), 120.0, every=publish), graph.status()
    graph.listener.spin_for(0.3)  # well into the transit: the hand moves


def _block(graph: FaultGraph, name: str = "A") -> np.ndarray:
    poses, _ = from_marker_array(graph.listener.last["/sim/ground_truth"])
    return np.array(next(p.position for p in poses if p.name == name))


def test_perception_killed_mid_task_the_arm_holds_and_the_task_completes_after_a_restart(
    tmp_path: Path,
) -> None:
    graph = FaultGraph(tmp_path, domains(), real_time_factor=0.5)
    try:
        _start_carrying(graph)
        publish = graph.publisher_of(MOVE, 0)
        graph.kill("perception_node")
        paused = graph.listener.spin_until(  # 0.5 s of sim time (pose_timeout), on a loaded machine 10 s
            lambda: "block poses stale" in graph.status().get("reason", ""), 60.0, every=publish
        )
        assert paused, graph.status()
        ee: list[tuple[float, np.ndarray]] = []
        graph.listener.subscribe(
            "/dlgp/ee_pose",
            PoseStamped,
            depth=100,
            callback=lambda m: ee.append(
                (stamp_s(m), np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z]))
            ),
            keep_all=False,
        )
        # windows in sim time (the sim runs at 0.5 x real time, far slower on a loaded machine): the hold
        # settles for 0.25 s, then is measured over 1.5 s (0.5 s and 3 s of wall time at 0.5)
        spans = lambda seconds: bool(ee) and ee[-1][0] - ee[0][0] >= seconds  # noqa: E731
        assert graph.listener.spin_until(lambda: spans(0.25), 60.0, every=publish), len(ee)
        del ee[:]
        block_before = _block(graph)
        assert graph.listener.spin_until(lambda: spans(HOLD_S), 90.0, every=publish), len(ee)
        assert graph.status()["state"] == "paused" and "block poses stale" in graph.status()["reason"]
        assert len(ee) > 50, len(ee)
        drift = max(float(np.linalg.norm(p - ee[0][1])) for _, p in ee)
        print(
            f"perception killed: the hand drifted {drift * 1e3:.3f} mm over {ee[-1][0] - ee[0][0]:.2f} s of "
            "sim time of stale poses"
        )
        assert drift <= HOLD_TOLERANCE, f"the hand drifted {drift * 1e3:.2f} mm while poses were stale"
        assert np.linalg.norm(_block(graph) - block_before) <= HOLD_TOLERANCE, "A stays in the hand"
        assert graph.status()["hand"]["holds"] == "A"
        graph.start("perception_node")
        done = graph.listener.spin_until(lambda: graph.finished(0), 150.0, every=publish)
        assert done and graph.status()["state"] == "done", graph.status()
        a, b = _block(graph, "A"), _block(graph, "B")
        assert np.linalg.norm(a[:2] - b[:2]) < 0.02 and abs(a[2] - b[2] - 0.05) < 0.005, (a, b)
    finally:
        exits = graph.close()
    assert exits["sim_node"] == 0 and exits["control_node"] == 0


def test_control_killed_mid_task_the_sim_holds_the_arm_on_stale_commands(tmp_path: Path) -> None:
    graph = FaultGraph(tmp_path, domains(), real_time_factor=0.5)
    model = build_scene(graph.problem)
    index = SceneIndex.of(model, graph.problem)
    fk = mujoco.MjData(model)
    states: list[tuple[float, np.ndarray]] = []

    def tcp_of(msg: JointState) -> None:
        order = [list(msg.name).index(name) for name in JOINT_NAMES]
        fk.qpos[np.concatenate([index.arm_qpos, index.finger_qpos])] = np.array(msg.position)[order]
        mujoco.mj_kinematics(model, fk)
        states.append((stamp_s(msg), tcp_pose(model, fk, index)[0].copy()))

    try:
        _start_carrying(graph)
        graph.kill("control_node")
        graph.listener.subscribe("/joint_states", JointState, depth=1000, callback=tcp_of, keep_all=False)
        # The last command is obeyed for effort_timeout (0.05 s), then the sim's joint PD catches the arm
        # from transit speed: it stops within a few cm and has settled 0.7 s later (measured: 16 mm, then
        # 0.00 mm from 0.7 s on). The hold is measured from 1 s after the kill, over 2 s of sim time.
        # sim-time windows; the wall-time timeouts leave room for a loaded machine (0.08 x real time seen)
        graph.listener.spin_until(lambda: bool(states) and states[-1][0] - states[0][0] > 1.0, 60.0)
        block_before = _block(graph)
        settled = states[-1]
        graph.listener.spin_until(lambda: states[-1][0] - settled[0] >= 2.0, 90.0)
        assert states[-1][0] - settled[0] >= 2.0, "2 s of sim time observed"
        stopping = max(float(np.linalg.norm(p - states[0][1])) for _, p in states)
        # the kill can come at the transit's top speed (0.4 m/s): the last command is obeyed for
        # effort_timeout (0.05 s, 20 mm), then the PD brakes (measured 11-16 mm more); 31 mm seen on CI
        assert stopping < 0.04, f"the arm took {stopping * 1e3:.1f} mm to stop"
        drift = max(float(np.linalg.norm(p - settled[1])) for t, p in states if t >= settled[0])
        print(
            f"control killed: stopped within {stopping * 1e3:.1f} mm, then drifted {drift * 1e3:.3f} mm over 2 s"
        )
        assert drift <= HOLD_TOLERANCE, f"the hand drifted {drift * 1e3:.2f} mm over 2 s on stale commands"
        assert np.linalg.norm(_block(graph) - block_before) <= HOLD_TOLERANCE, "A stays in the hand"
        assert graph.alive() == {"sim_node": True, "perception_node": True, "control_node": False}
        assert "no fresh effort command: holding the arm still" in graph.nodes["sim_node"].output()
    finally:
        exits = graph.close()
    assert exits["sim_node"] == 0 and exits["perception_node"] == 0


def test_planner_killed_mid_task_control_holds_the_arm_and_the_task_completes_after_a_restart(
    tmp_path: Path,
) -> None:
    """No action for control's ``action_timeout`` (1 s of sim time): it pauses ("/dlgp/action stale")
    and the arm holds still with the block; a new planner process plans from what it sees (A in the
    hand) and the goal is reached."""
    graph = FaultGraph(tmp_path, domains(), real_time_factor=0.5)
    ee: list[tuple[float, np.ndarray]] = []

    def on_ee(msg: PoseStamped) -> None:
        p = msg.pose.position
        ee.append((stamp_s(msg), np.array([p.x, p.y, p.z])))

    def sim_time_passes(seconds: float, timeout: float = 60.0) -> None:
        since = ee[-1][0]
        graph.listener.spin_until(lambda: ee[-1][0] - since >= seconds, timeout)

    try:
        assert graph.wait_ready(), {n: p.output()[-2000:] for n, p in graph.nodes.items()}
        # A far from the goal (0.5, 0): a transit of 0.43 m, longer than control's 1 s action timeout
        graph.teleport("A", *FAR_SPOT, 0.025)
        assert graph.listener.spin_until(lambda: np.linalg.norm(_block(graph)[:2] - FAR_SPOT) < 0.01, 20.0)
        graph.start("planner_node")
        lifted = lambda: graph.status().get("phase") in ("lift", "transit") and _holds(graph) == "A"  # noqa: E731
        assert graph.listener.spin_until(lifted, 150.0), (graph.status(), graph.plans[-1:])
        graph.listener.subscribe("/dlgp/ee_pose", PoseStamped, depth=100, callback=on_ee, keep_all=False)
        assert graph.listener.spin_until(lambda: bool(ee), 10.0)
        graph.kill("planner_node")
        killed = ee[-1]
        stale = lambda: "/dlgp/action stale" in graph.status().get("reason", "")  # noqa: E731
        assert graph.listener.spin_until(stale, 30.0), graph.status()
        paused = ee[-1]
        sim_time_passes(0.5)  # the hold settles
        held_from = len(ee)
        block_before = _block(graph)
        sim_time_passes(2.0)
        status = graph.status()
        assert status["state"] == "paused" and "/dlgp/action stale" in status["reason"], status
        assert status["hand"]["holds"] == "A", status
        hold = ee[held_from:]
        assert len(hold) > 50 and hold[-1][0] - hold[0][0] >= 1.9, (len(hold), hold[-1][0] - hold[0][0])
        drift = max(float(np.linalg.norm(p - hold[0][1])) for _, p in hold)
        print(
            f"planner killed in {status['phase']}: control went on {paused[0] - killed[0]:.2f} s of sim time "
            f"({np.linalg.norm(paused[1] - killed[1]) * 1e3:.0f} mm) to its action timeout, paused, and the "
            f"hand drifted {drift * 1e3:.3f} mm over {hold[-1][0] - hold[0][0]:.2f} s of sim time"
        )
        assert drift <= HOLD_TOLERANCE, f"the hand drifted {drift * 1e3:.2f} mm while the planner was gone"
        assert np.linalg.norm(_block(graph) - block_before) <= HOLD_TOLERANCE, "A stays in the hand"
        graph.start("planner_node")
        outcome = graph.planner_task(reset=False)
        print(f"planner restarted: {outcome}")
        assert outcome.state == "done", outcome
        assert graph.goal_holds()
    finally:
        exits = graph.close()
    assert exits == {"planner_node": 0, "control_node": 0, "perception_node": 0, "sim_node": 0}, exits
