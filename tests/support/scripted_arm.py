"""A kinematic stand-in for the arm, the gripper and the objects, to drive the executor without MuJoCo.

The TCP moves in a straight line toward each setpoint at ``speed`` (m/s, or the setpoint's own cap)
and takes its orientation at once; the fingers go to the commanded opening at once unless they close
on an object between the pads (the TCP within the object's footprint, between its bottom and top): they
stop at its width and the object then moves with the TCP until the fingers open past it, when it drops
onto whatever is below it. Every object is seen every cycle unless listed in ``hidden``; objects in
``dragged`` follow the TCP's horizontal motion (as a block behind the hook's foot does).
Lengths in m, times in s of sim time, poses in the world frame (z up).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from dlgp_control.executor import ActionExecutor
from dlgp_control.phases import Observation, Setpoint
from dlgp_interfaces.action_command import ActionCommand, make_action_command
from dlgp_interfaces.actions import Action
from dlgp_interfaces.problem import Problem, parse_problem
from dlgp_interfaces.transforms import Pose, top_down_hand

HOOK_REACH = 0.30
HOLDER = (0.30, -0.55, 0.0)


def scripted_problem(
    blocks: list[tuple[str, float, float, float, float]], tool: bool = False, size: float = 0.05
) -> Problem:
    """A problem with ``blocks`` (name, x, y, yaw, height) of side ``size`` on the table, and the hook
    (reach 0.30 m, holder at (0.30, -0.55, 0)) with ``tool``."""
    doc: dict[str, Any] = {
        "format": "dlgp-problem/1",
        "name": "scripted",
        "family": "tower_tool" if tool else "tower",
        "workspace": {"x": [0.15, 1.0], "y": [-0.6, 0.6]},
        "reach": {"r_min": 0.25, "r_max": 0.75},
        "clearance": 0.02,
        "ee_home": [0.4, 0.0],
        "blocks": [
            {"name": n, "marker_id": k, "size": size, "height": h, "pose": [x, y, yaw]}
            for k, (n, x, y, yaw, h) in enumerate(blocks)
        ],
        "goal": {"tower": {"base": [0.5, 0.0], "order": [blocks[0][0]]}},
    }
    if tool:
        doc["tool"] = {"name": "hook", "hook_reach": HOOK_REACH, "holder": list(HOLDER)}
    return parse_problem(doc)


@dataclass
class ScriptedWorld:
    """Objects (``name -> (pose, width, height)``), the TCP and the fingers, stepped ``dt`` at a time."""

    problem: Problem
    tcp: Pose = field(default_factory=lambda: Pose(np.array([0.4, 0.0, 0.4]), top_down_hand(0.0)))
    dt: float = 0.01
    speed: float = 1.0
    t: float = 0.0
    finger_width: float = 0.08
    tcp_speed: float = 0.0
    objects: dict[str, Pose] = field(default_factory=dict)
    sizes: dict[str, tuple[float, float]] = field(default_factory=dict)
    """Width across the pads and height of each object (m)."""
    held: str | None = None
    held_in_tcp: Pose | None = None
    hidden: set[str] = field(default_factory=set)
    dragged: set[str] = field(default_factory=set)
    seen: dict[str, float] = field(default_factory=dict)
    """Sim time (s) each object was last seen."""
    reported: dict[str, Pose] = field(default_factory=dict)
    """Each object's pose as last seen."""
    poses_age: float | None = 0.0
    """What the executor is told of the block poses' age (s); None: never received."""

    def __post_init__(self) -> None:
        for b in self.problem.blocks:
            assert b.pose is not None
            x, y, yaw = b.pose
            self.objects.setdefault(b.name, Pose.from_xyz_yaw(x, y, b.height / 2.0, yaw))
            self.sizes[b.name] = (b.size, b.height)
        if self.problem.tool is not None:
            x, y, yaw = self.problem.tool.holder
            self.objects.setdefault(self.problem.tool.name, Pose.from_xyz_yaw(x, y, 0.015, yaw))
            self.sizes[self.problem.tool.name] = (0.03, 0.03)
        self._observe()

    def _observe(self) -> None:
        for name in self.objects:
            if name not in self.hidden:
                self.seen[name] = self.t
                self.reported[name] = self.objects[name]

    def observation(self) -> Observation:
        poses = dict(self.reported)
        return Observation(self.t, self.tcp, self.tcp_speed, self.finger_width, poses, dict(self.seen))

    def move(self, name: str, dx: float = 0.0, dy: float = 0.0, dyaw: float = 0.0) -> None:
        """Displace an object on the table (someone nudges it; seen at once unless hidden)."""
        pose = self.objects[name]
        self.objects[name] = Pose.from_xyz_yaw(
            float(pose.position[0]) + dx,
            float(pose.position[1]) + dy,
            float(pose.position[2]),
            pose.yaw + dyaw,
        )
        self._observe()

    def apply(self, setpoint: Setpoint) -> None:
        """One cycle: the TCP and fingers answer ``setpoint``, time advances by ``dt``."""
        before = self.tcp.position.copy()
        step = self.dt * (self.speed if setpoint.max_speed is None else min(self.speed, setpoint.max_speed))
        delta = setpoint.tcp.position - before
        distance = float(np.linalg.norm(delta))
        position = setpoint.tcp.position.copy() if distance <= step else before + delta * (step / distance)
        self.tcp = Pose(position, setpoint.tcp.rotation.copy())
        self.tcp_speed = float(np.linalg.norm(position - before)) / self.dt
        for name in self.dragged:
            self.objects[name] = self.objects[name].translated(np.array([*(position - before)[:2], 0.0]))
        self._actuate(setpoint.opening)
        if self.held is not None and self.held_in_tcp is not None:
            self.objects[self.held] = self.tcp @ self.held_in_tcp
        self.t = round(self.t + self.dt, 9)
        self._observe()

    def _between_pads(self) -> str | None:
        tcp = self.tcp.position
        for name, pose in self.objects.items():
            width, height = self.sizes[name]
            local = pose.inverse() @ Pose(tcp, np.eye(3))
            x, y, z = (float(c) for c in local.position)
            if max(abs(x), abs(y)) < width / 2.0 and abs(z) < height / 2.0 + 1e-6:
                return name
        return None

    def _actuate(self, opening: float) -> None:
        if self.held is not None:
            width = self.sizes[self.held][0]
            if opening > width:
                self.finger_width = opening
                self._drop(self.held)
                self.held, self.held_in_tcp = None, None
            return
        inside = self._between_pads() if opening < self.finger_width else None
        if inside is not None and opening < self.sizes[inside][0]:
            self.finger_width = self.sizes[inside][0]
            self.held = inside
            self.held_in_tcp = self.tcp.inverse() @ self.objects[inside]
        else:
            self.finger_width = opening

    def _drop(self, name: str) -> None:
        """``name`` falls straight down onto the highest top below its centre (or the table)."""
        pose = self.objects[name]
        height = self.sizes[name][1]
        support = 0.0
        for other, other_pose in self.objects.items():
            if other == name:
                continue
            offset = other_pose.inverse() @ Pose(pose.position, np.eye(3))
            w, h = self.sizes[other]
            top = float(other_pose.position[2]) + h / 2.0
            below = float(pose.position[2]) - height / 2.0 >= top - 0.01
            if max(abs(float(offset.position[0])), abs(float(offset.position[1]))) < w / 2.0 and below:
                support = max(support, top)
        x, y, _ = (float(c) for c in pose.position)
        self.objects[name] = Pose.from_xyz_yaw(x, y, support + height / 2.0, pose.yaw)


@dataclass
class Cycle:
    """One control cycle as the executor saw and answered it."""

    t: float
    running: str | None
    """The phase that ran this cycle (None unless executing): the setpoint is its own."""
    state: str
    phase: str | None
    """State and phase after the cycle, as the status reports them."""
    setpoint: Setpoint
    obs: Observation


class Driver:
    """An :class:`ActionExecutor` closed around a :class:`ScriptedWorld`, recording every cycle."""

    def __init__(self, world: ScriptedWorld, executor: ActionExecutor | None = None) -> None:
        self.world = world
        self.executor = executor or ActionExecutor(world.problem)
        self.cycles: list[Cycle] = []
        self._seq = 0

    def command(self, action: Action, plan_id: str = "test", seq: int | None = None) -> ActionCommand:
        """Submit ``action`` as the planner would (a new ``seq`` each call unless given)."""
        if seq is None:
            seq, self._seq = self._seq, self._seq + 1
        command = make_action_command(plan_id, seq, self.world.t, action, self.world.problem)
        self.executor.submit(command)
        return command

    def step(self) -> Cycle:
        obs = self.world.observation()
        executor = self.executor
        command = executor.command
        before = executor.phase if executor.state == "executing" else None
        setpoint = executor.step(obs, self.world.poses_age)
        running: str | None = None
        if executor.state in ("paused", "failed"):
            running = None  # holding still
        elif before is not None and executor.command is command:
            running = before  # the phase ran, whether it went on, finished or went back
        elif executor.state == "executing":
            running = executor.phase  # a new action began, or a paused one resumed
        cycle = Cycle(obs.t, running, str(executor.state), executor.phase, setpoint, obs)
        self.cycles.append(cycle)
        self.world.apply(setpoint)
        return cycle

    def run(self, duration: float, until: Callable[[], bool] | None = None) -> bool:
        """Step for ``duration`` s or until ``until()`` holds after a cycle (then True)."""
        end = self.world.t + duration
        while self.world.t < end - 1e-9:
            self.step()
            if until is not None and until():
                return True
        return False

    def run_until_finished(self, timeout: float = 30.0) -> bool:
        return self.run(timeout, lambda: self.executor.finished)

    def phases(self) -> list[str]:
        """The phases that ran, each once per visit, in order."""
        names: list[str] = []
        for cycle in self.cycles:
            if cycle.running is not None and (not names or names[-1] != cycle.running):
                names.append(cycle.running)
        return names

    def cycles_in(self, phase: str) -> list[Cycle]:
        """The cycles in which ``phase`` ran."""
        return [c for c in self.cycles if c.running == phase]


def distance_xy(a: Any, b: Any) -> float:
    return math.hypot(float(a[0]) - float(b[0]), float(a[1]) - float(b[1]))
