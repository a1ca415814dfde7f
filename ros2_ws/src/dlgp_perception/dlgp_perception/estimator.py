"""The per-frame pipeline: grey image -> markers -> one flat pose per seen object -> tracks.

1. ArUco detection of the scene's ids, corners refined on the markers' border edges
   (:mod:`dlgp_perception.detector`);
2. per marker, the IPPE solution of a flat box (:mod:`dlgp_perception.pose_estimation`): a top or a side
   marker; a side marker's face is the one that makes the block's yaw closest to its top marker's (this
   frame) or to its tracked yaw;
3. per object, from the lowest up, the height of the first pose snapped to what the object rests on
   (:mod:`dlgp_perception.stacking`: the table or a block below it as currently believed) and all its
   faces fitted together at that height (:func:`dlgp_perception.fusion.fit_flat_block`): the
   regularisation that turns ~1 cm of depth error along the viewing ray into a fraction of a mm in the
   table plane. An object resting on nothing known (in the gripper) is fitted with its height free if
   its top marker is seen, and dropped if only side markers are. The depth of a marker read from its
   apparent size carries the bias of the image's edges (0.13 px smaller markers on the simulator's
   default texture: 1-2 cm deeper); every supported top marker tells how far along its ray it really
   was, and the median ratio (:attr:`BlockPoseEstimator.depth_scale`, within
   :data:`DEPTH_SCALE_LIMITS`) corrects the first poses of the next frames before they are snapped, and
   the poses of objects resting on nothing; until it is learnt, the table is looked for within twice
   the snap tolerance;
5. fits with a large reprojection error are dropped; the rest go to the tracker
   (:mod:`dlgp_perception.tracker`).

World frame, m, rad; stamps in s.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from dlgp_interfaces.transforms import wrap_angle, yaw_of_rotation

from dlgp_perception.camera_model import CameraModel
from dlgp_perception.detector import MarkerDetection, MarkerDetector
from dlgp_perception.fusion import BlockFit, FaceCorners, FlatPose, fit_flat_block
from dlgp_perception.marker_layout import SIDE_AZIMUTH, TOP
from dlgp_perception.pose_estimation import (
    MarkerSolution,
    ippe_solutions,
    observe_marker,
)
from dlgp_perception.scene import MarkedObject, PerceptionScene
from dlgp_perception.stacking import (
    TABLE,
    StackedBlock,
    SupportCandidate,
    snap_to_support,
    support_candidates,
)
from dlgp_perception.tracker import Measurement, TrackedBlock, Tracker, TrackerConfig

#: Supported top markers whose true range is remembered to learn the depth scale, and its bounds.
DEPTH_SCALE_SAMPLES = 60
DEPTH_SCALE_MIN_SAMPLES = 5
DEPTH_SCALE_LIMITS = (0.97, 1.03)
#: A face assignment without a top marker must explain the detections better than the best one with a
#: top marker by this much (px RMS) to be chosen: top markers are what the camera sees most of the time.
SIDE_PREFERENCE_PX = 0.1
#: How far (m) two blocks side by side on the table may be measured into each other before a support
#: hypothesis that puts them so is ruled out (:meth:`BlockPoseEstimator._support_along_ray`).
TOUCH_SLACK = 0.005


@dataclass(frozen=True)
class EstimatorConfig:
    """Parameters of the pipeline.

    ``snap_tolerance_m``: largest difference (m) between the free and the support-implied centre height
    for the object to be taken as resting there; ``max_rms_px``: largest RMS reprojection error (px) of
    an object's fit; ``min_side_px``: smallest marker (shortest side, px) that is used;
    ``min_side_marker_px``: the same for a side marker, which the camera sees at a grazing angle when it
    looks down (its corners, hence its depth, are poor when it is foreshortened); ``refinement``: corner
    refinement of the detector; ``sides_with_top``: fit side markers together with a seen top marker
    (off by default: seen from above, side markers are foreshortened and their corners less accurate
    than the top marker's, so they are used only for objects whose top marker is not seen);
    ``free_height``: fit an object resting on nothing known (in the gripper) with its height free from
    its top marker (off for a camera too far or too oblique for that depth: the second camera of
    :mod:`dlgp_perception.camera_merge`, whose free heights were 2-3 cm off along the viewing ray);
    ``supports_along_ray``: find what a top marker's object rests on from where its corners' rays meet
    each support's plane rather than from its size-based height, and measure no object from side
    markers alone (:meth:`BlockPoseEstimator._support_along_ray`;
    for the second camera), ``ray_tolerance`` the largest relative difference of that place's distance
    from the size-based one.
    """

    snap_tolerance_m: float = 0.02
    max_rms_px: float = 1.5
    min_side_px: float = 8.0
    min_side_marker_px: float = 12.0
    refinement: str = "edges"
    sides_with_top: bool = False
    free_height: bool = True
    supports_along_ray: bool = False
    ray_tolerance: float = 0.1
    tracker: TrackerConfig = field(default_factory=TrackerConfig)


@dataclass(frozen=True)
class ObjectFit:
    """One object's estimate in one frame before tracking; ``faces`` the markers used (top first)."""

    name: str
    pose: FlatPose
    support: str | None
    rms_px: float
    faces: tuple[str, ...]


@dataclass(frozen=True)
class FrameResult:
    """What one frame gave: all tracks after it, the raw detections, the accepted fits, the reasons of
    the rejected ones, and its wall and CPU (all threads of the process) processing times (s)."""

    stamp: float
    tracks: list[TrackedBlock]
    detections: list[MarkerDetection]
    fits: dict[str, ObjectFit]
    rejected: dict[str, str]
    processing_s: float
    processing_cpu_s: float


def _initial_track(obj: MarkedObject) -> TrackedBlock:
    return TrackedBlock(obj.name, obj.marker_id, obj.size, obj.height, obj.initial, "table", None, False)


class BlockPoseEstimator:
    """Poses of a scene's marked objects from the frames of one calibrated camera."""

    def __init__(
        self, scene: PerceptionScene, camera: CameraModel, config: EstimatorConfig | None = None
    ) -> None:
        self.scene = scene
        self.camera = camera
        self.config = config or EstimatorConfig()
        self._objects = scene.by_id()
        margin = (1.0 / scene.layout.top_ratio - 1.0) / 2.0
        self.detector = MarkerDetector(
            scene.dictionary, ids=self._objects.keys(), refinement=self.config.refinement, margin=margin
        )
        self.tracker = Tracker([_initial_track(o) for o in scene.objects], self.config.tracker)
        self._faces = {o.name: scene.layout.faces(o.size, o.height) for o in scene.objects}
        self._sizes = {o.name: o.size for o in scene.objects}
        self._depth_ratios: deque[float] = deque(maxlen=DEPTH_SCALE_SAMPLES)
        self.depth_scale = 1.0

    def _rescaled(self, pose: FlatPose, above: float) -> FlatPose:
        """``pose`` with the point ``above`` m over its centre (the top marker) moved along its viewing
        ray by the learnt :attr:`depth_scale`."""
        if self.depth_scale == 1.0:
            return pose
        c = self.camera.center
        p = c + self.depth_scale * (np.array([pose.x, pose.y, pose.z + above]) - c)
        return FlatPose(float(p[0]), float(p[1]), float(p[2]) - above, pose.yaw)

    def _learn_depth_scale(self, raw: FlatPose, fitted: FlatPose, above: float) -> None:
        """Fold in how far along its ray a supported top marker really was, against its first pose."""
        c = self.camera.center
        d_raw = float(np.linalg.norm(np.array([raw.x, raw.y, raw.z + above]) - c))
        d_fit = float(np.linalg.norm(np.array([fitted.x, fitted.y, fitted.z + above]) - c))
        if d_raw > 0.0:
            self._depth_ratios.append(d_fit / d_raw)
        if len(self._depth_ratios) >= DEPTH_SCALE_MIN_SAMPLES:
            lo, hi = DEPTH_SCALE_LIMITS
            self.depth_scale = float(np.clip(np.median(self._depth_ratios), lo, hi))

    def set_camera(self, camera: CameraModel) -> None:
        """Use new intrinsics/extrinsics from the next frame on."""
        self.camera = camera

    def process(
        self, grey: np.ndarray, stamp: float, beliefs: Mapping[str, StackedBlock] | None = None
    ) -> FrameResult:
        """Run one frame (a grey uint8 image of the camera's size) taken at ``stamp`` (s).

        ``beliefs``: where the objects are believed to be before this frame, for what a measured object
        rests on (by name; default: this estimator's own tracks; a node with two cameras passes the
        merged belief, :mod:`dlgp_perception.camera_merge`). Objects missing from it are not supports."""
        t0, c0 = time.perf_counter(), time.process_time()
        intr = self.camera.intrinsics
        if grey.shape != (intr.height, intr.width) or grey.dtype != np.uint8:
            raise ValueError(
                f"frame is {grey.dtype} {grey.shape}, camera is {intr.width}x{intr.height} uint8"
            )
        detections = self.detector.detect(grey)
        by_object: dict[str, list[MarkerDetection]] = {}
        for det in detections:
            if det.min_edge_px >= self.config.min_side_px:
                by_object.setdefault(self._objects[det.marker_id].name, []).append(det)
        seen: list[tuple[MarkedObject, list[FaceCorners], FlatPose]] = []
        rejected: dict[str, str] = {}
        for obj in self.scene.objects:
            dets = by_object.get(obj.name)
            if not dets:
                continue
            faces, init = self._faces_of(obj, dets)
            if not faces or init is None:
                rejected[obj.name] = "no marker pose of a flat block (or side markers too small)"
                continue
            seen.append((obj, faces, init))
        seen.sort(key=lambda item: item[2].z)  # from the lowest up: supports before what rests on them
        believed = self.tracker.stacked() if beliefs is None else dict(beliefs)
        fits: dict[str, ObjectFit] = {}
        for obj, faces, raw in seen:
            on_top = faces[0].face.name == TOP
            init = self._rescaled(raw, obj.height / 2.0 if on_top else 0.0)
            others = {k: v for k, v in believed.items() if k != obj.name}
            snap: tuple[SupportCandidate, float] | None
            if self.config.supports_along_ray and not on_top:
                # side markers give a support only through their size-based depth, which this camera lacks
                rejected[obj.name] = "side markers only (this camera needs the top marker)"
                continue
            if self.config.supports_along_ray:
                along = self._support_along_ray(obj, faces[0], init, others)
                snap = None if along is None else (along[0], along[1].z)
                init = init if along is None else along[1]
            else:
                cands = support_candidates(init.x, init.y, obj.size, others)
                snap = snap_to_support(init.z, obj.height, cands, self.config.snap_tolerance_m)
                if snap is None and len(self._depth_ratios) < DEPTH_SCALE_MIN_SAMPLES:
                    # Depth scale not learnt yet: the table, the commonest support, is looked for twice as far.
                    snap = snap_to_support(init.z, obj.height, cands[:1], 2.0 * self.config.snap_tolerance_m)
            support: str | None = None
            if snap is not None:
                fit = fit_flat_block(faces, self.camera, init, fixed_z=snap[1])
                support = snap[0].name
                if on_top:
                    self._learn_depth_scale(raw, fit.pose, obj.height / 2.0)
            elif faces[0].face.name != TOP:
                rejected[obj.name] = "side markers only, and resting on nothing known"
                continue
            elif not self.config.free_height:
                rejected[obj.name] = "resting on nothing known (this camera's fits need a support)"
                continue
            else:
                fit = fit_flat_block(faces, self.camera, init)
                fit = BlockFit(self._rescaled(fit.pose, obj.height / 2.0), fit.rms_px, fit.faces)
            if not math.isfinite(fit.rms_px) or fit.rms_px > self.config.max_rms_px:
                rejected[obj.name] = f"reprojection error {fit.rms_px:.2f} px"
                continue
            if fit.pose.z < obj.height / 2.0 - self.config.snap_tolerance_m:
                rejected[obj.name] = f"centre {fit.pose.z:.3f} m high: below the table"
                continue
            names = tuple(f.face.name for f in faces)
            fits[obj.name] = ObjectFit(obj.name, fit.pose, support, fit.rms_px, names)
            believed[obj.name] = StackedBlock(fit.pose.x, fit.pose.y, fit.pose.z, obj.height)
        self.tracker.update(
            stamp, {n: Measurement(f.pose, f.support, f.rms_px, f.faces[0] == TOP) for n, f in fits.items()}
        )
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        return FrameResult(stamp, self.tracker.blocks, detections, fits, rejected, wall, cpu)

    def _support_along_ray(
        self, obj: MarkedObject, top: FaceCorners, init: FlatPose, others: Mapping[str, StackedBlock]
    ) -> tuple[SupportCandidate, FlatPose] | None:
        """What ``obj`` rests on, for a camera whose depth from a marker's size is poor (far, oblique).

        Each support it may rest on (the table, every other believed block) puts its top marker in one
        horizontal plane; the rays through the marker's corners meet that plane where the block would
        be. A block is a possible support if that place is over it (centres within half the size); the
        table is, unless the block would overlap one believed on the table (centres closer than half
        their sizes' sum, less :data:`TOUCH_SLACK`). Of the possible ones, the support
        whose place is nearest along the ray to the size-based first pose ``init`` is taken, if within
        :attr:`EstimatorConfig.ray_tolerance` of its distance; returns it and the block's pose there
        (``init``'s yaw), else None.
        """
        c = self.camera.center
        d_cam = np.column_stack([top.normalized, np.ones(4)])
        rays = d_cam @ self.camera.pose.R_world_cam.T
        if np.any(rays[:, 2] >= 0.0):
            return None  # a ray that does not go down meets no support plane in front of the camera
        d_init = float(np.linalg.norm(np.array([init.x, init.y, init.z + obj.height / 2.0]) - c))
        half = 0.5 * obj.size
        on_table = [
            (b, 0.5 * (obj.size + self._sizes.get(n, obj.size)) - TOUCH_SLACK)
            for n, b in others.items()
            if abs(b.z - b.height / 2.0) < 0.01
        ]
        best: tuple[float, SupportCandidate, np.ndarray] | None = None
        candidates = [
            SupportCandidate(TABLE, 0.0),
            *(SupportCandidate(n, b.top_z) for n, b in others.items()),
        ]
        for cand in candidates:
            z_top = cand.top_z + obj.height
            s = (z_top - c[2]) / rays[:, 2]
            if np.any(s <= 0.0):
                continue
            p = (c + s[:, None] * rays).mean(axis=0)
            if cand.name == TABLE:
                # two blocks on the table whose centres are closer than half their sizes' sum overlap
                # (their inscribed circles do), whatever their yaws
                if any(math.hypot(b.x - p[0], b.y - p[1]) < apart for b, apart in on_table):
                    continue
            else:
                b = others[cand.name]
                if math.hypot(b.x - p[0], b.y - p[1]) > half:
                    continue
            err = abs(float(np.linalg.norm(p - c)) - d_init)
            if best is None or err < best[0]:
                best = (err, cand, p)
        if best is None or best[0] > self.config.ray_tolerance * d_init:
            return None
        _, cand, p = best
        return cand, FlatPose(float(p[0]), float(p[1]), cand.top_z + obj.height / 2.0, init.yaw)

    def _faces_of(
        self, obj: MarkedObject, dets: list[MarkerDetection]
    ) -> tuple[list[FaceCorners], FlatPose | None]:
        """The detections of one object assigned to its faces (top first), and a first pose from them.

        Each detection that can be a top marker gives a hypothesis (it is the top, the others are side
        markers), and one more has side markers only; every hypothesis fits the whole block to all the
        detections and the best explains them with the smallest reprojection error (one with a top
        marker is preferred unless one without is better by :data:`SIDE_PREFERENCE_PX`). A camera that
        looks down at 45 deg sees a side marker's mirrored pose point straight up, so one marker alone
        cannot tell on its own pose; the flat block fitted to it, or the block's other faces, can.
        """
        unit = [ippe_solutions(d.corners, 1.0, self.camera) for d in dets]
        hypotheses = []
        for top_index in [*range(len(dets)), None]:
            hyp = self._hypothesis(obj, dets, unit, top_index)
            if hyp is not None:
                hypotheses.append((top_index is not None, *hyp))
        best: tuple[float, list[FaceCorners], FlatPose] | None = None
        best_sides: tuple[float, list[FaceCorners], FlatPose] | None = None
        for with_top, faces, init in hypotheses:
            # A lone hypothesis needs no score (the common case: one top marker seen from above).
            rms = fit_flat_block(faces, self.camera, init).rms_px if len(hypotheses) > 1 else 0.0
            if not with_top:
                best_sides = (rms, faces, init)
            elif best is None or rms < best[0]:
                best = (rms, faces, init)
        if best_sides is not None and (best is None or best_sides[0] < best[0] - SIDE_PREFERENCE_PX):
            best = best_sides
        if best is None:
            return [], None
        faces, init = best[1], best[2]
        if faces[0].face.name == TOP and not self.config.sides_with_top:
            faces = faces[:1]
        elif faces[0].face.name != TOP:
            big = [
                f for f, d in zip(faces, dets, strict=True) if d.min_edge_px >= self.config.min_side_marker_px
            ]
            faces = big
        return faces, init

    def _hypothesis(
        self,
        obj: MarkedObject,
        dets: list[MarkerDetection],
        unit: list[list[MarkerSolution]],
        top_index: int | None,
    ) -> tuple[list[FaceCorners], FlatPose] | None:
        """All of ``dets`` on faces of ``obj``, ``dets[top_index]`` on the top, None if impossible;
        ``unit[i]`` are the IPPE solutions of ``dets[i]`` for a marker of side 1 m."""
        all_faces = self._faces[obj.name]
        top_face = all_faces[0]
        free_sides = [f for f in all_faces if f.name != TOP]
        normalized = self.camera.intrinsics.normalized
        out: list[FaceCorners] = []
        init: FlatPose | None = None
        ref_yaw = self.tracker.block(obj.name).pose.yaw
        if top_index is not None:
            top = observe_marker(dets[top_index], top_face.side, self.camera, "top", unit[top_index])
            if top is None:
                return None
            ref_yaw = yaw_of_rotation(top.R_world_marker)
            c = top.t_world_marker
            init = FlatPose(float(c[0]), float(c[1]), float(c[2]) - obj.height / 2.0, ref_yaw)
            out.append(FaceCorners(top_face, normalized(top.detection.corners)))
        for i, det in enumerate(dets):
            if i == top_index:
                continue
            if not free_sides:
                return None
            obs = observe_marker(det, free_sides[0].side, self.camera, "side", unit[i])
            if obs is None:
                return None
            azimuth = math.atan2(float(obs.normal[1]), float(obs.normal[0]))
            face = min(free_sides, key=lambda f: abs(wrap_angle(azimuth - SIDE_AZIMUTH[f.name] - ref_yaw)))
            free_sides.remove(face)
            if init is None:
                yaw = wrap_angle(azimuth - SIDE_AZIMUTH[face.name])
                c = obs.t_world_marker - _rot_z(yaw) @ face.t
                init = FlatPose(float(c[0]), float(c[1]), float(c[2]), yaw)
            out.append(FaceCorners(face, normalized(det.corners)))
        if init is None:
            return None
        return out, init


def _rot_z(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
