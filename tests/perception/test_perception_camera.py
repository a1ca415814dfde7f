"""Camera model: intrinsics from CameraInfo / fovy, extrinsics, rays and projection agree."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_interfaces.camera import camera_from_problem
from dlgp_interfaces.problem import resolve_problem
from dlgp_perception.camera_model import CameraIntrinsics, CameraModel, CameraModelError, CameraPose
from dlgp_perception.scene import problem_camera
from support.perception_scenes import oblique_camera, top_down_camera


def test_fovy_intrinsics_match_the_simulators_camera_info() -> None:
    cfg = camera_from_problem(resolve_problem("fig3"))
    ours = CameraIntrinsics.from_fovy(cfg.fovy_deg, cfg.width, cfg.height)
    assert np.allclose(ours.K, cfg.k_matrix())
    cam = problem_camera(resolve_problem("fig3"))
    pts = np.array([[0.4, 0.2, 0.0], [0.7, -0.5, 0.1], [0.2, 0.55, 0.05]])
    assert np.allclose(cam.project(pts), cfg.project(pts), atol=1e-9)


@pytest.mark.parametrize("camera", [top_down_camera(), oblique_camera()])
def test_plane_intersection_inverts_projection(camera: CameraModel) -> None:
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(0.2, 0.8, 20), rng.uniform(-0.4, 0.4, 20), np.full(20, 0.07)])
    px = camera.project(pts)
    back = camera.intersect_plane_z(px, 0.07)
    assert np.abs(back - pts).max() < 1e-9


def test_distortion_is_undone_by_rays() -> None:
    pose = CameraPose.look_at((0.5, 0.0, 1.0), (0.5, 0.0, 0.0), (1, 0, 0))
    k = [600.0, 0.0, 319.5, 0.0, 600.0, 239.5, 0.0, 0.0, 1.0]
    cam = CameraModel(CameraIntrinsics.from_camera_info(k, [-0.2, 0.05, 0.001, -0.001, 0.0], 640, 480), pose)
    pts = np.array([[0.2, 0.3, 0.0], [0.8, -0.35, 0.0], [0.5, 0.0, 0.0]])
    assert np.abs(cam.intersect_plane_z(cam.project(pts), 0.0) - pts).max() < 1e-6


def test_quaternion_and_mujoco_extrinsics() -> None:
    # Optical frame looking straight down, image up = world +x: x_cam = -y_world, y_cam = -x_world.
    R = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    ref = CameraPose.look_at((0.5, 0.0, 1.2), (0.5, 0.0, 0.0), (1, 0, 0))
    assert np.allclose(ref.R_world_cam, R)
    # The same rotation as a quaternion (x y z w) and as a MuJoCo camera (looks along its -z, y up).
    q = np.array([math.sqrt(0.5), -math.sqrt(0.5), 0.0, 0.0])
    assert np.allclose(CameraPose.from_xyz_quat([0.5, 0.0, 1.2, *q]).R_world_cam, R)
    mj = R @ np.diag([1.0, -1.0, -1.0])
    assert np.allclose(CameraPose.from_mujoco([0.5, 0.0, 1.2], mj.reshape(-1)).R_world_cam, R)


@pytest.mark.parametrize(
    "k",
    [
        [600.0, 0.0, 320.0, 0.0, 600.0, 240.0, 0.0, 0.0],  # 8 values
        [0.0] * 9,  # all zeros, as an uncalibrated CameraInfo
        [600.0, 0.0, 320.0, 0.0, math.nan, 240.0, 0.0, 0.0, 1.0],
    ],
)
def test_bad_camera_info_is_rejected(k: list[float]) -> None:
    with pytest.raises(CameraModelError):
        CameraIntrinsics.from_camera_info(k, [], 640, 480)


def test_bad_extrinsics_are_rejected() -> None:
    with pytest.raises(CameraModelError):
        CameraPose.from_xyz_quat([0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(CameraModelError):
        CameraPose(np.diag([1.0, 1.0, 2.0]), np.zeros(3))
