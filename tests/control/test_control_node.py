"""control_node and sim_node as processes: a pick through the ROS graph, bad and stale input."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from dlgp_bench.control.ros_harness import Listener, NodeProcess, control_on_ground_truth, next_domain, params
from dlgp_interfaces.action_command import make_action_command
from dlgp_interfaces.actions import Action
from dlgp_interfaces.block_poses import from_marker_array
from dlgp_interfaces.problem import resolve_problem
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray


@pytest.fixture
def graph(tmp_path: Path) -> Iterator[tuple[Listener, NodeProcess, NodeProcess]]:
    """sim_node (fig3, no camera, half real time: CI machines are shared) and control_node, with ground
    truth standing in for perception, and a listener; all stopped at the end."""
    domain = next_domain()
    sim = NodeProcess(
        "dlgp_sim.sim_node",
        domain,
        tmp_path / "sim.log",
        params(problem="fig3", camera_enabled="false", real_time_factor=0.5, stats_period=0.0),
    )
    control = control_on_ground_truth(domain, tmp_path, stats_path=tmp_path / "stats.json")
    listener = Listener(domain)
    listener.subscribe("/sim/ground_truth", MarkerArray, depth=10, keep_all=False)
    listener.subscribe("/dlgp/ee_pose", PoseStamped, depth=10, keep_all=False)
    listener.subscribe("/sim/effort_command", JointState, depth=10, keep_all=False)
    yield listener, sim, control
    listener.close()
    assert control.stop() == 0, control.output()
    sim.stop()


def latest_status(listener: Listener) -> dict[str, Any]:
    return listener.statuses[-1] if listener.statuses else {}


def test_a_pick_through_the_ros_graph(
    graph: tuple[Listener, NodeProcess, NodeProcess], tmp_path: Path
) -> None:
    listener, sim, control = graph
    ready = listener.spin_until(
        lambda: latest_status(listener).get("state") == "idle" or not (sim.alive() and control.alive()), 90.0
    )
    assert ready and control.alive() and sim.alive(), control.output() + sim.output()
    first = listener.statuses[0]  # before the first block poses: holding still, saying why
    assert first["state"] in ("paused", "idle")
    if first["state"] == "paused":
        assert "no block poses" in first["reason"]
    problem = resolve_problem("fig3")
    command = make_action_command("ros-test", 0, 0.0, Action("pick", "A"), problem)
    text = json.dumps(command.to_dict())

    def publish() -> None:  # the planner republishes its first action at 10 Hz
        listener.action.publish(String(data=text))

    done = listener.spin_until(
        lambda: latest_status(listener).get("state") in ("done", "failed"), 120.0, every=publish
    )
    status = latest_status(listener)
    assert done and status["state"] == "done", (status, control.output())
    assert status["hand"]["holds"] == "A"
    assert status["action"] == {"plan_id": "ros-test", "seq": 0, "kind": "pick", "object": "A"}
    phases = [s["phase"] for s in listener.statuses]
    for phase in ("approach", "descend", "grasp", "lift"):
        assert phase in phases
    poses, _ = from_marker_array(listener.last["/sim/ground_truth"])
    block = next(p for p in poses if p.name == "A")
    assert block.position[2] > 0.1  # lifted off the table
    ee = listener.last["/dlgp/ee_pose"]
    assert ee.header.frame_id == "world"
    assert abs(ee.pose.position.x - block.position[0]) < 0.01
    effort = listener.last["/sim/effort_command"]
    assert list(effort.name) == [f"panda_joint{i}" for i in range(1, 8)]

    # malformed input: the node says why in its status, holds still, and does not crash
    listener.action.publish(String(data="{not json"))
    paused = listener.spin_until(lambda: latest_status(listener).get("state") == "paused", 20.0)
    assert paused, listener.statuses[-3:]
    assert "rejected /dlgp/action" in latest_status(listener)["reason"]
    assert latest_status(listener)["hand"]["holds"] == "A"
    assert control.alive()

    # the simulator goes away: no joint states, the node says so and keeps running
    listener.action.publish(String(data=text))
    sim.stop()
    silent = listener.spin_until(
        lambda: "/joint_states stale" in latest_status(listener).get("reason", ""), 20.0
    )
    assert silent, listener.statuses[-2:]
    assert control.alive()
