"""The extrinsics board printed on the table (``dlgp_interfaces.marker_board``, ``SceneConfig.marker_board``)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from dlgp_interfaces.camera import camera_from_problem, override_camera
from dlgp_interfaces.marker_board import BOARD_DICTIONARY, GRID_U, GRID_V, default_board
from dlgp_planner.generators import generate
from dlgp_sim.scene_builder import SceneConfig
from dlgp_sim.simulation import SimConfig, Simulation
from support.problems import problem_of

BOARD = SimConfig(scene=SceneConfig(marker_board=True))


def _detect(grey: np.ndarray, dictionary: str) -> dict[int, np.ndarray]:
    detector = cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary)), cv2.aruco.DetectorParameters()
    )
    corners, ids, _ = detector.detectMarkers(grey)
    return {} if ids is None else {int(i): c.reshape(4, 2) for c, i in zip(corners, ids.ravel(), strict=True)}


def test_default_board_is_where_the_camera_sees_its_grid() -> None:
    problem = problem_of("fig3")
    camera = camera_from_problem(problem)
    board = default_board(camera)
    assert len(board.markers) == len(GRID_U) * len(GRID_V)
    centres = camera.project(np.array([[m.x, m.y, board.z] for m in board.markers]))
    expected = [(u * camera.width, v * camera.height) for v in GRID_V for u in GRID_U]
    np.testing.assert_allclose(centres, expected, atol=1.5)  # centres rounded to 1 mm
    c = board.corners(board.markers[0])
    assert np.allclose(np.linalg.norm(c - np.roll(c, -1, axis=0), axis=1), board.size)


@pytest.mark.parametrize("name", ["fig3", "tower_tool"])
def test_board_markers_render_where_the_board_says(name: str) -> None:
    problem = problem_of(name)
    sim = Simulation(problem, config=BOARD)
    grey = cv2.cvtColor(sim.render(), cv2.COLOR_RGB2GRAY)
    seen = _detect(grey, BOARD_DICTIONARY)
    board = default_board(camera_from_problem(problem))
    assert len(seen) >= 4, sorted(seen)  # the arm at home and blocks may hide some
    for marker_id, corners in seen.items():
        truth = sim.camera.project(board.corners(board.by_id()[marker_id]))
        assert np.abs(corners - truth).max() < 1.0, marker_id
    # The blocks' 4x4 markers are found exactly as without the board, and no board marker is taken
    # for one (nor the reverse).
    plain = Simulation(problem)
    blocks = _detect(cv2.cvtColor(plain.render(), cv2.COLOR_RGB2GRAY), problem.marker_dict)
    assert sorted(_detect(grey, problem.marker_dict)) == sorted(blocks)
    sim.close()
    plain.close()


def test_board_stays_put_when_the_camera_moves_and_nothing_collides_with_it() -> None:
    problem = generate("op", 6, 0)
    moved = override_camera(camera_from_problem(problem), {"position": [0.55, 0.05, 1.1]})
    a, b = Simulation(problem, config=BOARD), Simulation(problem, moved, BOARD)
    for name in ("board_0", "board_5"):
        assert np.array_equal(a.model.geom(name).pos, b.model.geom(name).pos)
        assert a.model.geom(name).contype[0] == 0 and a.model.geom(name).conaffinity[0] == 0
    board = default_board(camera_from_problem(problem))
    m = board.markers[0]
    a.teleport(problem.blocks[0].name, (m.x, m.y, 0.2), (1.0, 0.0, 0.0, 0.0))
    a.step(1500)
    z = a.body_pose(problem.blocks[0].name)[0][2]
    assert z == pytest.approx(problem.blocks[0].height / 2.0, abs=1e-3)  # on the table, not on the plate
    a.close()
    b.close()
