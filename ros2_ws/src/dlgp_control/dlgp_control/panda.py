"""The Franka Panda as the controller sees it: a Pinocchio model of the example-robot-data URDF.

Only the seven arm joints are free; the two finger joints are locked at a nominal opening (their 2 x 15 g
barely matter). The URDF and the rotor inertias (armature) are those of :mod:`dlgp_description.panda`,
the one source of truth that the simulator builds its MuJoCo model from too. The task frame is the URDF's
``panda_hand_tcp`` (between the finger pads, 0.1034 m beyond the flange, z along the approach direction). World frame = robot base frame (x forward, y left,
z up). Everything is computed from the measured joint state alone (no simulator quantity), so the same
model serves the real robot.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from dlgp_description.panda import ARM_JOINTS, ARMATURE, FINGER_JOINTS, TCP_FRAME, panda_urdf_path
from numpy.typing import NDArray

Vec = NDArray[np.float64]
Mat = NDArray[np.float64]


@dataclass(frozen=True)
class Kinematics:
    """Dynamics and TCP kinematics at one joint state, all in the world frame.

    ``M`` (7x7, kg·m²) joint-space inertia and ``Minv`` its inverse; ``h`` (7, N·m) Coriolis,
    centrifugal and gravity torques; ``J`` (6x7) TCP Jacobian, rows = linear (m/s per rad/s) then
    angular (rad/s per rad/s) velocity in world axes; ``bias`` (6) = dJ/dt · v, the TCP's bias
    acceleration (m/s², rad/s²); ``position`` (3, m) and ``rotation`` (3x3) of the TCP; ``twist`` (6)
    its linear (m/s) and angular (rad/s) velocity in world axes.
    """

    M: Mat
    Minv: Mat
    h: Vec
    J: Mat
    bias: Vec
    position: Vec
    rotation: Mat
    twist: Vec


class PandaModel:
    """Pinocchio model of the Panda arm (seven joints), evaluated at measured joint states."""

    def __init__(
        self, urdf: str | Path | None = None, tcp_frame: str = TCP_FRAME, finger_opening: float = 0.04
    ) -> None:
        path = Path(urdf) if urdf is not None else panda_urdf_path()
        full = pin.buildModelFromUrdf(str(path))
        full.armature[:] = np.array(ARMATURE)
        q_ref = pin.neutral(full)
        locked = []
        for name in FINGER_JOINTS:
            jid = full.getJointId(name)
            q_ref[full.joints[jid].idx_q] = finger_opening / 2.0
            locked.append(jid)
        self.model = pin.buildReducedModel(full, locked, q_ref)
        self.data = self.model.createData()
        if tuple(self.model.names[1:]) != ARM_JOINTS:
            raise ValueError(f"unexpected joints in {path}: {list(self.model.names[1:])}")
        self.tcp_id = self.model.getFrameId(tcp_frame)
        if self.tcp_id >= self.model.nframes:
            raise ValueError(f"no frame {tcp_frame!r} in {path}")
        self.q_lower: Vec = np.array(self.model.lowerPositionLimit, dtype=float)
        self.q_upper: Vec = np.array(self.model.upperPositionLimit, dtype=float)
        self._lower = np.tril_indices(self.model.nv, -1)
        self._zero = np.zeros(self.model.nv)

    @property
    def nv(self) -> int:
        return int(self.model.nv)

    def compute(self, q: Vec, v: Vec) -> Kinematics:
        """Everything the OSC needs at joint positions ``q`` (rad) and velocities ``v`` (rad/s)."""
        model, data = self.model, self.data
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        pin.computeAllTerms(model, data, q, v)  # M (upper triangle), nle, Jacobians, frame placements
        pin.updateFramePlacements(model, data)
        M = np.array(data.M, dtype=float)
        M[self._lower] = M.T[self._lower]
        h = np.array(data.nle, dtype=float)
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        J = np.array(pin.getFrameJacobian(model, data, self.tcp_id, frame), dtype=float)
        placement = data.oMf[self.tcp_id]
        position = np.array(placement.translation, dtype=float)
        rotation = np.array(placement.rotation, dtype=float)
        # Bias acceleration of the TCP: its classical acceleration at zero joint acceleration.
        pin.forwardKinematics(model, data, q, v, self._zero)
        acc = pin.getFrameClassicalAcceleration(model, data, self.tcp_id, frame)
        vel = pin.getFrameVelocity(model, data, self.tcp_id, frame)
        Minv = np.array(pin.computeMinverse(model, data, q), dtype=float)
        Minv[self._lower] = Minv.T[self._lower]
        return Kinematics(
            M=M,
            Minv=Minv,
            h=h,
            J=J,
            bias=np.concatenate([acc.linear, acc.angular]),
            position=position,
            rotation=rotation,
            twist=np.concatenate([vel.linear, vel.angular]),
        )

    def gravity(self, q: Vec) -> Vec:
        """Gravity torques (N·m) at ``q`` (rad)."""
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, np.asarray(q, dtype=float)))

    def tcp_pose(self, q: Vec) -> tuple[Vec, Mat]:
        """TCP position (m) and rotation matrix in the world frame at ``q`` (rad)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        placement = self.data.oMf[self.tcp_id]
        return np.array(placement.translation, dtype=float), np.array(placement.rotation, dtype=float)
