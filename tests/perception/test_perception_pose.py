"""Pose of markers and blocks: IPPE's flip handled, flat-block fits accurate against known poses."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_perception.camera_model import CameraModel
from dlgp_perception.detector import MarkerDetection
from dlgp_perception.fusion import FaceCorners, FlatPose, FrameAverager, fit_flat_block
from dlgp_perception.pose_estimation import TOP_MAX_TILT, ippe_solutions, observe_marker
from support.perception_scenes import LAYOUT, oblique_camera, top_down_camera, yaw_error
from support.synthetic_images import SyntheticBlock


def _noisy_top_corners(
    camera: CameraModel, block: SyntheticBlock, rng: np.random.Generator, sigma: float
) -> np.ndarray:
    top = LAYOUT.faces(block.size, block.height)[0]
    truth = camera.project(top.corners_block() @ block.rotation().T + np.array(block.position))
    return truth + rng.normal(0.0, sigma, truth.shape)


def _random_block(rng: np.random.Generator, height: float = 0.05) -> SyntheticBlock:
    xy = (rng.uniform(0.25, 0.75), rng.uniform(-0.45, 0.45))
    return SyntheticBlock(0, 0.05, height, (xy[0], xy[1], height / 2.0), rng.uniform(-math.pi, math.pi))


@pytest.mark.parametrize("camera", [top_down_camera(), oblique_camera()], ids=["top-down", "oblique"])
def test_ippe_flip_is_resolved_by_the_upward_normal(camera: CameraModel) -> None:
    rng = np.random.default_rng(7)
    side = LAYOUT.top_side(0.05)
    flipped_first = 0
    for _ in range(300):
        corners = _noisy_top_corners(camera, _random_block(rng), rng, 0.1)
        solutions = ippe_solutions(corners, side, camera)
        assert len(solutions) == 2
        first_normal = camera.pose.R_world_cam @ solutions[0].R_cam_marker[:, 2]
        flipped_first += first_normal[2] < math.cos(math.radians(10.0))
        obs = observe_marker(MarkerDetection(0, corners), side, camera, "top")
        assert obs is not None and obs.kind == "top"
        assert math.acos(min(1.0, obs.normal[2])) <= TOP_MAX_TILT
    # IPPE's own order puts the mirrored pose first often: the choice above is what makes it right.
    assert flipped_first >= 3  # measured: 58 (top-down) and 8 (oblique) of 300


def test_a_side_marker_is_not_a_top_marker_from_above() -> None:
    camera = top_down_camera()
    block = SyntheticBlock(0, 0.05, 0.05, (0.5, 0.45, 0.025), 0.0)  # -y face toward the camera
    face = next(f for f in LAYOUT.faces(0.05, 0.05) if f.name == "-y")
    corners = camera.project(face.corners_block() @ block.rotation().T + np.array(block.position))
    det = MarkerDetection(0, corners)
    assert observe_marker(det, face.side, camera, "top") is None
    side = observe_marker(det, face.side, camera, "side")
    assert side is not None and np.allclose(side.normal, [0.0, -1.0, 0.0], atol=0.02)


@pytest.mark.parametrize("camera", [top_down_camera(), oblique_camera()], ids=["top-down", "oblique"])
def test_flat_fit_at_the_known_height_beats_the_free_fit(camera: CameraModel) -> None:
    """With 0.1 px corner noise the known top plane cuts the error along the viewing ray."""
    rng = np.random.default_rng(11)
    top = LAYOUT.faces(0.05, 0.05)[0]
    fixed_err, free_err, yaw_err = [], [], []
    for _ in range(100):
        block = _random_block(rng)
        corners = _noisy_top_corners(camera, block, rng, 0.1)
        faces = [FaceCorners(top, camera.intrinsics.normalized(corners))]
        truth = np.array(block.position)
        init = FlatPose(truth[0] + 0.01, truth[1] - 0.01, truth[2] + 0.01, block.yaw + 0.1)
        fixed = fit_flat_block(faces, camera, init, fixed_z=truth[2])
        free = fit_flat_block(faces, camera, init)
        fixed_err.append(np.linalg.norm(fixed.pose.as_array()[:3] - truth))
        free_err.append(np.linalg.norm(free.pose.as_array()[:3] - truth))
        yaw_err.append(yaw_error(fixed.pose.yaw, block.yaw))
        assert fixed.rms_px < 0.4 and fixed.faces == 1
    assert np.median(fixed_err) < 0.0005 and np.percentile(fixed_err, 95) < 0.001
    assert np.median(free_err) > 3 * np.median(fixed_err)
    assert math.degrees(float(np.median(yaw_err))) < 0.3


def test_side_and_top_faces_fit_together() -> None:
    camera = oblique_camera()
    block = SyntheticBlock(0, 0.05, 0.06, (0.6, 0.1, 0.03), 0.4)
    R, t = block.rotation(), np.array(block.position)
    faces = [
        FaceCorners(f, camera.intrinsics.normalized(camera.project(f.corners_block() @ R.T + t)))
        for f in LAYOUT.faces(0.05, 0.06)
        if f.name in ("top", "+x")
    ]
    fit = fit_flat_block(faces, camera, FlatPose(0.61, 0.09, 0.05, 0.3))
    assert fit.faces == 2 and fit.rms_px < 1e-3
    assert np.allclose(fit.pose.as_array(), [0.6, 0.1, 0.03, 0.4], atol=1e-6)


def test_frame_average_of_a_still_block_and_restart_on_motion() -> None:
    rng = np.random.default_rng(2)
    avg = FrameAverager(still_m=0.002, still_rad=math.radians(1.5), window=15)
    out = FlatPose(0.0, 0.0, 0.0, 0.0)
    for _ in range(30):
        noisy = FlatPose(
            0.5 + rng.normal(0, 3e-4), 0.1 + rng.normal(0, 3e-4), 0.025, 0.2 + rng.normal(0, 0.003)
        )
        out = avg.add(noisy)
    assert abs(out.x - 0.5) < 2.5e-4 and abs(out.y - 0.1) < 2.5e-4 and abs(out.yaw - 0.2) < 0.002
    moved = avg.add(FlatPose(0.55, 0.1, 0.025, 0.2))
    assert moved.x == 0.55  # a real move is followed at once, not averaged away
