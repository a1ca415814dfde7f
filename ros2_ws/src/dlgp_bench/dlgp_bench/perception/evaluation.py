"""Perception measured against the simulator's ground truth, frame by frame (tests and bench only).

A :class:`SimEvaluator` renders the simulation's camera, runs the estimator on the frame exactly as the
node does (rgb8 bytes -> grey), and scores every object whose top marker is fully visible
(:mod:`dlgp_bench.perception.sim_visibility`) and resting flat (tilted by at most :data:`FLAT_TILT`; a tilted
block breaks the flat-block model and is counted apart): was it measured in this frame, and how far is
the published pose (the tracker's) from the true one. Positions in m (world), yaws in rad, times in s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from dlgp_interfaces.block_poses import BlockPose
from dlgp_perception.estimator import BlockPoseEstimator, EstimatorConfig, FrameResult
from dlgp_perception.fusion import FlatPose
from dlgp_perception.image_input import decode_image
from dlgp_perception.scene import TOOL, camera_of_config, scene_from_problem
from dlgp_sim.simulation import Simulation, View

from dlgp_bench.perception.sim_visibility import VisibilityOracle

#: Largest tilt (rad) of an object's z axis from the vertical for it to count as resting flat.
FLAT_TILT = math.radians(10.0)


def tilt(truth: BlockPose) -> float:
    """Angle (rad) between the object's z axis and world up."""
    x, y, _, _ = truth.orientation
    return math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (x * x + y * y))))


@dataclass(frozen=True)
class ObjectScore:
    """One visible object in one frame: measured or not, and the published pose's errors (m, rad)."""

    name: str
    measured: bool
    position_error: float
    yaw_error: float


@dataclass(frozen=True)
class FrameScore:
    """All visible flat objects of one frame, the visible tilted ones, the processing time (s)."""

    stamp: float
    objects: list[ObjectScore]
    tilted: list[str]
    processing_s: float
    result: FrameResult


def flat_pose_of(truth: BlockPose) -> FlatPose:
    """A ground-truth record as a flat pose (centre and yaw)."""
    return FlatPose(truth.position[0], truth.position[1], truth.position[2], truth.yaw)


class SimEvaluator:
    """The estimator of a simulation's problem and one of its cameras (``view``: ``main``, the problem's
    camera, or ``side``, :attr:`Simulation.side_camera`), scored against its ground truth."""

    def __init__(self, sim: Simulation, config: EstimatorConfig | None = None, view: View = "main") -> None:
        self.sim = sim
        self.view: View = view
        self.scene = scene_from_problem(sim.problem)
        cfg, index = (
            (sim.camera, sim.index.camera) if view == "main" else (sim.side_camera, sim.index.side_camera)
        )
        self.camera = camera_of_config(cfg)
        self.estimator = BlockPoseEstimator(self.scene, self.camera, config)
        self.oracle = VisibilityOracle(sim.model, index, cfg.width, cfg.height)
        self._objects = {o.name: o for o in self.scene.objects}

    def truth(self) -> dict[str, FlatPose]:
        """True reported poses (tool frame for the tool) of all objects now."""
        return {t.name: flat_pose_of(t) for t in self.sim.ground_truth()}

    def visible(self) -> set[str]:
        """Objects whose top marker the camera fully sees now."""
        entries = {}
        for name, pose in self.truth().items():
            obj = self._objects[name]
            box = obj.box(pose)
            geom = f"{name}_pad" if obj.kind == TOOL else name
            entries[name] = (obj, geom, np.array([box.x, box.y, box.z]), box.yaw)
        return self.oracle.visible_tops(self.sim.data, self.camera, self.scene.layout, entries)

    def frame(self) -> FrameScore:
        """Render, estimate and score one frame at the simulation's current time."""
        rgb = self.sim.render(self.view)
        h, w = rgb.shape[:2]
        grey = decode_image(w, h, "rgb8", 3 * w, rgb.tobytes(), (self.camera.intrinsics.width, h))
        return self.score_image(grey, self.sim.time)

    def score_image(self, grey: np.ndarray, stamp: float) -> FrameScore:
        """Estimate from ``grey`` (taken at ``stamp``, s) and score against the simulation's state now:
        a frame just rendered, or a recorded one after :meth:`Simulation.restore` put its state back."""
        result = self.estimator.process(grey, stamp)
        truth = self.truth()
        tracks = {t.name: t for t in result.tracks}
        tilts = {t.name: tilt(t) for t in self.sim.ground_truth()}
        visible = self.visible()
        tilted = sorted(n for n in visible if tilts[n] > FLAT_TILT)
        scores = []
        for name in sorted(visible - set(tilted)):
            obj = self._objects[name]
            est = obj.reported(tracks[name].pose)
            true = truth[name]
            err = math.dist((est.x, est.y, est.z), (true.x, true.y, true.z))
            yaw_err = abs(math.remainder(est.yaw - true.yaw, 2.0 * math.pi))
            scores.append(ObjectScore(name, name in result.fits, err, yaw_err))
        return FrameScore(stamp, scores, tilted, result.processing_s, result)

    def close(self) -> None:
        self.oracle.close()


@dataclass
class Tally:
    """Scores of one case accumulated over frames (a row of the perception bench)."""

    position: list[float] = field(default_factory=list)
    yaw: list[float] = field(default_factory=list)
    visible: int = 0
    measured: int = 0
    tilted: int = 0
    frames: int = 0
    processing: list[float] = field(default_factory=list)
    cpu: list[float] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def add(self, frame: FrameScore) -> None:
        self.frames += 1
        self.processing.append(frame.processing_s)
        self.cpu.append(frame.result.processing_cpu_s)
        self.tilted += len(frame.tilted)
        for obj in frame.objects:
            self.visible += 1
            self.measured += obj.measured
            self.position.append(obj.position_error)
            self.yaw.append(obj.yaw_error)

    @property
    def detection_rate(self) -> float:
        """Visible flat markers measured in their frame (fraction)."""
        return self.measured / max(self.visible, 1)

    def row(self, case: str) -> str:
        """The Markdown table row of this tally: frames, visible, detected, position and yaw errors, times."""
        p = np.array(self.position) * 1e3
        y = np.degrees(np.array(self.yaw))
        t = np.array(self.processing) * 1e3
        c = np.array(self.cpu) * 1e3
        rate = 100.0 * self.detection_rate
        return (
            f"| {case} | {self.frames} | {self.visible} | {rate:.2f} % | {np.median(p):.2f} | "
            f"{np.percentile(p, 95):.2f} | {p.max():.1f} | {np.median(y):.2f} | {np.percentile(y, 95):.2f} | "
            f"{np.median(t):.1f} / {np.percentile(t, 95):.1f} | {np.median(c):.1f} / {np.percentile(c, 95):.1f} |"
        )
