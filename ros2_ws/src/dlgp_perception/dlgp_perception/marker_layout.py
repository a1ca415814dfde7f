"""Where a block carries its ArUco markers: the face frames and marker sizes, in the block frame.

Block frame: origin at the block's centre, x/y along the sides of its square footprint (the yaw of the
problem file), z up; the block spans ``[-size/2, size/2]^2 x [-height/2, height/2]`` (m). Every face has a
frame whose x/y axes are the marker picture's "right"/"up" and whose z is the outward normal; the marker
(black border included, the square whose corners ArUco reports) is centred on the face.

- ``top``: the block's top face, picture right = block +x, picture up = block +y; side
  ``top_ratio * size``.
- ``+x``, ``+y``, ``-x``, ``-y`` (when ``side_ratio`` > 0): the four vertical faces, picture up = world up,
  picture right = the face normal turned by +90 deg about z (seen from outside, with z up); side ``side_ratio * min(size, height)``. Every face of a block shows the block's one ``marker_id``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TOP = "top"
SIDE_FACES = ("+x", "+y", "-x", "-y")
#: Outward normal azimuth (rad, in the block frame) of each vertical face.
SIDE_AZIMUTH = {"+x": 0.0, "+y": math.pi / 2.0, "-x": math.pi, "-y": -math.pi / 2.0}


@dataclass(frozen=True)
class FaceFrame:
    """A marker's frame in the block frame: ``p_block = R @ p_marker + t`` (m); marker side ``side`` (m)."""

    name: str
    R: np.ndarray
    t: np.ndarray
    side: float

    def corners_block(self) -> np.ndarray:
        """The marker's corners (4 x 3, m) in the block frame, in ArUco's TL TR BR BL order."""
        h = self.side / 2.0
        local = np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])
        out: np.ndarray = local @ self.R.T + self.t
        return out


@dataclass(frozen=True)
class MarkerLayout:
    """Marker sizes as fractions of the block's dimensions; ``side_ratio = 0`` means top markers only."""

    top_ratio: float = 0.8
    side_ratio: float = 0.0

    def __post_init__(self) -> None:
        if not 0.0 < self.top_ratio <= 1.0:
            raise ValueError(f"top_ratio must be in (0, 1], got {self.top_ratio}")
        if not 0.0 <= self.side_ratio <= 1.0:
            raise ValueError(f"side_ratio must be in [0, 1], got {self.side_ratio}")

    def top_side(self, size: float) -> float:
        """Side (m) of the top marker of a block of footprint side ``size`` (m)."""
        return self.top_ratio * size

    def faces(self, size: float, height: float) -> tuple[FaceFrame, ...]:
        """The marker-carrying faces of a block of footprint side ``size`` and ``height`` (m)."""
        out = [FaceFrame(TOP, np.eye(3), np.array([0.0, 0.0, height / 2.0]), self.top_side(size))]
        if self.side_ratio > 0.0:
            side = self.side_ratio * min(size, height)
            for name in SIDE_FACES:
                a = SIDE_AZIMUTH[name]
                normal = np.array([math.cos(a), math.sin(a), 0.0])
                right = np.array([-math.sin(a), math.cos(a), 0.0])
                up = np.array([0.0, 0.0, 1.0])
                R = np.column_stack([right, up, normal])
                out.append(FaceFrame(name, R, normal * (size / 2.0), side))
        return tuple(out)
