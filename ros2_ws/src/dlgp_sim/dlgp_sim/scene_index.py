"""Ids and addresses in a scene model, and the pose of its free bodies (blocks, tool).

Built once from a model made by :func:`dlgp_sim.scene_builder.build_scene`. Poses are world poses in
m, quaternions in MuJoCo's (w, x, y, z) order. A free body's pose is its free joint's ``qpos``, so it is
exact right after a step or a teleport (``data.xpos`` lags one step behind ``mj_step``).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from dlgp_description.panda import ARM_JOINTS, FINGER_JOINTS
from dlgp_interfaces.problem import Problem
from numpy.typing import NDArray

from dlgp_sim.gripper import GRIPPER
from dlgp_sim.scene_builder import CAMERA, SIDE_CAMERA, TCP_SITE


@dataclass(frozen=True)
class FreeBody:
    """A body on a free joint: its body id, and the addresses of its 7 qpos and 6 qvel entries."""

    name: str
    body_id: int
    qpos_adr: int
    dof_adr: int


@dataclass(frozen=True)
class SceneIndex:
    """Where things are in a scene model (all arrays of int indices into ``MjModel``/``MjData``)."""

    arm_qpos: NDArray[np.intp]
    arm_dof: NDArray[np.intp]
    finger_qpos: NDArray[np.intp]
    finger_dof: NDArray[np.intp]
    arm_actuators: NDArray[np.intp]
    gripper_actuator: int
    tcp_site: int
    camera: int
    side_camera: int
    blocks: dict[str, FreeBody]
    tool: FreeBody | None

    @classmethod
    def of(cls, model: mujoco.MjModel, problem: Problem) -> SceneIndex:
        """Look every name up in ``model`` (KeyError if the model is not the scene of ``problem``)."""
        joints = [model.joint(name) for name in ARM_JOINTS]
        fingers = [model.joint(name) for name in FINGER_JOINTS]
        return cls(
            arm_qpos=np.array([int(j.qposadr[0]) for j in joints], dtype=np.intp),
            arm_dof=np.array([int(j.dofadr[0]) for j in joints], dtype=np.intp),
            finger_qpos=np.array([int(j.qposadr[0]) for j in fingers], dtype=np.intp),
            finger_dof=np.array([int(j.dofadr[0]) for j in fingers], dtype=np.intp),
            arm_actuators=np.array([model.actuator(name).id for name in ARM_JOINTS], dtype=np.intp),
            gripper_actuator=model.actuator(GRIPPER).id,
            tcp_site=model.site(TCP_SITE).id,
            camera=model.camera(CAMERA).id,
            side_camera=model.camera(SIDE_CAMERA).id,
            blocks={name: free_body(model, name) for name in problem.block_names},
            tool=free_body(model, problem.tool.name) if problem.tool is not None else None,
        )

    def free_bodies(self) -> dict[str, FreeBody]:
        """Blocks and tool by name."""
        bodies = dict(self.blocks)
        if self.tool is not None:
            bodies[self.tool.name] = self.tool
        return bodies


def free_body(model: mujoco.MjModel, name: str) -> FreeBody:
    """The free body ``name`` (KeyError if absent, ValueError if it has no free joint)."""
    body = model.body(name)
    if body.jntnum[0] != 1 or model.jnt_type[body.jntadr[0]] != mujoco.mjtJoint.mjJNT_FREE:
        raise ValueError(f"body {name!r} is not a free body")
    joint = int(body.jntadr[0])
    return FreeBody(name, int(body.id), int(model.jnt_qposadr[joint]), int(model.jnt_dofadr[joint]))


def free_pose(data: mujoco.MjData, body: FreeBody) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """World position (3,) and unit quaternion (w, x, y, z) of a free body, from its ``qpos``."""
    q = data.qpos[body.qpos_adr : body.qpos_adr + 7]
    quat = np.array(q[3:7], dtype=float)
    return np.array(q[0:3], dtype=float), quat / np.linalg.norm(quat)


def set_free_pose(
    data: mujoco.MjData, body: FreeBody, position: NDArray[np.float64], quat_wxyz: NDArray[np.float64]
) -> None:
    """Put a free body at a world pose, at rest (its velocity zeroed); the quaternion is normalised."""
    quat = np.asarray(quat_wxyz, dtype=float)
    norm = float(np.linalg.norm(quat))
    if not np.isfinite(norm) or norm < 1e-9:
        raise ValueError(f"quaternion {quat.tolist()} cannot be normalised")
    data.qpos[body.qpos_adr : body.qpos_adr + 3] = position
    data.qpos[body.qpos_adr + 3 : body.qpos_adr + 7] = quat / norm
    data.qvel[body.dof_adr : body.dof_adr + 6] = 0.0
