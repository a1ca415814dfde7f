"""The full graph the fault bench and tests attack: sim_node, perception_node and control_node as
processes on a two-block problem, planner_node when asked, and an observer that floods, measures and
gives the graph a task.

Two kinds of task: without the planner, a :meth:`FaultGraph.move` the observer publishes at 10 Hz as
the planner would (A onto B, or back); with it, a :meth:`FaultGraph.planner_task`: A teleported back
to its start, then the problem's goal (A alone at (0.5, 0) on the table) reached by the planner (its
plans, control's moves), judged from the simulator's ground truth (:mod:`dlgp_bringup.goal`). The
teleport also puts A where the camera sees it: after a move the hand hovers over the block it placed
and hides it, and a planner that did not make that move (it was started after it) cannot know where
the block went.

Only documented topics and types are used (docs/spec/ros-graph.md, docs/action-format.md): the nodes'
health comes from their ``/diagnostics``, the task from ``/dlgp/action_status`` and ``/dlgp/plan``.
Rates are measured here in wall time (messages received per wall second). Lengths in m.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from dlgp_bringup.goal import GoalWatch, goal_reached
from dlgp_bringup.node_process import NodeProcess, params
from dlgp_bringup.ros_graph import stamp_s
from dlgp_interfaces.action_command import make_action_command
from dlgp_interfaces.actions import Action, BlockTarget, TableTarget
from dlgp_interfaces.block_poses import BlockPose, from_marker_array
from dlgp_interfaces.problem import Problem, parse_problem, save_problem
from geometry_msgs.msg import PoseStamped, TransformStamped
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
    "/dlgp/plan": ("planner_node", String),
}
#: Every node the graph can run, and its module.
MODULES = {
    "sim_node": "dlgp_sim.sim_node",
    "perception_node": "dlgp_perception.perception_node",
    "control_node": "dlgp_control.control_node",
    "planner_node": "dlgp_planner.planner_node",
}


def two_blocks() -> Problem:
    """Blocks A and B (5 cm) on the table, 0.4 m apart; the moves are A onto B and back. The goal (the
    planner's task): A alone at (0.5, 0) on the table (:func:`~dlgp_bench.control.scenarios.problem_doc`)."""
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


@dataclass(frozen=True)
class PlannerOutcome:
    """How a planner task ended: ``state`` done / timeout / teleport refused, the reason (the
    planner's last plan and control's status when not done), the wall time it took (s) and how many
    plans (plan ids) the planner made for it."""

    state: str
    reason: str
    seconds: float
    plans: int

    def __str__(self) -> str:
        if self.state == "done":
            return f"done (planner: {self.plans} plan(s), {self.seconds:.0f} s)"
        return f"{self.state}: {self.reason}"[:160]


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
        self.plans: list[dict[str, Any]] = []
        self.listener.subscribe("/dlgp/plan", String, depth=100, callback=self._on_plan, keep_all=False)
        self.health: dict[tuple[str, str], dict[str, str]] = {}
        self.listener.subscribe(
            "/diagnostics", DiagnosticArray, depth=50, callback=self._on_diagnostics, keep_all=False
        )
        self.moves = 0

    # -- nodes ------------------------------------------------------------------------------------
    def start(self, node: str) -> NodeProcess:
        """(Re)start ``node`` (one of :data:`MODULES`)."""
        if node not in MODULES:
            raise ValueError(f"no node {node!r} in this graph")
        common = {"problem": str(self.problem_path), "use_sim_time": "true", "stats_period": 0.0}
        log = self.folder / f"{node}-{sum(1 for p in self.folder.glob(f'{node}*.log'))}.log"
        extra = {"real_time_factor": self.real_time_factor} if node == "sim_node" else {}
        process = NodeProcess(MODULES[node], self.domain, log, params(**common, **extra))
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

    def _on_plan(self, msg: String) -> None:
        self.plans.append(json.loads(msg.data))
        del self.plans[:-100]

    def rejected(self, node: str, topic: str) -> int:
        """Messages on ``topic`` that ``node`` reported rejected in its latest ``/diagnostics``."""
        return sum(
            int(values.get(f"rejected {topic}", "0"))
            for (hardware, _), values in self.health.items()
            if hardware == node
        )

    def received(self, node: str, topic: str) -> int:
        """Messages on ``topic`` that reached ``node``'s callback, by its latest ``/diagnostics``."""
        return sum(
            int(values.get(f"received {topic}", "0"))
            for (hardware, _), values in self.health.items()
            if hardware == node
        )

    def status(self) -> dict[str, Any]:
        return self.listener.statuses[-1] if self.listener.statuses else {}

    def wait_ready(self, timeout: float = 120.0) -> bool:
        """Until control is idle (or, with the planner, has a status), block poses come and every
        running node has said how it is (and the planner has published a plan)."""

        def ready() -> bool:
            nodes = {hardware for hardware, _ in self.health}
            planner = "planner_node" in self.nodes
            return (
                (self.status().get("state") == "idle" or (planner and bool(self.status())))
                and self.listener.counts["/dlgp/block_poses"] > 0
                and set(self.nodes) <= nodes
                and (not planner or bool(self.plans))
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

    def truth(self) -> dict[str, BlockPose]:
        """The simulator's latest ground truth, by name (empty before the first)."""
        msg = self.listener.last.get("/sim/ground_truth")
        return {} if msg is None else {p.name: p for p in from_marker_array(msg)[0]}

    def goal_holds(self) -> bool:
        """Whether the problem's goal holds now by ground truth and control's hand (:func:`goal_reached`)."""
        return goal_reached(self.problem, self.truth(), (self.status().get("hand") or {}).get("holds"))

    def teleport(self, name: str, x: float, y: float, z: float) -> None:
        """Put ``name`` at (x, y, z) (m, world), upright, through ``/sim/teleport``."""
        msg = TransformStamped()
        msg.header.frame_id, msg.child_frame_id = "world", name
        t = msg.transform.translation
        t.x, t.y, t.z = x, y, z
        msg.transform.rotation.w = 1.0
        self.listener.publish("/sim/teleport", msg)

    def planner_task(self, timeout: float = 150.0, reset: bool = True) -> PlannerOutcome:
        """The planner's task: with ``reset``, A is teleported back to its start (a documented
        disturbance) and must be there by ground truth within 10 s; then done when the goal has held
        for 1 s of sim time (:class:`GoalWatch`, ground truth) while the planner's latest
        ``/dlgp/plan`` is a solved plan, made after the task began, with every action done (``seq`` =
        ``makespan``). Without ``reset`` the task goes on from where the world is (a block in the hand)."""
        start = time.monotonic()
        before = {doc.get("plan_id") for doc in self.plans}
        if reset:
            x, y, _ = A_POSE
            self.teleport("A", x, y, 0.025)
            moved = self.listener.spin_until(
                lambda: "A" in self.truth() and math.dist(self.truth()["A"].position[:2], (x, y)) < 0.01, 10.0
            )
            if not moved:
                return PlannerOutcome("teleport refused", "A not seen back at its start", 10.0, 0)
        watch = GoalWatch(self.problem)

        def done() -> bool:
            clock = self.listener.last.get("/clock")
            held = clock is not None and watch.update(
                stamp_s(clock), self.truth(), (self.status().get("hand") or {}).get("holds")
            )
            plan = self.plans[-1] if self.plans else {}
            finished = plan.get("status") == "solved" and plan.get("seq") == plan.get("makespan")
            return held and finished and plan.get("plan_id") not in before

        ended = self.listener.spin_until(done, timeout)
        made = {doc.get("plan_id") for doc in self.plans} - before - {None}
        seconds = time.monotonic() - start
        if ended:
            return PlannerOutcome("done", "", seconds, len(made))
        plan = self.plans[-1] if self.plans else {}
        status = self.status()
        reason = (
            f"plan {plan.get('status')} {plan.get('seq')}/{plan.get('makespan')} "
            f"({plan.get('reason') or (plan.get('monitor') or {}).get('reason', '')}); "
            f"control {status.get('state')}: {status.get('reason', '')}"
        )
        return PlannerOutcome("timeout", reason, seconds, len(made))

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
