"""The controller's model (Pinocchio on the same URDF) agrees with the simulated robot (MuJoCo)."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from dlgp_description.panda import ARM_JOINTS, ARM_LOWER, ARM_UPPER, ARMATURE, JOINT_NAMES, panda_urdf_path
from dlgp_interfaces.problem import resolve_problem
from dlgp_sim.panda_model import panda_spec, panda_urdf_for_mujoco
from dlgp_sim.scene_builder import build_scene

TOLERANCE = 1e-9
"""Relative error allowed (the issue asks <= 1 %; both compute the same rigid-body model exactly)."""


def test_urdf_is_the_installed_example_robot_data_panda() -> None:
    path = panda_urdf_path()
    assert path.is_file() and path.name == "panda.urdf"
    assert "example-robot-data" in str(path)
    text = panda_urdf_for_mujoco()
    assert "package://" not in text and ".dae" not in text and 'fusestatic="false"' in text


def test_static_frames_stay_separate_bodies() -> None:
    model = panda_spec().compile()
    for body in ("panda_link7", "panda_link8", "panda_hand", "panda_hand_tcp"):
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body) >= 0
    assert [model.joint(i).name for i in range(model.njnt)] == list(JOINT_NAMES)


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-12))


@pytest.fixture(scope="module")
def models() -> tuple[pin.Model, mujoco.MjModel]:
    robot = pin.buildModelFromUrdf(str(panda_urdf_path()))
    robot.armature[:] = ARMATURE
    return robot, build_scene(resolve_problem("fig3"))


def test_pinocchio_and_mujoco_agree_on_mass_matrix_gravity_and_coriolis(
    models: tuple[pin.Model, mujoco.MjModel],
) -> None:
    robot, model = models
    assert [robot.names[i] for i in range(1, robot.njoints)] == list(JOINT_NAMES)
    pdata = robot.createData()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(4)
    n = len(JOINT_NAMES)
    worst = {"M": 0.0, "g": 0.0, "Cv": 0.0}
    for _ in range(25):
        q = rng.uniform(robot.lowerPositionLimit, robot.upperPositionLimit)
        v = rng.uniform(-1.5, 1.5, n)
        data.qpos[:n], data.qvel[:n] = q, 0.0
        mujoco.mj_forward(model, data)
        gravity_mj = data.qfrc_bias[:n].copy()
        data.qvel[:n] = v
        mujoco.mj_forward(model, data)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)
        mass_pin = pin.crba(robot, pdata, q)
        mass_pin = np.triu(mass_pin) + np.triu(mass_pin, 1).T
        gravity_pin = pin.computeGeneralizedGravity(robot, pdata, q)
        coriolis_pin = pin.computeCoriolisMatrix(robot, pdata, q, v) @ v
        worst["M"] = max(worst["M"], _relative(full[:n, :n], mass_pin))
        worst["g"] = max(worst["g"], _relative(gravity_mj, gravity_pin))
        worst["Cv"] = max(worst["Cv"], _relative(data.qfrc_bias[:n] - gravity_mj, coriolis_pin))
        assert np.all(full[:n, n:] == 0.0), "robot dofs must not couple to the free bodies"
    print(f"worst relative error over 25 configurations: {worst}")  # shown by pytest -s
    assert max(worst.values()) <= TOLERANCE, worst


def test_armature_is_on_the_mass_matrix_diagonal(models: tuple[pin.Model, mujoco.MjModel]) -> None:
    """Without armature the two would disagree: the test above sees it."""
    robot, model = models
    bare = pin.buildModelFromUrdf(str(panda_urdf_path()))
    q = (robot.lowerPositionLimit + robot.upperPositionLimit) / 2.0
    delta = np.diag(pin.crba(robot, robot.createData(), q) - pin.crba(bare, bare.createData(), q))
    assert np.allclose(delta, ARMATURE)
    assert np.allclose(model.dof_armature[: len(ARM_JOINTS)], ARMATURE[: len(ARM_JOINTS)])


def test_the_arm_limits_are_the_urdfs(models: tuple[pin.Model, mujoco.MjModel]) -> None:
    robot, model = models
    np.testing.assert_allclose(robot.lowerPositionLimit[:7], ARM_LOWER, atol=1e-4)
    np.testing.assert_allclose(robot.upperPositionLimit[:7], ARM_UPPER, atol=1e-4)
    np.testing.assert_allclose(model.jnt_range[:7, 0], ARM_LOWER, atol=1e-4)
    np.testing.assert_allclose(model.jnt_range[:7, 1], ARM_UPPER, atol=1e-4)
