"""ROS 2 node ``perception_node``: the thin rclpy adapter over :class:`dlgp_perception.estimator`.

Subscribes ``/camera/camera_info`` (intrinsics K, D and image size) and ``/camera/image_raw`` (rgb8,
bgr8, rgba8, bgra8 or mono8); for every image publishes ``/dlgp/block_poses``
(``visualization_msgs/MarkerArray`` of :mod:`dlgp_interfaces.block_poses`, one marker per block and for the
tool), each marker stamped with the time its object was last seen: the image's stamp for what this
image measured, the stamp of an earlier image for what is hidden now, 0 for what has never been seen
(pose from the problem file). Every stamp is the camera's (sim) time. With ``side_camera:=true`` the
second camera's frames (``/camera_side/*``) go to an estimator of their own, and each published marker
is the main camera's pose, confirmed (restamped) or corrected by the side camera's later measurement
(:mod:`dlgp_perception.camera_merge`); the output still comes once per main camera image.

Camera extrinsics: ``camera_pose`` (x y z qx qy qz qw of the optical frame in ``world``) if given, else
the problem's camera (its ``"camera"`` field or the simulator's default) with ``camera_position`` /
``camera_lookat`` overriding it as they do on ``sim_node``. With ``extrinsics:=board`` the pose is
measured instead from the marker board on the table (:mod:`dlgp_interfaces.marker_board`, laid out for the
problem's camera; ``sim_node``'s ``marker_board:=true`` prints it): the first ``board_frames`` images that show
enough of the board are solved (:mod:`dlgp_perception.extrinsics`), the fit with the smallest
reprojection error is kept and logged as a ``camera_pose`` value, and estimation starts; nothing is
published before. Bad frames (unknown encoding, size that
disagrees with camera_info, short data, no camera_info yet) are dropped with a throttled log line.

``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``, 1 Hz of wall time, also when no image comes):
``perception_node: input`` (wall-time image rate, age of the last image, camera_info received, messages
rejected by topic and reason) and ``perception_node: output`` (/dlgp/block_poses rate).

An object that goes 2 s of image time without a measurement is logged once (INFO) with what the frames
made of it since (marker not found, too small, fit rejected and why, held back by the tracker), and
again when it is measured (:mod:`dlgp_perception.visibility_watch`).

Parameters: :data:`PARAMETERS` (descriptions, units and ranges; ``config/perception_node.yaml`` holds
the defaults), all read-only. A bad value (or ``camera_pose`` together with ``camera_position`` /
``camera_lookat``, or with ``extrinsics:=board``) stops the node at start-up with exit status 2 and a
FATAL line naming the parameter.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from dlgp_interfaces.block_poses import TOOL_ID, BlockPose, stamp_to_seconds, to_marker_array
from dlgp_interfaces.camera import camera_from_problem, side_camera
from dlgp_interfaces.marker_board import default_board
from dlgp_interfaces.problem import Problem
from dlgp_interfaces.ros.diagnostics import (
    DIAGNOSTICS_PERIOD_S,
    DIAGNOSTICS_TOPIC,
    Health,
    RateMeter,
    RejectionCounter,
    RejectionLog,
    count_received,
    diagnostic_array,
    rate_check,
)
from dlgp_interfaces.ros.parameters import (
    PROBLEM,
    NodeParameters,
    ParameterError,
    ParameterSpec,
    construct_node_or_exit,
    problem_parameter,
)
from dlgp_interfaces.ros.shutdown import stopping_on_shutdown
from dlgp_interfaces.ros.sim_clock import guard_clock
from dlgp_interfaces.ros.spinning import spin_events
from dlgp_interfaces.ros.throttled_log import ThrottledLog
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from sensor_msgs.msg import CameraInfo, Image
from visualization_msgs.msg import MarkerArray

from dlgp_perception.camera_merge import freshest, side_config, stacked_beliefs
from dlgp_perception.camera_model import CameraIntrinsics, CameraModel, CameraModelError, CameraPose
from dlgp_perception.estimator import BlockPoseEstimator, EstimatorConfig
from dlgp_perception.extrinsics import BoardExtrinsics, BoardPose, ExtrinsicsError
from dlgp_perception.image_input import ImageError, decode_image
from dlgp_perception.scene import TOOL, MarkedObject, PerceptionScene, scene_from_problem
from dlgp_perception.tracker import TrackedBlock, TrackerConfig
from dlgp_perception.visibility_watch import VisibilityWatch

#: A frame stamped this much (s) before the previous one means the clock restarted: tracks are reset.
CLOCK_RESET_S = 1.0
#: Depth of the image subscription (frames).
IMAGE_QUEUE = 3


#: Every parameter of perception_node (config/perception_node.yaml holds the defaults); all read once
#: at start-up.
PARAMETERS = (
    PROBLEM,
    ParameterSpec(
        "camera_pose",
        Parameter.Type.DOUBLE_ARRAY,
        "camera optical frame in world: [x, y, z, qx, qy, qz, qw] (m, unit quaternion); "
        "unset: the problem's camera",
        length=7,
    ),
    ParameterSpec(
        "camera_position",
        Parameter.Type.DOUBLE_ARRAY,
        "camera position [x, y, z] in world (m), as given to sim_node; unset: the problem's camera",
        length=3,
    ),
    ParameterSpec(
        "camera_lookat",
        Parameter.Type.DOUBLE_ARRAY,
        "point [x, y, z] in world (m) the camera looks at, as given to sim_node; unset: the problem's camera",
        length=3,
    ),
    ParameterSpec("image_topic", "/camera/image_raw", "image topic (sensor_msgs/Image)"),
    ParameterSpec("camera_info_topic", "/camera/camera_info", "intrinsics topic (sensor_msgs/CameraInfo)"),
    ParameterSpec(
        "side_camera",
        False,
        "also estimate from the second camera (dlgp_interfaces.camera.side_camera, as sim_node's "
        "side_camera:=true renders it), which confirms or corrects the main camera's poses "
        "(dlgp_perception.camera_merge)",
    ),
    ParameterSpec("side_image_topic", "/camera_side/image_raw", "the second camera's image topic"),
    ParameterSpec(
        "side_camera_info_topic", "/camera_side/camera_info", "the second camera's intrinsics topic"
    ),
    ParameterSpec("output_topic", "/dlgp/block_poses", "block poses topic (visualization_msgs/MarkerArray)"),
    ParameterSpec(
        "snap_tolerance",
        0.02,
        "largest difference between an object's measured centre height and the one its support implies, "
        "for it to be taken as resting there (m)",
        (0.0, math.inf),
    ),
    ParameterSpec(
        "max_reprojection_px",
        1.5,
        "largest RMS reprojection error of an object's fit that is accepted (px)",
        (0.0, math.inf),
    ),
    ParameterSpec(
        "jump_distance",
        0.03,
        "jump gate: a measurement farther than this from its block's track waits for the next frame (m)",
        (0.0, math.inf),
    ),
    ParameterSpec(
        "jump_angle_deg",
        20.0,
        "jump gate in yaw: a measurement turned more than this from its track waits for the next frame (deg)",
        (0.0, 180.0),
    ),
    ParameterSpec(
        "stats_period", 10.0, "wall time between two stats log lines (s); 0 = none", (0.0, math.inf)
    ),
    ParameterSpec(
        "extrinsics",
        "problem",
        "camera pose source: problem (camera_pose, else the problem's camera) or board (measured "
        "from the marker board)",
        choices=("problem", "board"),
    ),
    ParameterSpec(
        "board_frames",
        5,
        "extrinsics:=board: images of the board solved before the best fit is kept",
        (1, 1000),
    ),
)


class _SideCamera:
    """The second camera's input: its pose (:func:`side_camera` of the problem), its intrinsics once
    its camera_info came, its estimator, its image rate and its visibility watch."""

    def __init__(self, problem: Problem, image_topic: str, info_topic: str) -> None:
        cfg = side_camera(problem)
        self.pose = CameraPose(cfg.optical_rotation(), np.asarray(cfg.position, dtype=float))
        self.image_topic = image_topic
        self.info_topic = info_topic
        self.intrinsics: CameraIntrinsics | None = None
        self.estimator: BlockPoseEstimator | None = None
        self.info_key: tuple[Any, ...] | None = None
        self.last_stamp = -math.inf
        self.image_meter = RateMeter()
        self.visibility: VisibilityWatch | None = None

    def position_text(self) -> str:
        c = self.pose.t_world_cam
        return f"({c[0]:.3f}, {c[1]:.3f}, {c[2]:.3f}) m"

    def on_info(self, msg: CameraInfo, scene: PerceptionScene, config: EstimatorConfig) -> bool:
        """New intrinsics (CameraModelError if bad); True when this starts the estimator."""
        key = (tuple(msg.k), tuple(msg.d), msg.width, msg.height)
        if key == self.info_key:
            return False
        self.intrinsics = CameraIntrinsics.from_camera_info(list(msg.k), list(msg.d), msg.width, msg.height)
        self.info_key = key
        camera = CameraModel(self.intrinsics, self.pose)
        if self.estimator is None:
            self.estimator = BlockPoseEstimator(scene, camera, side_config(config))
            return True
        self.estimator.set_camera(camera)
        return False

    def reset(self, scene: PerceptionScene, config: EstimatorConfig) -> None:
        """Start the tracks again (the clock went back)."""
        if self.estimator is not None:
            self.estimator = BlockPoseEstimator(scene, self.estimator.camera, side_config(config))
        self.last_stamp = -math.inf


class PerceptionNode(Node):
    """Parameters: :data:`PARAMETERS`, declared first in ``__init__``."""

    def __init__(self) -> None:
        super().__init__("perception_node")
        params = NodeParameters(self, PARAMETERS)

        self.problem = problem_parameter(params)
        self.scene = scene_from_problem(self.problem)
        self.expected_pose = self._camera_pose(params)
        self.pose = self.expected_pose
        mode = params.get_str("extrinsics")
        if mode == "board" and params.is_given("camera_pose"):
            raise ParameterError(
                "camera_pose", "extrinsics:=board measures the camera pose: do not give it too"
            )
        self.board = (
            BoardExtrinsics(default_board(camera_from_problem(self.problem))) if mode == "board" else None
        )
        self.board_frames = params.get_int("board_frames")
        self._board_fits: list[BoardPose] = []
        self._intrinsics: CameraIntrinsics | None = None
        self.config = EstimatorConfig(
            snap_tolerance_m=params.get_float("snap_tolerance"),
            max_rms_px=params.get_float("max_reprojection_px"),
            tracker=TrackerConfig(
                jump_m=params.get_float("jump_distance"),
                jump_rad=math.radians(params.get_float("jump_angle_deg")),
            ),
        )
        self.stats_period = params.get_float("stats_period")
        self._objects = {o.name: o for o in self.scene.objects}
        self.visibility = VisibilityWatch(
            {o.name: o.marker_id for o in self.scene.objects}, self.config.min_side_px
        )
        self.estimator: BlockPoseEstimator | None = None
        self._info_key: tuple[Any, ...] | None = None
        self._last_stamp = -math.inf
        self._warnings = ThrottledLog(self.get_logger())
        self._frames = 0
        self._dropped = 0
        self._busy_s = 0.0
        self._stats_t0 = time.monotonic()
        self.rejected = RejectionCounter()
        self.image_meter = RateMeter()
        self.output_meter = RateMeter()
        self.image_topic = params.get_str("image_topic")
        self.info_topic = params.get_str("camera_info_topic")
        self.output_topic = params.get_str("output_topic")
        self.pub_diagnostics = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        # Wall-time timer: the health is reported also when images (and /clock) stop.
        self.create_timer(
            DIAGNOSTICS_PERIOD_S, self._publish_diagnostics, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )

        self.side = (
            _SideCamera(
                self.problem, params.get_str("side_image_topic"), params.get_str("side_camera_info_topic")
            )
            if params.get_bool("side_camera")
            else None
        )
        if self.side is not None:
            self.side.visibility = VisibilityWatch(
                {o.name: o.marker_id for o in self.scene.objects}, self.config.min_side_px
            )
        self.pub = self.create_publisher(MarkerArray, params.get_str("output_topic"), 10)
        self.create_subscription(CameraInfo, params.get_str("camera_info_topic"), self._on_info, 10)
        # A short queue: images that come in bursts are all processed, and a node that falls behind for
        # good skips images rather than lagging more than IMAGE_QUEUE frames.
        self.create_subscription(
            Image, params.get_str("image_topic"), self._on_image, QoSProfile(depth=IMAGE_QUEUE)
        )
        if self.side is not None:
            self.create_subscription(CameraInfo, self.side.info_topic, self._on_side_info, 10)
            self.create_subscription(
                Image, self.side.image_topic, self._on_side_image, QoSProfile(depth=IMAGE_QUEUE)
            )
        # a /clock message that is no time: rejected (counted with the others), not the node's end
        guard_clock(self, RejectionLog(self.get_logger(), counter=self.rejected))
        count_received(self, self.rejected)
        c = self.pose.t_world_cam
        self.get_logger().info(
            f"problem {self.problem.name}: {len(self.scene.objects)} marked objects, dictionary "
            f"{self.scene.dictionary}; camera at ({c[0]:.3f}, {c[1]:.3f}, {c[2]:.3f}) m"
            + ("" if self.side is None else f", side camera at {self.side.position_text()}")
        )

    def _camera_pose(self, params: NodeParameters) -> CameraPose:
        """``camera_pose`` if given, else the problem's camera with ``camera_position`` /
        ``camera_lookat`` applied (as sim_node does)."""
        explicit = params.optional_floats("camera_pose")
        position = params.optional_floats("camera_position")
        lookat = params.optional_floats("camera_lookat")
        if explicit is not None:
            if position is not None or lookat is not None:
                raise ParameterError(
                    "camera_pose", "give either camera_pose or camera_position/camera_lookat, not both"
                )
            try:
                return CameraPose.from_xyz_quat(explicit)
            except CameraModelError as exc:
                raise ParameterError("camera_pose", str(exc)) from None
        try:
            cfg = camera_from_problem(self.problem, position=position, lookat=lookat)
        except ValueError as exc:
            given = [n for n in ("camera_position", "camera_lookat") if params.is_given(n)]
            raise ParameterError(", ".join(given) or "problem", str(exc)) from None
        return CameraPose(cfg.optical_rotation(), np.asarray(cfg.position, dtype=float))

    def _on_info(self, msg: CameraInfo) -> None:
        key = (tuple(msg.k), tuple(msg.d), msg.width, msg.height)
        if key == self._info_key:
            return
        try:
            intrinsics = CameraIntrinsics.from_camera_info(list(msg.k), list(msg.d), msg.width, msg.height)
        except CameraModelError as exc:
            self._warnings.warning("info", f"camera_info rejected: {exc}")
            self.rejected.add(self.info_topic, str(exc))
            return
        self._intrinsics = intrinsics
        self._info_key = key
        if self.board is not None and self.estimator is None:
            return  # the estimator starts once the board has given the pose
        camera = CameraModel(intrinsics, self.pose)
        if self.estimator is None:
            self.estimator = BlockPoseEstimator(self.scene, camera, self.config)
            self.get_logger().info(
                f"camera_info {msg.width}x{msg.height}, f = {intrinsics.K[0, 0]:.1f} px: estimating"
            )
        else:
            self.estimator.set_camera(camera)

    def _calibrate(self, grey: np.ndarray, intrinsics: CameraIntrinsics) -> None:
        """One image toward the board's camera pose; starts the estimator after ``board_frames`` fits."""
        assert self.board is not None
        try:
            self._board_fits.append(self.board.solve(grey, intrinsics))
        except ExtrinsicsError as exc:
            self._warnings.warning("board", f"camera pose from the board: not from this image: {exc}")
            return
        if len(self._board_fits) < self.board_frames:
            return
        best = min(self._board_fits, key=lambda f: f.rms_px)
        expected = self.expected_pose
        moved = float(np.linalg.norm(best.pose.t_world_cam - expected.t_world_cam))
        turn = np.clip((np.trace(best.pose.R_world_cam.T @ expected.R_world_cam) - 1.0) / 2.0, -1.0, 1.0)
        self.pose = best.pose
        self.estimator = BlockPoseEstimator(self.scene, CameraModel(intrinsics, self.pose), self.config)
        value = ", ".join(f"{v:.5f}" for v in best.as_parameter())
        self.get_logger().info(
            f"camera pose from the board (markers {list(best.markers)}, RMS {best.rms_px:.3f} px, best of "
            f"{len(self._board_fits)}): camera_pose:=[{value}]; {1e3 * moved:.1f} mm and "
            f"{math.degrees(math.acos(turn)):.3f} deg from the problem's camera; estimating"
        )

    def _decode(self, msg: Image, intr: CameraIntrinsics | None, topic: str) -> np.ndarray | None:
        """The grey image of ``msg``, or None (dropped with a throttled log line and counted)."""
        if intr is None:
            self._warnings.warning(f"no_info {topic}", f"image dropped ({topic}): no valid camera_info yet")
            self.rejected.add(topic, "no valid camera_info yet")
            self._dropped += 1
            return None
        try:
            return decode_image(
                msg.width, msg.height, msg.encoding, msg.step, msg.data, (intr.width, intr.height)
            )
        except ImageError as exc:
            self._warnings.warning(f"image {topic}", f"image dropped ({topic}): {exc}")
            self.rejected.add(topic, str(exc)[:300])
            self._dropped += 1
            return None

    def _merged(self) -> list[TrackedBlock] | None:
        """The tracks of both cameras as one (:func:`freshest`), None before the main camera's estimator."""
        if self.estimator is None:
            return None
        main = self.estimator.tracker.blocks
        side = self.side.estimator if self.side is not None else None
        return main if side is None else freshest(main, side.tracker.blocks)

    def _on_image(self, msg: Image) -> None:
        self.image_meter.tick()
        intr = self._intrinsics
        grey = self._decode(msg, intr, self.image_topic)
        if grey is None or intr is None:
            return
        if self.estimator is None:
            self._calibrate(grey, intr)
            return
        stamp = stamp_to_seconds(msg.header.stamp)
        if stamp < self._last_stamp - CLOCK_RESET_S:
            self.get_logger().warning(
                f"image time went back from {self._last_stamp:.3f} to {stamp:.3f} s: reset"
            )
            self.estimator = BlockPoseEstimator(self.scene, self.estimator.camera, self.config)
            if self.side is not None:
                self.side.reset(self.scene, self.config)
        self._last_stamp = stamp
        merged = self._merged() if self.side is not None else None
        beliefs = stacked_beliefs(merged) if merged is not None else None
        try:
            result = self.estimator.process(grey, stamp, beliefs)
        except Exception as exc:  # a frame must never take the node down
            self._warnings.warning("process", f"frame at {stamp:.3f} s dropped: {type(exc).__name__}: {exc}")
            self.rejected.add(self.image_topic, f"{type(exc).__name__}: {exc}"[:300])
            self._dropped += 1
            return
        tracks = self._merged() if self.side is not None else result.tracks
        assert tracks is not None
        self.pub.publish(to_marker_array([self._record(t) for t in tracks]))
        prefix = "" if self.side is None else "main camera: "
        for line in self.visibility.update(result):
            self.get_logger().info(prefix + line)
        self.output_meter.tick()
        self._frames += 1
        self._busy_s += result.processing_s
        self._stats()

    def _on_side_info(self, msg: CameraInfo) -> None:
        side = self.side
        assert side is not None
        try:
            started = side.on_info(msg, self.scene, self.config)
        except CameraModelError as exc:
            self._warnings.warning("side info", f"side camera_info rejected: {exc}")
            self.rejected.add(side.info_topic, str(exc))
            return
        if started:
            self.get_logger().info(f"side camera_info {msg.width}x{msg.height}: estimating from it too")

    def _on_side_image(self, msg: Image) -> None:
        """A frame of the second camera: its estimator's tracks move on; nothing is published (the main
        camera's frames publish the merged belief)."""
        side = self.side
        assert side is not None
        side.image_meter.tick()
        grey = self._decode(msg, side.intrinsics, side.image_topic)
        if grey is None or side.estimator is None:
            return
        stamp = stamp_to_seconds(msg.header.stamp)
        if stamp < side.last_stamp - CLOCK_RESET_S:
            side.reset(self.scene, self.config)
        side.last_stamp = stamp
        merged = self._merged()
        try:
            result = side.estimator.process(grey, stamp, stacked_beliefs(merged) if merged else None)
        except Exception as exc:  # a frame must never take the node down
            self._warnings.warning(
                "side process", f"side frame at {stamp:.3f} s dropped: {type(exc).__name__}: {exc}"
            )
            self.rejected.add(side.image_topic, f"{type(exc).__name__}: {exc}"[:300])
            self._dropped += 1
            return
        if side.visibility is not None:
            # the side camera does not see much of the table: only what the main camera misses too
            both = self.visibility.unmeasured()
            for line in side.visibility.update(result):
                if line.split(" ", 1)[0] in both:
                    self.get_logger().info("side camera: " + line)
        self._busy_s += result.processing_s

    def _record(self, track: TrackedBlock) -> BlockPose:
        obj: MarkedObject = self._objects[track.name]
        pose = obj.reported(track.pose)
        half = pose.yaw / 2.0
        return BlockPose(
            name=track.name,
            marker_id=TOOL_ID if obj.kind == TOOL else obj.marker_id,
            position=(pose.x, pose.y, pose.z),
            orientation=(0.0, 0.0, math.sin(half), math.cos(half)),
            scale=obj.scale,
            stamp=track.last_seen if track.last_seen is not None else 0.0,
            kind="tool" if obj.kind == TOOL else "block",
        )

    def health(self) -> list[Health]:
        """The two statuses of ``/diagnostics`` now (see the module docstring)."""
        node = self.get_name()
        inputs = Health(f"{node}: input", node)
        rate_check(inputs, self.image_topic, self.image_meter, 5.0)
        age = self.image_meter.age()
        inputs.put("last image age (s)", -1.0 if age is None else age)
        inputs.put("camera_info", "received" if self._intrinsics is not None else "none yet")
        if self.side is not None:
            rate_check(inputs, self.side.image_topic, self.side.image_meter, 2.0)  # 10 Hz of sim time
            inputs.put("side camera_info", "received" if self.side.intrinsics is not None else "none yet")
        self.rejected.report(inputs)
        output = Health(f"{node}: output", node)
        rate_check(output, self.output_topic, self.output_meter, 5.0)
        output.put("estimating", self.estimator is not None)
        return [inputs, output]

    def _publish_diagnostics(self) -> None:
        stamp = self.get_clock().now().to_msg()
        self.pub_diagnostics.publish(diagnostic_array(self.health(), stamp))

    def _stats(self) -> None:
        elapsed = time.monotonic() - self._stats_t0
        if self.stats_period <= 0.0 or elapsed < self.stats_period:
            return
        mean_ms = 1000.0 * self._busy_s / max(self._frames, 1)
        self.get_logger().info(
            f"{self._frames / elapsed:.1f} frames/s processed, {mean_ms:.1f} ms each, {self._dropped} dropped"
        )
        self._frames, self._dropped, self._busy_s, self._stats_t0 = 0, 0, 0.0, time.monotonic()


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    node = construct_node_or_exit(PerceptionNode, "perception_node")
    try:
        # rclpy may fail to take or publish a message while SIGINT shuts the context down
        with stopping_on_shutdown():
            spin_events(node)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
