"""ArUco textures for the blocks: one MuJoCo cube texture per block, a marker on the top and four sides.

MuJoCo maps the six cells of a cube texture given as data (``width = N``, ``height = 6 N``) onto the six
faces of a box geom in the order +x, -x, +y, -y, +z, -z of the geom's frame, each cell stretched over
its whole face. The cells are laid out here so that, seen from outside:

- top (+z): the marker's x axis (OpenCV corner 0 -> corner 1) is the block's +x axis and its y axis
  (corner 3 -> corner 0) the block's +y axis, i.e. the OpenCV marker frame of the top marker equals
  the block frame moved to the centre of the top face;
- sides: the marker stands upright (its y axis is the block's +z) and is square on the face although
  the face is ``size`` wide and ``height`` tall (the cell is pre-squashed to undo MuJoCo's stretch);
- bottom: blank.

Each marker covers ``fraction`` of the face's shorter side, centred on a white margin (the quiet zone
the detector needs).
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

# Quarter turns (np.rot90, counter-clockwise) that make each side's marker upright, measured by
# rendering each face from outside (tests/sim/test_aruco_texture.py checks them).
_FACE_TURNS = {"+x": 1, "-x": 3, "+y": 2, "-y": 0, "+z": 0}
FACE_ORDER: tuple[str, ...] = ("+x", "-x", "+y", "-y", "+z", "-z")
"""Order of the cells in a MuJoCo cube texture given as data."""
WHITE = 235
"""Grey level of the blocks' unprinted surface (a little below 255 so that lighting keeps contrast)."""


def aruco_dictionary(name: str) -> cv2.aruco.Dictionary:
    """The OpenCV predefined dictionary called ``name`` (e.g. ``"DICT_4X4_50"``)."""
    code = getattr(cv2.aruco, name, None)
    if not isinstance(code, int):
        raise ValueError(f"unknown ArUco dictionary {name!r}")
    return cv2.aruco.getPredefinedDictionary(code)


def marker_image(dictionary: str, marker_id: int, width: int, height: int) -> NDArray[np.uint8]:
    """The marker ``marker_id`` (black border included) as a ``height x width`` grey image, 0/255."""
    aruco = aruco_dictionary(dictionary)
    if not 0 <= marker_id < aruco.bytesList.shape[0]:
        raise ValueError(f"marker id {marker_id} is not in {dictionary} (0..{aruco.bytesList.shape[0] - 1})")
    cells = aruco.markerSize + 2
    square = cv2.aruco.generateImageMarker(aruco, marker_id, cells * 16)
    return np.asarray(cv2.resize(square, (width, height), interpolation=cv2.INTER_NEAREST), dtype=np.uint8)


def face_cell(
    dictionary: str, marker_id: int, face_w: float, face_h: float, cell: int, fraction: float
) -> NDArray[np.uint8]:
    """One ``cell x cell`` texture cell showing an upright square marker on a ``face_w x face_h`` face (m).

    The cell is stretched over the face by MuJoCo, so the marker is drawn squashed by the face's
    aspect ratio: its physical side is ``fraction * min(face_w, face_h)``.
    """
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"marker fraction must be in (0, 1], got {fraction}")
    side = fraction * min(face_w, face_h)
    w_px = max(1, round(cell * side / face_w))
    h_px = max(1, round(cell * side / face_h))
    image = np.full((cell, cell), WHITE, dtype=np.uint8)
    top, left = (cell - h_px) // 2, (cell - w_px) // 2
    image[top : top + h_px, left : left + w_px] = np.where(
        marker_image(dictionary, marker_id, w_px, h_px) > 127, WHITE, 0
    )
    return image


def block_cube_texture(
    dictionary: str, marker_id: int, size: float, height: float, cell: int = 128, fraction: float = 0.8
) -> NDArray[np.uint8]:
    """RGB data (``6 cell x cell x 3``, uint8) of the cube texture of a ``size x size x height`` block."""
    faces = []
    for face in FACE_ORDER:
        if face == "-z":
            faces.append(np.full((cell, cell), WHITE, dtype=np.uint8))
            continue
        face_w, face_h = (size, size) if face == "+z" else (size, height)
        drawn = face_cell(dictionary, marker_id, face_w, face_h, cell, fraction)
        faces.append(np.ascontiguousarray(np.rot90(drawn, _FACE_TURNS[face])))
    grey = np.concatenate(faces, axis=0)
    return np.repeat(grey[:, :, None], 3, axis=2)
