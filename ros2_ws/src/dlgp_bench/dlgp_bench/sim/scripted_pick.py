"""A scripted pick-lift-carry in joint space, to exercise the gripper (tests, benchmark).

Not the stack's controller (that is dlgp_control's operational-space controller): waypoints are
top-down IK solutions (:mod:`dlgp_sim.kinematics`), joined by minimum-jerk segments and tracked with
a joint PD plus the robot's own bias forces (gravity and Coriolis, computed on the scene model without
payload). Times in s, joints in rad, openings in m.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from dlgp_sim.kinematics import solve_top_down_ik
from dlgp_sim.scene_index import SceneIndex
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from dlgp_sim.simulation import Simulation

PD_KP = np.array([600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0])
"""Joint stiffness of the tracking PD (N·m/rad)."""
PD_KD = np.array([50.0, 50.0, 50.0, 50.0, 20.0, 15.0, 5.0])
"""Joint damping of the tracking PD (N·m·s/rad)."""
PAD_CLEARANCE_Z = 0.014
"""Lowest TCP height (m) that keeps the finger pads off the table."""
GRASP_DEPTH = 0.025
"""Deepest the TCP goes below a block's top (m): the palm stays clear of tall blocks."""


@dataclass(frozen=True)
class Waypoint:
    """Reach arm joints ``q`` in ``duration`` s with the gripper commanded to ``opening``, then dwell."""

    q: tuple[float, ...]
    opening: float
    duration: float
    dwell: float = 0.0
    label: str = ""


class JointTrajectory:
    """Minimum-jerk joint trajectory through waypoints, starting at ``start`` at time ``t0``."""

    def __init__(self, start: ArrayLike, waypoints: Sequence[Waypoint], t0: float = 0.0) -> None:
        self.t0 = t0
        self._segments: list[tuple[float, float, NDArray[np.float64], NDArray[np.float64], Waypoint]] = []
        t, q = t0, np.asarray(start, dtype=float)
        for wp in waypoints:
            target = np.asarray(wp.q, dtype=float)
            self._segments.append((t, t + wp.duration, q, target, wp))
            t += wp.duration + wp.dwell
            q = target
        self.end = t

    def label_end(self, label: str) -> float:
        """Time at which the waypoint called ``label`` has been reached and its dwell is over."""
        for _, t1, _, _, wp in self._segments:
            if wp.label == label:
                return t1 + wp.dwell
        raise KeyError(label)

    def sample(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
        """Reference joint positions, velocities and gripper opening at time ``t``."""
        t0, t1, q0, q1, wp = self._segments[0]
        if t <= t0:
            return q0.copy(), np.zeros_like(q0), wp.opening
        for segment in self._segments:
            if segment[0] <= t:
                t0, t1, q0, q1, wp = segment
        if t >= t1:
            return q1.copy(), np.zeros_like(q1), wp.opening
        s = (t - t0) / (t1 - t0)
        blend = 10 * s**3 - 15 * s**4 + 6 * s**5
        rate = (30 * s**2 - 60 * s**3 + 30 * s**4) / (t1 - t0)
        return q0 + (q1 - q0) * blend, (q1 - q0) * rate, wp.opening


class BiasModel:
    """Gravity and Coriolis torques of the arm (N·m) from joint positions and velocities."""

    def __init__(self, model: mujoco.MjModel, index: SceneIndex) -> None:
        self.model = model
        self.index = index
        self.data = mujoco.MjData(model)
        self._bias = np.zeros(model.nv)

    def arm_bias(self, q9: ArrayLike, qd9: ArrayLike) -> NDArray[np.float64]:
        """Bias torques (7,) for the 9 robot joints' positions and velocities (arm then fingers)."""
        ix = self.index
        self.data.qpos[np.concatenate([ix.arm_qpos, ix.finger_qpos])] = q9
        self.data.qvel[np.concatenate([ix.arm_dof, ix.finger_dof])] = qd9
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        mujoco.mj_comVel(self.model, self.data)
        mujoco.mj_rne(self.model, self.data, 0, self._bias)
        return self._bias[ix.arm_dof].copy()


def pd_torque(
    q: NDArray[np.float64],
    qd: NDArray[np.float64],
    q_ref: NDArray[np.float64],
    qd_ref: NDArray[np.float64],
    bias: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Joint PD around the reference plus the bias torques (N·m)."""
    return np.asarray(bias + PD_KP * (q_ref - q) + PD_KD * (qd_ref - qd), dtype=float)


def grasp_yaw(yaw: float) -> float:
    """The TCP yaw closest to 0 that grasps a square block of yaw ``yaw`` across two faces."""
    return (yaw + math.pi / 4.0) % (math.pi / 2.0) - math.pi / 4.0


def pick_and_carry(
    model: mujoco.MjModel,
    index: SceneIndex,
    start_q: ArrayLike,
    centre: ArrayLike,
    yaw: float,
    height: float,
    carry: ArrayLike,
    lift: float = 0.15,
    approach: float = 0.12,
) -> list[Waypoint]:
    """Waypoints: above the block, down, close, lift by ``lift``, carry by ``carry`` (dx, dy), dwell.

    The pads close on the block's centre, or ``GRASP_DEPTH`` below its top if that is higher.

    Labels: ``"lifted"`` (block in the air, before the carry) and ``"carried"`` (after it).
    """
    x, y, z = (float(v) for v in np.asarray(centre, dtype=float))
    dx, dy = (float(v) for v in np.asarray(carry, dtype=float))
    z_grasp = max(z, z + height / 2.0 - GRASP_DEPTH, PAD_CLEARANCE_Z)
    g = grasp_yaw(yaw)
    above = solve_top_down_ik(model, index, (x, y, z_grasp + approach), g, start_q)
    down = solve_top_down_ik(model, index, (x, y, z_grasp), g, above)
    up = solve_top_down_ik(model, index, (x, y, z_grasp + lift), g, down)
    away = solve_top_down_ik(model, index, (x + dx, y + dy, z_grasp + lift), g, up)
    as_tuple = lambda q: tuple(float(v) for v in q)  # noqa: E731
    return [
        Waypoint(as_tuple(above), 0.08, 2.0, 0.2, "above"),
        Waypoint(as_tuple(down), 0.08, 1.2, 0.3, "down"),
        Waypoint(as_tuple(down), 0.0, 0.1, 0.6, "closed"),
        Waypoint(as_tuple(up), 0.0, 1.2, 0.5, "lifted"),
        Waypoint(as_tuple(away), 0.0, 2.0, 0.8, "carried"),
    ]


def relative_position(
    tcp_p: NDArray[np.float64], tcp_r: NDArray[np.float64], point: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``point`` (world) in the TCP frame (m)."""
    return np.asarray(tcp_r.T @ (np.asarray(point) - tcp_p), dtype=float)


@dataclass(frozen=True)
class CarryResult:
    """Outcome of :func:`run_pick_and_carry` (m, mm, us)."""

    slip_mm: float
    """Displacement of the block in the TCP frame from the end of the lift to the end of the carry."""
    travel_m: float
    """Horizontal distance the block's centre moved."""
    lift_m: float
    """Height the block had gained at the end of the lift."""
    finger_mismatch_mm: float
    """Largest |finger1 - finger2| while the gripper was closed."""
    step_us: float
    """Mean wall time of one physics step."""


def run_pick_and_carry(sim: Simulation, block: str, carry: ArrayLike = (0.0, -0.5)) -> CarryResult:
    """Grasp ``block`` top-down, lift it 0.15 m and carry it by ``carry`` (dx, dy) in the core simulation."""
    _, q, _, _ = sim.joint_state()
    start, quat = sim.body_pose(block)
    yaw = 2.0 * math.atan2(quat[3], quat[0])
    height = sim.problem.block(block).height
    waypoints = pick_and_carry(sim.model, sim.index, q[:7], start, yaw, height, carry)
    trajectory = JointTrajectory(q[:7], waypoints, sim.time)
    bias = BiasModel(sim.model, sim.index)
    lifted_at, closed_at = trajectory.label_end("lifted"), trajectory.label_end("closed")
    lifted: NDArray[np.float64] | None = None
    lift, mismatch, step_s, steps = 0.0, 0.0, 0.0, 0
    while sim.time < trajectory.end:
        _, q, qd, _ = sim.joint_state()
        q_ref, qd_ref, opening = trajectory.sample(sim.time)
        sim.set_effort(pd_torque(q[:7], qd[:7], q_ref, qd_ref, bias.arm_bias(q, qd)), sim.time)
        sim.set_gripper(opening)
        t0 = time.perf_counter()
        sim.step()
        step_s += time.perf_counter() - t0
        steps += 1
        if sim.time >= closed_at:
            mismatch = max(mismatch, abs(float(q[7] - q[8])))
        if lifted is None and sim.time >= lifted_at:
            position = sim.body_pose(block)[0]
            lifted, lift = relative_position(*sim.tcp_pose(), position), float(position[2] - start[2])
    assert lifted is not None
    end = sim.body_pose(block)[0]
    return CarryResult(
        slip_mm=1000.0 * float(np.linalg.norm(relative_position(*sim.tcp_pose(), end) - lifted)),
        travel_m=float(np.linalg.norm(end[:2] - start[:2])),
        lift_m=lift,
        finger_mismatch_mm=1000.0 * mismatch,
        step_us=1e6 * step_s / max(steps, 1),
    )
