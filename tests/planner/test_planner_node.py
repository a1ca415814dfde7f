"""planner_node as a process, fed by a scripted world through the ROS graph: the sim clock, block poses
(ground-truth-like, of fig3) and action statuses from this process; its plans and actions read back.

Checked: the plans validate from the perceived state, the first action is DTS's on that state, a done
action advances ``seq`` under the same ``plan_id``, a teleported block gives a new ``plan_id`` within
two cycles, the goal is reached, hostile input on both topics is logged and ignored, and the node's
``/diagnostics`` tell its cycle, its inputs' staleness, its rejections by reason and its plan.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from dlgp_bench.faults.hostile import HOSTILE_TOPICS
from dlgp_bench.planner.scripted_world import ScriptedWorld
from dlgp_bringup.node_process import NodeProcess, params
from dlgp_bringup.ros_graph import DomainPool, RosGraph
from dlgp_interfaces.action_command import ActionCommand, parse_action_command
from dlgp_interfaces.action_status import State, status_document
from dlgp_interfaces.block_poses import BlockPose, seconds_to_stamp, stamp_to_seconds, to_marker_array
from dlgp_interfaces.documents import check_schema
from dlgp_interfaces.problem import resolve_problem
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.feasibility import goal_conflicts
from dlgp_planner.perceived_state import perceive_state
from dlgp_planner.validate import validate_plan
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

#: ROS domains (170-184) of the planner node's test graphs (185-199: the episodes).
_DOMAINS = DomainPool(170, 15, stride=5)
TICK = 0.02  # s of sim time (and about as much wall time) per step of the scripted world's clock


class ScriptedGraph:
    """The observer: publishes the clock, the world's poses (every tick) and the controller's status
    (every 0.1 s), carries out the planner's actions in the scripted world, and records the plans."""

    def __init__(self, graph: RosGraph, world: ScriptedWorld) -> None:
        self.graph, self.world = graph, world
        self.now = 1.0
        self.next_status = 0.0
        self.plans: list[dict[str, Any]] = []
        self.actions: list[ActionCommand] = []
        self.sent_poses: dict[float, dict[str, BlockPose]] = {}
        self.sent_holds: dict[float, str | None] = {}
        graph.subscribe(
            "/dlgp/plan", String, callback=lambda m: self.plans.append(json.loads(m.data)), keep_all=False
        )
        graph.subscribe("/dlgp/action", String, callback=self._on_action, keep_all=False)
        self.pub_clock = graph.publisher("/clock", Clock)
        self.pub_poses = graph.publisher("/dlgp/block_poses", MarkerArray)
        self.pub_status = graph.publisher("/dlgp/action_status", String)
        self.paused = False

    def _on_action(self, msg: String) -> None:
        command = parse_action_command(msg.data)
        self.actions.append(command)
        if not self.paused:
            before = (self.world.state_name, self.world.command)
            self.world.receive(command)
            if (self.world.state_name, self.world.command) != before:  # on change, as control_node
                self.pub_status.publish(String(data=json.dumps(self.status_doc())))

    def tick(self) -> None:
        self.now = round(self.now + TICK, 6)
        self.pub_clock.publish(Clock(clock=seconds_to_stamp(self.now)))
        poses = self.world.poses(self.now)
        self.sent_poses[self.now] = poses
        self.sent_holds[self.now] = self.world.state.held
        self.pub_poses.publish(to_marker_array(list(poses.values())))
        if self.now >= self.next_status:
            self.next_status = self.now + 0.1
            if not self.paused:
                self.world.step()
            self.pub_status.publish(String(data=json.dumps(self.status_doc())))

    def status_doc(self) -> dict[str, Any]:
        w = self.world
        state = w.state_name
        phase = None if w.command is None else ("transit" if state == State.EXECUTING else "hold")
        reason = "scripted failure" if state == State.FAILED else None
        return status_document(self.now, state, phase, w.command, w.state.held, 0.0, reason)

    def run_until(self, predicate: Any, seconds: float) -> bool:
        return self.graph.spin_until(predicate, seconds, every=self.tick, period=TICK)


@pytest.fixture
def scripted(tmp_path: Path) -> Iterator[tuple[ScriptedGraph, NodeProcess]]:
    domain = _DOMAINS()
    node = NodeProcess(
        "dlgp_planner.planner_node",
        domain,
        tmp_path / "planner.log",
        params(problem="fig3", use_sim_time="true", stats_period=0.0),
    )
    graph = RosGraph(domain, "planner_test")
    world = ScriptedWorld(resolve_problem("fig3"), cycles_per_action=5)
    yield ScriptedGraph(graph, world), node
    graph.close()
    assert node.stop() == 0, node.output()


def test_the_planner_node_closes_the_loop_through_the_ros_graph(
    scripted: tuple[ScriptedGraph, NodeProcess],
) -> None:
    g, node = scripted
    problem = g.world.problem
    solved = lambda: [p for p in g.plans if p["status"] == "solved"]  # noqa: E731
    assert g.run_until(lambda: bool(solved()) or not node.alive(), 90.0), node.output()
    for doc in g.plans:  # before the first poses: no world state, said so
        check_schema(doc, "plan")
        if doc["status"] != "solved":
            assert doc["reason"].startswith("no world state: no pose known for") and doc["plan_id"] is None
    first = solved()[0]
    assert first["status"] == "solved" and first["seq"] == 0 and first["plan_id"], first
    # the plan is DTS's on the perceived state it was made from (the poses of the cycle's stamp)
    poses = max((t, p) for t, p in g.sent_poses.items() if t <= first["stamp"] + 1e-9)[1]
    state = perceive_state(problem, poses, first["stamp"]).state
    assert state is not None
    dts = dynamic_tree_search(problem, initial=state)
    assert [a.to_dict() for a in dts.actions] == first["actions"]
    _, actions = _plan_actions(first)
    assert validate_plan(problem, actions, initial=state).ok
    assert g.run_until(lambda: bool(g.actions), 10.0)
    assert (
        g.actions[0].action.to_dict() == dts.actions[0].to_dict() and g.actions[0].plan_id == first["plan_id"]
    )
    check_schema(g.actions[0].to_dict(), "action")

    # done -> the next action, same plan_id
    pid = first["plan_id"]
    assert g.run_until(lambda: any(p["seq"] == 1 for p in g.plans), 30.0), g.plans[-1]
    advanced = next(p for p in g.plans if p["seq"] == 1)
    assert advanced["plan_id"] == pid and advanced["monitor"]["verdict"] == "advance"
    assert g.run_until(lambda: any(a.seq == 1 for a in g.actions), 5.0)
    assert {a.plan_id for a in g.actions} == {pid}

    # a teleported block: a new plan_id within two cycles of the first poses that show it
    assert g.world.command is not None and g.world.command.action.object != "A"
    still = "A"  # fig3: A waits on the table for the last action
    x, y, _ = g.world.state.pose[still]
    g.world.teleport(still, x, y - 0.1)
    since = g.now + TICK
    assert g.run_until(lambda: any(p["plan_id"] not in (pid, None) for p in g.plans), 10.0)
    after = [p for p in g.plans if p["stamp"] >= since]
    changed = next(i for i, p in enumerate(after) if p["plan_id"] not in (pid, None))
    assert changed <= 1, [(p["stamp"], p["plan_id"], p["monitor"]) for p in after[:4]]
    replan = after[changed]
    assert replan["monitor"]["verdict"] == "replan" and f"'{still}'" in replan["monitor"]["reason"]
    # that plan validates from the state it was made in, too
    poses = max((t, p) for t, p in g.sent_poses.items() if t <= replan["stamp"] + 1e-9)[1]
    holds = g.sent_holds[max(t for t in g.sent_holds if t <= replan["stamp"] + 1e-9)]
    state = perceive_state(problem, poses, replan["stamp"], holds).state
    assert state is not None
    _, actions = _plan_actions(replan)
    assert validate_plan(problem, actions[replan["seq"] :], initial=state).ok

    pid = replan["plan_id"]

    # hostile input on both topics: logged, ignored, the node plans on
    count = len(g.plans)
    nan_pose = BlockPose("A", 0, (math.nan, 0.0, 0.025), (0.0, 0.0, 0.0, 1.0), (0.05, 0.05, 0.05), g.now)
    bogus = BlockPose("Z", 7, (0.5, 0.0, 0.025), (0.0, 0.0, 0.0, 1.0), (0.05, 0.05, 0.05), g.now)
    wrong = g.status_doc()
    wrong["hand"]["holds"] = "Z"
    hostile = [
        ("/dlgp/block_poses", to_marker_array([nan_pose]), "marker block/0 ('A'): pose or scale not finite"),
        ("/dlgp/block_poses", to_marker_array([bogus]), "unknown object 'Z'"),
        ("/dlgp/action_status", String(data="{not json"), "malformed JSON"),
        ("/dlgp/action_status", String(data='{"format": "dlgp-action-status/1"}'), "is a required property"),
        ("/dlgp/action_status", String(data=json.dumps(wrong)), "hand.holds: 'Z' is no block or tool"),
    ]
    for topic, msg, says in hostile:
        g.graph.publish(topic, msg)
        g.run_until(lambda: False, 1.2)  # the warnings are throttled to one a second per topic
        assert f"{topic}: ignored: " in node.output() and says in node.output(), node.output()
    assert node.alive() and len(g.plans) > count + 20
    assert {p["plan_id"] for p in g.plans[count:]} <= {pid, None}  # nothing changed the plan

    # and on to the goal: solved, no more actions
    assert g.run_until(lambda: not goal_conflicts(g.world.state), 60.0), g.plans[-1]
    assert g.run_until(lambda: g.plans[-1]["seq"] == g.plans[-1]["makespan"], 10.0)
    assert g.plans[-1]["status"] == "solved"
    cycle = g.plans[-1]["cycle"]
    assert 0.0 < cycle["p50_ms"] <= cycle["p95_ms"] < 1000.0


def test_the_planner_node_holds_back_actions_when_the_world_cannot_be_read(
    scripted: tuple[ScriptedGraph, NodeProcess],
) -> None:
    g, node = scripted
    # A tilted on the table: no state, no action, the reason in the plan document
    world = g.world
    real_poses = world.poses

    def tilted(now: float) -> dict[str, BlockPose]:
        poses = real_poses(now)
        a = poses["A"]
        half = math.radians(30.0) / 2.0
        poses["A"] = BlockPose(
            "A", a.marker_id, a.position, (math.sin(half), 0.0, 0.0, math.cos(half)), a.scale, now
        )
        return poses

    world.poses = tilted  # type: ignore[method-assign]
    assert g.run_until(lambda: len(g.plans) >= 5 or not node.alive(), 90.0), node.output()
    assert not g.actions
    last = g.plans[-1]
    check_schema(last, "plan")
    assert last["status"] == "exhausted" and "'A' is tilted 30 deg" in last["reason"]
    assert last["plan_id"] is None and last["monitor"]["verdict"] == "wait"
    world.poses = real_poses  # type: ignore[method-assign]
    assert g.run_until(lambda: bool(g.actions), 10.0)  # resumes by itself
    assert g.plans[-1]["status"] == "solved"


def _health(graph: RosGraph) -> dict[str, DiagnosticStatus]:
    """The latest status of each name of planner_node's /diagnostics."""
    out: dict[str, DiagnosticStatus] = {}
    for msg in graph.messages["/diagnostics"]:
        for status in msg.status:
            if status.hardware_id == "planner_node":
                out[status.name] = status
    return out


def _values(status: DiagnosticStatus) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def test_the_planner_node_reports_its_cycle_inputs_rejections_and_plan_on_diagnostics(
    scripted: tuple[ScriptedGraph, NodeProcess],
) -> None:
    g, node = scripted
    g.graph.subscribe("/diagnostics", DiagnosticArray, depth=50)
    health = lambda: _health(g.graph)  # noqa: E731
    solved = lambda: [p for p in g.plans if p["status"] == "solved"]  # noqa: E731
    assert g.run_until(lambda: bool(solved()) or not node.alive(), 90.0), node.output()
    since = len(g.graph.messages["/diagnostics"])

    # a few reports in (1 Hz of wall time), the last one while the plan holds: the scripted world's
    # block in the hand is seen floating for a cycle now and then, and the plan waits in that cycle
    def reported_solved() -> bool:
        plan = health().get("planner_node: plan")
        ready = len(g.graph.messages["/diagnostics"]) >= since + 3 and plan is not None
        return ready and _values(plan)["status"] == "solved"

    assert g.run_until(reported_solved, 15.0)
    # the fault bench attacks every topic the node reads
    subscribed = {t for t, _ in g.graph.node.get_subscriber_names_and_types_by_node("planner_node", "/")}
    assert subscribed == {h.topic for h in HOSTILE_TOPICS if h.node == "planner_node"}, subscribed
    statuses = health()
    assert set(statuses) == {"planner_node: cycle", "planner_node: inputs", "planner_node: plan"}
    cycle = _values(statuses["planner_node: cycle"])
    # the sim-time rate is that of the plans published over the last 2 s of sim time before the report
    # (10 Hz, or fewer on a loaded machine: a timer that misses a period skips it)
    reported = next(
        m
        for m in reversed(g.graph.messages["/diagnostics"])
        if "planner_node: cycle" in {s.name for s in m.status}
    )
    at = stamp_to_seconds(reported.header.stamp)
    expected = sum(1 for p in g.plans if at - 2.0 < p["stamp"] <= at + 1e-6) / 2.0
    assert float(cycle["cycle rate (Hz of sim time)"]) == pytest.approx(expected, abs=1.0), (cycle, expected)
    assert 0.0 < expected <= 10.5
    assert 0.2 <= float(cycle["cycle rate (Hz)"]) <= 12.0, cycle  # the scripted clock: about real time
    assert 0.0 < float(cycle["p50 cycle (ms)"]) <= float(cycle["p95 cycle (ms)"]), cycle
    assert float(cycle["p95 cycle (ms)"]) == pytest.approx(g.plans[-1]["cycle"]["p95_ms"], rel=0.5, abs=1.0)
    assert cycle["failed cycles"] == "0"
    inputs = _values(statuses["planner_node: inputs"])
    for topic in ("/dlgp/block_poses", "/dlgp/action_status"):
        assert 0.0 <= float(inputs[f"{topic} age (s)"]) < 1.0, inputs  # poses every tick, status at 10 Hz
        assert 0.0 <= float(inputs[f"{topic} stamp age (s of sim time)"]) < 1.0, inputs
    assert statuses["planner_node: inputs"].level == DiagnosticStatus.OK, inputs
    plan = _values(statuses["planner_node: plan"])
    assert plan["status"] == "solved" and plan["plan_id"] in {p["plan_id"] for p in solved()}, plan
    assert statuses["planner_node: plan"].level == DiagnosticStatus.OK

    # hostile input on its three inputs: rejected, counted once per message by reason, WARN
    def markers(count: int) -> MarkerArray:
        array = MarkerArray(
            markers=[Marker(ns="block", text=f"m{i}", type=Marker.CUBE) for i in range(count)]
        )
        for marker in array.markers:
            marker.header.frame_id, marker.pose.orientation.w = "world", 1.0
            marker.scale.x = marker.scale.y = marker.scale.z = 0.05
        return array

    count, pid = len(g.plans), g.plans[-1]["plan_id"] or solved()[-1]["plan_id"]
    g.graph.publish("/dlgp/block_poses", markers(5))
    g.graph.publish("/dlgp/block_poses", markers(10_000))  # 2.4 MB: not even read
    g.graph.publisher("/dlgp/block_poses", MarkerArray).publish(b"\x00\x01\x00\x00\xff\xff\xff\x7f")  # no CDR
    g.graph.publish("/dlgp/action_status", String(data="{not json"))
    g.graph.publish("/dlgp/action_status", String(data="{not json either"))
    future = json.loads(json.dumps(g.status_doc()))
    future["stamp"] = 2.0e9
    g.graph.publish("/dlgp/action_status", String(data=json.dumps(future)))
    # the node's /clock queue keeps one message (rclpy's): the next tick's clock would replace it
    g.graph.publish("/clock", Clock(clock=Time(sec=-5)))
    g.graph.spin_for(0.5)
    rejected = lambda: _values(health()["planner_node: inputs"]).get("rejected")  # noqa: E731
    assert g.run_until(lambda: rejected() == "7" or not node.alive(), 20.0), rejected()
    assert node.alive(), node.output()
    inputs = _values(health()["planner_node: inputs"])
    assert inputs["rejected /dlgp/block_poses"] == "3", inputs  # one count per message
    no_cdr = "rejected /dlgp/block_poses: not a MarkerArray: RMWError: failed to deserialize ROS message"
    assert [v for k, v in inputs.items() if k.startswith(no_cdr)] == ["1"], inputs
    assert inputs["rejected /dlgp/block_poses: unknown object 'm#' (and # more marker(s))"] == "1"
    too_long = "rejected /dlgp/block_poses: message of # bytes, longer than the # bytes of this problem's layout: not read"
    assert inputs[too_long] == "1", inputs
    assert inputs["rejected /dlgp/action_status"] == "3", inputs
    malformed = "<document>: malformed JSON: Expecting property name enclosed in double quotes"
    assert inputs[f"rejected /dlgp/action_status: {malformed}"] == "2", inputs
    assert inputs["rejected /dlgp/action_status: status stamped # s, # s ahead of the clock"] == "1"
    assert inputs["rejected /clock: time # s is negative"] == "1", inputs
    log = node.output()
    assert "/dlgp/block_poses: ignored: unknown object 'm0' (and 4 more marker(s))" in log
    assert "/clock: ignored: time -5 s is negative" in log
    assert g.run_until(lambda: len(g.plans) > count + 10, 10.0)  # it plans on, the same plan
    assert {p["plan_id"] for p in g.plans[count:]} <= {pid, None}

    # the poses stop (the clock and the statuses go on): stale inputs, said so
    def clock_and_status_only() -> None:
        g.now = round(g.now + TICK, 6)
        g.pub_clock.publish(Clock(clock=seconds_to_stamp(g.now)))
        if g.now >= g.next_status:
            g.next_status = g.now + 0.1
            g.pub_status.publish(String(data=json.dumps(g.status_doc())))

    g.graph.spin_until(lambda: False, 3.5, every=clock_and_status_only, period=TICK)
    statuses = health()
    inputs = _values(statuses["planner_node: inputs"])
    assert float(inputs["/dlgp/block_poses age (s)"]) > 2.0, inputs
    assert float(inputs["/dlgp/block_poses stamp age (s of sim time)"]) > 1.0, inputs
    assert float(inputs["/dlgp/action_status age (s)"]) < 1.0, inputs
    assert statuses["planner_node: inputs"].level == DiagnosticStatus.WARN
    assert "no /dlgp/block_poses for" in statuses["planner_node: inputs"].message
    assert node.alive()


def _plan_actions(doc: dict[str, Any]) -> tuple[dict[str, Any], list[Any]]:
    from dlgp_interfaces.plan import parse_plan

    return parse_plan(doc)
