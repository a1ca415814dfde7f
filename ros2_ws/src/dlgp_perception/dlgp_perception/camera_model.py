"""The pinhole camera: intrinsics (from ``CameraInfo`` K/D or a MuJoCo fovy) and its pose in the world.

Frames: ``world`` is the robot base frame (x forward, y left, z up, table surface at z = 0). The camera
frame is the *optical* frame of REP-103/OpenCV: x right, y down, z forward along the optical axis. A MuJoCo
camera looks along its own -z with y up; :meth:`CameraPose.from_mujoco` converts. Lengths in metres,
pixels in px with the origin at the centre of the top-left pixel (OpenCV's convention).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np


class CameraModelError(ValueError):
    """Intrinsics or extrinsics that cannot describe a camera (non-finite, singular, wrong shape)."""


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics: ``K`` (3x3, px), distortion ``D`` (OpenCV plumb_bob order), image size in px."""

    K: np.ndarray
    D: np.ndarray
    width: int
    height: int

    @staticmethod
    def from_camera_info(k: Sequence[float], d: Sequence[float], width: int, height: int) -> CameraIntrinsics:
        """From the fields of a ``sensor_msgs/CameraInfo`` (``k`` row-major 9 values, ``d`` any length)."""
        K = np.asarray(k, dtype=float)
        if K.shape != (9,) or not np.all(np.isfinite(K)):
            raise CameraModelError(f"K must hold 9 finite values, got {K.tolist()}")
        K = K.reshape(3, 3)
        if K[0, 0] <= 0.0 or K[1, 1] <= 0.0 or abs(K[2, 2] - 1.0) > 1e-9 or np.any(K[2, :2] != 0.0):
            raise CameraModelError(f"K is not a pinhole camera matrix: {K.tolist()}")
        D = np.asarray(d, dtype=float).reshape(-1)
        if not np.all(np.isfinite(D)):
            raise CameraModelError(f"D must be finite, got {D.tolist()}")
        if width <= 0 or height <= 0:
            raise CameraModelError(f"image size must be positive, got {width}x{height}")
        return CameraIntrinsics(K=K, D=D, width=int(width), height=int(height))

    @staticmethod
    def from_fovy(fovy_deg: float, width: int, height: int) -> CameraIntrinsics:
        """Ideal camera with square pixels and vertical field of view ``fovy_deg`` (MuJoCo's model)."""
        if not 0.0 < fovy_deg < 180.0:
            raise CameraModelError(f"fovy must be in (0, 180) deg, got {fovy_deg}")
        f = 0.5 * height / math.tan(math.radians(fovy_deg) / 2.0)
        K = np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0], [0.0, 0.0, 1.0]])
        return CameraIntrinsics(K=K, D=np.zeros(5), width=int(width), height=int(height))

    @cached_property
    def has_distortion(self) -> bool:
        return bool(np.any(self.D != 0.0))

    def normalized(self, pixels: np.ndarray) -> np.ndarray:
        """Undistorted normalised image coordinates (N x 2, z = 1 in the optical frame) of pixels (N x 2)."""
        pts = np.asarray(pixels, dtype=float).reshape(-1, 1, 2)
        if self.has_distortion:
            return np.asarray(cv2.undistortPoints(pts, self.K, self.D), dtype=float).reshape(-1, 2)
        K = self.K
        out = pts.reshape(-1, 2).copy()
        out[:, 1] = (out[:, 1] - K[1, 2]) / K[1, 1]
        out[:, 0] = (out[:, 0] - K[0, 2] - K[0, 1] * out[:, 1]) / K[0, 0]
        return out


def _orthonormal(R: np.ndarray) -> np.ndarray:
    U, _, Vt = np.linalg.svd(R)
    out: np.ndarray = U @ Vt
    if np.linalg.det(out) < 0.0:
        raise CameraModelError("rotation has a negative determinant")
    return out


@dataclass(frozen=True)
class CameraPose:
    """Pose of the optical frame in the world: ``p_world = R_world_cam @ p_cam + t_world_cam`` (m)."""

    R_world_cam: np.ndarray
    t_world_cam: np.ndarray

    def __post_init__(self) -> None:
        R = np.asarray(self.R_world_cam, dtype=float)
        t = np.asarray(self.t_world_cam, dtype=float).reshape(3)
        if R.shape != (3, 3) or not np.all(np.isfinite(R)) or not np.all(np.isfinite(t)):
            raise CameraModelError("camera pose must be a finite 3x3 rotation and 3-vector")
        if np.abs(R.T @ R - np.eye(3)).max() > 1e-6:
            raise CameraModelError("R_world_cam is not a rotation matrix")
        object.__setattr__(self, "R_world_cam", R)
        object.__setattr__(self, "t_world_cam", t)

    @staticmethod
    def look_at(
        eye: Sequence[float], target: Sequence[float], up: Sequence[float] = (0.0, 0.0, 1.0)
    ) -> CameraPose:
        """Camera at ``eye`` looking at ``target`` (world, m), image "up" toward ``up`` where possible."""
        e = np.asarray(eye, dtype=float)
        z = np.asarray(target, dtype=float) - e
        if np.linalg.norm(z) < 1e-9:
            raise CameraModelError("eye and target coincide")
        z = z / np.linalg.norm(z)
        u = np.asarray(up, dtype=float)
        x = np.cross(z, u)
        if np.linalg.norm(x) < 1e-9:
            x = np.cross(z, np.array([1.0, 0.0, 0.0]))
        x = x / np.linalg.norm(x)
        y = np.cross(z, x)
        return CameraPose(np.column_stack([x, y, z]), e)

    @staticmethod
    def from_mujoco(pos: Sequence[float], xmat: Sequence[float]) -> CameraPose:
        """From a MuJoCo camera's world position and 9-value ``cam_xmat`` (camera looks along its -z)."""
        R_mj = np.asarray(xmat, dtype=float).reshape(3, 3)
        return CameraPose(_orthonormal(R_mj @ np.diag([1.0, -1.0, -1.0])), np.asarray(pos, dtype=float))

    @staticmethod
    def from_xyz_quat(values: Sequence[float]) -> CameraPose:
        """From ``[x, y, z, qx, qy, qz, qw]`` (optical frame in world, ROS quaternion order)."""
        v = np.asarray(values, dtype=float)
        if v.shape != (7,) or not np.all(np.isfinite(v)):
            raise CameraModelError(f"camera pose must be 7 finite values x y z qx qy qz qw, got {v.tolist()}")
        q = v[3:]
        n = float(np.linalg.norm(q))
        if n < 1e-9:
            raise CameraModelError("camera quaternion has zero norm")
        x, y, z, w = q / n
        R = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        return CameraPose(R, v[:3])

    def world_to_cam(self) -> tuple[np.ndarray, np.ndarray]:
        """``(R, t)`` with ``p_cam = R @ p_world + t`` (m)."""
        R = self.R_world_cam.T
        return R, -R @ self.t_world_cam


@dataclass(frozen=True)
class CameraModel:
    """A calibrated camera: intrinsics and the pose of its optical frame in the world."""

    intrinsics: CameraIntrinsics
    pose: CameraPose

    @property
    def center(self) -> np.ndarray:
        """Optical centre in the world (m)."""
        return self.pose.t_world_cam

    def rays(self, pixels: np.ndarray) -> np.ndarray:
        """Unit directions in the world (N x 3) of the viewing rays through pixels (N x 2, px)."""
        n = self.intrinsics.normalized(pixels)
        d_cam = np.column_stack([n, np.ones(len(n))])
        d = d_cam @ self.pose.R_world_cam.T
        out: np.ndarray = d / np.linalg.norm(d, axis=1, keepdims=True)
        return out

    def intersect_plane_z(self, pixels: np.ndarray, z: float) -> np.ndarray:
        """World points (N x 3) where the rays through pixels meet the horizontal plane at height z (m).

        Rays parallel to the plane or meeting it behind the camera give NaN rows.
        """
        d = self.rays(pixels)
        c = self.center
        with np.errstate(divide="ignore", invalid="ignore"):
            s = (z - c[2]) / d[:, 2]
        s = np.where(s > 0.0, s, np.nan)
        out: np.ndarray = c + s[:, None] * d
        return out

    def project(self, points_world: np.ndarray) -> np.ndarray:
        """Pixels (N x 2, px) of world points (N x 3, m) with the full distortion model."""
        pts = np.asarray(points_world, dtype=float).reshape(-1, 3)
        R_cw, t_cw = self.pose.world_to_cam()
        rvec, _ = cv2.Rodrigues(R_cw)
        px, _ = cv2.projectPoints(pts, rvec, t_cw, self.intrinsics.K, self.intrinsics.D)
        out: np.ndarray = np.asarray(px, dtype=float).reshape(-1, 2)
        return out
