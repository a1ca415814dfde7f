"""The simulated tabletop without ROS: physics, commands, disturbances, camera and ground truth.

Times are sim time in s, lengths in m, angles in rad, torques in N·m, forces in N, all in the world
frame. Each :meth:`Simulation.step` is one physics step (``mj_step1``, controls from the current
state, ``mj_step2``). The arm follows the last effort command while it is fresh (stamped no more
than ``effort_timeout`` ago); otherwise it holds still where it was when the commands stopped
(gravity and Coriolis compensation plus a joint PD), and resumes when fresh commands arrive.

Disturbances are bounded (:mod:`dlgp_sim.disturbance_limits`): a push beyond the force, torque or
duration limits, and a teleport outside the teleport box, below or into the table, into the robot or
into another body, raise :class:`SimInputError` with the reason and change nothing. Each step is
checked by a :class:`~dlgp_sim.numerical_guard.NumericalGuard`: a numerical blow-up is recorded
(:attr:`Simulation.blowups`, with the inputs applied just before it), every push is cancelled, and the
state is restored from the last good snapshot while sim time runs on.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Literal

import mujoco
import numpy as np
from dlgp_description.panda import ARM_JOINTS, HOME_Q, JOINT_NAMES, TAU_MAX
from dlgp_interfaces.block_poses import TOOL_ID, BlockPose, Kind
from dlgp_interfaces.camera import CameraConfig, camera_from_problem, side_camera
from dlgp_interfaces.hook import tool_scale
from dlgp_interfaces.problem import Problem
from numpy.typing import ArrayLike, NDArray

from dlgp_sim.disturbance_limits import (
    MAX_WRENCH_DURATION,
    MAX_WRENCH_FORCE,
    MAX_WRENCH_TORQUE,
    TELEPORT_PENETRATION,
    TeleportBox,
)
from dlgp_sim.gripper import MAX_OPENING
from dlgp_sim.kinematics import solve_top_down_ik, tcp_pose
from dlgp_sim.mujoco_log import ensure_mujoco_warnings_routed
from dlgp_sim.numerical_guard import BlowUp, NumericalGuard
from dlgp_sim.scene_builder import TABLE, SceneConfig, build_scene
from dlgp_sim.scene_index import SceneIndex, free_pose, set_free_pose

#: The arm's start poses of :attr:`SimConfig.arm_start`.
ArmStart = Literal["above_ee_home", "ready"]
ARM_STARTS: tuple[ArmStart, ...] = ("above_ee_home", "ready")
#: The scene's cameras, as :meth:`Simulation.render` names them.
View = Literal["main", "side"]


class SimInputError(ValueError):
    """A command or disturbance that the simulation rejects; the message says why."""


@dataclass(frozen=True)
class SimConfig:
    """Behaviour of the simulation around the physics (SI units, sim time)."""

    scene: SceneConfig = field(default_factory=SceneConfig)
    effort_timeout: float = 0.05
    """An effort command older than this (s) is stale: the arm holds still."""
    future_tolerance: float = 0.002
    """Commands stamped later than now + this (s) are rejected (wrong clock)."""
    wrench_duration: float = 0.2
    """How long (s) a wrench disturbance pushes its body."""
    hold_kp: tuple[float, ...] = (400.0, 400.0, 400.0, 400.0, 100.0, 100.0, 40.0)
    """Stiffness (N·m/rad) holding the arm still when commands are stale."""
    hold_kd: tuple[float, ...] = (40.0, 40.0, 40.0, 40.0, 10.0, 10.0, 4.0)
    """Damping (N·m·s/rad) of the hold."""
    arm_start: ArmStart = "above_ee_home"
    """Where the arm starts, at rest: ``"above_ee_home"`` (default), the TCP ``home_height`` above the
    problem's ``ee_home`` pointing down (top-down IK), or ``"ready"``, the Panda's ready configuration
    ``HOME_Q`` (TCP at about (0.307, 0, 0.487) m pointing down: near the base and high, so that from
    the default camera no link hides a block's top; measured by ``dlgp_bench.perception.viewpoint``)."""
    home_height: float = 0.30
    """Initial TCP height (m) above ``ee_home`` with ``arm_start = "above_ee_home"``."""
    initial_opening: float = MAX_OPENING
    snapshot_every: int = 100
    """Physics steps between two snapshots of a good state, restored after a numerical blow-up."""


#: Disturbances and commands remembered for the record of a blow-up.
RECENT_INPUTS = 8


def _finite(values: ArrayLike, what: str) -> NDArray[np.float64]:
    array = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(array)):
        raise SimInputError(f"{what} is not finite: {array.tolist()}")
    return array


class Simulation:
    """The scene of a problem, stepped by hand; see the module docstring for the control rules."""

    def __init__(
        self, problem: Problem, camera: CameraConfig | None = None, config: SimConfig = SimConfig()
    ) -> None:
        self.problem = problem
        self.config = config
        self.camera = camera if camera is not None else camera_from_problem(problem)
        self.side_camera = side_camera(problem)
        """The second camera (:func:`dlgp_interfaces.camera.side_camera`), rendered by :meth:`render`."""
        self.model: mujoco.MjModel = build_scene(problem, self.camera, config.scene)
        self.data = mujoco.MjData(self.model)
        self.index = SceneIndex.of(self.model, problem)
        self._free = self.index.free_bodies()
        self._limits = np.array(TAU_MAX)
        self._hold_kp = np.array(config.hold_kp)
        self._hold_kd = np.array(config.hold_kd)
        ensure_mujoco_warnings_routed()
        self.teleport_box = self._teleport_box()
        self._recent_inputs: deque[str] = deque(maxlen=RECENT_INPUTS)
        self.blowups: deque[BlowUp] = deque(maxlen=100)
        """The latest numerical blow-ups (oldest first); :attr:`blowup_count` counts them all."""
        self.blowup_count = 0
        self._effort = np.zeros(len(ARM_JOINTS))
        self._effort_stamp = -math.inf
        self._gripper = float(np.clip(config.initial_opening, 0.0, MAX_OPENING))
        self._wrench_until: dict[int, float] = {}
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
        q0 = self._start_configuration()
        self.data.qpos[self.index.arm_qpos] = q0
        self.data.qpos[self.index.finger_qpos] = self._gripper / 2.0
        self._hold_q = q0.copy()
        self._holding = True
        mujoco.mj_forward(self.model, self.data)
        self.guard = NumericalGuard(self.model, self.data, config.snapshot_every)

    def _start_configuration(self) -> NDArray[np.float64]:
        """The arm's joint values (7,) at the start (:attr:`SimConfig.arm_start`)."""
        if self.config.arm_start == "ready":
            return np.array(HOME_Q, dtype=float)
        if self.config.arm_start == "above_ee_home":
            home = (self.problem.ee_home[0], self.problem.ee_home[1], self.config.home_height)
            return solve_top_down_ik(self.model, self.index, home, 0.0, HOME_Q)
        raise ValueError(f"arm_start must be one of {ARM_STARTS}, got {self.config.arm_start!r}")

    # -- time and state ---------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Sim time (s)."""
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)

    @property
    def holding(self) -> bool:
        """True while the arm holds still because no fresh effort command is in force."""
        return self._holding

    def joint_state(
        self,
    ) -> tuple[tuple[str, ...], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Names (arm joints, then fingers), positions (rad, m), velocities and applied efforts (N·m, N)."""
        ix = self.index
        qpos = np.concatenate([self.data.qpos[ix.arm_qpos], self.data.qpos[ix.finger_qpos]])
        dofs = np.concatenate([ix.arm_dof, ix.finger_dof])
        return JOINT_NAMES, qpos, self.data.qvel[dofs].copy(), self.data.qfrc_actuator[dofs].copy()

    def tcp_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """TCP world position (3,) and rotation matrix (3x3) now."""
        return tcp_pose(self.model, self.data, self.index)

    def gripper_opening(self) -> float:
        """Current opening between the pads (m): the sum of the finger joints."""
        return float(np.sum(self.data.qpos[self.index.finger_qpos]))

    def body_pose(self, name: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """World position and quaternion (w, x, y, z) of a block or the tool (KeyError if unknown)."""
        return free_pose(self.data, self._free[name])

    def ground_truth(self) -> list[BlockPose]:
        """True poses of every block and of the tool, stamped now (records of ``dlgp_interfaces.block_poses``)."""
        poses = [
            self._record(spec.name, spec.marker_id, (spec.size, spec.size, spec.height), "block")
            for spec in self.problem.blocks
        ]
        tool = self.problem.tool
        if tool is not None:
            poses.append(self._record(tool.name, TOOL_ID, tool_scale(tool, self.config.scene.hook), "tool"))
        return poses

    def _record(self, name: str, marker_id: int, scale: tuple[float, float, float], kind: Kind) -> BlockPose:
        pos, q = free_pose(self.data, self._free[name])
        return BlockPose(
            name=name,
            marker_id=marker_id,
            position=(float(pos[0]), float(pos[1]), float(pos[2])),
            orientation=(float(q[1]), float(q[2]), float(q[3]), float(q[0])),
            scale=scale,
            stamp=self.time,
            kind=kind,
        )

    # -- inputs -----------------------------------------------------------------------------------
    def set_effort(self, effort: ArrayLike, stamp: float) -> None:
        """Arm torques (7, N·m, clipped to the motor limits) commanded at sim time ``stamp`` (s)."""
        tau = _finite(effort, "effort")
        if tau.shape != (len(ARM_JOINTS),):
            raise SimInputError(f"effort needs {len(ARM_JOINTS)} values, got {tau.size}")
        if not math.isfinite(stamp):
            raise SimInputError(f"effort stamp {stamp} is not finite")
        if stamp > self.time + self.config.future_tolerance:
            raise SimInputError(f"effort stamped {stamp:.4f} s, in the future of sim time {self.time:.4f} s")
        self._effort = np.clip(tau, -self._limits, self._limits)
        self._effort_stamp = stamp

    def set_gripper(self, opening: float) -> None:
        """Commanded opening between the pads (m), clipped to 0 .. 0.08; closing is force-limited."""
        value = float(_finite([opening], "gripper opening")[0])
        self._gripper = min(max(value, 0.0), MAX_OPENING)

    def teleport(self, name: str, position: ArrayLike, quat_wxyz: ArrayLike) -> None:
        """Put block or tool ``name`` at a world pose, at rest; the quaternion is normalised.

        Rejected (:class:`SimInputError`, nothing moved): another name, a non-finite or zero
        quaternion or position, a centre outside :attr:`teleport_box`, and a pose where the body
        overlaps the table, the robot's links (at the current configuration) or another body by more
        than :data:`~dlgp_sim.disturbance_limits.TELEPORT_PENETRATION` (MuJoCo's geom distances)."""
        if name not in self._free:
            raise SimInputError(
                f"cannot teleport {name!r}: not a block or the tool (known: {sorted(self._free)})"
            )
        pos = _finite(position, "teleport position")
        quat = _finite(quat_wxyz, "teleport orientation")
        if pos.shape != (3,) or quat.shape != (4,):
            raise SimInputError("teleport needs a position of 3 and a quaternion of 4 values")
        norm = float(np.linalg.norm(quat))
        if not math.isfinite(norm) or norm < 1e-6:
            raise SimInputError("teleport orientation is a zero quaternion")
        outside = self.teleport_box.outside((float(pos[0]), float(pos[1]), float(pos[2])))
        if outside is not None:
            raise SimInputError(f"cannot teleport {name!r}: {outside}")
        body = self._free[name]
        saved = self.data.qpos[body.qpos_adr : body.qpos_adr + 7].copy(), self.data.qvel.copy()
        self._place(name, pos, quat / norm)
        overlap = self._overlap(body.body_id)
        if overlap is not None:
            self.data.qpos[body.qpos_adr : body.qpos_adr + 7] = saved[0]
            self.data.qvel[:] = saved[1]
            mujoco.mj_kinematics(self.model, self.data)
            raise SimInputError(f"cannot teleport {name!r} to {np.round(pos, 4).tolist()}: {overlap}")
        self._recent_inputs.append(f"t={self.time:.3f} teleport {name} to {np.round(pos, 4).tolist()}")

    def _place(self, name: str, pos: NDArray[np.float64], quat_wxyz: NDArray[np.float64]) -> None:
        set_free_pose(self.data, self._free[name], pos, quat_wxyz)
        mujoco.mj_kinematics(self.model, self.data)

    def _teleport_box(self) -> TeleportBox:
        """The table's footprint (from its geom) up to the highest teleport."""
        table = self.model.geom(TABLE)
        centre, half = table.pos, table.size
        return TeleportBox(
            x=(float(centre[0] - half[0]), float(centre[0] + half[0])),
            y=(float(centre[1] - half[1]), float(centre[1] + half[1])),
        )

    def _overlap(self, body_id: int) -> str | None:
        """What body ``body_id`` (just placed, kinematics done) overlaps, or None: the first other
        colliding geom whose signed distance to one of its geoms is below ``-TELEPORT_PENETRATION``."""
        model, data = self.model, self.data
        own = [g for g in range(model.ngeom) if model.geom_bodyid[g] == body_id]
        fromto = np.zeros(6)
        for other in range(model.ngeom):
            other_body = int(model.geom_bodyid[other])
            if other_body == body_id or not (model.geom_contype[other] or model.geom_conaffinity[other]):
                continue
            for geom in own:
                distance = mujoco.mj_geomDistance(model, data, geom, other, 0.01, fromto)
                if distance < -TELEPORT_PENETRATION:
                    return f"it would be {-1e3 * distance:.1f} mm inside {self._what(other_body)}"
        return None

    def _what(self, body_id: int) -> str:
        name = self.model.body(body_id).name
        if body_id == 0:
            return "the table"
        if name in self._free:
            return f"{name!r}"
        first_link = self.model.jnt_bodyid[self.model.joint(ARM_JOINTS[0]).id]
        if self.model.body_rootid[body_id] == self.model.body_rootid[first_link]:
            return f"the robot ({name})"
        return f"the fixed {name!r}"

    def restore(self, joint_positions: ArrayLike, poses: Iterable[BlockPose]) -> None:
        """Put the scene into a recorded state, at rest: arm and finger positions (``JOINT_NAMES``
        order, rad and m, as ``/joint_states`` carries them) and the world poses of the objects (records
        of ``/sim/ground_truth``; unknown names raise). For offline evaluation of recordings; the physics
        is not advanced."""
        q = _finite(joint_positions, "joint positions")
        ix = self.index
        if q.shape != (len(JOINT_NAMES),):
            raise SimInputError(f"restore needs {len(JOINT_NAMES)} joint positions, got {q.size}")
        self.data.qpos[ix.arm_qpos] = q[: len(ix.arm_qpos)]
        self.data.qpos[ix.finger_qpos] = q[len(ix.arm_qpos) :]
        for record in poses:
            if record.name not in self._free:
                raise SimInputError(f"cannot restore {record.name!r}: not a block or the tool")
            x, y, z, w = record.orientation
            quat = _finite((w, x, y, z), "restored orientation")
            if float(np.linalg.norm(quat)) < 1e-6:
                raise SimInputError(f"restored orientation of {record.name!r} is a zero quaternion")
            self._place(record.name, _finite(record.position, "restored position"), quat)
        self.data.qvel[:] = 0.0
        mujoco.mj_kinematics(self.model, self.data)

    def apply_wrench(
        self, body: str, force: ArrayLike, torque: ArrayLike, duration: float | None = None
    ) -> None:
        """Push ``body`` at its centre of mass with a world-axes force (N) and torque (N·m) for a while."""
        body_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, body)
        if body_id < 0:
            raise SimInputError(f"cannot push {body!r}: no such body")
        if self.model.body_weldid[body_id] == 0:
            raise SimInputError(f"cannot push {body!r}: it is fixed to the world")
        f = _finite(force, "wrench force")
        t = _finite(torque, "wrench torque")
        if f.shape != (3,) or t.shape != (3,):
            raise SimInputError("wrench force and torque need 3 values each")
        span = self.config.wrench_duration if duration is None else duration
        if not math.isfinite(span) or span <= 0.0:
            raise SimInputError(f"wrench duration {span} must be positive")
        if span > MAX_WRENCH_DURATION:
            raise SimInputError(f"wrench duration {span:.3g} s is above the limit {MAX_WRENCH_DURATION:g} s")
        force_n, torque_n = float(np.linalg.norm(f)), float(np.linalg.norm(t))
        if force_n > MAX_WRENCH_FORCE:
            raise SimInputError(f"wrench force {force_n:.3g} N is above the limit {MAX_WRENCH_FORCE:g} N")
        if torque_n > MAX_WRENCH_TORQUE:
            raise SimInputError(
                f"wrench torque {torque_n:.3g} N·m is above the limit {MAX_WRENCH_TORQUE:g} N·m"
            )
        self._push(body_id, f, t, span)

    def _push(
        self, body_id: int, force: NDArray[np.float64], torque: NDArray[np.float64], span: float
    ) -> None:
        """Apply a checked (or, in tests, deliberately unchecked) push."""
        self.data.xfrc_applied[body_id, :3] = force
        self.data.xfrc_applied[body_id, 3:] = torque
        self._wrench_until[body_id] = self.time + span
        self._recent_inputs.append(
            f"t={self.time:.3f} wrench on {self.model.body(body_id).name}: force "
            f"{np.round(force, 3).tolist()} N, torque {np.round(torque, 3).tolist()} N·m for {span:g} s"
        )

    # -- stepping ---------------------------------------------------------------------------------
    def effort_fresh(self) -> bool:
        """True if the last effort command is recent enough to be obeyed."""
        return self.time - self._effort_stamp <= self.config.effort_timeout

    def _control(self) -> None:
        ix = self.index
        if self.effort_fresh():
            self._holding = False
            tau = self._effort
        else:
            if not self._holding:
                self._hold_q = self.data.qpos[ix.arm_qpos].copy()
                self._holding = True
            q = self.data.qpos[ix.arm_qpos]
            qd = self.data.qvel[ix.arm_dof]
            tau = self.data.qfrc_bias[ix.arm_dof] + self._hold_kp * (self._hold_q - q) - self._hold_kd * qd
        self.data.ctrl[ix.arm_actuators] = np.clip(tau, -self._limits, self._limits)
        self.data.ctrl[ix.gripper_actuator] = self._gripper
        for body_id, until in list(self._wrench_until.items()):
            if self.time >= until:
                self.data.xfrc_applied[body_id] = 0.0
                del self._wrench_until[body_id]

    def step(self, steps: int = 1) -> None:
        """Advance the physics by ``steps`` time steps; a step that blows up is undone (module docstring)."""
        for _ in range(steps):
            before = self.time
            mujoco.mj_step1(self.model, self.data)
            self._control()
            mujoco.mj_step2(self.model, self.data)
            reason = self.guard.check()
            if reason is not None:
                self._recover(reason, before + self.timestep)

    def _recover(self, reason: str, now: float) -> None:
        """Record the blow-up, cancel every push, restore the last good state at sim time ``now``."""
        cancelled = tuple(sorted(self.model.body(b).name for b in self._wrench_until))
        self._wrench_until.clear()
        inputs = [*self._recent_inputs]
        if math.isfinite(self._effort_stamp):
            inputs.append(
                f"effort stamped {self._effort_stamp:.3f} (max |tau| {np.abs(self._effort).max():.3g} N·m)"
            )
        inputs.append(f"gripper opening {self._gripper:.4f} m")
        restored_from = self.guard.restore()
        self.data.time = now
        if self._holding:
            self._hold_q = self.data.qpos[self.index.arm_qpos].copy()
        self.blowups.append(BlowUp(now, reason, tuple(inputs), cancelled, restored_from))
        self.blowup_count += 1

    # -- camera -----------------------------------------------------------------------------------
    def render(self, view: View = "main") -> NDArray[np.uint8]:
        """The image of the camera ``view`` now (``main``: :attr:`camera`, ``side``: :attr:`side_camera`),
        ``height x width x 3`` RGB (needs an OpenGL context: MUJOCO_GL=egl)."""
        camera, index = (
            (self.camera, self.index.camera) if view == "main" else (self.side_camera, self.index.side_camera)
        )
        size = (camera.height, camera.width)
        renderer = self._renderers.get(size)
        if renderer is None:
            renderer = self._renderers[size] = mujoco.Renderer(self.model, *size)
        try:
            renderer.update_scene(self.data, camera=index)
            image: NDArray[np.uint8] = renderer.render()
        except Exception:
            self.close()  # the next call starts from a new renderer
            raise
        return image

    def close(self) -> None:
        """Release the renderers' OpenGL contexts."""
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
