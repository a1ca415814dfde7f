"""Fusion of the marker faces of one block (one pose from all its corners) and of frames (a static average).

Faces: a flat block has four pose parameters, centre (x, y, z) and yaw, in the world frame (m, rad). All
corners of all its detected markers are fitted together by Gauss-Newton on their reprojection error
(px), with z either free or fixed to the height that the block's support implies. Fixing z is the
regularisation that makes a marker of 20 px accurate to about a millimetre: the viewing rays of its
corners are cut by the known top plane instead of a depth guessed from the marker's apparent size.

Frames: :class:`FrameAverager` averages the measurements of a block that has not moved (within the
noise), so that a static block's pose improves with every frame, and restarts at once when it moves.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from dlgp_interfaces.transforms import wrap_angle

from dlgp_perception.camera_model import CameraModel
from dlgp_perception.marker_layout import FaceFrame

#: The fit stops when no parameter moves by more than this in an iteration (m, rad).
STEP_TOLERANCE = 1e-6


@dataclass(frozen=True)
class FaceCorners:
    """A detected marker assigned to a face of its block: undistorted normalised corners (4 x 2)."""

    face: FaceFrame
    normalized: np.ndarray


@dataclass(frozen=True)
class FlatPose:
    """A block resting flat: centre (x, y, z) in the world (m) and yaw (rad)."""

    x: float
    y: float
    z: float
    yaw: float

    def as_array(self) -> np.ndarray:
        return np.array([self.x, self.y, self.z, self.yaw])


@dataclass(frozen=True)
class BlockFit:
    """The fitted pose, its RMS reprojection error (px) over all corners, and the number of faces used."""

    pose: FlatPose
    rms_px: float
    faces: int


def _residual_and_jacobian(
    params: np.ndarray, model: np.ndarray, observed: np.ndarray, R_cw: np.ndarray, C: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Normalised-coordinate residuals (2N,: all u, then all v) of block points ``model`` (N x 3) seen
    as ``observed`` (N x 2), and their Jacobian (2N x 4) with respect to (x, y, z, yaw)."""
    c, s = math.cos(params[3]), math.sin(params[3])
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    dRz = np.array([[-s, -c, 0.0], [c, -s, 0.0], [0.0, 0.0, 0.0]])
    pc = model @ (R_cw @ Rz).T + R_cw @ (params[:3] - C)  # N x 3, optical frame
    d_yaw = model @ (R_cw @ dRz).T  # N x 3: d pc / d yaw; d pc / d (x, y, z) = R_cw
    iz = 1.0 / pc[:, 2]
    u = pc[:, 0] * iz
    v = pc[:, 1] * iz
    J = np.empty((2 * len(model), 4))
    n = len(model)
    J[:n, :3] = (R_cw[0] - u[:, None] * R_cw[2]) * iz[:, None]
    J[n:, :3] = (R_cw[1] - v[:, None] * R_cw[2]) * iz[:, None]
    J[:n, 3] = (d_yaw[:, 0] - u * d_yaw[:, 2]) * iz
    J[n:, 3] = (d_yaw[:, 1] - v * d_yaw[:, 2]) * iz
    r = np.concatenate([u - observed[:, 0], v - observed[:, 1]])
    return r, J


def fit_flat_block(
    faces: Sequence[FaceCorners],
    camera: CameraModel,
    init: FlatPose,
    fixed_z: float | None = None,
    iterations: int = 10,
) -> BlockFit:
    """Least-squares pose of a flat block from its faces' corners, starting at ``init``.

    Gauss-Newton with Levenberg damping on the reprojection error; with ``fixed_z`` the centre height is
    held at that value (m) and only x, y and yaw are fitted.
    """
    if not faces:
        raise ValueError("fit_flat_block needs at least one face")
    model = np.concatenate([f.face.corners_block() for f in faces])
    observed = np.concatenate([f.normalized for f in faces])
    R_cw = camera.pose.R_world_cam.T
    C = camera.center
    f_px = float(camera.intrinsics.K[0, 0])
    params = init.as_array().astype(float)
    if fixed_z is not None:
        params[2] = fixed_z
    free = np.array([0, 1, 3] if fixed_z is not None else [0, 1, 2, 3])
    damping = 1e-6
    r, J = _residual_and_jacobian(params, model, observed, R_cw, C)
    cost = float(r @ r)
    for _ in range(iterations):
        Jf = J[:, free]
        H = Jf.T @ Jf
        g = Jf.T @ r
        H.flat[:: len(free) + 1] *= 1.0 + damping  # Levenberg: scale the diagonal
        try:
            delta = -np.linalg.solve(H, g)
        except np.linalg.LinAlgError:
            break
        trial = params.copy()
        trial[free] += delta
        r_t, J_t = _residual_and_jacobian(trial, model, observed, R_cw, C)
        cost_t = float(r_t @ r_t)
        if np.isfinite(cost_t) and cost_t <= cost:
            converged = float(np.max(np.abs(delta))) < STEP_TOLERANCE
            params, r, J, cost = trial, r_t, J_t, cost_t
            damping = max(damping / 10.0, 1e-9)
            if converged:
                break
        else:
            damping *= 10.0
            if damping > 1e4:
                break
    rms = math.sqrt(cost / (r.size / 2)) * f_px
    pose = FlatPose(float(params[0]), float(params[1]), float(params[2]), wrap_angle(float(params[3])))
    return BlockFit(pose, rms, len(faces))


class FrameAverager:
    """Running mean of a block's measurements while it stays within ``still_m`` / ``still_rad``.

    ``window`` bounds the number of frames averaged (an exponential mean past it), so that a slow drift
    is followed. A measurement outside the tolerance restarts the average at that measurement.
    """

    def __init__(
        self, still_m: float = 0.002, still_rad: float = math.radians(1.5), window: int = 15
    ) -> None:
        self.still_m = still_m
        self.still_rad = still_rad
        self.window = window
        self._mean: np.ndarray | None = None
        self._count = 0

    def reset(self, pose: FlatPose | None = None) -> None:
        """Forget the average (and start a new one at ``pose`` if given)."""
        self._mean = None if pose is None else pose.as_array()
        self._count = 0 if pose is None else 1

    def add(self, pose: FlatPose) -> FlatPose:
        """Fold ``pose`` in and return the current average."""
        p = pose.as_array()
        if self._mean is None or not self._is_still(p):
            self.reset(pose)
            return pose
        self._count = min(self._count + 1, self.window)
        w = 1.0 / self._count
        mean = self._mean
        mean[:3] = (1.0 - w) * mean[:3] + w * p[:3]
        mean[3] = wrap_angle(mean[3] + w * wrap_angle(p[3] - mean[3]))
        return FlatPose(float(mean[0]), float(mean[1]), float(mean[2]), float(mean[3]))

    def _is_still(self, p: np.ndarray) -> bool:
        assert self._mean is not None
        d = float(np.linalg.norm(p[:3] - self._mean[:3]))
        return d <= self.still_m and abs(wrap_angle(p[3] - self._mean[3])) <= self.still_rad
