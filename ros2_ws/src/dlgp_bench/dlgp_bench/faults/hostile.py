"""Hostile messages for every input topic of the stack, knowing only the documented topics and types.

What a client that read docs/spec/ros-graph.md and docs/action-format.md (and nothing of the nodes'
code) can send to hurt them: malformed and empty documents, wrong field types, non-finite and absurd
numbers, unknown names and frames, oversized messages (1 MB strings, 10 000 markers). The topics are
data (:data:`HOSTILE_TOPICS`, one :class:`HostileTopic` per input topic and subscribing node; a bench
skips rows whose node does not run). ``/clock`` is an input of every node run with ``use_sim_time``
(perception, control, planner: rclpy subscribes them): its rows send times that are none (negative,
a nanosecond field of a second or more) and valid but absurd ones (0, 63 years ahead). Lengths in m,
forces in N, times in s.

Not here: inputs that are valid and merely unwelcome (a good teleport of a block, a well-formed action
for another block), which are the stack's normal disturbances, not faults.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped, WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Float64, String
from visualization_msgs.msg import Marker, MarkerArray

#: A 1 MB string (names, frames, documents).
MEGABYTE = "x" * 1_000_000
#: A stamp 63 years after the sim's start (s): a time no run reaches.
FAR_FUTURE_S = 2_000_000_000
#: Arm joints as the contract names them.
ARM = [f"panda_joint{i}" for i in range(1, 8)]
FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]


@dataclass(frozen=True)
class Case:
    """One kind of hostile message: ``make()`` builds it once; at most ``limit`` are sent in a flood
    (None: no limit; oversized messages are limited so that a flood stays a flood of 1 kHz)."""

    name: str
    make: Callable[[], Any]
    limit: int | None = None


@dataclass(frozen=True)
class HostileTopic:
    """The hostile cases of one input ``topic`` of message type ``kind``, subscribed by ``node``."""

    topic: str
    kind: Any
    node: str
    cases: tuple[Case, ...]

    def schedule(self, count: int) -> Iterator[tuple[str, Any]]:
        """``count`` (case name, message) pairs, the cases taken in turn (each message built once)."""
        built = [(case, case.make()) for case in self.cases]
        sent = {case.name: 0 for case in self.cases}
        index = 0
        for _ in range(count):
            for _ in range(len(built)):
                case, message = built[index % len(built)]
                index += 1
                if case.limit is None or sent[case.name] < case.limit:
                    break
            sent[case.name] += 1
            yield case.name, message


# -- /sim/wrench, /sim/teleport ---------------------------------------------------------------------
def _wrench(
    body: str, force: tuple[float, float, float], torque: tuple[float, float, float] = (0, 0, 0)
) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.frame_id = body
    msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = (float(v) for v in force)
    msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z = (float(v) for v in torque)
    return msg


def absurd_wrenches(block: str) -> tuple[Case, ...]:
    """Pushes of 1e9 N and 1e12 N·m (what broke the simulation before it had limits)."""
    return (
        Case("force 1e9 N", lambda: _wrench(block, (1e9, 0.0, 0.0))),
        Case("torque 1e12 N·m", lambda: _wrench(block, (0.0, 0.0, 0.0), (0.0, 0.0, 1e12))),
        Case("force 1e300 N", lambda: _wrench(block, (0.0, 1e300, -1e300), (1e300, 0.0, 0.0))),
    )


def wrench_cases(block: str) -> tuple[Case, ...]:
    return (
        *absurd_wrenches(block),
        Case("NaN force", lambda: _wrench(block, (math.nan, 0.0, 0.0))),
        Case("inf torque", lambda: _wrench(block, (0.0, 0.0, 0.0), (math.inf, 0.0, 0.0))),
        Case("unknown body", lambda: _wrench("no_such_body", (1.0, 0.0, 0.0))),
        Case("empty body name", lambda: _wrench("", (1.0, 0.0, 0.0))),
        Case("the fixed table", lambda: _wrench("table", (1.0, 0.0, 0.0))),
        Case("1 MB body name", lambda: _wrench(MEGABYTE, (1.0, 0.0, 0.0)), limit=20),
    )


def _teleport(
    name: str,
    position: tuple[float, float, float],
    quat_xyzw: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0),
    frame: str = "world",
) -> TransformStamped:
    msg = TransformStamped()
    msg.header.frame_id, msg.child_frame_id = frame, name
    t, r = msg.transform.translation, msg.transform.rotation
    t.x, t.y, t.z = (float(v) for v in position)
    r.x, r.y, r.z, r.w = (float(v) for v in quat_xyzw)
    return msg


def teleport_cases(block: str, other_centre: tuple[float, float, float]) -> tuple[Case, ...]:
    """``other_centre``: where another block's centre is (m, world), to teleport ``block`` into it."""
    return (
        Case("into another block", lambda: _teleport(block, other_centre)),
        Case("inside the robot's base", lambda: _teleport(block, (0.0, 0.0, 0.1))),
        Case("0.5 m under the table", lambda: _teleport(block, (0.6, 0.0, -0.5))),
        Case("1000 km away", lambda: _teleport(block, (1e6, 0.0, 0.1))),
        Case("into the table top", lambda: _teleport(block, (0.6, 0.0, 0.0))),
        Case("NaN position", lambda: _teleport(block, (math.nan, 0.0, 0.1))),
        Case("zero quaternion", lambda: _teleport(block, (0.6, 0.0, 0.2), (0.0, 0.0, 0.0, 0.0))),
        Case("inf quaternion", lambda: _teleport(block, (0.6, 0.0, 0.2), (math.inf, 0.0, 0.0, 1.0))),
        Case("frame map", lambda: _teleport(block, (0.6, 0.0, 0.2), frame="map")),
        Case("the robot's hand", lambda: _teleport("panda_hand", (0.6, 0.0, 0.2))),
        Case("unknown body", lambda: _teleport("no_such_block", (0.6, 0.0, 0.2))),
        Case("1 MB child frame", lambda: _teleport(MEGABYTE, (0.6, 0.0, 0.2)), limit=20),
    )


# -- /sim/effort_command, /sim/gripper_command, /joint_states ---------------------------------------
def _joints(
    names: list[str], position: list[float], velocity: list[float], effort: list[float]
) -> JointState:
    return JointState(name=names, position=position, velocity=velocity, effort=effort)


def effort_cases() -> tuple[Case, ...]:
    return (
        Case("empty", JointState),
        Case("NaN efforts", lambda: JointState(name=ARM, effort=[math.nan] * 7)),
        Case("one joint", lambda: JointState(name=ARM[:1], effort=[1.0])),
        Case("names without efforts", lambda: JointState(name=ARM, effort=[])),
        Case("unknown joints", lambda: JointState(name=[f"j{i}" for i in range(7)], effort=[1.0] * 7)),
        Case("stamped in 63 years", lambda: _future(JointState(name=ARM, effort=[0.0] * 7))),
        Case(
            "10 000 names",
            lambda: JointState(name=[f"j{i}" for i in range(10_000)], effort=[0.0] * 10_000),
            limit=20,
        ),
    )


def gripper_cases() -> tuple[Case, ...]:
    return (
        Case("NaN opening", lambda: Float64(data=math.nan)),
        Case("inf opening", lambda: Float64(data=math.inf)),
        Case("-inf opening", lambda: Float64(data=-math.inf)),
    )


def joint_state_cases() -> tuple[Case, ...]:
    names = ARM + FINGERS
    return (
        Case("empty", JointState),
        Case("no finger joints", lambda: _joints(ARM, [0.0] * 7, [0.0] * 7, [0.0] * 7)),
        Case("NaN positions", lambda: _joints(names, [math.nan] * 9, [0.0] * 9, [0.0] * 9)),
        Case("inf velocities", lambda: _joints(names, [0.0] * 9, [math.inf] * 9, [0.0] * 9)),
        Case("short positions", lambda: _joints(names, [0.0] * 3, [0.0] * 9, [0.0] * 9)),
        Case("unknown joints", lambda: _joints([f"j{i}" for i in range(9)], [0.0] * 9, [0.0] * 9, [0.0] * 9)),
        Case("1 MB joint name", lambda: _joints([MEGABYTE], [0.0], [0.0], [0.0]), limit=20),
        Case("stamped in 63 years", lambda: _future(_joints(names, [0.0] * 9, [0.0] * 9, [0.0] * 9))),
    )


def _future(msg: JointState) -> JointState:
    msg.header.stamp = Time(sec=FAR_FUTURE_S)
    return msg


# -- /camera/image_raw, /camera/camera_info ---------------------------------------------------------
def _image(width: int, height: int, encoding: str, step: int, data: bytes) -> Image:
    msg = Image(width=width, height=height, encoding=encoding, step=step, is_bigendian=0)
    msg.data = data
    msg.header.frame_id = "camera_optical_frame"
    return msg


def image_cases() -> tuple[Case, ...]:
    return (
        Case("empty", Image),
        Case("unknown encoding", lambda: _image(640, 480, "yuv422_weird", 1280, bytes(640 * 480 * 2))),
        Case("size disagrees with camera_info", lambda: _image(32, 24, "rgb8", 96, bytes(32 * 24 * 3))),
        Case("short data", lambda: _image(640, 480, "rgb8", 1920, bytes(100))),
        Case(
            "claims 4e9 x 4e9 px", lambda: _image(4_000_000_000, 4_000_000_000, "mono8", 4_000_000_000, b"")
        ),
        Case("step too small", lambda: _image(640, 480, "rgb8", 3, bytes(640 * 480 * 3))),
        Case(
            "1 MB of noise as mono8",
            lambda: _image(1000, 1000, "mono8", 1000, bytes(range(256)) * 3906 + bytes(64)),
            limit=20,
        ),
    )


def camera_info_cases() -> tuple[Case, ...]:
    def info(k: list[float], width: int = 640, height: int = 480, d: list[float] | None = None) -> CameraInfo:
        msg = CameraInfo(width=width, height=height, distortion_model="plumb_bob")
        msg.k = k
        msg.d = [0.0] * 5 if d is None else d
        return msg

    good_k = [580.0, 0.0, 320.0, 0.0, 580.0, 240.0, 0.0, 0.0, 1.0]
    return (
        Case("empty", CameraInfo),
        Case("NaN focal length", lambda: info([math.nan, *good_k[1:]])),
        Case("zero K", lambda: info([0.0] * 9)),
        Case("negative focal length", lambda: info([-580.0, *good_k[1:]])),
        Case("zero image size", lambda: info(good_k, 0, 0)),
        Case("inf distortion", lambda: info(good_k, d=[math.inf] * 5)),
        Case("10 000 distortion terms", lambda: info(good_k, d=[0.0] * 10_000), limit=20),
    )


# -- /dlgp/action, /dlgp/action_status, /dlgp/block_poses -------------------------------------------
def _action_doc(**changes: Any) -> str:
    doc: dict[str, Any] = {
        "format": "dlgp-action/1",
        "plan_id": "hostile",
        "seq": 0,
        "stamp": 0.0,
        "action": {"kind": "pick", "object": "A"},
        "targets": [{"role": "grasp", "object": "A", "frame": "A", "position": [0, 0, 0], "yaw": 0}],
    }
    doc.update(changes)
    return json.dumps(doc)


def action_cases() -> tuple[Case, ...]:
    return (
        Case("empty string", lambda: String(data="")),
        Case("not JSON", lambda: String(data="{not json")),
        Case("JSON list", lambda: String(data="[1, 2, 3]")),
        Case("wrong format", lambda: String(data=_action_doc(format="dlgp-action/99"))),
        Case("seq is a string", lambda: String(data=_action_doc(seq="zero"))),
        Case("NaN stamp", lambda: String(data=_action_doc(stamp=math.nan))),
        Case("unknown kind", lambda: String(data=_action_doc(action={"kind": "teleport", "object": "A"}))),
        Case(
            "unknown object",
            lambda: String(
                data=_action_doc(
                    action={"kind": "pick", "object": "no_such_block"},
                    targets=[
                        {
                            "role": "grasp",
                            "object": "no_such_block",
                            "frame": "no_such_block",
                            "position": [0, 0, 0],
                            "yaw": 0,
                        }
                    ],
                )
            ),
        ),
        Case(
            "unknown frame",
            lambda: String(
                data=_action_doc(
                    targets=[
                        {"role": "grasp", "object": "A", "frame": "mars", "position": [0, 0, 0], "yaw": 0}
                    ]
                )
            ),
        ),
        Case(
            "absurd target",
            lambda: String(
                data=_action_doc(
                    targets=[
                        {
                            "role": "grasp",
                            "object": "A",
                            "frame": "A",
                            "position": [1e308, 0, 0],
                            "yaw": 1e308,
                        }
                    ]
                )
            ),
        ),
        Case("another problem", lambda: String(data=_action_doc(problem="not_this_one"))),
        Case("1 MB string", lambda: String(data=MEGABYTE), limit=20),
        Case("1 MB plan id", lambda: String(data=_action_doc(plan_id=MEGABYTE)), limit=20),
    )


def _status_doc(**changes: Any) -> str:
    """A ``dlgp-action-status/1`` document as docs/action-format.md lays it out, with ``changes``."""
    doc: dict[str, Any] = {
        "format": "dlgp-action-status/1",
        "stamp": 0.0,
        "state": "executing",
        "phase": "transit",
        "action": {"plan_id": "hostile", "seq": 0, "kind": "pick", "object": "A"},
        "hand": {"holds": None, "finger_width": 0.08},
    }
    doc.update(changes)
    return json.dumps(doc)


def status_cases(block: str = "A") -> tuple[Case, ...]:
    action = {"plan_id": "hostile", "seq": 0, "kind": "pick", "object": block}
    return (
        Case("empty string", lambda: String(data="")),
        Case("not JSON", lambda: String(data="{not json")),
        Case("JSON list", lambda: String(data="[1, 2, 3]")),
        Case("wrong format", lambda: String(data=json.dumps({"format": "dlgp-action-status/9"}))),
        Case("unknown state", lambda: String(data=_status_doc(state="exploded"))),
        Case("NaN stamp", lambda: String(data=_status_doc(stamp=math.nan))),
        Case("stamp is a string", lambda: String(data=_status_doc(stamp="now"))),
        Case("stamp 1e308 s", lambda: String(data=_status_doc(stamp=1e308, action=action))),
        Case(
            "stamped in 63 years", lambda: String(data=_status_doc(stamp=float(FAR_FUTURE_S), action=action))
        ),
        Case(
            "unknown object in the hand",
            lambda: String(data=_status_doc(hand={"holds": "no_such_block", "finger_width": 0.05})),
        ),
        Case("hand is a list", lambda: String(data=_status_doc(hand=[block]))),
        Case("inf TCP position", lambda: String(data=_status_doc(ee=[math.inf, 0.0, 0.3]))),
        Case("1 MB string", lambda: String(data=MEGABYTE), limit=20),
        Case("1 MB reason", lambda: String(data=_status_doc(state="failed", reason=MEGABYTE)), limit=20),
    )


def clock_cases() -> tuple[Case, ...]:
    return (
        Case("negative time", lambda: Clock(clock=Time(sec=-1))),
        Case("most negative time", lambda: Clock(clock=Time(sec=-(2**31)))),
        Case("nanosec of 4 s", lambda: Clock(clock=Time(sec=1, nanosec=2**32 - 1))),
        Case("time 0", Clock),
        Case("63 years ahead", lambda: Clock(clock=Time(sec=FAR_FUTURE_S))),
        Case("last second of int32", lambda: Clock(clock=Time(sec=2**31 - 1, nanosec=999_999_999))),
    )


def _marker(
    name: str,
    x: float = 0.5,
    frame: str = "world",
    ns: str = "block",
    w: float = 1.0,
    scale: float = 0.05,
    stamp_s: int = 0,
) -> Marker:
    marker = Marker(ns=ns, id=0, type=Marker.CUBE, action=Marker.ADD, text=name)
    marker.header.frame_id = frame
    marker.header.stamp = Time(sec=stamp_s)
    marker.pose.position.x, marker.pose.position.z = x, 0.025
    marker.pose.orientation.w = w
    marker.scale.x = marker.scale.y = marker.scale.z = scale
    return marker


def block_poses_cases(block: str) -> tuple[Case, ...]:
    return (
        Case("empty", MarkerArray),
        Case("frame map", lambda: MarkerArray(markers=[_marker(block, frame="map")])),
        Case("NaN position", lambda: MarkerArray(markers=[_marker(block, x=math.nan)])),
        Case("position 1e300 m", lambda: MarkerArray(markers=[_marker(block, x=1e300)])),
        Case("stamped in 63 years", lambda: MarkerArray(markers=[_marker(block, stamp_s=FAR_FUTURE_S)])),
        Case("zero quaternion", lambda: MarkerArray(markers=[_marker(block, w=0.0)])),
        Case("negative scale", lambda: MarkerArray(markers=[_marker(block, scale=-1.0)])),
        Case("unknown ns", lambda: MarkerArray(markers=[_marker(block, ns="alien")])),
        Case("unknown name", lambda: MarkerArray(markers=[_marker("no_such_block")])),
        Case("no name", lambda: MarkerArray(markers=[_marker("")])),
        Case(
            "10 000 markers", lambda: MarkerArray(markers=[_marker(f"m{i}") for i in range(10_000)]), limit=10
        ),
        Case("1 MB name", lambda: MarkerArray(markers=[_marker(MEGABYTE)]), limit=20),
    )


def hostile_topics(
    block: str = "A", other_centre: tuple[float, float, float] = (0.45, -0.2, 0.025)
) -> tuple[HostileTopic, ...]:
    """Every input topic of the stack's nodes with its hostile cases: ``block`` names a block of the
    problem the graph runs, ``other_centre`` is where another block's centre is (m, world)."""
    return (
        HostileTopic("/sim/wrench", WrenchStamped, "sim_node", wrench_cases(block)),
        HostileTopic("/sim/teleport", TransformStamped, "sim_node", teleport_cases(block, other_centre)),
        HostileTopic("/sim/effort_command", JointState, "sim_node", effort_cases()),
        HostileTopic("/sim/gripper_command", Float64, "sim_node", gripper_cases()),
        HostileTopic("/camera/image_raw", Image, "perception_node", image_cases()),
        HostileTopic("/camera/camera_info", CameraInfo, "perception_node", camera_info_cases()),
        HostileTopic("/clock", Clock, "perception_node", clock_cases()),
        HostileTopic("/joint_states", JointState, "control_node", joint_state_cases()),
        HostileTopic("/dlgp/action", String, "control_node", action_cases()),
        HostileTopic("/dlgp/block_poses", MarkerArray, "control_node", block_poses_cases(block)),
        HostileTopic("/clock", Clock, "control_node", clock_cases()),
        HostileTopic("/dlgp/block_poses", MarkerArray, "planner_node", block_poses_cases(block)),
        HostileTopic("/dlgp/action_status", String, "planner_node", status_cases(block)),
        HostileTopic("/clock", Clock, "planner_node", clock_cases()),
    )


#: The topics and cases of the fault bench's scene (:func:`dlgp_bench.faults.bench.two_blocks`).
HOSTILE_TOPICS = hostile_topics()
