"""Synthetic scenes for the perception tests: a top-down and an oblique camera, a scene of marked boxes."""

from __future__ import annotations

import math

import numpy as np
from dlgp_perception.camera_model import CameraIntrinsics, CameraModel, CameraPose
from dlgp_perception.fusion import FlatPose
from dlgp_perception.marker_layout import MarkerLayout
from dlgp_perception.scene import BLOCK, MarkedObject, PerceptionScene

from support.synthetic_images import SyntheticBlock

LAYOUT = MarkerLayout(top_ratio=0.8, side_ratio=0.8)
SIZE = 0.05


def top_down_camera() -> CameraModel:
    """The simulator's default for a 0.7 x 1.2 m workspace: 1.18 m above (0.5, 0), fovy 45 deg, 640x480."""
    return CameraModel(
        CameraIntrinsics.from_fovy(45.0, 640, 480),
        CameraPose.look_at((0.5, 0.0, 1.177), (0.5, 0.0, 0.0), (1, 0, 0)),
    )


def oblique_camera() -> CameraModel:
    """A camera in front of the table looking down at 45 deg."""
    return CameraModel(
        CameraIntrinsics.from_fovy(45.0, 640, 480), CameraPose.look_at((1.35, 0.0, 0.85), (0.5, 0, 0))
    )


def scene_of(heights: list[float]) -> PerceptionScene:
    """Blocks named B0, B1, ... with marker ids 0, 1, ... and the given heights (m)."""
    objects = tuple(
        MarkedObject(
            f"B{i}", BLOCK, i, SIZE, h, FlatPose(0.3 + 0.1 * i, 0.0, h / 2.0, 0.0), scale=(SIZE, SIZE, h)
        )
        for i, h in enumerate(heights)
    )
    return PerceptionScene(objects, "DICT_4X4_50", LAYOUT)


def scattered(scene: PerceptionScene, rng: np.random.Generator) -> dict[str, FlatPose]:
    """Random table poses of all blocks of ``scene``, at least 1.8 sizes apart, inside x 0.25-0.75, |y| < 0.5."""
    poses: dict[str, FlatPose] = {}
    for obj in scene.objects:
        while True:
            x, y = rng.uniform(0.25, 0.75), rng.uniform(-0.5, 0.5)
            if all(math.hypot(x - p.x, y - p.y) > 1.8 * SIZE for p in poses.values()):
                break
        poses[obj.name] = FlatPose(x, y, obj.height / 2.0, rng.uniform(-math.pi, math.pi))
    return poses


def synthetic_blocks(scene: PerceptionScene, poses: dict[str, FlatPose]) -> list[SyntheticBlock]:
    by_name = {o.name: o for o in scene.objects}
    return [
        SyntheticBlock(by_name[n].marker_id, by_name[n].size, by_name[n].height, (p.x, p.y, p.z), p.yaw)
        for n, p in poses.items()
    ]


def yaw_error(a: float, b: float) -> float:
    """|a - b| wrapped to [0, pi] (rad)."""
    return abs(math.remainder(a - b, 2.0 * math.pi))
