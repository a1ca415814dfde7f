"""Disturbance schedules (``dlgp-disturbances/1`` documents) of the closed-loop bench's conditions,
generated from a problem (no ROS).

World frame = robot base frame (x forward, y left, z up), table top at z = 0, metres and radians.

Conditions (docs/closed-loop-bench.md):

- ``none``: no disturbance.
Which block, and when, is read from the plan the offline DTS makes of the problem (panda rules, as
planner_node's first plan; :func:`tower_after` replays its moves): the episode's first plan is
expected to be that one (the same search on the same start), and the report shows what was applied.

- ``knock``: once the 2nd action is done (or, if the tower is still empty then, once the first action
  that puts a block on it is done), the tower's top block is knocked off: the launcher's ``knock`` (a
  teleport beside its column). Holding goal (OP): the target is teleported beside the obstacle
  farthest from it, after action 2 (a world change that invalidates the plan mid-way).
- ``out_of_reach``: once action 1 is done, a block still to be placed (:func:`block_to_disturb`; OP:
  the target) is teleported to a free spot at ``r_max + 0.4 hook_reach`` from the robot base: beyond
  ``r_max``, within ``r_max + hook_reach``, the hook's reach away from its holder's rails (a way back
  by a pull). Only where the problem has the hook (else ``n/a``).
- ``on_base``: once action 1 is done, that block still to be placed is dropped onto the tower base
  (a teleport to the base's (x, y)); where the plan's action 1 itself puts the tower's first block on
  the base, the drop comes during action 1 instead, at sim time :data:`EARLY_DROP` (before the
  tower is begun). No base in a holding goal: ``n/a``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from dlgp_interfaces.actions import Action, BlockTarget, TableTarget
from dlgp_interfaces.hand import grasp_depth, reach_annulus
from dlgp_interfaces.hook import resting_footprint
from dlgp_interfaces.problem import HoldingGoal, Problem, TowerGoal, initial_block_pose
from dlgp_planner.polygons import point_polygon_distance

from dlgp_bench.loop.conditions import CONDITIONS

__all__ = ["NotApplicableError", "schedule_for", "tower_after"]

#: Fraction of the hook's reach beyond r_max at which ``out_of_reach`` puts its block (the example
#: schedule of ``make run-loop`` puts A 0.886 m away with r_max 0.75 m and a 0.3 m hook).
OUT_OF_REACH_FRACTION = 0.4
#: Sim time (s) between the triggering action's done and the disturbance.
DELAY = 0.5
#: Sim time (s) of ``on_base``'s drop where action 1 begins the tower (the robot is on its way then).
EARLY_DROP = 2.0
#: A block on the table within this (m) of the tower base stands on the base.
BASE_TOLERANCE = 0.01
#: Clearance (m) kept between a teleported block's footprint circle and any other body's.
SPOT_GAP = 0.02


class NotApplicableError(ValueError):
    """The condition does not apply to the problem (the message says why)."""


def _positions(problem: Problem, without: str) -> list[tuple[float, float, float]]:
    """(x, y, radius) of every body at the start but ``without``: blocks (footprint circle), the hook's
    holder, and the tower base (a footprint of the tower's first block)."""
    out = []
    for block in problem.blocks:
        if block.name != without:
            (x, y, _), _ = initial_block_pose(problem, block.name)
            out.append((x, y, block.size / math.sqrt(2.0)))
    if problem.tool is not None:
        out.append((problem.tool.holder[0], problem.tool.holder[1], 0.08))
    if isinstance(problem.goal, TowerGoal):
        size = max(b.size for b in problem.blocks)
        out.append((problem.goal.base[0], problem.goal.base[1], size / math.sqrt(2.0)))
    return out


def free_spot(problem: Problem, body: str, candidates: Sequence[tuple[float, float]]) -> tuple[float, float]:
    """The first of ``candidates`` (x, y) inside the workspace where ``body``'s footprint circle clears
    every other body's at the start by :data:`SPOT_GAP`; :class:`NotApplicableError` if none does."""
    size = next(b.size for b in problem.blocks if b.name == body)
    radius = size / math.sqrt(2.0)
    others = _positions(problem, body)
    (x0, x1), (y0, y1) = problem.workspace_x, problem.workspace_y
    for x, y in candidates:
        if not (x0 + radius <= x <= x1 - radius and y0 + radius <= y <= y1 - radius):
            continue
        if all(math.dist((x, y), (ox, oy)) >= radius + r + SPOT_GAP for ox, oy, r in others):
            return (x, y)
    raise NotApplicableError(f"no free spot for {body} among {len(candidates)} candidates")


def supports_after(problem: Problem, actions: Sequence[Action], done: int) -> dict[str, str]:
    """What each block stands on (a block's name, or ``table@x,y``) once the first ``done`` actions of
    a plan are carried out as planned (moves and pulls; picks, the tool and holding change nothing)."""
    support: dict[str, str] = {}
    for block in problem.blocks:
        (x, y, _), _ = initial_block_pose(problem, block.name)
        support[block.name] = block.on if block.on is not None else f"table@{x:.5f},{y:.5f}"
    for action in actions[:done]:
        if action.object not in support:
            continue
        if isinstance(action.to, BlockTarget):
            support[action.object] = action.to.block
        elif isinstance(action.to, TableTarget):
            support[action.object] = f"table@{action.to.pose[0]:.5f},{action.to.pose[1]:.5f}"
    return support


def tower_after(problem: Problem, actions: Sequence[Action], done: int) -> list[str]:
    """The tower's blocks, bottom to top, once the first ``done`` actions are carried out as planned:
    the goal's ``order`` prefix standing on the base."""
    assert isinstance(problem.goal, TowerGoal)
    support = supports_after(problem, actions, done)
    order = problem.goal.order
    bottom = support[order[0]]
    if not bottom.startswith("table@"):
        return []
    x, y = (float(v) for v in bottom[len("table@") :].split(","))
    if math.dist((x, y), problem.goal.base) > BASE_TOLERANCE:
        return []
    tower = [order[0]]
    for below, above in itertools.pairwise(order):
        if support[above] != below:
            break
        tower.append(above)
    return tower


def block_to_disturb(problem: Problem, actions: Sequence[Action] = ()) -> str:
    """The block ``out_of_reach`` and ``on_base`` move once action 1 is done: of a tower, the block of
    ``order`` the plan puts in its tower place last, with nothing standing on it after action 1 and
    not moved by action 1 (without a plan: the highest of ``order`` with nothing on it at the start);
    the target of a holding goal."""
    if isinstance(problem.goal, HoldingGoal):
        return problem.goal.block
    goal = problem.goal
    support = supports_after(problem, actions, 1)
    carrying = {s for s in support.values()}
    moved = {a.object for a in actions[:1]}
    candidates = [b for b in problem.goal.order if b not in carrying and b not in moved]
    if not candidates:
        raise NotApplicableError("every tower block carries another or was just moved after action 1")
    if not actions:
        return candidates[-1]
    last_placed: dict[str, int] = {}
    for k in range(len(actions) + 1):
        for name in tower_after(problem, actions, k):
            last_placed.setdefault(name, k)
    return max(candidates, key=lambda b: (last_placed.get(b, len(actions) + 1), goal.order.index(b)))


def out_of_reach_spot(problem: Problem, body: str) -> tuple[float, float]:
    """A free spot at ``r_max + OUT_OF_REACH_FRACTION * hook_reach`` from the base, nearest in azimuth
    to ``body``'s start (the azimuth is searched in 5 degree steps either side), and farther from the
    resting hook's footprint (its holder's rails included) than the hook's reach plus the block's
    footprint radius: wherever the hook stands to pull the block back, it cannot meet the rails (a
    spot by the rails, Tower-Tool-4 seed 6, left no pull: a disturbance without a way back)."""
    if problem.tool is None:
        raise NotApplicableError("no hook in this problem")
    radius = problem.r_max + OUT_OF_REACH_FRACTION * problem.tool.hook_reach
    (x, y, _), _ = initial_block_pose(problem, body)
    azimuth = math.atan2(y, x)
    angles = [azimuth + math.radians(5.0 * k * s) for k in range(37) for s in ((1, -1) if k else (1,))]
    holder = resting_footprint(problem.tool)
    size = next(b.size for b in problem.blocks if b.name == body)
    away = problem.tool.hook_reach + size / math.sqrt(2.0)
    spots = [(radius * math.cos(a), radius * math.sin(a)) for a in angles]
    spots = [p for p in spots if point_polygon_distance(np.asarray(p), holder) >= away]
    return free_spot(problem, body, spots)


def beside_farthest_obstacle(problem: Problem, body: str) -> tuple[float, float]:
    """A free spot beside the block farthest from ``body`` at the start (four sides at one block
    size plus :data:`SPOT_GAP` from its centre, the side nearest the robot base first), among those
    where the arm still reaches a top-down grasp of ``body``: within the reach annulus at its grasp's
    TCP height for every hand yaw within 45 degrees of radial (one of a square block's four grasps
    always is; :func:`dlgp_interfaces.hand.reach_annulus`). OP-6 seed 7 had its target teleported to
    r = 0.257 m, inside the arm's inner reach (0.30 m at block heights): a disturbance that leaves the
    goal unreachable, which the planner proved and the episode could only wait out."""
    (x, y, _), _ = initial_block_pose(problem, body)
    others = [b for b in problem.blocks if b.name != body]
    if not others:
        raise NotApplicableError("no other block")
    far = max(others, key=lambda b: math.dist(initial_block_pose(problem, b.name)[0][:2], (x, y)))
    (fx, fy, _), _ = initial_block_pose(problem, far.name)
    step = far.size * math.sqrt(2.0) + SPOT_GAP
    radial = math.atan2(fy, fx)
    sides = (radial + math.pi, radial + math.pi / 2.0, radial - math.pi / 2.0, radial)
    height = problem.block(body).height
    lo, hi = reach_annulus(height - grasp_depth(height), math.pi / 4.0)
    spots = [(fx + step * math.cos(a), fy + step * math.sin(a)) for a in sides]
    return free_spot(problem, body, [p for p in spots if lo <= math.hypot(*p) <= hi])


def knock_trigger(problem: Problem, actions: Sequence[Action]) -> tuple[int, str]:
    """(actions done, block): the first count >= 2 after which the planned tower has a block, and its
    top block then; :class:`NotApplicableError` if the plan never puts one there."""
    for done in range(2, len(actions) + 1):
        tower = tower_after(problem, actions, done)
        if tower:
            return done, tower[-1]
    raise NotApplicableError("the plan never puts a block on the tower")


def schedule_for(problem: Problem, condition: str, actions: Sequence[Action] = ()) -> dict[str, Any] | None:
    """The ``dlgp-disturbances/1`` document of ``condition`` on ``problem`` with its planned
    ``actions`` (the offline plan; without one a tower's knock takes ``order[0]`` after action 2);
    None for ``none``; :class:`NotApplicableError` where the condition does not apply."""
    if condition not in CONDITIONS:
        raise ValueError(f"unknown condition {condition!r}: one of {CONDITIONS}")
    if condition == "none":
        return None
    entry: dict[str, Any]
    if condition == "knock":
        if isinstance(problem.goal, TowerGoal):
            done, top = knock_trigger(problem, actions) if actions else (2, problem.goal.order[0])
            entry = {"after_actions": done, "delay": DELAY, "knock": {"body": top}}
        else:
            body = problem.goal.block
            x, y = beside_farthest_obstacle(problem, body)
            entry = {"after_actions": 2, "delay": DELAY, "teleport": _teleport(body, x, y)}
    elif condition == "out_of_reach":
        body = block_to_disturb(problem, actions)
        x, y = out_of_reach_spot(problem, body)
        entry = {"after_actions": 1, "delay": DELAY, "teleport": _teleport(body, x, y)}
    else:  # on_base
        if not isinstance(problem.goal, TowerGoal):
            raise NotApplicableError("a holding goal has no tower base")
        body = block_to_disturb(problem, actions)
        x, y = problem.goal.base
        if actions and tower_after(problem, actions, 1):  # action 1 builds on the base: drop during it
            entry = {"at": EARLY_DROP, "teleport": _teleport(body, x, y)}
        else:
            entry = {"after_actions": 1, "delay": DELAY, "teleport": _teleport(body, x, y)}
    return {"format": "dlgp-disturbances/1", "disturbances": [entry]}


def _teleport(body: str, x: float, y: float) -> dict[str, Any]:
    return {"body": body, "x": round(x, 4), "y": round(y, 4)}
