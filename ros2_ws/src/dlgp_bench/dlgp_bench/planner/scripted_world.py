"""A scripted world and controller for the planner's closed loop (its tests and
``dlgp-planner-cycle-bench``): it carries out the actions it is sent symbolically (WorldState.apply)
over a few cycles, and reports block poses and statuses as perception and control_node would (poses
of the world, optionally noisy; the controller's rules of docs/action-format.md for replacing and
finishing actions). No ROS, no physics."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from dlgp_interfaces.action_command import ActionCommand
from dlgp_interfaces.action_status import State
from dlgp_interfaces.actions import Action
from dlgp_interfaces.block_poses import BlockPose
from dlgp_interfaces.problem import Problem
from dlgp_interfaces.transforms import yaw_quaternion
from dlgp_planner.closed_loop import ClosedLoopPlanner, CycleOutput
from dlgp_planner.controller_status import ControllerStatus
from dlgp_planner.perceived_state import poses_of_state
from dlgp_planner.state import WorldState


def noisy(
    poses: dict[str, BlockPose], rng: np.random.Generator, position: float, yaw_deg: float
) -> dict[str, BlockPose]:
    """``poses`` with uniform noise: +-``position`` (m) on x, y, z and +-``yaw_deg`` on the yaw."""
    out = {}
    for name, p in poses.items():
        x, y, z = (v + rng.uniform(-position, position) for v in p.position)
        yaw = p.yaw + math.radians(rng.uniform(-yaw_deg, yaw_deg))
        out[name] = BlockPose(name, p.marker_id, (x, y, z), yaw_quaternion(yaw), p.scale, p.stamp, p.kind)
    return out


@dataclass
class ScriptedWorld:
    """The world and a controller that takes ``cycles_per_action`` calls of :meth:`step` per action."""

    problem: Problem
    cycles_per_action: int = 3
    noise_m: float = 0.0
    noise_deg: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        self.state = WorldState.initial(self.problem)
        self.rng = np.random.default_rng(self.seed)
        self.command: ActionCommand | None = None
        self.state_name = State.IDLE
        self.left = 0
        self.before: WorldState | None = None
        self.done_actions: list[Action] = []
        self.fail_next = False

    def poses(self, now: float) -> dict[str, BlockPose]:
        """What perception reports at sim time ``now``."""
        poses = poses_of_state(self.state, now)
        if self.noise_m > 0.0 or self.noise_deg > 0.0:
            poses = noisy(poses, self.rng, self.noise_m, self.noise_deg)
        return poses

    def status(self, now: float) -> ControllerStatus:
        """What control_node reports at sim time ``now``."""
        cmd = self.command
        return ControllerStatus(
            stamp=now,
            state=self.state_name,
            plan_id=None if cmd is None else cmd.plan_id,
            seq=None if cmd is None else cmd.seq,
            holds=self.state.held,
            reason="scripted failure" if self.state_name == State.FAILED else "",
        )

    def receive(self, command: ActionCommand | None) -> None:
        """A ``/dlgp/action`` document (None: none this cycle): a new task starts, the same one goes on."""
        if command is None:
            return
        current = self.command
        running = self.state_name in (State.EXECUTING, State.PAUSED)
        same_task = current is not None and current.same_task(command)
        same_id = current is not None and (current.plan_id, current.seq) == (command.plan_id, command.seq)
        if (running and same_task) or (not running and same_id):
            if running:
                self.command = command
            return
        self.command = command
        self.state_name = State.EXECUTING
        self.left = self.cycles_per_action
        self.before = self.state
        if command.action.kind == "move" and self.state.held != command.action.object:
            self.state = self.state.apply(Action("pick", command.action.object))

    def step(self) -> None:
        """One cycle of the controller."""
        if self.state_name != State.EXECUTING or self.command is None or self.before is None:
            return
        self.left -= 1
        if self.left > 0:
            return
        if self.fail_next:
            self.fail_next = False
            self.state = self.before
            self.state_name = State.FAILED
            return
        self.state = self.before.apply(self.command.action)
        self.done_actions.append(self.command.action)
        self.state_name = State.DONE

    def teleport(self, block: str, x: float, y: float) -> None:
        """Put a clear block on the table at (x, y) (a disturbance), keeping its yaw."""
        state = self.state.copy()
        assert state.is_clear(block) and state.support[block] != "hand"
        below = state.support[block]
        if below != "table":
            del state.above[below]
        state.support[block] = "table"
        state.pose[block] = (x, y, state.pose[block][2])
        self.state = state


DT = 0.1  # s of sim time per cycle (10 Hz)


def run(
    loop: ClosedLoopPlanner,
    world: ScriptedWorld,
    cycles: int,
    t0: float = 1.0,
    before: Callable[[int], None] | None = None,
) -> list[CycleOutput]:
    """``cycles`` cycles of poses and status -> loop -> action -> world."""
    outputs = []
    for i in range(cycles):
        if before is not None:
            before(i)
        now = t0 + i * DT
        loop.update_poses(world.poses(now).values())
        loop.update_status(world.status(now))
        out = loop.cycle(now)
        world.receive(out.action)
        world.step()
        outputs.append(out)
    return outputs


def plan_ids(outputs: list[CycleOutput]) -> list[str]:
    """The distinct plan_ids in the order they appeared."""
    seen: list[str] = []
    for out in outputs:
        pid = out.plan["plan_id"]
        if pid is not None and (not seen or seen[-1] != pid):
            seen.append(pid)
    return seen
