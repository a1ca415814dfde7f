"""Every rotation and rigid pose of the stack, in one module: angles, planar and spatial rotations,
quaternions, :class:`Pose`, top-down hand orientations.

A :class:`Pose` maps coordinates in its own frame to its parent's (world unless said otherwise):
``p_parent = position + rotation @ p_local``. Lengths in m, angles in rad, world z up (REP-103).
Quaternions are (x, y, z, w) as in ``geometry_msgs`` unless a name says ``wxyz`` (MuJoCo's order).
The hand points down with its TCP frame ``R = Rz(ψ) · diag(1, -1, -1)``: z down, x along yaw ψ,
fingers closing along the TCP's y axis. On the Panda at its home posture ψ = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Vec = NDArray[np.float64]
Mat = NDArray[np.float64]

TOP_DOWN: Mat = np.diag([1.0, -1.0, -1.0])
"""Orientation of a downward-pointing hand at yaw 0, relative to the object or world frame."""


def wrap_angle(angle: float) -> float:
    """``angle`` (rad) wrapped into [-π, π)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def angle_difference(a: float, b: float) -> float:
    """|a - b| wrapped into [0, π] (rad)."""
    return abs(wrap_angle(a - b))


def rotation_2d(yaw: float) -> Mat:
    """R(yaw): the planar rotation (2x2) by ``yaw`` (rad), e.g. of a block frame in the world."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def yaw_rotation(yaw: float) -> Mat:
    """Rotation (3x3) by ``yaw`` (rad) about z."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def yaw_of_rotation(rotation: Mat) -> float:
    """Heading (rad) of a rotation's x axis in the parent's xy plane (exact for pure yaw rotations)."""
    return math.atan2(float(rotation[1, 0]), float(rotation[0, 0]))


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) of a rotation by ``yaw`` (rad) about z."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def yaw_quaternion_wxyz(yaw: float) -> list[float]:
    """The same rotation in MuJoCo's order (w, x, y, z)."""
    x, y, z, w = yaw_quaternion(yaw)
    return [w, x, y, z]


def quaternion_yaw(quaternion_xyzw: tuple[float, float, float, float]) -> float:
    """Rotation about z (rad) of the rotated x axis, from a unit quaternion (x, y, z, w)."""
    x, y, z, w = quaternion_xyzw
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def nearest_equivalent(angle: float, reference: float, period: float) -> float:
    """The angle ``angle + k·period`` (rad) closest to ``reference``."""
    return reference + wrap_angle((angle - reference) * 2.0 * math.pi / period) * period / (2.0 * math.pi)


@dataclass(frozen=True)
class Pose:
    """A rigid transform: ``position`` (3, m) and ``rotation`` (3x3) of a frame in its parent."""

    position: Vec
    rotation: Mat

    @classmethod
    def identity(cls) -> Pose:
        return cls(np.zeros(3), np.eye(3))

    @classmethod
    def from_xyz_yaw(cls, x: float, y: float, z: float, yaw: float) -> Pose:
        return cls(np.array([x, y, z], dtype=float), yaw_rotation(yaw))

    @classmethod
    def from_quaternion(cls, position: Vec, quaternion_xyzw: Vec) -> Pose:
        """From a position and a unit quaternion (x, y, z, w), as in geometry_msgs/Pose."""
        x, y, z, w = (float(c) for c in quaternion_xyzw)
        n = math.sqrt(x * x + y * y + z * z + w * w)
        if not n > 1e-9:
            raise ValueError("quaternion of zero norm")
        x, y, z, w = x / n, y / n, z / n, w / n
        R = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        return cls(np.array(position, dtype=float), R)

    def quaternion(self) -> Vec:
        """Unit quaternion (x, y, z, w) of the rotation."""
        R = self.rotation
        w = math.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2.0
        x = math.sqrt(max(0.0, 1.0 + R[0, 0] - R[1, 1] - R[2, 2])) / 2.0
        y = math.sqrt(max(0.0, 1.0 - R[0, 0] + R[1, 1] - R[2, 2])) / 2.0
        z = math.sqrt(max(0.0, 1.0 - R[0, 0] - R[1, 1] + R[2, 2])) / 2.0
        x = math.copysign(x, R[2, 1] - R[1, 2])
        y = math.copysign(y, R[0, 2] - R[2, 0])
        z = math.copysign(z, R[1, 0] - R[0, 1])
        return np.array([x, y, z, w])

    @property
    def yaw(self) -> float:
        """Heading (rad) of the frame's x axis in the parent's xy plane."""
        return yaw_of_rotation(self.rotation)

    def __matmul__(self, other: Pose) -> Pose:
        """Composition: ``self @ other`` is ``other`` (given in self's frame) expressed in self's parent."""
        return Pose(self.position + self.rotation @ other.position, self.rotation @ other.rotation)

    def inverse(self) -> Pose:
        return Pose(-self.rotation.T @ self.position, self.rotation.T)

    def translated(self, offset: Vec) -> Pose:
        """The same orientation, moved by ``offset`` (3, m) in the parent's axes."""
        return Pose(self.position + np.asarray(offset, dtype=float), self.rotation)


def top_down_hand(yaw: float) -> Mat:
    """TCP orientation pointing straight down with its x axis at ``yaw`` (rad)."""
    return yaw_rotation(yaw) @ TOP_DOWN
