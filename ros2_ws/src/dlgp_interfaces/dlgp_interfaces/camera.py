"""The scene camera: pose, field of view, pinhole intrinsics and frames.

Frames: the MuJoCo camera frame has x right, y up and looks along -z; the *optical* frame (OpenCV,
REP-103 ``*_optical_frame``) has x right, y down and z forward. Poses are given in the world frame (m).
Intrinsics follow OpenCV's convention (pixel centres at integer coordinates), so the principal point of
a ``W x H`` image is ``((W - 1) / 2, (H - 1) / 2)`` and ``fy = (H / 2) / tan(fovy / 2)``, ``fx = fy``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dlgp_interfaces.problem import Problem

DEFAULT_FOVY_DEG = 45.0
VIEW_MARGIN = 0.05
"""Extra border (m) seen around the workspace by the default camera."""
SIDE_CAMERA_FOVY_DEG = 45.0
"""Vertical field of view (deg) of :func:`side_camera`."""
SIDE_CAMERA_OFFSET = (0.25, 1.0)
"""Where :func:`side_camera` stands (m): this far beyond the workspace's -y edge, this high above the
table, over the workspace's middle in x."""


@dataclass(frozen=True)
class CameraConfig:
    """A fixed pinhole camera at ``position`` looking at ``lookat`` (world, m), ``fovy_deg`` vertical.

    When the view is (nearly) vertical the image's up direction is world +x (the far edge of the
    table at the top of the image, the robot at the bottom), else world +z.
    """

    position: tuple[float, float, float]
    lookat: tuple[float, float, float]
    fovy_deg: float = DEFAULT_FOVY_DEG
    width: int = 640
    height: int = 480

    def __post_init__(self) -> None:
        values = [*self.position, *self.lookat, self.fovy_deg]
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"camera pose and fovy must be finite: {values}")
        if not 1.0 <= self.fovy_deg <= 170.0:
            raise ValueError(f"camera fovy must be in [1, 170] degrees, got {self.fovy_deg}")
        if self.width < 8 or self.height < 8:
            raise ValueError(f"camera image must be at least 8x8, got {self.width}x{self.height}")
        if np.linalg.norm(np.subtract(self.lookat, self.position)) < 1e-6:
            raise ValueError("camera lookat must differ from its position")

    def camera_axes(self) -> NDArray[np.float64]:
        """3x3 rotation world <- MuJoCo camera frame (columns: x right, y up, z backward)."""
        forward = np.subtract(self.lookat, self.position).astype(float)
        forward /= np.linalg.norm(forward)
        up_hint = np.array([1.0, 0.0, 0.0]) if abs(forward[2]) > 0.99 else np.array([0.0, 0.0, 1.0])
        right = np.cross(forward, up_hint)
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        return np.column_stack([right, up, -forward])

    def optical_rotation(self) -> NDArray[np.float64]:
        """3x3 rotation world <- optical frame (columns: x right, y down, z forward)."""
        axes = self.camera_axes()
        return np.column_stack([axes[:, 0], -axes[:, 1], -axes[:, 2]])

    def fy(self) -> float:
        """Focal length in pixels (square pixels: fx = fy)."""
        return (self.height / 2.0) / math.tan(math.radians(self.fovy_deg) / 2.0)

    def k_matrix(self) -> NDArray[np.float64]:
        """The 3x3 intrinsic matrix K (OpenCV convention, no distortion)."""
        f = self.fy()
        return np.array(
            [[f, 0.0, (self.width - 1) / 2.0], [0.0, f, (self.height - 1) / 2.0], [0.0, 0.0, 1.0]]
        )

    def p_matrix(self) -> NDArray[np.float64]:
        """The 3x4 projection matrix P = [K | 0] of a monocular camera."""
        return np.hstack([self.k_matrix(), np.zeros((3, 1))])

    def project(self, points_world: NDArray[np.float64]) -> NDArray[np.float64]:
        """Pixel coordinates (N x 2, OpenCV convention) of world points (N x 3)."""
        rot = self.optical_rotation()
        local = (np.atleast_2d(points_world) - np.asarray(self.position)) @ rot
        uvw = local @ self.k_matrix().T
        return np.asarray(uvw[:, :2] / uvw[:, 2:3], dtype=float)


def default_camera(
    problem: Problem, fovy_deg: float = DEFAULT_FOVY_DEG, width: int = 640, height: int = 480
) -> CameraConfig:
    """A camera looking straight down at the workspace centre, high enough to see all of it.

    The image's long side runs along world y, so the height is the larger of the two that fit the
    workspace (plus :data:`VIEW_MARGIN`) in each image direction.
    """
    x0, x1 = problem.workspace_x
    y0, y1 = problem.workspace_y
    if problem.tool is not None:
        x0, x1 = min(x0, problem.tool.holder[0]), max(x1, problem.tool.holder[0])
        y0, y1 = min(y0, problem.tool.holder[1]), max(y1, problem.tool.holder[1])
    half_x = (x1 - x0) / 2.0 + VIEW_MARGIN
    half_y = (y1 - y0) / 2.0 + VIEW_MARGIN
    tan_v = math.tan(math.radians(fovy_deg) / 2.0)
    tan_h = tan_v * width / height
    z = max(half_x / tan_v, half_y / tan_h)
    cx, cy = (x0 + x1) / 2.0, (y0 + y1) / 2.0
    return CameraConfig((cx, cy, z), (cx, cy, 0.0), fovy_deg, width, height)


def side_camera(problem: Problem, width: int = 640, height: int = 480) -> CameraConfig:
    """The second camera: beyond the workspace's -y edge (the robot's right), over the middle of its
    x range, 1 m up, looking at the workspace centre (:data:`SIDE_CAMERA_OFFSET`,
    :data:`SIDE_CAMERA_FOVY_DEG`): about 50 deg below the horizontal.

    From above, :func:`default_camera` loses what lies under the arm, a band from the robot's base to
    the hand; from the side, this camera sees the table under that band, below the links. It does not
    see all of the workspace well (markers on the far side are small): it fills the main camera's gaps.
    Chosen by ``python -m dlgp_bench.perception.side_view`` among five candidate poses (results in
    docs/perception.md, "The side camera").
    """
    x0, x1 = problem.workspace_x
    y0, y1 = problem.workspace_y
    beyond, z = SIDE_CAMERA_OFFSET
    cx, cy = (x0 + x1) / 2.0, (y0 + y1) / 2.0
    return CameraConfig((cx, y0 - beyond, z), (cx, cy, 0.0), SIDE_CAMERA_FOVY_DEG, width, height)


def camera_from_problem(
    problem: Problem,
    *,
    position: Sequence[float] | None = None,
    lookat: Sequence[float] | None = None,
    fovy_deg: float | None = None,
    width: int | None = None,
    height: int | None = None,
) -> CameraConfig:
    """The problem's camera: its optional ``"camera"`` object, else :func:`default_camera`; then each
    keyword given (not None) replaces that field, as the nodes' ``camera_*`` parameters do.

    ``"camera": {"position": [x, y, z], "lookat": [x, y, z], "fovy_deg": 45, "width": 640,
    "height": 480}``; every field is optional (missing ones come from the default camera).
    ``position`` / ``lookat`` are in the world frame (m), ``fovy_deg`` the vertical field of view (deg),
    ``width`` / ``height`` the image size (px). ValueError if the result is not a valid camera.
    """
    base = default_camera(problem)
    doc = problem.extra.get("camera")
    if doc is not None:
        if not isinstance(doc, Mapping):
            raise ValueError(f"problem {problem.name}: 'camera' must be an object")
        base = override_camera(base, doc)
    return replace_camera(
        base, position=position, lookat=lookat, fovy_deg=fovy_deg, width=width, height=height
    )


def replace_camera(
    base: CameraConfig,
    *,
    position: Sequence[float] | None = None,
    lookat: Sequence[float] | None = None,
    fovy_deg: float | None = None,
    width: int | None = None,
    height: int | None = None,
) -> CameraConfig:
    """``base`` with every field given (not None) replaced: ``position`` / ``lookat`` (3 numbers, world,
    m), ``fovy_deg`` (deg), ``width`` / ``height`` (px). ValueError if the result is not a valid camera."""

    def triple(value: Sequence[float]) -> tuple[float, float, float]:
        if len(value) != 3:
            raise ValueError(f"camera position/lookat need 3 numbers, got {list(value)}")
        return (float(value[0]), float(value[1]), float(value[2]))

    return CameraConfig(
        position=base.position if position is None else triple(position),
        lookat=base.lookat if lookat is None else triple(lookat),
        fovy_deg=base.fovy_deg if fovy_deg is None else float(fovy_deg),
        width=base.width if width is None else int(width),
        height=base.height if height is None else int(height),
    )


def override_camera(base: CameraConfig, fields: Mapping[str, Any]) -> CameraConfig:
    """``base`` with the fields given in ``fields`` (position, lookat, fovy_deg, width, height) replaced,
    as a problem document's ``"camera"`` object gives them (see :func:`replace_camera`)."""
    known = {"position", "lookat", "fovy_deg", "width", "height"}
    unknown = set(fields) - known
    if unknown:
        raise ValueError(f"unknown camera fields {sorted(unknown)} (known: {sorted(known)})")
    return replace_camera(
        base,
        position=fields.get("position"),
        lookat=fields.get("lookat"),
        fovy_deg=fields.get("fovy_deg"),
        width=fields.get("width"),
        height=fields.get("height"),
    )
