"""The one camera override of sim_node and perception_node: the problem's camera, then the keywords given."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from dlgp_interfaces.camera import CameraConfig, camera_from_problem, default_camera, replace_camera
from support.problems import problem_of


def test_no_keyword_is_the_problems_camera_and_none_changes_nothing() -> None:
    problem = problem_of("fig3")
    base = camera_from_problem(problem)
    assert base == default_camera(problem)  # fig3 has no "camera" object
    given_none = camera_from_problem(
        problem, position=None, lookat=None, fovy_deg=None, width=None, height=None
    )
    assert given_none == base


def test_each_keyword_replaces_its_field_only() -> None:
    problem = problem_of("tower")
    base = camera_from_problem(problem)
    cases: dict[str, object] = {
        "position": (0.6, 0.1, 1.3),
        "lookat": (0.45, -0.05, 0.02),
        "fovy_deg": 60.0,
        "width": 320,
        "height": 200,
    }
    for field, value in cases.items():
        moved = camera_from_problem(problem, **{field: value})  # type: ignore[arg-type]
        assert getattr(moved, field) == value
        assert dataclasses.replace(moved, **{field: getattr(base, field)}) == base, field


def test_keywords_apply_over_the_problems_camera_object() -> None:
    problem = problem_of("fig3")
    problem.extra["camera"] = {"position": [0.5, 0.2, 1.0], "fovy_deg": 50.0}
    camera = camera_from_problem(problem, lookat=[0.5, 0.0, 0.0], fovy_deg=40.0)
    assert camera.position == (0.5, 0.2, 1.0)  # the document's
    assert camera.lookat == (0.5, 0.0, 0.0) and camera.fovy_deg == 40.0  # the keywords'
    # the pose follows: the optical axis points from the position to the look-at point
    axis = camera.optical_rotation()[:, 2]
    expected = np.subtract(camera.lookat, camera.position)
    assert np.allclose(axis, expected / np.linalg.norm(expected))
    # and the intrinsics the new field of view
    assert camera.fy() == pytest.approx(240.0 / math.tan(math.radians(20.0)))


def test_a_bad_override_is_a_value_error() -> None:
    base = CameraConfig((0.5, 0.0, 1.0), (0.5, 0.0, 0.0))
    with pytest.raises(ValueError, match="3 numbers"):
        replace_camera(base, position=[0.5, 0.0])
    with pytest.raises(ValueError, match="differ"):
        replace_camera(base, lookat=[0.5, 0.0, 1.0])
    with pytest.raises(ValueError, match="fovy"):
        replace_camera(base, fovy_deg=0.5)
    with pytest.raises(ValueError, match="8x8"):
        replace_camera(base, width=4)
