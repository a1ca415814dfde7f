"""One control cycle without ROS: measured joint state and block poses in, torques and gripper out.

The loop body of the control node and of the MuJoCo tests and bench: the
:class:`dlgp_control.executor.ActionExecutor` turns the current action into a TCP setpoint (with its
velocity fed forward when it follows a moving block), the OSC on the Pinocchio model turns that into
joint torques, and the :class:`TorqueLimiter` keeps them within what the real Franka accepts. Nothing
here reads the simulator: the inputs are what ``/joint_states`` and ``/dlgp/block_poses`` carry.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from dlgp_description.panda import HOME_Q
from dlgp_interfaces.action_command import ActionCommand
from dlgp_interfaces.block_poses import BlockPose
from dlgp_interfaces.problem import Problem
from dlgp_interfaces.transforms import Pose

from dlgp_control.executor import ActionExecutor
from dlgp_control.executor_config import ExecutorConfig
from dlgp_control.hand_turn import turn_target
from dlgp_control.limits import TorqueLimiter
from dlgp_control.osc import OperationalSpaceController, OscGains
from dlgp_control.panda import PandaModel, Vec
from dlgp_control.phases import Observation, Setpoint
from dlgp_control.posture import facing_posture
from dlgp_control.target_velocity import TargetVelocity


def pose_of(record: BlockPose) -> Pose:
    """World pose of a block or tool record of ``dlgp_interfaces.block_poses``."""
    return Pose.from_quaternion(np.array(record.position), np.array(record.orientation))


@dataclass(frozen=True)
class ControlOutput:
    """``tau`` (7, N·m) joint torques to send, ``opening`` (m) gripper command, ``tcp`` measured TCP pose,
    ``setpoint`` the TCP target of this cycle, ``error`` (m) distance from TCP to target."""

    tau: Vec
    opening: float
    tcp: Pose
    setpoint: Setpoint
    error: float


class ArmController:
    """The controller of the whole arm: executor + OSC + limits, stepped once per joint-state sample."""

    def __init__(
        self,
        problem: Problem,
        gains: OscGains | None = None,
        config: ExecutorConfig | None = None,
        model: PandaModel | None = None,
        park: bool = True,
    ) -> None:
        """``park``: after an action, with no action document for the node's ``action_timeout``, the
        arm parks at the TCP pose of the ready configuration ``HOME_Q`` (out of the camera's view:
        :mod:`dlgp_control.skills.park`); False: it holds still where the action left it."""
        self.model = model or PandaModel()
        self.osc = OperationalSpaceController(gains)
        self.limiter = TorqueLimiter()
        self.target_velocity = TargetVelocity()
        """Velocity of a setpoint that follows a moving object, fed forward into the OSC."""
        self.executor = ActionExecutor(problem, config, park=self.ready_tcp() if park else None)
        self.poses: dict[str, Pose] = {}
        self.seen: dict[str, float] = {}
        """Sim time (s) each object was last seen (the records' stamps)."""
        self.poses_time: float | None = None
        """Sim time (s) at which block poses last arrived."""
        self._last_t: float | None = None
        self._held: str | None = None
        self.last_observation: Observation | None = None

    def ready_tcp(self) -> Pose:
        """The TCP pose (world) at the Panda's ready configuration ``HOME_Q``."""
        position, rotation = self.model.tcp_pose(np.array(HOME_Q))
        return Pose(np.array(position), np.array(rotation))

    # -- inputs --------------------------------------------------------------------------------------
    def update_poses(self, records: Iterable[BlockPose], now: float) -> None:
        """Block and tool poses arrived at sim time ``now`` (s); unknown names are ignored."""
        for record in records:
            if self.executor.scene.knows(record.name):
                self.poses[record.name] = pose_of(record)
                self.seen[record.name] = record.stamp
        self.poses_time = now

    def submit(self, command: ActionCommand) -> None:
        self.executor.submit(command)

    def reject(self, reason: str) -> None:
        self.executor.reject(reason)

    # -- the cycle -----------------------------------------------------------------------------------
    def step(self, t: float, q: Vec, v: Vec, finger_width: float) -> ControlOutput:
        """One cycle at sim time ``t`` (s): joint positions ``q`` (rad), velocities ``v`` (rad/s), the
        measured opening between the pads (m)."""
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        dt = 0.0 if self._last_t is None else min(max(t - self._last_t, 0.0), 0.01)
        self._last_t = t
        kin = self.model.compute(q, v)
        tcp = Pose(kin.position, kin.rotation)
        speed = float(np.linalg.norm(kin.twist[:3]))
        obs = Observation(
            t, tcp, speed, float(finger_width), self._current_poses(), dict(self.seen), tuple(q[:7].tolist())
        )
        self.last_observation = obs
        age = None if self.poses_time is None else t - self.poses_time
        setpoint = self.executor.step(obs, age)
        if self.executor.held != self._held:  # the payload changed: forget the integral's estimate
            self._held = self.executor.held
            self.osc.reset_integral()
        twist = None
        if setpoint.feed_forward:
            twist = np.concatenate([self.target_velocity.update(t, setpoint.tcp.position), np.zeros(3)])
        else:
            self.target_velocity.reset()
        # the way round a large turn of the hand is the one joint 7 can go (hand_turn)
        turn = turn_target(tcp.rotation, setpoint.tcp.rotation, float(q[6]))
        commanded = setpoint.tcp if turn is setpoint.tcp.rotation else Pose(setpoint.tcp.position, turn)
        # the null space pulls toward the home posture turned to face the target (posture.py)
        self.osc.posture = facing_posture(commanded.position, self.osc.posture)
        tau = self.osc.terms(kin, q, v, commanded, dt, setpoint.max_speed, twist).tau
        tau = self.limiter(tau, dt)
        error = float(np.linalg.norm(setpoint.tcp.position - tcp.position))
        return ControlOutput(tau, setpoint.opening, tcp, setpoint, error)

    def _current_poses(self) -> dict[str, Pose]:
        """The latest poses, where an object this controller has put down since it was last seen at
        the pose it was put down at (:attr:`Scene.placed`); an object in the hand is no longer placed."""
        placed = self.executor.scene.placed
        if self.executor.held is not None:
            placed.pop(self.executor.held, None)
        poses = dict(self.poses)
        for name, (pose, since) in placed.items():
            if self.seen.get(name, -math.inf) < since:
                poses[name] = pose
        return poses

    def status(self, paused_reason: str | None = None) -> dict[str, Any] | None:
        """The ``dlgp-action-status/1`` document of the last cycle (None before the first); with
        ``paused_reason``, reported as paused for it (see :meth:`ActionExecutor.report`)."""
        if self.last_observation is None:
            return None
        return self.executor.report(self.last_observation, paused_reason)
