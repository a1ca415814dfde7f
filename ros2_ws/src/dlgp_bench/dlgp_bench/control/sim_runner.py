"""The controller closed around the MuJoCo simulation without ROS, for tests and the bench.

The simulation (``dlgp_sim.simulation.Simulation``) stands in for the robot; ground-truth poses stand
in for perception and arrive every ``poses_period`` s of sim time, as ``/dlgp/block_poses`` would. The
controller sees only what the ROS topics carry: joint positions and velocities, finger width, poses.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from dlgp_control.control_loop import ArmController, ControlOutput
from dlgp_control.executor_config import ExecutorConfig
from dlgp_control.limits import TorqueLimiter
from dlgp_control.osc import OperationalSpaceController, OscGains, orientation_error
from dlgp_control.panda import PandaModel
from dlgp_control.target_velocity import TargetVelocity
from dlgp_description.panda import TAU_MAX
from dlgp_interfaces.action_command import ActionCommand, make_action_command
from dlgp_interfaces.actions import Action
from dlgp_interfaces.problem import Problem
from dlgp_interfaces.transforms import Pose
from dlgp_sim.simulation import SimConfig, Simulation


@dataclass
class Trace:
    """Per-control-cycle records: sim time (s), TCP position (m), setpoint position (m), phase."""

    t: list[float] = field(default_factory=list)
    tcp: list[Any] = field(default_factory=list)
    target: list[Any] = field(default_factory=list)
    phase: list[str | None] = field(default_factory=list)


class ClosedLoop:
    """Simulation + :class:`ArmController`: control every ``control_every`` physics steps (1 ms each)."""

    def __init__(
        self,
        problem: Problem,
        gains: OscGains | None = None,
        config: ExecutorConfig | None = None,
        sim_config: SimConfig | None = None,
        control_every: int = 1,
        poses_period: float = 1.0 / 30.0,
        model: PandaModel | None = None,
    ) -> None:
        self.problem = problem
        self.sim = Simulation(problem, config=sim_config or SimConfig())
        self.controller = ArmController(problem, gains, config, model)
        self.control_every = control_every
        self.poses_period = poses_period
        self.poses_enabled = True
        self._next_poses = 0.0
        self._steps = 0
        self._seq = 0
        self.trace: Trace | None = None
        self.last: ControlOutput | None = None

    @property
    def time(self) -> float:
        return self.sim.time

    def command(self, action: Action, plan_id: str = "test") -> ActionCommand:
        """Send ``action`` as the planner would (a new ``seq`` each call)."""
        command = make_action_command(plan_id, self._seq, self.sim.time, action, self.problem)
        self._seq += 1
        self.controller.submit(command)
        return command

    def step(self) -> None:
        """One physics step, preceded by the poses and control cycle that fall due."""
        sim = self.sim
        if self.poses_enabled and sim.time >= self._next_poses - 1e-9:
            self.controller.update_poses(sim.ground_truth(), sim.time)
            self._next_poses = sim.time + self.poses_period
        if self._steps % self.control_every == 0:
            _, q, v, _ = sim.joint_state()
            out = self.controller.step(sim.time, q[:7], v[:7], float(q[7] + q[8]))
            sim.set_effort(out.tau.tolist(), sim.time)
            sim.set_gripper(out.opening)
            self.last = out
            if self.trace is not None:
                self.trace.t.append(sim.time)
                self.trace.tcp.append(out.tcp.position.copy())
                self.trace.target.append(out.setpoint.tcp.position.copy())
                self.trace.phase.append(self.controller.executor.phase)
        sim.step()
        self._steps += 1

    def run(self, duration: float, until: Callable[[], bool] | None = None) -> bool:
        """Step for ``duration`` s of sim time or until ``until()`` holds (then True)."""
        end = self.sim.time + duration
        while self.sim.time < end:
            self.step()
            if until is not None and until():
                return True
        return False

    def run_action(self, action: Action, timeout: float = 30.0) -> dict[str, Any]:
        """Command ``action`` and step until it is done or failed; returns the last status document."""
        self.command(action)
        executor = self.controller.executor
        self.step()
        self.run(timeout, lambda: executor.finished)
        status = self.controller.status()
        assert status is not None
        return status

    def body_xyz_yaw(self, name: str) -> tuple[float, float, float, float]:
        """True world position (m) and yaw (rad) of a block or the tool."""
        for record in self.sim.ground_truth():
            if record.name == name:
                x, y, z = record.position
                return x, y, z, record.yaw
        raise KeyError(name)

    def finger_width(self) -> float:
        return float(self.sim.gripper_opening())

    def tcp_position(self) -> Any:
        return np.array(self.sim.tcp_pose()[0])


def track_pose(
    sim: Simulation,
    panda: PandaModel,
    target: Callable[[float], Pose],
    duration: float,
    gains: OscGains | None = None,
    feed_forward: bool = False,
    sample_period: float = 0.0,
) -> tuple[Any, Any]:
    """The bare OSC (1 kHz, Franka limits) driving the TCP toward ``target(t)`` for ``duration`` s.

    ``sample_period`` (s) > 0 shows the controller the target only every so often and holds it in
    between, as a block's pose arrives from the camera (1/30 s); ``feed_forward`` feeds the velocity
    that :class:`TargetVelocity` estimates from what the controller saw. Returns sim times (s) and one
    row per step: TCP - true target position (3, m, TCP measured in MuJoCo), orientation error (rad),
    largest |tau| / limit, largest |dtau/dt| (N·m/s).
    """
    osc, limiter, velocity = OperationalSpaceController(gains), TorqueLimiter(), TargetVelocity()
    dt = sim.timestep
    times, rows = [], []
    last = None
    end = sim.time + duration
    seen, seen_at = target(sim.time), sim.time
    while sim.time < end - 1e-9:
        _, q, v, _ = sim.joint_state()
        kin = panda.compute(q[:7], v[:7])
        if sim.time - seen_at >= sample_period - 1e-9:
            seen, seen_at = target(sim.time), sim.time
        twist = (
            np.concatenate([velocity.update(sim.time, seen.position), np.zeros(3)]) if feed_forward else None
        )
        tau = limiter(osc.terms(kin, q[:7], v[:7], seen, dt, target_twist=twist).tau, dt)
        sim.set_effort(tau.tolist(), sim.time)
        sim.step()
        rate = 0.0 if last is None else float(np.max(np.abs(tau - last))) / dt
        last = tau
        p, R = sim.tcp_pose()
        goal = target(sim.time)
        angle = float(np.linalg.norm(orientation_error(goal.rotation, R)))
        times.append(sim.time)
        rows.append([*(p - goal.position), angle, float(np.max(np.abs(tau) / np.array(TAU_MAX))), rate])
    return np.array(times), np.array(rows)
