"""Synthetic camera images of marked blocks, made with OpenCV alone (for tests and the bench).

Each marker-carrying face (see :mod:`dlgp_perception.marker_layout`) is a white square with the marker
picture centred on it, warped into the image by the exact homography of the face plane, painted far to
near, supersampled and box-filtered down so that edges are anti-aliased like a real render. Poses are
world poses of block centres (m, rad); the image is grey (uint8) or RGB.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from dlgp_perception.camera_model import CameraModel
from dlgp_perception.detector import aruco_dictionary
from dlgp_perception.marker_layout import FaceFrame, MarkerLayout


@dataclass(frozen=True)
class SyntheticBlock:
    """A block to draw: centre ``position`` (world, m), ``yaw`` (rad), ``roll_pitch`` (rad, 0 = flat)."""

    marker_id: int
    size: float
    height: float
    position: tuple[float, float, float]
    yaw: float
    roll_pitch: tuple[float, float] = (0.0, 0.0)

    def rotation(self) -> np.ndarray:
        """R_world_block (3 x 3): yaw about z after roll about x and pitch about y."""
        r, p = self.roll_pitch
        cz, sz = math.cos(self.yaw), math.sin(self.yaw)
        cy, sy = math.cos(p), math.sin(p)
        cx, sx = math.cos(r), math.sin(r)
        Rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
        Ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
        Rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
        out: np.ndarray = Rz @ Ry @ Rx
        return out


def _face_texture(dictionary: str, marker_id: int, face: FaceFrame, face_side: float, px: int) -> np.ndarray:
    """A white face of side ``face_side`` (m) drawn in ``px`` pixels with the marker centred on it."""
    marker_px = round(px * face.side / face_side)
    tex = np.full((px, px), 255, np.uint8)
    marker = cv2.aruco.generateImageMarker(aruco_dictionary(dictionary), marker_id, marker_px, borderBits=1)
    off = (px - marker_px) // 2
    tex[off : off + marker_px, off : off + marker_px] = marker
    return tex


def render(
    camera: CameraModel,
    blocks: Sequence[SyntheticBlock],
    layout: MarkerLayout,
    dictionary: str = "DICT_4X4_50",
    supersample: int = 4,
    background: int = 110,
    noise_sigma: float = 0.0,
    seed: int = 0,
    occluders: Sequence[tuple[tuple[int, int], int]] = (),
) -> np.ndarray:
    """Grey image (height x width uint8) of ``blocks`` seen by ``camera``.

    ``occluders`` are dark discs ((u, v) centre px, radius px) painted last, standing for the arm.
    """
    intr = camera.intrinsics
    F = supersample
    canvas = np.full((intr.height * F, intr.width * F), background, np.uint8)
    faces: list[tuple[float, np.ndarray, np.ndarray]] = []
    for block in blocks:
        R = block.rotation()
        t = np.asarray(block.position, dtype=float)
        for face in layout.faces(block.size, block.height):
            face_side = block.size if face.name == "top" else min(block.size, block.height)
            h = face_side / 2.0
            quad = np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])
            world = (quad @ face.R.T + face.t) @ R.T + t
            normal = R @ face.R[:, 2]
            centre = R @ face.t + t
            if float(normal @ (camera.center - centre)) <= 0.0:
                continue  # back face
            depth = float(np.linalg.norm(centre - camera.center))
            faces.append((depth, world, _face_texture(dictionary, block.marker_id, face, face_side, 200)))
    faces.sort(key=lambda f: -f[0])
    for _, world, tex in faces:
        px = camera.project(world) * F + (F - 1) / 2.0
        n = tex.shape[0]
        src = np.array([[-0.5, -0.5], [n - 0.5, -0.5], [n - 0.5, n - 0.5], [-0.5, n - 0.5]], np.float32)
        H = cv2.getPerspectiveTransform(src, px.astype(np.float32))
        size = (canvas.shape[1], canvas.shape[0])
        warped = cv2.warpPerspective(tex, H, size, flags=cv2.INTER_LINEAR, borderValue=0)
        mask = cv2.warpPerspective(np.full_like(tex, 255), H, size, flags=cv2.INTER_NEAREST, borderValue=0)
        canvas[mask > 0] = warped[mask > 0]
    for (u, v), radius in occluders:
        cv2.circle(canvas, (u * F + (F - 1) // 2, v * F + (F - 1) // 2), radius * F, 30, -1)
    image = cv2.resize(canvas, (intr.width, intr.height), interpolation=cv2.INTER_AREA)
    if noise_sigma > 0.0:
        rng = np.random.default_rng(seed)
        noisy = image.astype(float) + rng.normal(0.0, noise_sigma, image.shape)
        image = np.clip(np.round(noisy), 0, 255).astype(np.uint8)
    return image
