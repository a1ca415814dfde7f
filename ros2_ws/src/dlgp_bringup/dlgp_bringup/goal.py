"""Whether a run reached its problem's goal, judged from the simulator's ground truth (no ROS).

Tolerances (:class:`GoalTolerance`): a tower goal is reached when every block of ``order`` has its
centre within ``horizontal`` (2 cm) of its goal position in x-y and within ``vertical`` (1 cm) in z,
stands upright (tilt at most ``tilt_deg``, 10 deg), and the hand is empty; a holding goal when the hand
holds the block (the controller's status) and the block is ``lift`` (2 cm) above where it rested at the
start. :class:`GoalWatch` asks for that to hold for ``hold`` (1 s) of sim time without a break.

Goal positions of a tower ``order`` (bottom -> top) at ``base`` (x, y): block k's centre at ``base``,
``z = sum of the heights below + height_k / 2``. World frame, metres, sim-time seconds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from dlgp_interfaces.block_poses import BlockPose
from dlgp_interfaces.problem import HoldingGoal, Problem, TowerGoal, initial_block_pose


@dataclass(frozen=True)
class GoalTolerance:
    """How close counts as reached (m, deg) and for how long (s of sim time)."""

    horizontal: float = 0.02
    vertical: float = 0.01
    tilt_deg: float = 10.0
    lift: float = 0.02
    hold: float = 1.0


@dataclass(frozen=True)
class BlockError:
    """A block's final error against its goal position: x-y distance and z offset (m), tilt (deg);
    ``goal`` None when the goal says nothing of the block (the errors are then None too)."""

    name: str
    position: tuple[float, float, float]
    goal: tuple[float, float, float] | None
    horizontal: float | None
    vertical: float | None
    tilt_deg: float

    def to_dict(self) -> dict[str, object]:
        return {
            "name": self.name,
            "position": [round(v, 5) for v in self.position],
            "goal": None if self.goal is None else [round(v, 5) for v in self.goal],
            "horizontal_error": None if self.horizontal is None else round(self.horizontal, 5),
            "vertical_error": None if self.vertical is None else round(self.vertical, 5),
            "tilt_deg": round(self.tilt_deg, 3),
        }


def goal_positions(problem: Problem) -> dict[str, tuple[float, float, float]]:
    """Goal centre (m, world) of every block the goal places: the tower's blocks; none for a holding goal."""
    if not isinstance(problem.goal, TowerGoal):
        return {}
    out: dict[str, tuple[float, float, float]] = {}
    z = 0.0
    for name in problem.goal.order:
        height = problem.block(name).height
        out[name] = (problem.goal.base[0], problem.goal.base[1], z + height / 2.0)
        z += height
    return out


def tilt_deg(orientation_xyzw: tuple[float, float, float, float]) -> float:
    """Angle (deg) between the body's z axis and world z, from a unit quaternion (x, y, z, w)."""
    x, y, _, _ = orientation_xyzw
    # z-axis's world z component of R(q) = 1 - 2 (x^2 + y^2)
    cos_tilt = max(-1.0, min(1.0, 1.0 - 2.0 * (x * x + y * y)))
    return math.degrees(math.acos(cos_tilt))


def block_errors(problem: Problem, truth: Mapping[str, BlockPose]) -> list[BlockError]:
    """The error of every block of the problem (in the problem's order) against :func:`goal_positions`."""
    goals = goal_positions(problem)
    out = []
    for name in problem.block_names:
        if name not in truth:
            continue
        pose = truth[name]
        goal = goals.get(name)
        horizontal = vertical = None
        if goal is not None:
            horizontal = math.hypot(pose.position[0] - goal[0], pose.position[1] - goal[1])
            vertical = pose.position[2] - goal[2]
        out.append(BlockError(name, pose.position, goal, horizontal, vertical, tilt_deg(pose.orientation)))
    return out


def goal_reached(
    problem: Problem,
    truth: Mapping[str, BlockPose],
    holds: str | None,
    tolerance: GoalTolerance = GoalTolerance(),
) -> bool:
    """Whether ``truth`` (ground-truth poses by name) and the hand (``holds``: what the controller's
    status says the hand holds) meet the goal within ``tolerance`` at this instant."""
    if isinstance(problem.goal, HoldingGoal):
        name = problem.goal.block
        if holds != name or name not in truth:
            return False
        rest_z = initial_block_pose(problem, name)[0][2]
        return truth[name].position[2] >= rest_z + tolerance.lift
    if holds is not None:
        return False
    errors = {e.name: e for e in block_errors(problem, truth)}
    for name in goal_positions(problem):
        error = errors.get(name)
        if error is None or error.horizontal is None or error.vertical is None:
            return False
        if error.horizontal > tolerance.horizontal or abs(error.vertical) > tolerance.vertical:
            return False
        if error.tilt_deg > tolerance.tilt_deg:
            return False
    return True


@dataclass
class GoalWatch:
    """The goal held for ``tolerance.hold`` s of sim time without a break: feed :meth:`update`."""

    problem: Problem
    tolerance: GoalTolerance = field(default_factory=GoalTolerance)
    since: float | None = None
    reached_at: float | None = None

    def update(self, sim_time: float, truth: Mapping[str, BlockPose], holds: str | None) -> bool:
        """Whether the goal has held long enough at ``sim_time`` (s); once True it stays True."""
        if self.reached_at is not None:
            return True
        if goal_reached(self.problem, truth, holds, self.tolerance):
            if self.since is None:
                self.since = sim_time
            if sim_time - self.since >= self.tolerance.hold:
                self.reached_at = sim_time
                return True
        else:
            self.since = None
        return False
