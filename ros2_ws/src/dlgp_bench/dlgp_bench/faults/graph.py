"""The full graph the fault bench and tests attack: sim_node, perception_node and control_node as
processes on a two-block problem, and an observer that floods, measures and moves.

Only documented topics and types are used (docs/spec/ros-graph.md, docs/action-format.md): the nodes'
health comes from their ``/diagnostics``, the task from ``/dlgp/action_status``. Rates are measured
here in wall time (messages received per wall second). Lengths in m.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from dlgp_bringup.node_process import NodeProcess, params
from dlgp_interfaces.action_command import make_action_command
from dlgp_interfaces.actions import Action, BlockTarget, TableTarget
from dlgp_interfaces.problem import Problem, parse_problem, save_problem
from geometry_msgs.msg import PoseStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from dlgp_bench.control.ros_harness import Listener
from dlgp_bench.control.scenarios import problem_doc
from dlgp_bench.faults.hostile import HostileTopic

#: Where the two blocks stand (x, y, yaw of their centres; 5 cm cubes).
A_POSE = (0.45, 0.2, 0.0)
B_POSE = (0.45, -0.2, 0.0)
#: The outputs whose rates are measured after each attack, and the node that publishes each.
OUTPUTS: dict[str, tuple[str, Any]] = {
    "/clock": ("sim_node", Clock),
    "/joint_states": ("sim_node", JointState),
    "/camera/image_raw": ("sim_node", Image),
    "/dlgp/block_poses": ("perception_node", MarkerArray),
    "/sim/effort_command": ("control_node", JointState),
    "/dlgp/action_status": ("control_node", String),
}


def two_blocks() -> Problem:
    """Blocks A and B (5 cm) on the table, 0.4 m apart; the moves are A onto B and back."""
    blocks = [
        {"name": "A", "marker_id": 0, "size": 0.05, "height": 0.05, "pose": list(A_POSE)},
        {"name": "B", "marker_id": 1, "size": 0.05, "height": 0.05, "pose": list(B_POSE)},
    ]
    return parse_problem(problem_doc(blocks, name="fault-bench"))


@dataclass(frozen=True)
class MoveOutcome:
    """How a move ended: ``state`` done / failed / timeout, the reason, and the wall time it took (s)."""

    state: str
    reason: str
    seconds: float

    def __str__(self) -> str:
        return self.state if self.state == "done" else f"{self.state}: {self.reason}"[:120]


class FaultGraph:
    """sim, perception and control on :func:`two_blocks`, their logs in ``folder``, in ROS ``domain``.

    ``real_time_factor``: the sim's pace (the machine is shared: 0.5 leaves room for the three nodes).
    """

    def __init__(self, folder: Path, domain: int, real_time_factor: float = 0.5) -> None:
        self.folder, self.domain = folder, domain
        self.problem = two_blocks()
        self.problem_path = folder / "fault-bench.json"
        save_problem(self.problem, self.problem_path)
        self.real_time_factor = real_time_factor
        self.nodes: dict[str, NodeProcess] = {}
        self.start("sim_node")
        self.start("perception_node")
        self.start("control_node")
        self.listener = Listener(domain)
        for topic, (_, kind) in OUTPUTS.items():
            if topic != "/dlgp/action_status":
                self.listener.subscribe(topic, kind, depth=5 if kind is Image else 100, keep_all=False)
        self.listener.subscribe("/dlgp/ee_pose", PoseStamped, depth=100, keep_all=False)
        self.listener.subscribe("/sim/ground_truth", MarkerArray, depth=10, keep_all=False)
        self.health: dict[tuple[str, str], dict[str, str]] = {}
        self.listener.subscribe(
            "/diagnostics", DiagnosticArray, depth=50, callback=self._on_diagnostics, keep_all=False
        )
        self.moves = 0

    # -- nodes ------------------------------------------------------------------------------------
    def start(self, node: str) -> NodeProcess:
        """(Re)start ``node`` (sim_node, perception_node or control_node)."""
        common = {"problem": str(self.problem_path), "use_sim_time": "true", "stats_period": 0.0}
        log = self.folder / f"{node}-{sum(1 for p in self.folder.glob(f'{node}*.log'))}.log"
        if node == "sim_node":
            args = params(**common, real_time_factor=self.real_time_factor)
            process = NodeProcess("dlgp_sim.sim_node", self.domain, log, args)
        elif node == "perception_node":
            process = NodeProcess("dlgp_perception.perception_node", self.domain, log, params(**common))
        elif node == "control_node":
            process = NodeProcess("dlgp_control.control_node", self.domain, log, params(**common))
        else:
            raise ValueError(f"no node {node!r} in this graph")
        self.nodes[node] = process
        return process

    def kill(self, node: str) -> None:
        """``kill -9`` ``node``, and wait for it to be gone."""
        process = self.nodes[node].process
        process.kill()
        process.wait(timeout=10.0)

    def alive(self) -> dict[str, bool]:
        return {name: process.alive() for name, process in self.nodes.items()}

    def close(self) -> dict[str, int]:
        """Stop everything; each node's exit status."""
        self.listener.close()
        return {name: process.stop() for name, process in reversed(list(self.nodes.items()))}

    # -- observation ------------------------------------------------------------------------------
    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            values["_level"] = str(status.level[0] if isinstance(status.level, bytes) else status.level)
            values["_message"] = status.message
            self.health[(status.hardware_id, status.name)] = values

    def rejected(self, node: str, topic: str) -> int:
        """Messages on ``topic`` that ``node`` reported rejected in its latest ``/diagnostics``."""
        return sum(
            int(values.get(f"rejected {topic}", "0"))
            for (hardware, _), values in self.health.items()
            if hardware == node
        )

    def status(self) -> dict[str, Any]:
        return self.listener.statuses[-1] if self.listener.statuses else {}

    def wait_ready(self, timeout: float = 120.0) -> bool:
        """Until control is idle, block poses come and every node has said how it is."""

        def ready() -> bool:
            nodes = {hardware for hardware, _ in self.health}
            return (
                self.status().get("state") == "idle"
                and self.listener.counts["/dlgp/block_poses"] > 0
                and {"sim_node", "perception_node", "control_node"} <= nodes
            )

        return (
            self.listener.spin_until(lambda: ready() or not all(self.alive().values()), timeout) and ready()
        )

    def rates(self, seconds: float = 3.0) -> dict[str, float]:
        """Messages per wall second received on each of :data:`OUTPUTS` over ``seconds``."""
        before = {topic: self.listener.counts[topic] for topic in OUTPUTS}
        start = time.monotonic()
        self.listener.spin_for(seconds)
        span = time.monotonic() - start
        return {topic: (self.listener.counts[topic] - before[topic]) / span for topic in OUTPUTS}

    # -- attacks ----------------------------------------------------------------------------------
    def flood(self, hostile: HostileTopic, count: int, rate_hz: float = 1000.0) -> float:
        """Send ``count`` hostile messages on ``hostile.topic`` at up to ``rate_hz``; the rate reached (Hz)."""
        publisher = self.listener.publisher(hostile.topic, hostile.kind, depth=10)
        schedule = list(hostile.schedule(count))
        start = time.monotonic()
        for i, (_, message) in enumerate(schedule):
            publisher.publish(message)
            ahead = start + (i + 1) / rate_hz - time.monotonic()
            if ahead > 0.0:
                time.sleep(ahead)
            if i % 100 == 99:
                self.listener.executor.spin_once(timeout_sec=0.0)
        return count / max(time.monotonic() - start, 1e-9)

    # -- the task ---------------------------------------------------------------------------------
    def next_move(self) -> Action:
        """A onto B, then A back to its spot, and so on."""
        if self.moves % 2 == 0:
            return Action("move", "A", BlockTarget("B"))
        return Action("move", "A", TableTarget(A_POSE))

    def publisher_of(self, action: Action, seq: int) -> Callable[[], None]:
        """A function publishing ``action`` as document ``seq`` of plan ``fault-bench`` (call at 10 Hz)."""
        text = json.dumps(make_action_command("fault-bench", seq, 0.0, action, self.problem).to_dict())
        return lambda: self.listener.action.publish(String(data=text))

    def finished(self, seq: int) -> bool:
        """Whether the latest status is document ``seq`` done or failed."""
        status = self.status()
        return (status.get("action") or {}).get("seq") == seq and status.get("state") in ("done", "failed")

    def move(self, timeout: float = 150.0, action: Action | None = None) -> MoveOutcome:
        """Publish the next move at 10 Hz (as the planner would) until it is done or failed."""
        action = action if action is not None else self.next_move()
        seq = self.moves
        start = time.monotonic()
        ended = self.listener.spin_until(
            lambda: self.finished(seq), timeout, every=self.publisher_of(action, seq)
        )
        self.moves += 1
        status = self.status()
        state = str(status.get("state")) if ended else "timeout"
        return MoveOutcome(state, str(status.get("reason", "")), time.monotonic() - start)
