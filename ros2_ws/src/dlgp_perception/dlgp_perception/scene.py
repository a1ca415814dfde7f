"""What perception knows of a scene from its problem file: the marked objects, their boxes and first poses.

Each block is a marked box (its ArUco id, footprint ``size``, ``height``). The hook is tracked through
the box of its elbow pad, which carries the tool's marker with a block's layout
(:mod:`dlgp_interfaces.markers`, :mod:`dlgp_interfaces.hook`): the tool frame that is reported (``ns = "tool"``) is the pad's centre moved by
``-hook_reach`` along the pad's x axis. Initial poses are those of the problem file (stacked blocks
centred on their support), world frame, m and rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from dlgp_interfaces.camera import CameraConfig, camera_from_problem
from dlgp_interfaces.hook import HookGeometry, tool_scale
from dlgp_interfaces.markers import MARKER_FRACTION, tool_marker_id
from dlgp_interfaces.problem import Problem, initial_block_pose

from dlgp_perception.camera_model import CameraIntrinsics, CameraModel, CameraPose
from dlgp_perception.fusion import FlatPose
from dlgp_perception.marker_layout import MarkerLayout

BLOCK = "block"
TOOL = "tool"


@dataclass(frozen=True)
class MarkedObject:
    """A box carrying one marker id on its faces.

    ``size``/``height``: the marked box (m); ``offset_x``: reported frame = box centre moved by this
    along the box's x axis (m, 0 for a block); ``scale``: the reported box size (m, x y z).
    """

    name: str
    kind: str
    marker_id: int
    size: float
    height: float
    initial: FlatPose
    offset_x: float = 0.0
    scale: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def box(self, reported: FlatPose) -> FlatPose:
        """The marked box of the object whose reported frame is at ``reported`` (inverse of reported)."""
        return self._moved(reported, -self.offset_x)

    def reported(self, box: FlatPose) -> FlatPose:
        """The reported frame (tool frame for the hook) of the marked box at ``box``."""
        return self._moved(box, self.offset_x)

    @staticmethod
    def _moved(pose: FlatPose, dx: float) -> FlatPose:
        if dx == 0.0:
            return pose
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        return FlatPose(pose.x + c * dx, pose.y + s * dx, pose.z, pose.yaw)


@dataclass(frozen=True)
class PerceptionScene:
    """The marked objects of a problem, the marker dictionary and where markers sit on a box."""

    objects: tuple[MarkedObject, ...]
    dictionary: str
    layout: MarkerLayout

    def by_id(self) -> dict[int, MarkedObject]:
        return {o.marker_id: o for o in self.objects}


def scene_from_problem(problem: Problem, layout: MarkerLayout | None = None) -> PerceptionScene:
    """The marked objects of ``problem``, printed as :mod:`dlgp_interfaces.markers` says."""
    if layout is None:
        layout = MarkerLayout(top_ratio=MARKER_FRACTION, side_ratio=MARKER_FRACTION)
    objects = []
    for spec in problem.blocks:
        (x, y, z), yaw = initial_block_pose(problem, spec.name)
        objects.append(
            MarkedObject(
                spec.name,
                BLOCK,
                spec.marker_id,
                spec.size,
                spec.height,
                FlatPose(x, y, z, yaw),
                scale=(spec.size, spec.size, spec.height),
            )
        )
    if problem.tool is not None:
        tool = problem.tool
        hook = HookGeometry()
        hx, hy, hyaw = tool.holder
        c, s = math.cos(hyaw), math.sin(hyaw)
        pad = FlatPose(hx + c * tool.hook_reach, hy + s * tool.hook_reach, hook.height / 2.0, hyaw)
        objects.append(
            MarkedObject(
                tool.name,
                TOOL,
                tool_marker_id(problem),
                hook.pad,
                hook.height,
                pad,
                offset_x=-tool.hook_reach,
                scale=tool_scale(tool, hook),
            )
        )
    return PerceptionScene(tuple(objects), problem.marker_dict, layout)


def problem_camera(problem: Problem) -> CameraModel:
    """The problem's camera (its ``"camera"`` field, else the default camera), as a camera model."""
    return camera_of_config(camera_from_problem(problem))


def camera_of_config(cfg: CameraConfig) -> CameraModel:
    """The camera model of a camera configuration (position, look-at point, fovy, size)."""
    intrinsics = CameraIntrinsics.from_camera_info(
        cfg.k_matrix().reshape(-1).tolist(), [0.0] * 5, cfg.width, cfg.height
    )
    return CameraModel(intrinsics, CameraPose(cfg.optical_rotation(), np.asarray(cfg.position, dtype=float)))
