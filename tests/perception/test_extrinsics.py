"""Camera extrinsics from the marker board (``dlgp_perception.extrinsics``) on MuJoCo renders."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from dlgp_interfaces.camera import CameraConfig, camera_from_problem, override_camera
from dlgp_interfaces.marker_board import default_board
from dlgp_interfaces.problem import Problem, resolve_problem
from dlgp_perception.camera_model import CameraPose
from dlgp_perception.extrinsics import BoardExtrinsics, ExtrinsicsError
from dlgp_perception.scene import camera_of_config
from dlgp_planner.generators import generate
from dlgp_sim.scene_builder import SceneConfig
from dlgp_sim.simulation import SimConfig, Simulation


def _render(problem: Problem, camera: CameraConfig | None = None) -> tuple[np.ndarray, CameraConfig]:
    sim = Simulation(problem, camera, SimConfig(scene=SceneConfig(marker_board=True)))
    grey = cv2.cvtColor(sim.render(), cv2.COLOR_RGB2GRAY)
    used = sim.camera
    sim.close()
    return grey, used


def _errors(pose: CameraPose, truth: CameraPose) -> tuple[float, float]:
    moved = float(np.linalg.norm(pose.t_world_cam - truth.t_world_cam))
    cos = np.clip((np.trace(pose.R_world_cam.T @ truth.R_world_cam) - 1.0) / 2.0, -1.0, 1.0)
    return moved, float(np.degrees(np.arccos(cos)))


@pytest.mark.parametrize(
    ("problem", "move"),
    [
        (resolve_problem("fig3"), None),
        (generate("tower_tool", 8, seed=1), None),
        # The real camera 4 cm off and looking elsewhere: the board (laid out for the problem's camera)
        # still gives the pose the camera really has.
        (generate("op", 6, seed=0), {"position": [0.54, 0.03, 1.15], "lookat": [0.52, -0.02, 0.0]}),
    ],
)
def test_pose_from_the_board_within_2_mm_and_0_05_deg(
    problem: Problem, move: dict[str, object] | None
) -> None:
    nominal = camera_from_problem(problem)
    camera = override_camera(nominal, move) if move else None
    grey, used = _render(problem, camera)
    truth = camera_of_config(used)
    fit = BoardExtrinsics(default_board(nominal)).solve(grey, truth.intrinsics)
    moved, turned = _errors(fit.pose, truth.pose)
    assert len(fit.markers) >= 3 and fit.rms_px < 0.5
    assert moved < 2e-3 and turned < 0.05, (moved, turned)
    # The logged parameter value is the same pose.
    again = CameraPose.from_xyz_quat(fit.as_parameter())
    assert _errors(again, fit.pose)[0] < 1e-9 and _errors(again, fit.pose)[1] < 1e-6


def test_too_little_of_the_board_is_an_error_not_a_pose() -> None:
    problem = resolve_problem("fig3")
    nominal = camera_from_problem(problem)
    grey, used = _render(problem)
    intrinsics = camera_of_config(used).intrinsics
    extrinsics = BoardExtrinsics(default_board(nominal))
    with pytest.raises(ExtrinsicsError, match="needed"):
        extrinsics.solve(np.full_like(grey, 128), intrinsics)
    one_row = grey.copy()
    one_row[grey.shape[0] // 2 :] = 120  # only the upper row of markers left: all on one line
    with pytest.raises(ExtrinsicsError, match="along a line"):
        extrinsics.solve(one_row, intrinsics)
