"""``dlgp run``: the whole stack on one problem, watched until the goal, the budget or a failure.

Starts ``sim_node``, ``perception_node`` (unless ground-truth poses stand in for it), ``control_node``
and the planner node as separate processes (the executables ``ros2 run`` starts, each with its
package's YAML parameter file), in the environment's ``ROS_DOMAIN_ID`` with
``ROS_AUTOMATIC_DISCOVERY_RANGE`` (LOCALHOST when unset), and one observer node in this process
(:class:`RunObserver`) that reads ground truth, the controller's status and the planner's documents,
measures the contract's topic rates, applies scheduled disturbances and records a bag if asked. The
simulator, which is the clock, starts last, once the observer sees the other nodes' publishers
(``discovery_timeout``): nothing cycles before the first ``/clock``, so the report and the bag hold
every node's first message.

Time keeping: by default the simulator runs in **lock-step** with the controller (``sim_node``
``lockstep_timeout``: after each joint state it waits for the effort command answering it), paced to at
most real time, so every rate of the contract holds in sim time whatever real-time factor the machine
gives. ``--rtf R`` instead free-runs the simulator at R x real time (for machines fast enough).

The run ends when the goal holds (:mod:`dlgp_bringup.goal`), when the sim-time budget is spent, when a
node dies (reported with the end of its log), on Ctrl-C or SIGTERM, or at the wall-clock ``timeout``;
every node is then stopped with SIGINT (planner, controller, perception, simulator: the simulator
last, so that the others see the clock until they exit) and the report is written
(:class:`~dlgp_bringup.run_report.RunReport`: ``report.json``, ``report.md`` in the run's folder,
beside the nodes' logs).
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import signal
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from dlgp_interfaces.block_poses import BlockPose, from_marker_array
from dlgp_interfaces.documents import DocumentError
from dlgp_interfaces.problem import Problem

from dlgp_bringup.disturbances import BodyState, DisturbanceError
from dlgp_bringup.goal import GoalTolerance, GoalWatch, block_errors
from dlgp_bringup.node_process import NodeProcess, params
from dlgp_bringup.observed_documents import SCHEMAS, RejectedDocuments, observed_document
from dlgp_bringup.run_report import (
    CONTRACT,
    AppliedDisturbance,
    PoseFreshnessCount,
    RateMeter,
    RunReport,
    topic_rates,
)
from dlgp_bringup.schedule import ScheduleClock, ScheduleEntry

#: The second camera's topics, listened to and recorded in runs that have it (``side_camera``).
SIDE_CAMERA_TOPICS: tuple[str, ...] = ("/camera_side/image_raw", "/camera_side/camera_info")
#: Topics a ``--record`` bag holds: the contract's (the side camera's only with it), plus ground truth,
#: status, camera info, the controller's other outputs and the disturbances.
RECORDED_TOPICS: tuple[str, ...] = (
    *(t for t in CONTRACT if t not in SIDE_CAMERA_TOPICS),
    "/camera/camera_info",
    "/sim/ground_truth",
    "/dlgp/action_status",
    "/sim/gripper_command",
    "/dlgp/ee_pose",
    "/sim/teleport",
    "/sim/wrench",
)
#: The 1 kHz topics, measured in windows unless recorded.
HIGH_RATE: tuple[str, ...] = ("/clock", "/joint_states", "/sim/effort_command")


@dataclass(frozen=True)
class NodeSpec:
    """A node to start: its name in reports, package, executable, and ``--ros-args`` arguments.

    ``module`` set: started as ``python -m MODULE`` instead of the executable (a stand-in node)."""

    name: str
    package: str
    executable: str
    args: tuple[str, ...] = ()
    module: str | None = None


@dataclass(frozen=True)
class RunSettings:
    """Everything ``dlgp run`` was asked for (command-line options, docs/launcher.md)."""

    problem: str
    """A problem file's path or a packaged problem's name (as the nodes' ``problem`` parameter)."""
    out: Path
    """Folder of the report and the nodes' logs."""
    budget: float = 300.0
    """Sim time (s) after which the run stops without the goal."""
    rtf: float | None = None
    """None: lock-step with the controller, paced to at most ``lockstep_rtf``; a number: free-running at
    that real-time factor (0: as fast as possible), no lock-step."""
    lockstep_timeout: float = 0.5
    """Wall time (s) the simulator waits for the answer to a joint state in lock-step."""
    lockstep_rtf: float = 1.0
    perception: bool = True
    """False: ground truth stands in for perception (``/dlgp/block_poses`` remapped to ``/sim/ground_truth``)."""
    side_camera: bool = False
    """With perception: the simulator renders the second camera too and perception merges both
    (``side_camera:=true`` on both nodes, ``--cameras 2``); False (the default): the main camera alone
    (docs/closed-loop-bench.md, "The side camera, tried": two of twelve episodes failed with it)."""
    planner: NodeSpec = NodeSpec("planner", "dlgp_planner", "planner_node")
    schedule: tuple[ScheduleEntry, ...] = ()
    record: Path | None = None
    video: Path | None = None
    timeout: float | None = None
    """Wall time (s) after which the run stops (None: no limit)."""
    tolerance: GoalTolerance = field(default_factory=GoalTolerance)
    progress_period: float = 5.0
    sim_params: tuple[str, ...] = ()
    """Extra ``-p name:=value`` of sim_node (after the launcher's own)."""
    control_params: tuple[str, ...] = ()
    perception_params: tuple[str, ...] = ()
    window: tuple[float, float] = (2.0, 8.0)
    """High-rate topics are listened to ``window[0]`` s of wall time every ``window[1]`` s."""
    discovery_timeout: float = 30.0
    """Wall time (s) the launcher waits to see the other nodes' publishers before it starts the
    simulator anyway (and says so)."""


def ros_environment() -> int:
    """The run's ``ROS_DOMAIN_ID`` (the environment's, else 0); sets localhost discovery and Fast DDS
    where the environment does not say otherwise."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    os.environ.setdefault("MUJOCO_GL", "egl")
    text = os.environ.get("ROS_DOMAIN_ID", "0") or "0"
    domain = int(text)
    if not 0 <= domain <= 232:
        raise ValueError(f"ROS_DOMAIN_ID {domain} is outside 0..232")
    return domain


def executable_command(package: str, executable: str) -> list[str] | None:
    """How ``ros2 run PACKAGE EXECUTABLE`` starts: ``lib/PACKAGE/EXECUTABLE`` of a prefix in
    ``AMENT_PREFIX_PATH`` (a colcon install), else the console script ``EXECUTABLE`` beside this
    Python (a pip install); None if neither exists."""
    for prefix in filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)):
        candidate = Path(prefix) / "lib" / package / executable
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return [str(candidate)]
    beside = Path(sys.executable).parent / executable
    if beside.is_file() and os.access(beside, os.X_OK):
        return [str(beside)]
    found = shutil.which(executable)
    return None if found is None else [found]


def parameter_file(package: str, node: str) -> Path | None:
    """``share/PACKAGE/config/NODE.yaml`` of an install (``AMENT_PREFIX_PATH``, this Python's prefix),
    else ``config/NODE.yaml`` beside the package's sources (an editable install)."""
    prefixes = [*filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)), sys.prefix]
    for prefix in prefixes:
        candidate = Path(prefix) / "share" / package / "config" / f"{node}.yaml"
        if candidate.is_file():
            return candidate
    spec = importlib.util.find_spec(package)
    if spec is not None and spec.submodule_search_locations:
        candidate = Path(next(iter(spec.submodule_search_locations))).parent / "config" / f"{node}.yaml"
        if candidate.is_file():
            return candidate
    return None


#: The topics whose publishers the launcher waits for before it starts the simulator, by run name.
OUTPUT_TOPICS = {
    "perception": ("/dlgp/block_poses",),
    "control": ("/dlgp/action_status",),
    "planner": ("/dlgp/plan", "/dlgp/action"),
}

#: Wall time (s) the launcher waits after its subscriptions have matched those publishers.
MATCH_GRACE = 0.5


def node_specs(settings: RunSettings) -> list[NodeSpec]:
    """The four (or three) nodes of a run with their arguments, the simulator first (the run starts it
    last, :func:`run`)."""
    problem = settings.problem
    common = params(problem=problem, use_sim_time="true")
    if settings.rtf is None:
        timing = params(
            real_time_factor=float(settings.lockstep_rtf), lockstep_timeout=float(settings.lockstep_timeout)
        )
    else:
        timing = params(real_time_factor=float(settings.rtf), lockstep_timeout=0.0)
    remap = [] if settings.perception else ["-r", "/dlgp/block_poses:=/sim/ground_truth"]
    # the arm starts at the Panda's ready pose, where it hides no block from the default camera
    start = params(arm_start="ready")
    # the second camera sees the table under the arm, which the main camera (above) cannot
    side = params(side_camera="true") if settings.perception and settings.side_camera else []
    specs = [NodeSpec("sim", "dlgp_sim", "sim_node", (*common, *timing, *start, *side, *settings.sim_params))]
    if settings.perception:
        specs.append(
            NodeSpec(
                "perception",
                "dlgp_perception",
                "perception_node",
                (*common, *side, *settings.perception_params),
            )
        )
    specs.append(
        NodeSpec("control", "dlgp_control", "control_node", (*common, *settings.control_params, *remap))
    )
    planner = settings.planner
    specs.append(
        NodeSpec(
            planner.name,
            planner.package,
            planner.executable,
            (*common, *planner.args, *remap),
            planner.module,
        )
    )
    return specs


def start_node(spec: NodeSpec, domain: int, folder: Path) -> NodeProcess:
    """Start ``spec`` with its package's parameter file first (when there is one), its log in ``folder``."""
    args = list(spec.args)
    config = parameter_file(spec.package, spec.executable)
    if config is not None and spec.module is None:
        args = ["--params-file", str(config), *args]
    log = folder / f"{spec.name}.log"
    if spec.module is not None:
        return NodeProcess(spec.module, domain, log, args, new_session=True)
    command = executable_command(spec.package, spec.executable)
    if command is None:  # no console script: the module of the same name
        return NodeProcess(f"{spec.package}.{spec.executable}", domain, log, args, new_session=True)
    return NodeProcess(spec.module or "", domain, log, args, command=command, new_session=True)


@dataclass
class _Tracker:
    """What the observer learnt from the documents: actions done and failed, plan ids, the hand."""

    done: list[dict[str, Any]] = field(default_factory=list)
    failed: list[dict[str, Any]] = field(default_factory=list)
    plan_ids: list[str] = field(default_factory=list)
    action_changes: list[dict[str, Any]] = field(default_factory=list)
    """Each change of the commanded action on /dlgp/action, in order: ``sim_time`` (s, the observer's
    clock when it arrived), ``plan_id``, ``seq`` (a plan id that comes back appears again here)."""
    holds: str | None = None
    state: str = "-"
    phase: str | None = None
    current: str = "-"
    pauses: dict[str, int] = field(default_factory=dict)
    """How often the controller went into ``paused``, by reason (numbers in parentheses dropped)."""
    parks: list[float] = field(default_factory=list)
    """Sim times (s) at which the controller began to park the arm (phase ``park``)."""
    problem: str | None = None
    """The run's problem name: action documents of another problem are not counted."""
    freshness: PoseFreshnessCount = field(default_factory=PoseFreshnessCount)
    """The planner's cycles and whether each had a fresh pose of every block (its plan documents)."""
    rejected: dict[str, RejectedDocuments] = field(default_factory=dict)
    """Documents that failed their topic's checks (:mod:`dlgp_bringup.observed_documents`), by topic."""
    _seen: set[tuple[Any, ...]] = field(default_factory=set)

    def on_document(self, topic: str, text: str, sim_time: float) -> dict[str, Any] | None:
        """One document of ``/dlgp/action_status``, ``/dlgp/action`` or ``/dlgp/plan`` as it arrived:
        checked, then counted; the checked document, or None (counted in :attr:`rejected`)."""
        try:
            doc = observed_document(topic, text)
        except DocumentError as exc:
            self.rejected.setdefault(topic, RejectedDocuments()).add(exc)
            return None
        if topic == "/dlgp/action_status":
            self.on_status(doc, sim_time)
        elif topic == "/dlgp/plan":
            self.on_plan(doc)
        else:
            self.on_action(doc, sim_time)
        return doc

    def on_status(self, doc: dict[str, Any], sim_time: float) -> None:
        self.holds = (doc.get("hand") or {}).get("holds")
        state = doc.get("state", "-")
        if state == "paused" and self.state != "paused":
            reason = str(doc.get("reason", "")).split(" (")[0]
            self.pauses[reason] = self.pauses.get(reason, 0) + 1
        if doc.get("phase") == "park" and self.phase != "park":
            self.parks.append(round(sim_time, 4))
        self.state, self.phase = state, doc.get("phase")
        action = doc.get("action")
        if action is None:
            return
        self.current = f"{action['plan_id']}#{action['seq']} {action['kind']} {action['object']}"
        key = (doc["state"], action["plan_id"], action["seq"], action["kind"], action["object"])
        if doc["state"] in ("done", "failed") and key not in self._seen:
            self._seen.add(key)
            entry = {"sim_time": round(sim_time, 4), **action}
            if doc["state"] == "failed":
                entry["reason"] = doc.get("reason", "")
                self.failed.append(entry)
            else:
                self.done.append(entry)

    def on_plan(self, doc: dict[str, Any]) -> None:
        if self.problem is not None and doc.get("problem") not in (None, self.problem):
            return
        self.freshness.add(doc.get("poses"))

    def on_action(self, doc: dict[str, Any], sim_time: float = 0.0) -> None:
        if self.problem is not None and doc.get("problem") not in (None, self.problem):
            return  # another graph's planner in the same domain: not this run's plan
        plan_id = doc.get("plan_id")
        if isinstance(plan_id, str) and plan_id not in self.plan_ids:
            self.plan_ids.append(plan_id)
        if isinstance(plan_id, str):
            last = self.action_changes[-1] if self.action_changes else None
            if last is None or (last["plan_id"], last["seq"]) != (plan_id, doc.get("seq")):
                self.action_changes.append(
                    {"sim_time": round(sim_time, 4), "plan_id": plan_id, "seq": doc.get("seq")}
                )


class RunObserver:
    """The launcher's rclpy node: ground truth, status, plan and action documents, topic rates,
    disturbances and the ``--record`` bag. Its own context and an EventsExecutor; :meth:`spin` for a
    while, then read its fields."""

    def __init__(
        self, domain: int, record: Path | None, window: tuple[float, float], side_camera: bool = False
    ) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.experimental import EventsExecutor
        from rclpy.node import Node
        from rclpy.qos import QoSProfile

        from dlgp_bringup import ros_io

        self._rclpy = rclpy
        self._io = ros_io
        self.context = Context()
        rclpy.init(args=[], context=self.context, domain_id=domain)  # not sys.argv: the CLI's own
        self.node = Node("dlgp_run", context=self.context)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._qos = QoSProfile(depth=1000)
        self.sim_time = 0.0
        self.truth: dict[str, BlockPose] = {}
        self.truth_msg: Any = None
        self.meter = RateMeter()
        self.tracker = _Tracker()
        self.on_truth: Callable[[], None] | None = None
        self._bag: Any = None
        self._high_rate_subs: list[Any] = []
        self._window = window
        self._window_open = False
        self._next_window = 0.0
        self._publishers: dict[str, Any] = {}
        self.subscriptions: dict[str, Any] = {}
        """The observer's subscription of each topic it always listens to."""
        kinds = self._kinds()
        self.topics = (*RECORDED_TOPICS, *(SIDE_CAMERA_TOPICS if side_camera else ()))
        """What the observer listens to (the 1 kHz ones in windows unless recorded) and records."""
        if record is not None:
            from dlgp_bringup.bag import BagWriter

            self._bag = BagWriter(record, {t: kinds[t] for t in self.topics})
        recorded = set(self.topics) if self._bag is not None else set()
        for topic in self.topics:
            if topic in HIGH_RATE and topic not in recorded:
                continue  # windows
            self.subscriptions[topic] = self._subscribe_raw(topic, kinds[topic])
        self.always_high_rate = self._bag is not None

    @staticmethod
    def _kinds() -> dict[str, type]:
        from geometry_msgs.msg import PoseStamped, TransformStamped, WrenchStamped
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import CameraInfo, Image, JointState
        from std_msgs.msg import Float64, String
        from visualization_msgs.msg import MarkerArray

        return {
            "/clock": Clock,
            "/joint_states": JointState,
            "/sim/effort_command": JointState,
            "/camera/image_raw": Image,
            "/camera/camera_info": CameraInfo,
            "/camera_side/image_raw": Image,
            "/camera_side/camera_info": CameraInfo,
            "/dlgp/block_poses": MarkerArray,
            "/dlgp/plan": String,
            "/dlgp/action": String,
            "/sim/ground_truth": MarkerArray,
            "/dlgp/action_status": String,
            "/sim/gripper_command": Float64,
            "/dlgp/ee_pose": PoseStamped,
            "/sim/teleport": TransformStamped,
            "/sim/wrench": WrenchStamped,
        }

    # -- subscriptions ------------------------------------------------------------------------------
    def _subscribe_raw(self, topic: str, kind: type) -> Any:
        def on_message(data: bytes) -> None:
            self._on_raw(topic, data)

        return self.node.create_subscription(kind, topic, on_message, self._qos, raw=True)

    def _on_raw(self, topic: str, data: bytes) -> None:
        io = self._io
        stamp: float
        if topic == "/sim/ground_truth":
            from rclpy.serialization import deserialize_message
            from visualization_msgs.msg import MarkerArray

            msg = deserialize_message(data, MarkerArray)
            poses, _ = from_marker_array(msg)
            if poses:
                self.sim_time = max(self.sim_time, poses[0].stamp)
            self.truth = {p.name: p for p in poses}
            self.truth_msg = msg
            stamp = self.sim_time
            if self.on_truth is not None:
                self.on_truth()
        elif topic in SCHEMAS:  # the JSON documents
            stamp = self.sim_time
            doc = self.tracker.on_document(topic, self._text(data), self.sim_time)
            if doc is not None and topic == "/dlgp/action":
                stamp = float(doc["stamp"])
        elif topic in ("/dlgp/block_poses", "/sim/gripper_command"):
            # block poses carry each object's time last seen, not the frame's: counted at arrival
            stamp = self.sim_time
        else:
            stamp = io.header_stamp(data)
        if topic in CONTRACT:
            self.meter.add(topic, stamp)
        if self._bag is not None:
            self._bag.write_raw(topic, data, round(stamp * 1e9))

    @staticmethod
    def _text(data: bytes) -> str:
        from rclpy.serialization import deserialize_message
        from std_msgs.msg import String

        return str(deserialize_message(data, String).data)

    def _update_windows(self) -> None:
        if self.always_high_rate:
            return
        now = time.monotonic()
        if not self._window_open and now >= self._next_window:
            kinds = self._kinds()
            for topic in HIGH_RATE:
                self.meter.open_window(topic)
                self._high_rate_subs.append(self._subscribe_raw(topic, kinds[topic]))
            self._window_open = True
            self._next_window = now + self._window[0]
        elif self._window_open and now >= self._next_window:
            for sub in self._high_rate_subs:
                self.node.destroy_subscription(sub)
            self._high_rate_subs.clear()
            self._window_open = False
            self._next_window = now + self._window[1] - self._window[0]

    # -- publishing -----------------------------------------------------------------------------------
    def publish(self, topic: str, msg: Any) -> None:
        if topic not in self._publishers:
            self._publishers[topic] = self.node.create_publisher(type(msg), topic, 10)
        self._publishers[topic].publish(msg)

    def bodies(self) -> dict[str, BodyState]:
        return {} if self.truth_msg is None else self._io.body_states(self.truth_msg)

    def wait_for_publishers(
        self, topics: Sequence[str], seconds: float, alive: Callable[[], bool]
    ) -> tuple[list[str], float]:
        """Process callbacks until this node's subscription of every topic of ``topics`` has matched a
        publisher, then ``MATCH_GRACE`` s more (the publisher's side of the match comes from the same
        discovery, not at the same instant), for at most ``seconds`` of wall time, or until ``alive()``
        turns false; (the topics still without one, the wall time waited in s). A publisher in the
        graph (``count_publishers``) is not enough: the graph's news can come before the match, and a
        bag then missed the first second of the planner's documents."""
        start = time.monotonic()
        missing = list(topics)
        while missing and alive() and time.monotonic() - start < seconds:
            self.spin(0.05)
            missing = [t for t in missing if self.subscriptions[t].get_publisher_count() == 0]
        if not missing and alive():
            self.spin(MATCH_GRACE)
        return missing, time.monotonic() - start

    def spin(self, seconds: float) -> None:
        """Process callbacks for about ``seconds`` of wall time."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self._update_windows()
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))

    def close(self) -> None:
        if self._bag is not None:
            self._bag.close()
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)


def _tail(text: str, lines: int = 15) -> str:
    return "\n".join(text.rstrip().splitlines()[-lines:])


def run(settings: RunSettings, problem: Problem, out: TextIO = sys.stderr) -> RunReport:
    """Run the stack on ``problem`` (the problem ``settings.problem`` names) until it ends; the report
    is written to ``settings.out``."""
    domain = ros_environment()
    folder = settings.out
    folder.mkdir(parents=True, exist_ok=True)
    observer = RunObserver(
        domain, settings.record, settings.window, settings.perception and settings.side_camera
    )
    observer.tracker.problem = problem.name
    from dlgp_bringup.ros_io import DisturbanceSender

    sender = DisturbanceSender(observer.publish)
    schedule = ScheduleClock(list(settings.schedule))
    applied: list[AppliedDisturbance] = []
    watch = GoalWatch(problem, settings.tolerance)

    def on_truth() -> None:
        sim_time = observer.sim_time
        sender.tick(sim_time)
        for entry in schedule.due(sim_time, len(observer.tracker.done)):
            try:
                description = sender.send(entry.disturbance, observer.bodies(), sim_time)
                applied.append(AppliedDisturbance(sim_time, description, entry.describe_trigger()))
            except DisturbanceError as exc:
                applied.append(
                    AppliedDisturbance(
                        sim_time, entry.disturbance.describe(), entry.describe_trigger(), str(exc)
                    )
                )
            print(f"[dlgp run] t={sim_time:.2f} s: {applied[-1].description}", file=out, flush=True)
        watch.update(sim_time, observer.truth, observer.tracker.holds)

    observer.on_truth = on_truth
    processes: dict[str, NodeProcess] = {}
    stop_signal: list[int] = []

    def on_term(signum: int, _frame: Any) -> None:
        stop_signal.append(signum)

    # SIGINT (Ctrl-C) and SIGTERM only set a flag that the loop below reads every 0.1 s: a
    # KeyboardInterrupt raised inside a callback that the C++ events executor runs can be lost there
    # (a loaded machine spends more time in those callbacks: a run went on for 20 s after its SIGINT)
    previous_term = signal.signal(signal.SIGTERM, on_term)
    previous_int = signal.signal(signal.SIGINT, on_term)
    specs = node_specs(settings)
    wall0 = time.monotonic()
    outcome = "interrupted"
    try:
        # the simulator (the clock) last, once this process sees the others' publishers: no node
        # cycles before the first /clock, so the first plan and the first status reach the report
        # and the bag (started first, the bag missed the planner's first document in two of three
        # recordings: its subscription had not yet matched the planner's publisher)
        clock, rest = specs[0], specs[1:]
        for spec in rest:
            processes[spec.name] = start_node(spec, domain, folder)

        def going() -> bool:
            return all(p.alive() for p in processes.values()) and not stop_signal

        topics = [t for s in rest for t in OUTPUT_TOPICS.get(s.name, ())]
        missing, waited = observer.wait_for_publishers(topics, settings.discovery_timeout, going)
        if going():
            if missing:
                print(
                    f"[dlgp run] no publisher of {', '.join(missing)} seen after {waited:.1f} s: "
                    "starting the simulator anyway",
                    file=out,
                    flush=True,
                )
            processes[clock.name] = start_node(clock, domain, folder)
        print(
            f"[dlgp run] {problem.name}: {', '.join(processes)} started in ROS_DOMAIN_ID {domain} "
            f"({waited:.1f} s of discovery"
            + (" before the simulator" if clock.name in processes else "; the simulator not started")
            + f"; logs in {folder})",
            file=out,
            flush=True,
        )
        next_progress = time.monotonic() + settings.progress_period
        while True:
            observer.spin(0.1)
            dead = [(name, p) for name, p in processes.items() if not p.alive()]
            if dead:
                name, process = dead[0]
                outcome = f"node died: {name} (exit status {process.process.returncode})"
                print(
                    f"[dlgp run] {outcome}; the end of its log:\n{_tail(process.output())}",
                    file=out,
                    flush=True,
                )
                break
            if watch.reached_at is not None:
                outcome = "goal reached"
                break
            if observer.sim_time >= settings.budget:
                outcome = "budget exhausted"
                break
            if settings.timeout is not None and time.monotonic() - wall0 >= settings.timeout:
                outcome = "timeout"
                break
            if stop_signal:
                outcome = "interrupted"
                break
            if time.monotonic() >= next_progress:
                next_progress += settings.progress_period
                wall = time.monotonic() - wall0
                t = observer.tracker
                print(
                    f"[dlgp run] wall {wall:6.1f} s  sim {observer.sim_time:7.2f} s  "
                    f"rtf {observer.sim_time / max(wall, 1e-9):.2f}  done {len(t.done)}  "
                    f"{t.state}{'/' + t.phase if t.phase else ''}: {t.current}  plans {len(t.plan_ids)}  "
                    f"disturbances {len(applied)}/{len(settings.schedule)}",
                    file=out,
                    flush=True,
                )
    finally:
        signal.signal(signal.SIGTERM, previous_term)
        signal.signal(signal.SIGINT, previous_int)
        wall = time.monotonic() - wall0
        sim_time = observer.sim_time
        truth = dict(observer.truth)
        statuses = {}
        for spec in reversed(specs):  # planner, control, perception, sim
            if spec.name in processes:
                statuses[spec.name] = processes[spec.name].stop()
        observer.close()
    errors = [e.to_dict() for e in block_errors(problem, truth)]
    report = RunReport(
        problem=problem.name,
        outcome=outcome,
        success=outcome == "goal reached",
        sim_time=sim_time,
        wall_time=wall,
        settings=_settings_summary(settings),
        rates=topic_rates(observer.meter, [t for t in CONTRACT if t in observer.topics]),
        actions_done=observer.tracker.done,
        actions_failed=observer.tracker.failed,
        plan_ids=observer.tracker.plan_ids,
        action_changes=observer.tracker.action_changes,
        pauses=dict(observer.tracker.pauses),
        parks=list(observer.tracker.parks),
        rejected_documents={t: r.to_dict() for t, r in observer.tracker.rejected.items()},
        pose_freshness=observer.tracker.freshness,
        disturbances=applied,
        block_errors=errors,
        goal_reached_at=watch.reached_at,
        nodes={
            name: {"exit_status": status, "log": str(folder / f"{name}.log")}
            for name, status in statuses.items()
        },
    )
    report.write(folder)
    return report


def _settings_summary(settings: RunSettings) -> dict[str, Any]:
    timing = (
        f"lock-step (timeout {settings.lockstep_timeout:g} s, at most {settings.lockstep_rtf:g} x real time)"
        if settings.rtf is None
        else f"free-running at {settings.rtf:g} x real time"
    )
    planner = settings.planner.module or f"{settings.planner.package}/{settings.planner.executable}"
    return {
        "timing": timing,
        "block_poses": "perception" if settings.perception else "ground truth",
        "cameras": (2 if settings.side_camera else 1) if settings.perception else 0,
        "budget_s": settings.budget,
        "planner": planner,
        "record": None if settings.record is None else str(settings.record),
        "tolerance": {
            "horizontal_m": settings.tolerance.horizontal,
            "vertical_m": settings.tolerance.vertical,
            "tilt_deg": settings.tolerance.tilt_deg,
            "hold_s": settings.tolerance.hold,
        },
    }
