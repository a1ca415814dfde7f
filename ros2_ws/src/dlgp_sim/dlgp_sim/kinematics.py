"""Kinematics of the simulated Panda on the MuJoCo model: TCP pose and a top-down inverse kinematics.

World frame, m and rad. The TCP frame (site ``tcp``) has z along the approach direction and y along
the fingers' closing direction; "top-down with yaw" means TCP z = world -z and TCP x = (cos yaw,
sin yaw, 0), which is the TCP's attitude at :data:`~dlgp_description.panda.HOME_Q` for yaw 0.
"""

from __future__ import annotations

import mujoco
import numpy as np
from dlgp_description.panda import HOME_Q
from dlgp_interfaces.transforms import top_down_hand
from numpy.typing import ArrayLike, NDArray

from dlgp_sim.scene_index import SceneIndex


def tcp_pose(
    model: mujoco.MjModel, data: mujoco.MjData, index: SceneIndex
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """TCP position (3,) and rotation (3x3) in the world for ``data.qpos`` (runs ``mj_kinematics``)."""
    mujoco.mj_kinematics(model, data)
    return data.site_xpos[index.tcp_site].copy(), data.site_xmat[index.tcp_site].reshape(3, 3).copy()


def solve_top_down_ik(
    model: mujoco.MjModel,
    index: SceneIndex,
    position: ArrayLike,
    yaw: float,
    seed: ArrayLike = HOME_Q,
    iterations: int = 300,
    tolerance: float = 1e-5,
) -> NDArray[np.float64]:
    """Arm joint values (7,) putting the TCP at ``position`` pointing down with ``yaw``.

    Damped least squares on position and orientation error, joints kept inside their limits; raises
    ValueError if the residual stays above 1 mm / 0.01 rad (target out of reach).
    """
    data = mujoco.MjData(model)
    q = np.array(seed, dtype=float)
    target_p = np.asarray(position, dtype=float)
    target_r = top_down_hand(yaw)
    lower = model.jnt_range[[model.dof_jntid[d] for d in index.arm_dof], 0]
    upper = model.jnt_range[[model.dof_jntid[d] for d in index.arm_dof], 1]
    jacp = np.zeros((3, model.nv))
    jacr = np.zeros((3, model.nv))
    err = np.zeros(6)
    for _ in range(iterations):
        data.qpos[index.arm_qpos] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        p = data.site_xpos[index.tcp_site]
        r = data.site_xmat[index.tcp_site].reshape(3, 3)
        err[:3] = target_p - p
        r_err = target_r @ r.T
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, r_err.ravel())
        mujoco.mju_quat2Vel(err[3:], quat, 1.0)
        if np.linalg.norm(err[:3]) < tolerance and np.linalg.norm(err[3:]) < 10 * tolerance:
            break
        mujoco.mj_jacSite(model, data, jacp, jacr, index.tcp_site)
        jac = np.vstack([jacp[:, index.arm_dof], jacr[:, index.arm_dof]])
        step = jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(6), err)
        q = np.clip(q + step, lower, upper)
    if np.linalg.norm(err[:3]) > 1e-3 or np.linalg.norm(err[3:]) > 1e-2:
        raise ValueError(f"no top-down IK solution at {target_p.tolist()} yaw {yaw:.3f}")
    return q
