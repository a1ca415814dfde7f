"""Pose of one detected marker: IPPE's two solutions, the physically possible one, and the face it is on.

A square marker seen by a pinhole camera has two poses that explain its corners almost equally well (the
second is the first mirrored about the viewing ray; ``SOLVEPNP_IPPE_SQUARE`` returns both). Blocks rest
flat, so a top marker's normal points up and a side marker's normal is horizontal: the solution whose
normal agrees best with the marker's face is kept. Which face a marker is on is decided by the caller
(:mod:`dlgp_perception.estimator`): a side marker's mirrored solution leans about 40 deg from the
vertical when the camera looks down, beyond :data:`TOP_MAX_TILT`, so it is not taken for a top marker.

Frames: ``R_cam_marker``/``t_cam_marker`` take marker-frame points (x right, y up in the marker's picture,
z out of the face; m) to the camera's optical frame; world quantities are in the world frame (z up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from dlgp_perception.camera_model import CameraModel
from dlgp_perception.detector import MarkerDetection

#: Largest angle (rad) between a top marker's estimated normal and world up (the true one is within a
#: few degrees with sub-pixel corners).
TOP_MAX_TILT = math.radians(25.0)
#: Largest angle (rad) between a side marker's estimated normal and the horizontal.
SIDE_MAX_TILT = math.radians(35.0)
#: An IPPE solution whose RMS reprojection error exceeds the best one's by more than this (px) is wrong.
MAX_EXTRA_RMS_PX = 1.0


@dataclass(frozen=True)
class MarkerSolution:
    """One PnP solution: marker frame -> optical frame (m), and its RMS reprojection error (px)."""

    R_cam_marker: np.ndarray
    t_cam_marker: np.ndarray
    rms_px: float


@dataclass(frozen=True)
class MarkerObservation:
    """A detection with its chosen pose in the world: ``kind`` is ``"top"`` or ``"side"``.

    ``R_world_marker``/``t_world_marker``: marker frame -> world (m); ``normal`` its unit normal (world).
    """

    detection: MarkerDetection
    kind: str
    R_world_marker: np.ndarray
    t_world_marker: np.ndarray
    rms_px: float

    @property
    def normal(self) -> np.ndarray:
        out: np.ndarray = self.R_world_marker[:, 2]
        return out


def square_object_points(side: float) -> np.ndarray:
    """The marker's corners (4 x 3, m) in its frame, in IPPE_SQUARE's (and ArUco's) order."""
    h = side / 2.0
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


def ippe_solutions(corners_px: np.ndarray, side: float, camera: CameraModel) -> list[MarkerSolution]:
    """Both IPPE_SQUARE poses of a square marker of side ``side`` (m) from its corners (4 x 2, px)."""
    intr = camera.intrinsics
    img = np.ascontiguousarray(np.asarray(corners_px, dtype=np.float64).reshape(4, 1, 2))
    obj = np.ascontiguousarray(square_object_points(side).reshape(4, 1, 3))
    try:
        n, rvecs, tvecs, errs = cv2.solvePnPGeneric(obj, img, intr.K, intr.D, flags=cv2.SOLVEPNP_IPPE_SQUARE)
    except cv2.error:
        return []
    out = []
    for i in range(int(n)):
        R, _ = cv2.Rodrigues(rvecs[i])
        t = np.asarray(tvecs[i], dtype=float).reshape(3)
        err = float(np.asarray(errs).reshape(-1)[i]) if errs is not None else math.nan
        if np.all(np.isfinite(R)) and np.all(np.isfinite(t)) and t[2] > 0.0:
            out.append(MarkerSolution(np.asarray(R, dtype=float), t, err))
    return out


def observe_marker(
    detection: MarkerDetection,
    side: float,
    camera: CameraModel,
    kind: str,
    unit_solutions: list[MarkerSolution] | None = None,
) -> MarkerObservation | None:
    """The detection as a ``kind`` ("top" or "side") marker of a flat block, or None if it cannot be one.

    ``unit_solutions``: the detection's IPPE solutions for a marker of side 1 m, if already computed (a
    marker of side ``side`` has the same rotations and reprojection errors, translations times ``side``).

    Of IPPE's solutions that explain the corners about as well as the best one (within
    :data:`MAX_EXTRA_RMS_PX`), the one whose world normal is closest to up (top) or to the horizontal
    (side) is kept, if within :data:`TOP_MAX_TILT` / :data:`SIDE_MAX_TILT`.
    """
    if kind not in ("top", "side"):
        raise ValueError(f"marker kind must be 'top' or 'side', got {kind!r}")
    R_wc = camera.pose.R_world_cam
    if unit_solutions is None:
        solutions = ippe_solutions(detection.corners, side, camera)
    else:
        solutions = [MarkerSolution(u.R_cam_marker, u.t_cam_marker * side, u.rms_px) for u in unit_solutions]
    if not solutions:
        return None
    least = min(s.rms_px for s in solutions)
    best: tuple[float, MarkerSolution] | None = None
    for sol in solutions:
        if sol.rms_px > least + MAX_EXTRA_RMS_PX:
            continue
        nz = max(-1.0, min(1.0, float((R_wc @ sol.R_cam_marker[:, 2])[2])))
        tilt = math.acos(nz) if kind == "top" else abs(math.asin(nz))
        limit = TOP_MAX_TILT if kind == "top" else SIDE_MAX_TILT
        if tilt <= limit and (best is None or tilt < best[0]):
            best = (tilt, sol)
    if best is None:
        return None
    sol = best[1]
    R_wm = R_wc @ sol.R_cam_marker
    t_wm = R_wc @ sol.t_cam_marker + camera.pose.t_world_cam
    return MarkerObservation(detection, kind, R_wm, t_wm, sol.rms_px)
