"""The scene of every family builds, starts where the problem file says and rests still."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from dlgp_description.panda import ARM_JOINTS, TAU_MAX
from dlgp_interfaces.camera import camera_from_problem, default_camera, override_camera
from dlgp_interfaces.problem import Problem, initial_block_pose
from dlgp_sim.gripper import GRIPPER, MAX_OPENING
from dlgp_sim.hook import HOLDER_BODY
from dlgp_sim.scene_builder import SceneConfig, build_scene
from dlgp_sim.scene_index import SceneIndex, free_pose
from dlgp_sim.simulation import Simulation
from support.problems import problem_of


def test_scene_builds_for_every_family(any_problem: Problem) -> None:
    model = build_scene(any_problem)
    index = SceneIndex.of(model, any_problem)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and model.opt.impratio >= 10
    assert model.opt.timestep == pytest.approx(0.001)
    assert set(index.blocks) == set(any_problem.block_names)
    assert (index.tool is not None) == (any_problem.tool is not None)
    for joint, limit in zip(ARM_JOINTS, TAU_MAX, strict=True):
        actuator = model.actuator(joint)
        assert actuator.ctrlrange.tolist() == [-limit, limit] and actuator.gainprm[0] == 1.0
    gripper = model.actuator(GRIPPER)
    assert gripper.trntype == mujoco.mjtTrn.mjTRN_TENDON and gripper.ctrlrange.tolist() == [0.0, MAX_OPENING]
    data = mujoco.MjData(model)
    for spec in any_problem.blocks:
        pos, quat = free_pose(data, index.blocks[spec.name])
        expected, yaw = initial_block_pose(any_problem, spec.name)
        assert np.allclose(pos, expected)
        assert np.allclose(quat, [math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)])
        geom = model.geom(spec.name)
        assert np.allclose(geom.size, [spec.size / 2, spec.size / 2, spec.height / 2])


def test_stacked_block_sits_on_its_support() -> None:
    problem = problem_of("tower")
    b, a = problem.block("B"), problem.block("A")
    (x, y, z), yaw = initial_block_pose(problem, b.name)
    assert a.pose is not None and (x, y, yaw) == a.pose
    assert z == pytest.approx(a.height + b.height / 2)


def test_tool_rests_in_its_holder() -> None:
    problem = problem_of("tower_tool")
    assert problem.tool is not None
    model = build_scene(problem)
    index = SceneIndex.of(model, problem)
    assert index.tool is not None
    pos, _ = free_pose(mujoco.MjData(model), index.tool)
    assert np.allclose(pos[:2], problem.tool.holder[:2])
    assert model.body(HOLDER_BODY).weldid == 0, "the holder is fixed to the table"


@pytest.mark.parametrize("family", ["op", "tower", "tower_tool"])
def test_objects_rest_still(family: str) -> None:
    """One second without commands: the arm holds, blocks and tool only settle (no initial overlaps)."""
    sim = Simulation(problem_of(family))
    start = {name: sim.body_pose(name)[0] for name in sim.index.free_bodies()}
    q0 = sim.joint_state()[1]
    sim.step(1000)
    assert np.abs(sim.joint_state()[1] - q0).max() < 1e-4
    for name, pos in start.items():
        moved = np.linalg.norm(sim.body_pose(name)[0] - pos)
        assert moved < 1e-3, f"{name} moved {moved * 1000:.2f} mm"


def test_default_camera_sees_the_whole_workspace(any_problem: Problem) -> None:
    camera = camera_from_problem(any_problem)
    assert (camera.width, camera.height) == (640, 480)
    corners = np.array(
        [[x, y, 0.0] for x in any_problem.workspace_x for y in any_problem.workspace_y], dtype=float
    )
    pixels = camera.project(corners)
    assert np.all(pixels >= 0.0) and np.all(pixels[:, 0] <= 639) and np.all(pixels[:, 1] <= 479)
    # far edge of the table at the top of the image, robot (origin) below the workspace
    near, far = camera.project(np.array([[0.15, 0.0, 0.0], [0.85, 0.0, 0.0]]))
    assert far[1] < near[1]


def test_camera_intrinsics_and_overrides() -> None:
    problem = problem_of("fig3")
    camera = override_camera(default_camera(problem), {"fovy_deg": 60.0, "width": 320, "height": 240})
    k = camera.k_matrix()
    assert k[1, 1] == pytest.approx(120.0 / math.tan(math.radians(30.0)))
    assert k[0, 0] == k[1, 1] and (k[0, 2], k[1, 2]) == (159.5, 119.5)
    assert camera.p_matrix().shape == (3, 4)
    rot = camera.optical_rotation()
    assert np.allclose(rot.T @ rot, np.eye(3)) and np.linalg.det(rot) == pytest.approx(1.0)
    with pytest.raises(ValueError):
        override_camera(camera, {"zoom": 2})
    with pytest.raises(ValueError):
        override_camera(camera, {"position": [0.5, 0.0, 0.0], "lookat": [0.5, 0.0, 0.0]})
    model = build_scene(problem, camera)
    assert model.cam_fovy[0] == pytest.approx(60.0)


def test_clashing_names_are_rejected() -> None:
    problem = problem_of("op")
    bad = Problem(
        **{
            **problem.__dict__,
            "blocks": (problem.blocks[0].__class__("table", 1, 0.05, 0.05, (0.5, 0.0, 0.0)),),
        }
    )
    with pytest.raises(ValueError, match="clashes"):
        build_scene(bad, config=SceneConfig())
