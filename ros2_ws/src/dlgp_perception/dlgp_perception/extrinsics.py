"""Camera extrinsics from the marker board on the table (:mod:`dlgp_interfaces.marker_board`).

The board's markers are detected with their own dictionary (corners refined as the blocks' are), and
the camera pose is the PnP solution over all their corners: SQPnP for a global start, then
Levenberg-Marquardt on the reprojection error. With a few markers spread over the view this is far
better conditioned than any single marker. World frame, m; reprojection errors in px.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from dlgp_interfaces.marker_board import MarkerBoard

from dlgp_perception.camera_model import CameraIntrinsics, CameraPose
from dlgp_perception.detector import MarkerDetector

#: Fewest board markers a pose is solved from (8 corners, two separate squares).
MIN_MARKERS = 2
#: Smallest spread (m) of the corners used, along their narrowest direction on the table (standard
#: deviation): markers along one line leave the rotation about that line weak (measured: 3 markers in
#: one row of the default board, 0.04 m of spread, gave 6.7 mm and 0.32 deg of error; two rows, 0.4 mm).
MIN_SPREAD = 0.1


class ExtrinsicsError(ValueError):
    """The board does not give a camera pose (too few markers seen, or a poor fit)."""


@dataclass(frozen=True)
class BoardPose:
    """A camera pose solved from the board: the pose, the board markers used, the RMS reprojection error."""

    pose: CameraPose
    markers: tuple[int, ...]
    rms_px: float

    def as_parameter(self) -> list[float]:
        """The pose as ``perception_node``'s ``camera_pose`` parameter: x y z qx qy qz qw."""
        R = self.pose.R_world_cam
        quat = _quaternion_xyzw(R)
        return [*(float(v) for v in self.pose.t_world_cam), *quat]


def _quaternion_xyzw(R: np.ndarray) -> list[float]:
    w = np.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2.0
    x = np.sqrt(max(0.0, 1.0 + R[0, 0] - R[1, 1] - R[2, 2])) / 2.0
    y = np.sqrt(max(0.0, 1.0 - R[0, 0] + R[1, 1] - R[2, 2])) / 2.0
    z = np.sqrt(max(0.0, 1.0 - R[0, 0] - R[1, 1] + R[2, 2])) / 2.0
    x = float(np.copysign(x, R[2, 1] - R[1, 2]))
    y = float(np.copysign(y, R[0, 2] - R[2, 0]))
    z = float(np.copysign(z, R[1, 0] - R[0, 1]))
    return [x, y, z, float(w)]


class BoardExtrinsics:
    """Solves the camera pose from images of ``board`` taken with ``intrinsics``."""

    def __init__(self, board: MarkerBoard, max_rms_px: float = 1.5) -> None:
        self.board = board
        self.max_rms_px = max_rms_px
        self._markers = board.by_id()
        self.detector = MarkerDetector(board.dictionary, ids=self._markers.keys())

    def solve(self, grey: np.ndarray, intrinsics: CameraIntrinsics) -> BoardPose:
        """The camera pose from one grey image (raises :class:`ExtrinsicsError`)."""
        detections = [d for d in self.detector.detect(grey) if d.marker_id in self._markers]
        seen = sorted({d.marker_id for d in detections})
        if len(seen) < MIN_MARKERS:
            raise ExtrinsicsError(f"{len(seen)} board markers seen ({seen}); at least {MIN_MARKERS} needed")
        # One detection per id (the board has each id once): the one with the longest edges.
        best = {d.marker_id: d for d in sorted(detections, key=lambda d: d.min_edge_px)}
        world = np.concatenate([self.board.corners(self._markers[i]) for i in seen])
        spread = float(np.linalg.svd(world[:, :2] - world[:, :2].mean(axis=0), compute_uv=False)[-1])
        spread /= np.sqrt(len(world))
        if spread < MIN_SPREAD:
            raise ExtrinsicsError(
                f"board markers {seen} lie along a line (spread {spread:.3f} m < {MIN_SPREAD} m): pose too weak"
            )
        image = np.concatenate([best[i].corners for i in seen]).astype(np.float64)
        return self._fit(world, image, intrinsics, tuple(seen))

    def _fit(
        self, world: np.ndarray, image: np.ndarray, intrinsics: CameraIntrinsics, seen: Sequence[int]
    ) -> BoardPose:
        K, D = intrinsics.K, intrinsics.D
        ok, rvec, tvec = cv2.solvePnP(world, image, K, D, flags=cv2.SOLVEPNP_SQPNP)
        if not ok:
            raise ExtrinsicsError("PnP found no solution")
        rvec, tvec = cv2.solvePnPRefineLM(world, image, K, D, rvec, tvec)
        projected, _ = cv2.projectPoints(world, rvec, tvec, K, D)
        rms = float(np.sqrt(np.mean(np.sum((projected.reshape(-1, 2) - image) ** 2, axis=1))))
        if rms > self.max_rms_px:
            raise ExtrinsicsError(
                f"board fit RMS {rms:.2f} px > {self.max_rms_px:g} px (markers {list(seen)})"
            )
        R_cam_world, _ = cv2.Rodrigues(rvec)
        R_world_cam = R_cam_world.T
        return BoardPose(CameraPose(R_world_cam, -R_world_cam @ tvec.reshape(3)), tuple(seen), rms)
