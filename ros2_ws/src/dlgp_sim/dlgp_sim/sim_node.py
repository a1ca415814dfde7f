"""ROS 2 node ``sim_node``: the thin rclpy adapter over :class:`dlgp_sim.simulation.Simulation`.

The physics runs in the main thread at ``physics_rate`` (paced to ``real_time_factor`` x wall time, or
as fast as it can with 0); the rclpy executor runs in a background thread and only queues what
arrives, which the physics loop applies between two steps. Every stamp is sim time.

Publishes: ``/clock`` (every ``clock_every`` steps), ``/joint_states`` (``joint_state_rate``),
``/camera/image_raw`` rgb8 + ``/camera/camera_info`` (``camera_rate``; with ``side_camera:=true`` also
the second camera's ``/camera_side/image_raw`` + ``/camera_side/camera_info`` at ``side_camera_rate``,
each at the instant of a main camera frame),
``/sim/ground_truth`` (``ground_truth_rate``, MarkerArray of :mod:`dlgp_interfaces.block_poses`).
Subscribes: ``/sim/effort_command`` (JointState: ``name`` panda_joint1..7, ``effort`` N·m, stamp =
command time), ``/sim/gripper_command`` (Float64, opening in m), ``/sim/teleport``
(TransformStamped, ``header.frame_id`` world, ``child_frame_id`` block or tool name) and
``/sim/wrench`` (WrenchStamped, ``header.frame_id`` body name, world axes, for ``wrench_duration``).
Bad messages are logged (throttled per topic and reason) and ignored; so are disturbances beyond
:mod:`dlgp_sim.disturbance_limits`. A numerical blow-up is logged (ERROR) with its cause and undone
(:class:`~dlgp_sim.numerical_guard.NumericalGuard`); a frame that fails to render is logged and
skipped. MuJoCo's own warnings go to this node's log. ``/diagnostics`` (``diagnostic_msgs/
DiagnosticArray``, 1 Hz of wall time): ``sim_node: physics`` (blow-ups, restores, the last cause),
``sim_node: inputs`` (rejected messages by topic and reason), ``sim_node: outputs`` (wall-time rates
of /joint_states, /camera/image_raw, /camera_side/image_raw and /sim/ground_truth, frames that failed to
render).

Parameters: :data:`PARAMETERS` (descriptions, units and ranges; ``config/sim_node.yaml`` holds the
defaults), all read-only. A bad value stops the node at start-up with exit status 2 and a FATAL line
naming the parameter.
"""

from __future__ import annotations

import contextlib
import math
import signal
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from dlgp_description.panda import ARM_JOINTS
from dlgp_interfaces.block_poses import WORLD_FRAME, seconds_to_stamp, stamp_to_seconds, to_marker_array
from dlgp_interfaces.camera import CameraConfig, camera_from_problem
from dlgp_interfaces.ros.diagnostics import (
    DIAGNOSTICS_PERIOD_S,
    DIAGNOSTICS_TOPIC,
    MAX_REASON_CHARS,
    Health,
    Level,
    RateMeter,
    RejectionLog,
    count_received,
    diagnostic_array,
    rate_check,
    reason_key,
)
from dlgp_interfaces.ros.parameters import (
    PROBLEM,
    NodeParameters,
    ParameterError,
    ParameterSpec,
    construct_node_or_exit,
    problem_parameter,
)
from dlgp_interfaces.ros.throttled_log import ThrottledLog
from geometry_msgs.msg import TransformStamped, WrenchStamped
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Float64
from visualization_msgs.msg import MarkerArray

from dlgp_sim.disturbance_limits import MAX_WRENCH_DURATION
from dlgp_sim.mujoco_log import route_mujoco_warnings
from dlgp_sim.scene_builder import SceneConfig
from dlgp_sim.simulation import ARM_STARTS, ArmStart, SimConfig, SimInputError, Simulation
from dlgp_sim.video import VideoRecorder

OPTICAL_FRAME = "camera_optical_frame"
SIDE_OPTICAL_FRAME = "side_camera_optical_frame"
#: Wall time (s) a blow-up keeps ``sim_node: physics`` at ERROR (WARN afterwards).
BLOWUP_ERROR_S = 5.0

#: The parameters that replace fields of the problem's camera (:func:`camera_from_problem`).
CAMERA_OVERRIDES = (
    ParameterSpec(
        "camera_position",
        Parameter.Type.DOUBLE_ARRAY,
        "camera position [x, y, z] in world (m); unset: the problem's camera",
        length=3,
    ),
    ParameterSpec(
        "camera_lookat",
        Parameter.Type.DOUBLE_ARRAY,
        "point [x, y, z] in world (m) the camera looks at; unset: the problem's camera",
        length=3,
    ),
    ParameterSpec(
        "camera_fovy",
        Parameter.Type.DOUBLE,
        "camera vertical field of view (deg); unset: the problem's camera",
        (1.0, 170.0),
    ),
    ParameterSpec(
        "camera_width", Parameter.Type.INTEGER, "image width (px); unset: the problem's camera", (8, 8192)
    ),
    ParameterSpec(
        "camera_height", Parameter.Type.INTEGER, "image height (px); unset: the problem's camera", (8, 8192)
    ),
)
#: Every parameter of sim_node (config/sim_node.yaml holds the defaults); all read once at start-up.
PARAMETERS = (
    PROBLEM,
    ParameterSpec("physics_rate", 1000.0, "physics steps per second of sim time (Hz)", (50.0, 20000.0)),
    ParameterSpec(
        "real_time_factor",
        1.0,
        "sim seconds per wall-clock second the loop is paced to; 0 = unpaced",
        (0.0, math.inf),
    ),
    ParameterSpec("clock_every", 1, "physics steps per /clock message", (1, math.inf)),
    ParameterSpec(
        "joint_state_rate",
        1000.0,
        "/joint_states rate (Hz of sim time; at most one per step)",
        (1.0, 20000.0),
    ),
    ParameterSpec("ground_truth_rate", 30.0, "/sim/ground_truth rate (Hz of sim time)", (0.1, 1000.0)),
    ParameterSpec("camera_enabled", True, "render and publish /camera/image_raw and /camera/camera_info"),
    ParameterSpec("camera_rate", 30.0, "camera frame rate (Hz of sim time)", (0.1, 1000.0)),
    ParameterSpec(
        "side_camera",
        False,
        "also render the second camera (dlgp_interfaces.camera.side_camera) and publish "
        "/camera_side/image_raw and /camera_side/camera_info at side_camera_rate, with a main camera frame",
    ),
    ParameterSpec(
        "side_camera_rate",
        10.0,
        "the second camera's frame rate (Hz of sim time; its frames are taken with main camera frames, "
        "so at most camera_rate)",
        (0.1, 1000.0),
    ),
    *CAMERA_OVERRIDES,
    ParameterSpec(
        "effort_timeout",
        0.05,
        "an effort command older than this is stale and the arm holds still (s of sim time)",
        (0.0, math.inf),
    ),
    ParameterSpec(
        "wrench_duration",
        0.2,
        "how long a /sim/wrench disturbance pushes (s of sim time)",
        (0.0, MAX_WRENCH_DURATION),
    ),
    ParameterSpec(
        "video_path", Parameter.Type.STRING, "mp4 file the camera frames are recorded to; unset: no video"
    ),
    ParameterSpec(
        "stats_period", 10.0, "wall time between two stats log lines (s); 0 = none", (0.0, math.inf)
    ),
    ParameterSpec(
        "lockstep_timeout",
        0.0,
        "> 0: lock-step with the controller: after each joint state, wait up to this long (s, wall time) "
        "for an effort command stamped at or after it before stepping on; 0 = free-running",
        (0.0, math.inf),
    ),
    ParameterSpec(
        "marker_board", False, "print the marker board (dlgp_interfaces.marker_board) on the table"
    ),
    ParameterSpec(
        "arm_start",
        "above_ee_home",
        "where the arm starts at rest: above_ee_home (TCP 0.30 m above the problem's ee_home) or ready "
        "(the Panda's ready pose HOME_Q, near the base and high: it hides no block from the default camera)",
        choices=ARM_STARTS,
    ),
)


class SimNode(Node):
    """Parameters: :data:`PARAMETERS`, declared first in ``__init__``; :meth:`run` is the physics loop."""

    def __init__(self) -> None:
        super().__init__("sim_node")
        params = NodeParameters(self, PARAMETERS)

        if self.get_parameter("use_sim_time").value:
            # The sim is the clock: following its own /clock would only cost a callback per step.
            self.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, False)])
        self.problem = problem_parameter(params)
        self.camera = self._camera_config(params)
        rate = params.get_float("physics_rate")
        config = SimConfig(
            scene=replace(SceneConfig(), timestep=1.0 / rate, marker_board=params.get_bool("marker_board")),
            effort_timeout=params.get_float("effort_timeout"),
            wrench_duration=params.get_float("wrench_duration"),
            arm_start=_arm_start(params.get_str("arm_start")),
        )
        self.sim = Simulation(self.problem, self.camera, config)
        self.rtf = params.get_float("real_time_factor")
        self.clock_every = params.get_int("clock_every")
        self.js_every = max(1, round(rate / params.get_float("joint_state_rate")))
        self.gt_period = 1.0 / params.get_float("ground_truth_rate")
        self.camera_enabled = params.get_bool("camera_enabled")
        self.side_enabled = self.camera_enabled and params.get_bool("side_camera")
        self.camera_period = 1.0 / params.get_float("camera_rate")
        self.side_period = max(1.0 / params.get_float("side_camera_rate"), self.camera_period)
        self._next_side = -math.inf
        self.stats_period = params.get_float("stats_period")
        self.lockstep_timeout = params.get_float("lockstep_timeout")
        self.stop_requested = threading.Event()
        self._effort_stamp = -1.0
        video_path = params.optional_str("video_path")
        self.video = (
            VideoRecorder(video_path, self.camera.width, self.camera.height, 1.0 / self.camera_period)
            if video_path is not None and self.camera_enabled
            else None
        )

        self.pub_clock = self.create_publisher(Clock, "/clock", 10)
        self.pub_joints = self.create_publisher(JointState, "/joint_states", 10)
        self.pub_image = self.create_publisher(Image, "/camera/image_raw", 5)
        self.pub_info = self.create_publisher(CameraInfo, "/camera/camera_info", 5)
        if self.side_enabled:
            self.pub_side_image = self.create_publisher(Image, "/camera_side/image_raw", 5)
            self.pub_side_info = self.create_publisher(CameraInfo, "/camera_side/camera_info", 5)
        self.pub_truth = self.create_publisher(MarkerArray, "/sim/ground_truth", 10)
        self.create_subscription(JointState, "/sim/effort_command", self._on_effort, 10)
        self.create_subscription(Float64, "/sim/gripper_command", self._on_gripper, 10)
        self.create_subscription(TransformStamped, "/sim/teleport", self._on_teleport, 10)
        self.create_subscription(WrenchStamped, "/sim/wrench", self._on_wrench, 10)
        self._inbox: deque[tuple[str, Callable[[], None]]] = deque()
        self._info = self._camera_info(self.camera, OPTICAL_FRAME)
        self._side_info = self._camera_info(self.sim.side_camera, SIDE_OPTICAL_FRAME)
        self._mujoco_log = ThrottledLog(self.get_logger())
        route_mujoco_warnings(lambda text: self._mujoco_log.warning(reason_key(text), text))
        self.pub_diagnostics = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        # a flood costs a line a second; on the disturbance topics, each new kind of fault is still seen
        self._reject = RejectionLog(self.get_logger(), per_reason=("/sim/teleport", "/sim/wrench"))
        self.rejected = self._reject.counter
        count_received(self, self.rejected)  # every subscription exists by now
        self.meters = {
            "/joint_states": RateMeter(),
            "/camera/image_raw": RateMeter(),
            "/sim/ground_truth": RateMeter(),
        }
        self.expected_hz = {
            "/joint_states": rate / self.js_every,
            "/camera/image_raw": 1.0 / self.camera_period,
            "/sim/ground_truth": 1.0 / self.gt_period,
        }
        if self.side_enabled:
            self.meters["/camera_side/image_raw"] = RateMeter()
            self.expected_hz["/camera_side/image_raw"] = 1.0 / self.side_period
        self.render_failures = 0
        self._blowups_seen = 0
        self._last_blowup_wall = -math.inf
        self._camera_log = ThrottledLog(self.get_logger())
        self.get_logger().info(
            f"problem {self.problem.name}: {len(self.problem.blocks)} blocks, physics {rate:.0f} Hz, "
            f"real-time factor {self.rtf or 'unpaced'}, camera {self.camera.width}x{self.camera.height} "
            f"at {self.camera.position} fovy {self.camera.fovy_deg:.1f} deg"
            + (f", side camera at {self.sim.side_camera.position}" if self.side_enabled else "")
        )

    # -- parameters -------------------------------------------------------------------------------
    def _camera_config(self, params: NodeParameters) -> CameraConfig:
        """The problem's camera with the ``camera_*`` parameters given replacing its fields."""
        try:
            return camera_from_problem(
                self.problem,
                position=params.optional_floats("camera_position"),
                lookat=params.optional_floats("camera_lookat"),
                fovy_deg=params.optional_float("camera_fovy"),
                width=params.optional_int("camera_width"),
                height=params.optional_int("camera_height"),
            )
        except ValueError as exc:
            given = [s.name for s in CAMERA_OVERRIDES if params.is_given(s.name)]
            raise ParameterError(", ".join(given) or "problem", str(exc)) from None

    @staticmethod
    def _camera_info(camera: CameraConfig, frame_id: str) -> CameraInfo:
        info = CameraInfo()
        info.header.frame_id = frame_id
        info.width, info.height = camera.width, camera.height
        info.distortion_model = "plumb_bob"
        info.d = [0.0] * 5
        info.k = [float(v) for v in camera.k_matrix().ravel()]
        info.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        info.p = [float(v) for v in camera.p_matrix().ravel()]
        return info

    # -- inputs (executor thread: check, then queue for the physics loop) -------------------------
    def _on_effort(self, msg: JointState) -> None:
        if len(msg.effort) != len(msg.name):
            self._reject("/sim/effort_command", f"{len(msg.name)} names but {len(msg.effort)} efforts")
            return
        given = dict(zip(msg.name, msg.effort, strict=True))
        missing = [name for name in ARM_JOINTS if name not in given]
        if missing:
            self._reject("/sim/effort_command", f"no effort for {missing}")
            return
        effort = [float(given[name]) for name in ARM_JOINTS]
        stamp = stamp_to_seconds(msg.header.stamp)
        self._inbox.append(("/sim/effort_command", lambda: self.sim.set_effort(effort, stamp)))
        self._effort_stamp = max(self._effort_stamp, stamp)

    def _on_gripper(self, msg: Float64) -> None:
        opening = float(msg.data)
        self._inbox.append(("/sim/gripper_command", lambda: self.sim.set_gripper(opening)))

    def _on_teleport(self, msg: TransformStamped) -> None:
        if msg.header.frame_id != WORLD_FRAME:
            self._reject("/sim/teleport", f"frame {msg.header.frame_id!r}, expected {WORLD_FRAME!r}")
            return
        t, r = msg.transform.translation, msg.transform.rotation
        name = msg.child_frame_id
        position, quat = [t.x, t.y, t.z], [r.w, r.x, r.y, r.z]
        self._inbox.append(("/sim/teleport", lambda: self.sim.teleport(name, position, quat)))

    def _on_wrench(self, msg: WrenchStamped) -> None:
        f, t = msg.wrench.force, msg.wrench.torque
        body = msg.header.frame_id
        force, torque = [f.x, f.y, f.z], [t.x, t.y, t.z]
        self._inbox.append(("/sim/wrench", lambda: self.sim.apply_wrench(body, force, torque)))

    def _apply_inbox(self) -> None:
        while self._inbox:
            topic, command = self._inbox.popleft()
            try:
                command()
            except SimInputError as exc:
                self._reject(topic, str(exc))

    # -- outputs ----------------------------------------------------------------------------------
    def _publish_clock(self) -> None:
        self.pub_clock.publish(Clock(clock=seconds_to_stamp(self.sim.time)))

    def _publish_joints(self) -> None:
        self.meters["/joint_states"].tick()
        names, q, qd, tau = self.sim.joint_state()
        msg = JointState(name=list(names), position=q.tolist(), velocity=qd.tolist(), effort=tau.tolist())
        msg.header.stamp = seconds_to_stamp(self.sim.time)
        self.pub_joints.publish(msg)

    def _publish_truth(self) -> None:
        self.meters["/sim/ground_truth"].tick()
        self.pub_truth.publish(to_marker_array(self.sim.ground_truth()))

    def _publish_camera_safely(self) -> float:
        """:meth:`_publish_camera`, or a logged failure (the renderer starts anew on the next frame)."""
        try:
            return self._publish_camera()
        except Exception as exc:  # a frame must never stop the camera for good
            if not rclpy.ok():
                raise
            self.render_failures += 1
            self._camera_log.warning(
                "render", f"t={self.sim.time:.3f}: camera frame skipped: {type(exc).__name__}: {exc}"
            )
            return 0.0

    def _check_blowups(self) -> None:
        """Log each new blow-up of the simulation (ERROR) with its cause."""
        sim = self.sim
        if sim.blowup_count == self._blowups_seen:
            return
        for blowup in list(sim.blowups)[-(sim.blowup_count - self._blowups_seen) :]:
            self.get_logger().error(blowup.describe()[: 4 * MAX_REASON_CHARS])
        self._blowups_seen = sim.blowup_count
        self._last_blowup_wall = time.monotonic()

    def health(self) -> list[Health]:
        """The three statuses of ``/diagnostics`` now (see the module docstring)."""
        node, sim = self.get_name(), self.sim
        physics = Health(f"{node}: physics", node)
        physics.put("sim time (s)", sim.time)
        physics.put("blow-ups", sim.blowup_count)
        physics.put("restores", sim.blowup_count)
        if sim.blowups:
            last = sim.blowups[-1]
            physics.put("last blow-up time (s)", last.time)
            physics.put("last blow-up cause", last.describe()[: 2 * MAX_REASON_CHARS])
            recent = time.monotonic() - self._last_blowup_wall < BLOWUP_ERROR_S
            physics.worsen(
                Level.ERROR if recent else Level.WARN,
                f"{sim.blowup_count} numerical blow-up(s) undone, last at t={last.time:.3f}: {last.reason}",
            )
        inputs = Health(f"{node}: inputs", node)
        self.rejected.report(inputs)
        outputs = Health(f"{node}: outputs", node)
        for topic, meter in self.meters.items():
            if topic == "/camera/image_raw" and not self.camera_enabled:
                continue  # (the side camera's meter exists only when it renders)
            if self.rtf > 0.0:
                rate_check(outputs, topic, meter, self.expected_hz[topic] * self.rtf)
            else:
                outputs.put(f"{topic} rate (Hz)", meter.rate())
        outputs.put("render failures", self.render_failures)
        if self.render_failures:
            outputs.worsen(Level.WARN, f"{self.render_failures} camera frame(s) failed to render")
        return [physics, inputs, outputs]

    def _publish_diagnostics(self) -> None:
        self.pub_diagnostics.publish(diagnostic_array(self.health(), seconds_to_stamp(self.sim.time)))

    def _publish_camera(self) -> float:
        """Render and publish the main camera's frame (and the side camera's, when it is on and one is
        due); returns the wall time (s) the rendering took."""
        start = time.perf_counter()
        frame = self.sim.render()
        rendered = time.perf_counter() - start
        stamp = seconds_to_stamp(self.sim.time)
        self._publish_frame(frame, stamp, OPTICAL_FRAME, self._info, self.pub_image, self.pub_info)
        self.meters["/camera/image_raw"].tick()
        if self.video is not None:
            self.video.write(frame)
        if self.side_enabled and self.sim.time >= self._next_side - 0.5 * self.sim.timestep:
            start_at = self._next_side if math.isfinite(self._next_side) else self.sim.time
            self._next_side = start_at + self.side_period
            if self._next_side <= self.sim.time:  # fell behind (a skipped frame): from now on
                self._next_side = self.sim.time + self.side_period
            start = time.perf_counter()
            side = self.sim.render("side")
            rendered += time.perf_counter() - start
            self._publish_frame(
                side, stamp, SIDE_OPTICAL_FRAME, self._side_info, self.pub_side_image, self.pub_side_info
            )
            self.meters["/camera_side/image_raw"].tick()
        return rendered

    @staticmethod
    def _publish_frame(
        frame: np.ndarray,
        stamp: Time,
        frame_id: str,
        info: CameraInfo,
        pub_image: Publisher,
        pub_info: Publisher,
    ) -> None:
        image = Image(height=frame.shape[0], width=frame.shape[1], encoding="rgb8", is_bigendian=0)
        image.step = frame.shape[1] * 3
        image.data = frame.tobytes()
        image.header.stamp = stamp
        image.header.frame_id = frame_id
        info.header.stamp = stamp
        pub_image.publish(image)
        pub_info.publish(info)

    # -- physics loop -----------------------------------------------------------------------------
    def run(self) -> None:
        """Step, publish and pace until ROS shuts down."""
        try:
            self._loop()
        except Exception:
            if rclpy.ok():
                raise
            # shutting down: a publish raced the context going away

    def _loop(self) -> None:
        sim = self.sim
        eps = 0.5 * sim.timestep
        next_truth = next_frame = sim.time
        wall0, sim0 = time.monotonic(), sim.time
        stats_wall, stats_sim, steps, render_s, frames = wall0, sim.time, 0, 0.0, 0
        step_s = 0.0
        holding = sim.holding
        next_diagnostics = wall0
        while rclpy.ok() and not self.stop_requested.is_set():
            self._apply_inbox()
            start = time.perf_counter()
            sim.step()
            step_s += time.perf_counter() - start
            steps += 1
            self._check_blowups()
            if sim.holding != holding:
                holding = sim.holding
                self.get_logger().info(
                    f"t={sim.time:.3f}: "
                    + (
                        "no fresh effort command: holding the arm still"
                        if holding
                        else "effort commands obeyed"
                    )
                )
            if steps % self.clock_every == 0:
                self._publish_clock()
            if steps % self.js_every == 0:
                self._publish_joints()
                if self.lockstep_timeout > 0.0:
                    self._wait_for_effort(sim.time - eps)
            if sim.time >= next_truth - eps:
                self._publish_truth()
                next_truth += self.gt_period
            if self.camera_enabled and sim.time >= next_frame - eps:
                render_s += self._publish_camera_safely()
                frames += 1
                next_frame += self.camera_period
            now = time.monotonic()
            if self.rtf > 0.0:
                ahead = (sim.time - sim0) / self.rtf - (now - wall0)
                if ahead > 0.002:
                    time.sleep(ahead)
                elif ahead < -0.2:  # fell behind (machine busy): do not burst to catch up
                    wall0, sim0 = now, sim.time
            if now >= next_diagnostics:
                self._publish_diagnostics()
                next_diagnostics = now + DIAGNOSTICS_PERIOD_S
            if self.stats_period > 0.0 and now - stats_wall >= self.stats_period:
                self.get_logger().info(
                    f"stats: rtf {(sim.time - stats_sim) / (now - stats_wall):.3f} "
                    f"step_us {1e6 * step_s / max(steps, 1):.1f} "
                    f"render_ms {1e3 * render_s / max(frames, 1):.2f} "
                    f"steps {steps} frames {frames} sim_time {sim.time:.3f}"
                )
                stats_wall, stats_sim, steps, render_s, frames, step_s = now, sim.time, 0, 0.0, 0, 0.0

    def _wait_for_effort(self, stamp: float) -> None:
        """Lock-step: block until an effort command stamped >= ``stamp`` arrived, or the timeout."""
        deadline = time.monotonic() + self.lockstep_timeout
        while self._effort_stamp < stamp and time.monotonic() < deadline and not self.stop_requested.is_set():
            time.sleep(5e-5)

    def close(self) -> None:
        """Finish the video and release the renderer."""
        if self.video is not None:
            self.video.close()
            self.get_logger().info(f"video: {self.video.frames} frames in {self.video.path}")
        self.sim.close()


def _arm_start(value: str) -> ArmStart:
    """The checked ``arm_start`` parameter (its choices are :data:`ARM_STARTS`) as the config's literal."""
    for choice in ARM_STARTS:
        if value == choice:
            return choice
    raise ParameterError("arm_start", f"{value!r} is not one of {list(ARM_STARTS)}")


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    node = construct_node_or_exit(SimNode, "sim_node")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    # SIGINT/SIGTERM end the physics loop between steps: a KeyboardInterrupt raised anywhere (e.g. inside
    # imageio-ffmpeg's writer, which then kills ffmpeg) could leave the mp4 without its index.
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: node.stop_requested.set())
    spinner = threading.Thread(target=_spin, args=(executor,), daemon=True)
    spinner.start()
    try:
        node.run()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.close()
        executor.shutdown(timeout_sec=1.0)
        spinner.join(timeout=2.0)
        node.destroy_node()
        rclpy.try_shutdown()


def _spin(executor: SingleThreadedExecutor) -> None:
    with contextlib.suppress(KeyboardInterrupt, ExternalShutdownException):
        executor.spin()


if __name__ == "__main__":
    main()
