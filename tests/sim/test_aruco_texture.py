"""Markers render so that OpenCV decodes the right ids, upright on the sides, aligned on top."""

from __future__ import annotations

import math

import cv2
import mujoco
import numpy as np
import pytest
from dlgp_bench.sim.example_problems import single_block
from dlgp_interfaces.camera import camera_from_problem
from dlgp_interfaces.markers import dictionary_size, tool_marker_id
from dlgp_sim.aruco_texture import aruco_dictionary, block_cube_texture, marker_image
from dlgp_sim.scene_builder import build_scene_spec
from support.problems import problem_of


def detect(image: np.ndarray, dictionary: str = "DICT_4X4_50") -> dict[int, np.ndarray]:
    detector = cv2.aruco.ArucoDetector(aruco_dictionary(dictionary), cv2.aruco.DetectorParameters())
    corners, ids, _ = detector.detectMarkers(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY))
    if ids is None:
        return {}
    return {int(i): c.reshape(4, 2) for i, c in zip(ids.ravel(), corners, strict=True)}


def test_marker_image_is_the_dictionary_marker() -> None:
    image = marker_image("DICT_4X4_50", 17, 120, 120)
    padded = np.pad(image, 20, constant_values=255)
    found = detect(np.repeat(padded[:, :, None], 3, axis=2))
    assert list(found) == [17]
    with pytest.raises(ValueError):
        marker_image("DICT_4X4_50", 50, 60, 60)
    assert dictionary_size("DICT_4X4_50") == 50


def test_dictionary_sizes_are_opencvs() -> None:
    """The contract's table of dictionary sizes (no OpenCV in dlgp_interfaces) agrees with OpenCV's."""
    names = [n for n in dir(cv2.aruco) if n.startswith("DICT_") and isinstance(getattr(cv2.aruco, n), int)]
    assert len(names) >= 20
    for name in names:
        assert dictionary_size(name) == aruco_dictionary(name).bytesList.shape[0], name
    with pytest.raises(ValueError):
        dictionary_size("DICT_3X3_50")


def test_cube_texture_layout() -> None:
    data = block_cube_texture("DICT_4X4_50", 3, 0.05, 0.03, cell=64)
    assert data.shape == (6 * 64, 64, 3) and data.dtype == np.uint8
    bottom = data[5 * 64 :]
    assert bottom.min() == bottom.max(), "the bottom face is blank"


@pytest.mark.parametrize(("size", "height"), [(0.05, 0.03), (0.05, 0.08), (0.03, 0.03)])
def test_every_face_decodes_upright_and_square(size: float, height: float) -> None:
    yaw = 0.4
    problem = single_block(size, height, (0.6, 0.3, yaw), marker_id=9)
    spec = build_scene_spec(problem)
    centre = np.array([0.6, 0.3, height / 2.0])
    rot = np.array(
        [[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0], [0.0, 0.0, 1.0]]
    )
    bx, by, bz = rot[:, 0], rot[:, 1], rot[:, 2]
    distance = 4.0 * max(size, height)
    views = {"top": (bz, bx, by)}
    for name, out in (("+x", bx), ("-x", -bx), ("+y", by), ("-y", -by)):
        views[name] = (out, np.cross(bz, out), bz)  # image right = z x out, image up = block z
    for name, (out, right, up) in views.items():
        camera = spec.worldbody.add_camera(name=f"view{name}", pos=list(centre + distance * out), fovy=40.0)
        camera.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
        camera.alt.xyaxes = [*right, *up]
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with mujoco.Renderer(model, 480, 640) as renderer:
        for name in views:
            renderer.update_scene(data, camera=f"view{name}")
            found = detect(renderer.render())
            assert list(found) == [9], f"face {name}: decoded {list(found)}"
            c = found[9]
            x_axis, y_axis = c[1] - c[0], c[0] - c[3]  # image coordinates, y down
            assert abs(math.degrees(math.atan2(-x_axis[1], x_axis[0]))) < 5.0, (
                f"face {name}: marker x not right"
            )
            assert abs(math.degrees(math.atan2(y_axis[0], -y_axis[1]))) < 5.0, (
                f"face {name}: marker not upright"
            )
            assert np.linalg.norm(x_axis) / np.linalg.norm(y_axis) == pytest.approx(1.0, abs=0.1), name


@pytest.mark.parametrize("family", ["op", "tower", "tower_tool", "fig3"])
def test_default_camera_decodes_every_uncovered_top_marker(family: str) -> None:
    problem = problem_of(family)
    spec = build_scene_spec(problem)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    camera = camera_from_problem(problem)
    with mujoco.Renderer(model, camera.height, camera.width) as renderer:
        renderer.update_scene(data, camera="camera")
        found = detect(renderer.render(), problem.marker_dict)
    covered = {spec_.on for spec_ in problem.blocks if spec_.on is not None}
    expected = {b.marker_id for b in problem.blocks if b.name not in covered}
    if problem.tool is not None:
        expected.add(tool_marker_id(problem))
    assert set(found) == expected
    # the decoded marker centres are where the camera model projects the top-face centres
    for block in problem.blocks:
        if block.marker_id not in found:
            continue
        body = model.body(block.name).id
        top = data.xpos[body] + data.xmat[body].reshape(3, 3) @ np.array([0.0, 0.0, block.height / 2.0])
        projected = camera.project(top[None, :])[0]
        error = float(np.linalg.norm(found[block.marker_id].mean(axis=0) - projected))
        print(f"{family} {block.name}: decoded marker centre {error:.3f} px from its projection")  # pytest -s
        assert error < 0.6, block.name
