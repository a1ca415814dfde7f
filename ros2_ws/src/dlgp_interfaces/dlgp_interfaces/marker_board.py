"""A board of ArUco markers fixed on the table, from which the camera's extrinsics can be measured.

The simulator prints the markers on the table (``SceneConfig(marker_board=True)``, ``sim_node``'s
``marker_board`` parameter) and perception solves the camera pose from them
(:mod:`dlgp_perception.extrinsics`, ``perception_node``'s ``extrinsics:=board``); both read the layout
from here. The markers come from their own dictionary (``DICT_5X5_50``: a 5x5 code, so the blocks'
4x4 detector never decodes one, nor the board's detector a block) and lie just outside the
workspace, at its near and far edges, where the default camera sees them and no block is placed.

World frame, m, rad. A marker's frame: centre on the table plane at height ``z``, x axis along its
OpenCV corner 0 -> corner 1, y axis along corner 3 -> corner 0 (as the blocks' top markers).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dlgp_interfaces.camera import CameraConfig

BOARD_DICTIONARY = "DICT_5X5_50"
#: Printed side of each board marker (m, black border included).
BOARD_MARKER_SIZE = 0.08
#: Thickness of the printed plates (m); the markers are on their top.
BOARD_THICKNESS = 0.002
#: Where the default board's markers are seen: fractions of the image width and height.
GRID_U = (0.2, 0.5, 0.8)
GRID_V = (0.25, 0.75)


@dataclass(frozen=True)
class BoardMarker:
    """One marker of the board: its id, centre (x, y) on the table and yaw (rad)."""

    marker_id: int
    x: float
    y: float
    yaw: float = 0.0


@dataclass(frozen=True)
class MarkerBoard:
    """Markers of ``dictionary``, each ``size`` m wide, whose printed faces lie in the plane ``z``."""

    markers: tuple[BoardMarker, ...]
    dictionary: str = BOARD_DICTIONARY
    size: float = BOARD_MARKER_SIZE
    z: float = BOARD_THICKNESS

    def corners(self, marker: BoardMarker) -> NDArray[np.float64]:
        """World corners (4 x 3) of ``marker`` in OpenCV's order (0 top-left, 1 top-right, 2, 3)."""
        h = self.size / 2.0
        local = np.array([[-h, h], [h, h], [h, -h], [-h, -h]])
        c, s = math.cos(marker.yaw), math.sin(marker.yaw)
        rot = np.array([[c, -s], [s, c]])
        xy = local @ rot.T + np.array([marker.x, marker.y])
        return np.column_stack([xy, np.full(4, self.z)])

    def by_id(self) -> dict[int, BoardMarker]:
        return {m.marker_id: m for m in self.markers}


def default_board(camera: CameraConfig) -> MarkerBoard:
    """Six markers on the table, where ``camera`` sees them at :data:`GRID_U` x :data:`GRID_V` of its
    image (centres rounded to the millimetre), all with yaw 0. The scene and perception both lay it
    out from the problem's camera (``camera_from_problem``), so that it stays put when the real
    camera is elsewhere."""
    K_inv = np.linalg.inv(camera.k_matrix())
    rot = camera.optical_rotation()
    origin = np.asarray(camera.position, dtype=float)
    spots = []
    for v in GRID_V:
        for u in GRID_U:
            ray = rot @ (K_inv @ np.array([u * camera.width, v * camera.height, 1.0]))
            if ray[2] >= -1e-9:
                raise ValueError("the camera does not look down at the table")
            t = (BOARD_THICKNESS - origin[2]) / ray[2]
            x, y = origin[0] + t * ray[0], origin[1] + t * ray[1]
            spots.append((round(float(x), 3), round(float(y), 3)))
    return MarkerBoard(tuple(BoardMarker(k, x, y) for k, (x, y) in enumerate(spots)))
