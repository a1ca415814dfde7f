"""ROS 2 node ``control_node``: the thin rclpy adapter over :class:`dlgp_control.control_loop.ArmController`.

One control cycle per ``/joint_states`` message (the sim publishes them at 1 kHz of sim time), stamped
with that message's sim time. Every stamp is sim time; nothing of the simulator is read but topics.

Subscribes: ``/joint_states`` (sensor_msgs/JointState: panda_joint1..7 and the two finger joints),
``/dlgp/action`` (std_msgs/String, ``dlgp-action/1``), ``/dlgp/block_poses`` (MarkerArray of
:mod:`dlgp_interfaces.block_poses`).
Publishes: ``/sim/effort_command`` (JointState: ``name`` panda_joint1..7, ``effort`` N·m, stamp = sim
time of the joint state it answers), ``/sim/gripper_command`` (Float64, opening in m; when it changes and at ``gripper_rate``: a publish
costs about as much as the whole OSC cycle), ``/dlgp/ee_pose``
(PoseStamped, TCP in ``world``, ``ee_pose_rate``), ``/dlgp/action_status`` (String,
``dlgp-action-status/1``, on change and at ``status_rate``).
Bad input is logged (throttled) and never crashes the node; stale input makes the arm hold still.
``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``, 1 Hz of wall time): ``control_node: inputs``
(wall-time rate of /joint_states, age of the last /dlgp/block_poses and /dlgp/action, messages
rejected by topic and reason) and ``control_node: task`` (the state and reason of the last status).

Parameters: :data:`PARAMETERS` (descriptions, units and ranges; ``config/control_node.yaml`` holds the
defaults), all read-only. A bad value stops the node at start-up with exit status 2 and a FATAL line
naming the parameter.
"""

from __future__ import annotations

import json
import math
import os
import time
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from dlgp_interfaces.action_command import parse_action_command
from dlgp_interfaces.block_poses import WORLD_FRAME, from_marker_array, seconds_to_stamp, stamp_to_seconds
from dlgp_interfaces.documents import DocumentError
from dlgp_interfaces.ros.diagnostics import (
    DIAGNOSTICS_PERIOD_S,
    DIAGNOSTICS_TOPIC,
    Health,
    Level,
    RateMeter,
    RejectionLog,
    count_received,
    diagnostic_array,
    rate_check,
)
from dlgp_interfaces.ros.parameters import (
    PROBLEM,
    NodeParameters,
    ParameterSpec,
    construct_node_or_exit,
    problem_parameter,
)
from dlgp_interfaces.ros.shutdown import stopping_on_shutdown
from dlgp_interfaces.ros.sim_clock import guard_clock
from dlgp_interfaces.ros.spinning import spin_events
from geometry_msgs.msg import PoseStamped
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String
from visualization_msgs.msg import MarkerArray

from dlgp_control.control_loop import ArmController, ControlOutput
from dlgp_control.executor_config import ExecutorConfig
from dlgp_control.loop_stats import LoopStats
from dlgp_control.osc import OscGains
from dlgp_control.panda import ARM_JOINTS, FINGER_JOINTS

#: A joint state stamped more than this (s) ahead of the node's clock is rejected.
JOINT_STATE_LEAD_S = 1.0

#: Every parameter of control_node (config/control_node.yaml holds the defaults); all read once at
#: start-up.
PARAMETERS = (
    PROBLEM,
    ParameterSpec(
        "position_frequency",
        OscGains.position_frequency,
        "natural frequency of the OSC's position loop (rad/s)",
        (0.0, math.inf),
    ),
    ParameterSpec(
        "orientation_frequency",
        OscGains.orientation_frequency,
        "natural frequency of the OSC's orientation loop (rad/s)",
        (0.0, math.inf),
    ),
    ParameterSpec(
        "max_linear_speed", OscGains.max_linear_speed, "TCP speed limit of the OSC (m/s)", (0.0, math.inf)
    ),
    ParameterSpec(
        "pose_timeout",
        ExecutorConfig.pose_timeout,
        "block poses older than this are stale: the arm holds still (s of sim time)",
        (0.0, math.inf),
    ),
    ParameterSpec(
        "action_timeout",
        1.0,
        "an action not republished for this long is stale and the arm holds still (s of sim time); 0 = never",
        (0.0, math.inf),
    ),
    ParameterSpec(
        "park",
        True,
        "after an action, with no action for action_timeout, the arm parks at the ready pose (out of the "
        "camera's view); false: it holds still where the action left it",
    ),
    ParameterSpec(
        "joint_state_timeout",
        0.2,
        "wall time without /joint_states after which the status says the arm is not commanded (s)",
        (0.0, math.inf),
    ),
    ParameterSpec(
        "status_rate", 10.0, "/dlgp/action_status rate besides every change (Hz of sim time)", (0.1, 10000.0)
    ),
    ParameterSpec("ee_pose_rate", 100.0, "/dlgp/ee_pose rate (Hz of sim time)", (0.1, 10000.0)),
    ParameterSpec(
        "gripper_rate",
        50.0,
        "/sim/gripper_command rate besides every change (Hz of sim time)",
        (0.1, 10000.0),
    ),
    ParameterSpec(
        "stats_period", 10.0, "wall time between two stats log lines (s); 0 = none", (0.0, math.inf)
    ),
    ParameterSpec(
        "stats_path",
        Parameter.Type.STRING,
        "JSON file the loop statistics are written to at exit; unset: none",
    ),
)


class ControlNode(Node):
    """Parameters: :data:`PARAMETERS`, declared first in ``__init__``; the work happens in :meth:`_on_joints`."""

    def __init__(self) -> None:
        # Parameters are read once at start-up; no parameter services (six more entities per wait).
        super().__init__("control_node", start_parameter_services=False)
        params = NodeParameters(self, PARAMETERS)

        self.problem = problem_parameter(params)
        gains = OscGains(
            position_frequency=params.get_float("position_frequency"),
            orientation_frequency=params.get_float("orientation_frequency"),
            max_linear_speed=params.get_float("max_linear_speed"),
        )
        config = ExecutorConfig(pose_timeout=params.get_float("pose_timeout"))
        self.controller = ArmController(self.problem, gains, config, park=params.get_bool("park"))
        self.action_timeout = params.get_float("action_timeout")
        self.joint_state_timeout = params.get_float("joint_state_timeout")
        self.status_period = 1.0 / params.get_float("status_rate")
        self.ee_period = 1.0 / params.get_float("ee_pose_rate")
        self.gripper_period = 1.0 / params.get_float("gripper_rate")
        self.stats_period = params.get_float("stats_period")
        self.stats_path = params.optional_str("stats_path")

        # No QoS-event handlers: each would be one more entity in every executor wait (1 kHz).
        pub_events = PublisherEventCallbacks(use_default_callbacks=False)
        sub_events = SubscriptionEventCallbacks(use_default_callbacks=False)
        self.pub_effort = self.create_publisher(
            JointState, "/sim/effort_command", 10, event_callbacks=pub_events
        )
        self.pub_gripper = self.create_publisher(
            Float64, "/sim/gripper_command", 10, event_callbacks=pub_events
        )
        self.pub_ee = self.create_publisher(PoseStamped, "/dlgp/ee_pose", 10, event_callbacks=pub_events)
        self.pub_status = self.create_publisher(String, "/dlgp/action_status", 10, event_callbacks=pub_events)
        # Only the newest joint state matters: a cycle that falls behind skips, it does not queue.
        self.create_subscription(
            JointState, "/joint_states", self._on_joints, QoSProfile(depth=1), event_callbacks=sub_events
        )
        self.create_subscription(String, "/dlgp/action", self._on_action, 10, event_callbacks=sub_events)
        self.create_subscription(
            MarkerArray, "/dlgp/block_poses", self._on_poses, 10, event_callbacks=sub_events
        )
        self.create_timer(0.1, self._watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.pub_diagnostics = self.create_publisher(
            DiagnosticArray, DIAGNOSTICS_TOPIC, 10, event_callbacks=pub_events
        )
        self.create_timer(
            DIAGNOSTICS_PERIOD_S, self._publish_diagnostics, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )
        self._warn = RejectionLog(self.get_logger())
        self.rejected = self._warn.counter
        self.meters = {
            "/joint_states": RateMeter(),
            "/dlgp/block_poses": RateMeter(),
            "/dlgp/action": RateMeter(),
        }
        self._last_status_doc: dict[str, Any] | None = None

        self._effort_msg = JointState(name=list(ARM_JOINTS))
        self.stats = LoopStats()
        self._sim_time: float | None = None
        self._joint_index: dict[str, int] | None = None
        self._last_joints_wall = -math.inf
        self._last_action_time: float | None = None
        self._next_status = 0.0
        self._next_ee = 0.0
        self._next_gripper = 0.0
        self._last_opening = math.nan
        self._last_status_key: Any = None
        self._stats_wall = time.monotonic()
        guard_clock(self, self._warn)  # a /clock message that is no time: rejected, not the node's end
        count_received(self, self.rejected)  # after guard_clock: a refused /clock counts as received
        self.get_logger().info(
            f"problem {self.problem.name}: OSC at {gains.position_frequency:.0f} rad/s, "
            f"v_max {gains.max_linear_speed:.2f} m/s; one cycle per /joint_states"
        )

    # -- inputs --------------------------------------------------------------------------------------
    def _on_action(self, msg: String) -> None:
        self.meters["/dlgp/action"].tick()
        try:
            command = parse_action_command(msg.data)
        except DocumentError as exc:
            self._warn("/dlgp/action", str(exc))
            self.controller.reject(f"rejected /dlgp/action: {exc}")
            return
        if command.problem is not None and command.problem != self.problem.name:
            reason = f"action is for problem {command.problem!r}, this node runs {self.problem.name!r}"
            self._warn("/dlgp/action", reason)
            self.controller.reject(f"rejected /dlgp/action: {reason}")
            return
        self._last_action_time = self._sim_time
        self.controller.submit(command)

    def _on_poses(self, msg: MarkerArray) -> None:
        self.meters["/dlgp/block_poses"].tick()
        records, errors = from_marker_array(msg)
        for error in errors:
            self._warn("/dlgp/block_poses", error)
        if self._sim_time is not None:
            self.controller.update_poses(records, self._sim_time)

    def _on_joints(self, msg: JointState) -> None:
        wall = time.perf_counter()
        self.meters["/joint_states"].tick()
        try:
            t, q, v, width = self._read_joints(msg)
        except ValueError as exc:
            self._warn("/joint_states", str(exc))
            return
        clock_now = self.get_clock().now().nanoseconds * 1e-9  # /clock with use_sim_time; 0 before it
        if clock_now > 0.0 and t > clock_now + JOINT_STATE_LEAD_S:
            # one joint state stamped far ahead would make every real one look old: never take it
            self._warn("/joint_states", f"stamped {t:.3f} s, {t - clock_now:.3f} s ahead of the clock")
            return
        if self._sim_time is not None and t <= self._sim_time:
            return  # an old sample (or the same one again): never act twice on it
        self._sim_time = t
        self._last_joints_wall = time.monotonic()
        self._check_action_freshness(t)
        try:
            out = self.controller.step(t, q, v, width)
        except ValueError as exc:  # a non-finite command: never sent, the node never dies of it
            self._warn("control cycle", f"t={t:.3f}: {exc}: no command sent, action rejected")
            self.controller.reject(f"control cycle failed: {exc}")
            return
        self._publish_commands(msg, out)
        self._publish_ee(t, out)
        self._publish_status(t)
        self.stats.add(t, wall, time.perf_counter() - wall, out.error)
        if self.stats_period > 0.0 and time.monotonic() - self._stats_wall >= self.stats_period:
            self._stats_wall = time.monotonic()
            self.get_logger().info(f"stats: {self.stats.summary_line()}")

    def _read_joints(self, msg: JointState) -> tuple[float, Any, Any, float]:
        if self._joint_index is None or len(msg.name) != len(self._joint_index):
            names = list(msg.name)
            missing = [n for n in (*ARM_JOINTS, *FINGER_JOINTS) if n not in names]
            if missing:
                raise ValueError(f"no {missing} in the joint state")
            self._joint_index = {n: names.index(n) for n in names}
        index = self._joint_index
        if len(msg.position) != len(index) or len(msg.velocity) != len(index):
            raise ValueError("position and velocity must have one value per name")
        q = np.array([msg.position[index[n]] for n in ARM_JOINTS])
        v = np.array([msg.velocity[index[n]] for n in ARM_JOINTS])
        width = float(sum(msg.position[index[n]] for n in FINGER_JOINTS))
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v)) and math.isfinite(width)):
            raise ValueError("joint state is not finite")
        return stamp_to_seconds(msg.header.stamp), q, v, width

    def _check_action_freshness(self, t: float) -> None:
        executor = self.controller.executor
        if self.action_timeout <= 0.0 or self._last_action_time is None:
            return
        age = t - self._last_action_time
        if age > self.action_timeout:
            executor.set_stale_action(age)
        else:
            executor.clear_stale_action()

    # -- outputs -------------------------------------------------------------------------------------
    def _publish_commands(self, joints: JointState, out: ControlOutput) -> None:
        effort = self._effort_msg
        effort.effort = [float(x) for x in out.tau]
        effort.header.stamp = joints.header.stamp
        self.pub_effort.publish(effort)
        t = stamp_to_seconds(joints.header.stamp)
        if out.opening != self._last_opening or t >= self._next_gripper:
            self._last_opening = out.opening
            self._next_gripper = t + self.gripper_period
            self.pub_gripper.publish(Float64(data=float(out.opening)))

    def _publish_ee(self, t: float, out: ControlOutput) -> None:
        if t < self._next_ee:
            return
        self._next_ee = t + self.ee_period
        msg = PoseStamped()
        msg.header.stamp = seconds_to_stamp(t)
        msg.header.frame_id = WORLD_FRAME
        p, qu = out.tcp.position, out.tcp.quaternion()
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(c) for c in p)
        o = msg.pose.orientation
        o.x, o.y, o.z, o.w = (float(c) for c in qu)
        self.pub_ee.publish(msg)

    def _publish_status(self, t: float) -> None:
        """On change of state, phase, reason, hand contents or action, and every ``status_period`` s."""
        executor = self.controller.executor
        obs = self.controller.last_observation
        if obs is None:
            return
        key = executor.status_key(obs)
        if key == self._last_status_key and t < self._next_status:
            return
        self._last_status_key = key
        self._next_status = t + self.status_period
        self._last_status_doc = executor.report(obs)
        self.pub_status.publish(String(data=json.dumps(self._last_status_doc)))

    def _watchdog(self) -> None:
        """Wall-clock check: with no joint states the node cannot act; it says so in the status."""
        silent = time.monotonic() - self._last_joints_wall
        if silent < self.joint_state_timeout or self.controller.last_observation is None:
            return
        reason = f"/joint_states stale ({silent:.1f} s without one): not commanding the arm"
        status = self.controller.status(paused_reason=reason)
        if status is None:
            return
        self.pub_status.publish(String(data=json.dumps(status)))

    def health(self) -> list[Health]:
        """The two statuses of ``/diagnostics`` now (see the module docstring)."""
        node = self.get_name()
        inputs = Health(f"{node}: inputs", node)
        rate_check(inputs, "/joint_states", self.meters["/joint_states"], 100.0)
        for topic in ("/dlgp/block_poses", "/dlgp/action"):
            age = self.meters[topic].age()
            inputs.put(f"{topic} age (s)", -1.0 if age is None else age)
        self.rejected.report(inputs)
        task = Health(f"{node}: task", node)
        doc = self._last_status_doc or {}
        state = str(doc.get("state", "none"))
        task.put("state", state)
        task.put("phase", doc.get("phase"))
        if "reason" in doc:
            task.put("reason", doc["reason"])
        if state in ("paused", "failed"):
            task.worsen(Level.WARN, f"{state}: {doc.get('reason', '')}")
        return [inputs, task]

    def _publish_diagnostics(self) -> None:
        stamp = (
            seconds_to_stamp(self._sim_time)
            if self._sim_time is not None
            else self.get_clock().now().to_msg()
        )
        self.pub_diagnostics.publish(diagnostic_array(self.health(), stamp))

    def close(self) -> None:
        if self.stats_path is not None:
            self.stats.write(self.stats_path)


def main(args: list[str] | None = None) -> None:
    # Fast DDS writes from its own thread: the effort publish then costs half as much in this loop
    # (measured 0.8 vs 1.6 ms per cycle on the shared 2-core machine). Set before rclpy.init.
    os.environ.setdefault("RMW_FASTRTPS_PUBLICATION_MODE", "ASYNCHRONOUS")
    rclpy.init(args=args)
    node = construct_node_or_exit(ControlNode, "control_node")
    try:
        # an error of SIGINT's shutdown (a callback that published into the context, the interrupt
        # inside the events executor's call of a callback): the node is stopping anyway
        with stopping_on_shutdown():
            # rclpy's C++ events executor: 0.17 instead of 0.42 ms of CPU per message (measured,
            # docs/control.md)
            spin_events(node)
    finally:
        node.close()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
