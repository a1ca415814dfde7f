"""The arm's skeleton from the TCP alone (``dlgp_description.arm_skeleton``) against the robot model: at
TCP positions over the reachable workspace, the shoulder, elbow, wrist and flange it gives are where
the URDF's forward kinematics puts ``panda_link2``, ``panda_link4``, ``panda_link6`` and
``panda_link8`` at the configuration the controller's posture task settles in, and its capsules hold
every collision-mesh vertex of links 1-7 and the hand."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from dlgp_bench.arm_clearance_map import solve_posture_ik
from dlgp_control.panda import PandaModel
from dlgp_description.arm_skeleton import ELBOW_SLACK, Capsule, arm_capsules, arm_joints
from dlgp_description.panda import HOME_Q
from dlgp_sim.panda_model import panda_spec

JOINT_TOLERANCE = 0.02
"""The shoulder, wrist and flange within this (m) of the model's (measured: at most 14 mm, the wrist at
an azimuth of 52 degrees, where joint 3 takes part of the turn); the elbow
within :data:`~dlgp_description.arm_skeleton.ELBOW_SLACK` (the posture task swings it out of the arm's
plane)."""

TCPS = [
    (0.307, 0.0, 0.487),  # the ready pose
    (0.45, 0.1, 0.05),
    (0.55, -0.25, 0.12),
    (0.35, 0.45, 0.08),
    (0.62, 0.05, 0.30),
    (0.53, 0.02, 0.45),
    (0.32, -0.3, 0.25),
    (0.7, 0.2, 0.1),
]


@pytest.fixture(scope="module")
def postures() -> list[tuple[tuple[float, float, float], np.ndarray]]:
    model = PandaModel()
    out = []
    for tcp in TCPS:
        azimuth = math.atan2(tcp[1], tcp[0])
        # the hand's x axis along the neutral wrist (yaw = azimuth) the controller's posture task keeps
        q = solve_posture_ik(model, np.array(tcp), azimuth, np.array(HOME_Q))
        assert q is not None, tcp
        out.append((tcp, q))
    return out


def test_the_joints_are_where_the_urdf_puts_them(
    postures: list[tuple[tuple[float, float, float], np.ndarray]],
) -> None:
    model = PandaModel()
    worst = 0.0
    for tcp, q in postures:
        full = np.zeros(model.model.nq)
        full[:7] = q
        pin.framesForwardKinematics(model.model, model.data, full)
        joints = arm_joints(tcp)
        for name, frame in (
            ("shoulder", "panda_link2"),
            ("elbow", "panda_link4"),
            ("wrist", "panda_link6"),
            ("flange", "panda_link8"),
        ):
            truth = model.data.oMf[model.model.getFrameId(frame)].translation
            error = float(np.linalg.norm(np.subtract(joints[name], truth)))
            worst = max(worst, error)
            limit = ELBOW_SLACK if name == "elbow" else JOINT_TOLERANCE
            assert error <= limit, (tcp, name, joints[name], truth)
    print(f"skeleton joints within {worst * 1e3:.1f} mm of the URDF's")


def _inside(point: np.ndarray, capsules: list[Capsule]) -> bool:
    for c in capsules:
        a, b = np.array(c.a), np.array(c.b)
        ab = b - a
        t = float(np.clip(np.dot(point - a, ab) / max(float(np.dot(ab, ab)), 1e-12), 0.0, 1.0))
        if np.linalg.norm(point - (a + t * ab)) <= c.radius:
            return True
    return False


def test_the_capsules_hold_the_links_and_the_hand(
    postures: list[tuple[tuple[float, float, float], np.ndarray]],
) -> None:
    spec_model = panda_spec().compile()
    data = mujoco.MjData(spec_model)
    bodies = [f"panda_link{i}" for i in range(1, 8)] + ["panda_hand", "panda_leftfinger", "panda_rightfinger"]
    ids = {mujoco.mj_name2id(spec_model, mujoco.mjtObj.mjOBJ_BODY, b) for b in bodies}
    for tcp, q in postures:
        data.qpos[:7] = q
        data.qpos[7:9] = 0.04  # fingers open
        mujoco.mj_kinematics(spec_model, data)
        capsules = arm_capsules(tcp)
        outside = 0
        total = 0
        for g in range(spec_model.ngeom):
            if spec_model.geom_bodyid[g] not in ids or spec_model.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
                continue
            if spec_model.geom_contype[g] == 0 and spec_model.geom_conaffinity[g] == 0:
                continue  # visual only
            mesh = spec_model.geom_dataid[g]
            start, count = spec_model.mesh_vertadr[mesh], spec_model.mesh_vertnum[mesh]
            verts = spec_model.mesh_vert[start : start + count]
            world = data.geom_xpos[g] + verts @ data.geom_xmat[g].reshape(3, 3).T
            for v in world:
                total += 1
                outside += not _inside(v, capsules)
        assert total > 100, total
        assert outside == 0, f"{outside} of {total} vertices outside the capsules at TCP {tcp}"
