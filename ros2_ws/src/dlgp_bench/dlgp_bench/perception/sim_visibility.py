"""Ground truth for evaluation: which top markers the simulated camera can see (MuJoCo segmentation).

A top marker counts as visible when every point of a 5 x 5 grid over it (its border included) projects
onto a pixel that MuJoCo's segmentation render assigns to the object's own geom: nothing (arm, another
block) covers any part of it and it is inside the image. Used by the tests and the bench only; perception
itself never reads the simulator. World frame, m; pixels in px.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from dlgp_perception.camera_model import CameraModel
from dlgp_perception.marker_layout import MarkerLayout
from dlgp_perception.scene import MarkedObject

#: Grid of marker-frame points (fractions of the marker side) that must all be seen.
_GRID = np.linspace(-0.5, 0.5, 5)


class VisibilityOracle:
    """Segmentation renders of a simulation's model, at the camera's resolution."""

    def __init__(self, model: mujoco.MjModel, camera_id: int, width: int, height: int) -> None:
        self.model = model
        self.camera_id = camera_id
        self._renderer = mujoco.Renderer(model, height, width)
        self._renderer.enable_segmentation_rendering()

    def geom_ids(self, data: mujoco.MjData) -> np.ndarray:
        """Per pixel, the id of the geom seen there (-1 for none), height x width."""
        self._renderer.update_scene(data, camera=self.camera_id)
        seg = self._renderer.render()
        ids = np.where(seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), seg[..., 0], -1)
        out: np.ndarray = ids
        return out

    def visible_tops(
        self,
        data: mujoco.MjData,
        camera: CameraModel,
        layout: MarkerLayout,
        objects: dict[str, tuple[MarkedObject, str, np.ndarray, float]],
    ) -> set[str]:
        """Names whose top marker is fully seen; ``objects[name] = (object, geom name, centre, yaw)``.

        ``centre`` is the world centre (m) of the object's marked box and ``yaw`` its yaw (rad).
        """
        ids = self.geom_ids(data)
        h, w = ids.shape
        out = set()
        for name, (obj, geom, centre, yaw) in objects.items():
            geom_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, geom)
            side = layout.top_side(obj.size)
            gx, gy = np.meshgrid(_GRID * side, _GRID * side)
            local = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, obj.height / 2.0)])
            c, s = math.cos(yaw), math.sin(yaw)
            R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            px = np.round(camera.project(local @ R.T + centre)).astype(int)
            inside = (px[:, 0] >= 0) & (px[:, 0] < w) & (px[:, 1] >= 0) & (px[:, 1] < h)
            if not np.all(inside):
                continue
            if np.all(ids[px[:, 1], px[:, 0]] == geom_id):
                out.add(name)
        return out

    def close(self) -> None:
        self._renderer.close()
