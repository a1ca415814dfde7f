"""sim_node as a process under attack: rejections and blow-ups on /diagnostics, topics keep their rate.

Each test starts its own nodes (subprocesses, own ROS domain, localhost discovery) and listens here.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from dlgp_bench.faults.graph import FaultGraph
from dlgp_bench.faults.hostile import HostileTopic, absurd_wrenches, hostile_topics
from dlgp_bringup.node_process import NodeProcess, params
from dlgp_bringup.ros_graph import RosGraph, sim_rate
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import Image
from support.problems import DATA
from visualization_msgs.msg import MarkerArray

TESTS = Path(__file__).resolve().parents[1]


def _latest(graph: RosGraph, node: str, name: str) -> DiagnosticStatus | None:
    for msg in reversed(graph.messages["/diagnostics"]):
        for status in msg.status:
            if status.hardware_id == node and status.name == f"{node}: {name}":
                return status
    return None


def _values(status: DiagnosticStatus | None) -> dict[str, str]:
    assert status is not None
    return {kv.key: kv.value for kv in status.values}


def test_absurd_wrenches_and_teleports_are_rejected_on_diagnostics_and_the_camera_goes_on(
    tmp_path: Path, ros_domain: int
) -> None:
    """The measurement of issue 12: 1 000 absurd wrenches at ~1 kHz, with perception in the graph."""
    graph = FaultGraph(tmp_path, ros_domain, real_time_factor=0.5)
    graph.listener.subscribe("/camera/image_raw", Image, depth=5)
    graph.listener.subscribe("/dlgp/block_poses", MarkerArray, depth=100)
    try:
        assert graph.wait_ready(), {n: p.output()[-2000:] for n, p in graph.nodes.items()}
        wrenches = HostileTopic("/sim/wrench", WrenchStamped, "sim_node", absurd_wrenches("A"))
        teleports = next(h for h in hostile_topics() if h.topic == "/sim/teleport")
        graph.flood(teleports, 60, 200.0)
        reached = graph.flood(wrenches, 1000, 1000.0)
        assert reached > 500.0, reached
        graph.listener.spin_for(2.5)
        for topic in ("/camera/image_raw", "/dlgp/block_poses"):
            graph.listener.messages[topic].clear()
        graph.listener.spin_for(4.0)
        camera = sim_rate(graph.listener.messages["/camera/image_raw"])
        poses = graph.listener.messages["/dlgp/block_poses"]
        assert camera > 20.0, f"camera at {camera:.1f} Hz of sim time (nominal 30)"
        assert len(poses) > 20 and sim_rate(poses) > 15.0, (
            f"{len(poses)} block poses, {sim_rate(poses):.1f} Hz"
        )
        inputs = graph.health[("sim_node", "sim_node: inputs")]
        # every wrench and teleport sent is invalid: each one sim_node took was rejected; the rest was
        # dropped by the subscription's queue before the node saw it (how many depends on the load)
        assert int(inputs["rejected /sim/wrench"]) == int(inputs["received /sim/wrench"]), inputs
        assert int(inputs["received /sim/wrench"]) >= 100, inputs
        assert int(inputs["rejected /sim/wrench: wrench force # N is above the limit # N"]) > 0
        assert int(inputs["rejected /sim/wrench: wrench torque # N·m is above the limit # N·m"]) > 0
        assert int(inputs["rejected /sim/teleport"]) == int(inputs["received /sim/teleport"]), inputs
        assert int(inputs["received /sim/teleport"]) >= 10, inputs
        for reason in (
            "inside the robot (panda_link#)",
            "outside the teleport box",
            "inside 'B'",
            "inside the table",
        ):
            assert any(reason in key for key in inputs), (reason, inputs)
        physics = graph.health[("sim_node", "sim_node: physics")]
        assert physics["blow-ups"] == "0" and physics["_level"] == "0", physics
        assert all(graph.alive().values())
        log = graph.nodes["sim_node"].output()
        assert "wrench torque 1e+12 N·m is above the limit 0.05 N·m" in log
    finally:
        exits = graph.close()
    assert exits == {"control_node": 0, "perception_node": 0, "sim_node": 0}


def test_a_blow_up_is_logged_reported_and_undone_and_every_topic_goes_on(
    tmp_path: Path, ros_domain: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """With the limits taken out (support.unchecked_sim_node), 1e9 N blows MuJoCo up: the node says so
    (log, /diagnostics ERROR with the cause), restores the state, and its camera keeps its rate."""
    monkeypatch.chdir(tmp_path)  # MuJoCo would write MUJOCO_LOG.TXT here
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]))
    problem = str(DATA / "tower_tool3.json")
    args = params(problem=problem, use_sim_time="true", stats_period=0.0, real_time_factor=0.5)
    node = NodeProcess("support.unchecked_sim_node", ros_domain, tmp_path / "sim.log", args)
    graph = RosGraph(ros_domain)
    graph.subscribe("/diagnostics", DiagnosticArray, depth=50)
    graph.subscribe("/camera/image_raw", Image, depth=5)
    graph.subscribe("/sim/ground_truth", MarkerArray, depth=100)
    try:
        assert graph.spin_until(
            lambda: _latest(graph, "sim_node", "physics") is not None or not node.alive(), 60.0
        )
        assert node.alive(), node.output()
        pusher = graph.publisher("/sim/wrench", WrenchStamped)
        graph.spin_for(1.0)
        msg = WrenchStamped()
        msg.header.frame_id = "A"
        msg.wrench.force.x, msg.wrench.torque.z = 1e9, 1e12
        for _ in range(5):
            pusher.publish(msg)
            graph.spin_for(0.3)

        def reported() -> bool:
            status = _latest(graph, "sim_node", "physics")
            return status is not None and int(_values(status)["blow-ups"]) >= 1

        assert graph.spin_until(reported, 10.0), node.output()[-3000:]
        status = _latest(graph, "sim_node", "physics")
        assert status is not None and status.level == DiagnosticStatus.ERROR, status
        values = _values(status)
        assert "QACC" in values["last blow-up cause"] and "wrench on A" in values["last blow-up cause"]
        assert values["restores"] == values["blow-ups"]
        for topic in ("/camera/image_raw", "/sim/ground_truth"):
            graph.messages[topic].clear()
        graph.spin_for(3.0)
        assert sim_rate(graph.messages["/camera/image_raw"]) > 20.0
        assert sim_rate(graph.messages["/sim/ground_truth"]) > 25.0
        log = node.output()
        assert "numerical blow-up: MuJoCo: Nan, Inf or huge value in QACC" in log
        assert "[ERROR]" in log and "cancelled pushes: A" in log
        assert "MuJoCo: Nan, Inf or huge value in QACC" in log  # MuJoCo's own warning, in the node's log
        assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
        assert node.alive()
    finally:
        graph.close()
    assert node.stop() == 0, node.output()[-2000:]
