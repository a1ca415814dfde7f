"""World state: the symbolic state s_k (what supports what, what the hand holds) and the geometric
state x(kT) (planar poses of the table-level blocks), as the planner and the validator see it.

A stacked block sits centred on its support, so its (x, y) is its column's; its own yaw is kept (the
gripper grasps top-down and keeps yaw). Heights are along z from the table surface (z = 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from dlgp_interfaces.actions import Action, BlockTarget, HolderTarget, TableTarget, Target
from dlgp_interfaces.problem import Problem, TowerGoal
from dlgp_interfaces.transforms import nearest_equivalent

from dlgp_planner.geometry import BASE_TOL

TABLE = "table"
HAND = "hand"


@dataclass
class WorldState:
    """Symbolic and geometric state of the tabletop.

    ``support[b]`` is ``"table"``, the name of the block b sits on, or ``"hand"``; ``pose[b]`` is
    (x, y, yaw) of b's centre (for a stacked block, its column's x, y). ``held`` is the name of the
    block or tool in the hand, ``tool_in_holder`` whether the tool rests in its holder.
    """

    problem: Problem
    support: dict[str, str]
    pose: dict[str, tuple[float, float, float]]
    held: str | None = None
    tool_in_holder: bool = True
    above: dict[str, str] = field(default_factory=dict)
    turned: dict[str, float] = field(default_factory=dict)
    """Table blocks whose yaw on the robot's table is not their own (rad): a pulled block turns flush
    with the hook's foot (:meth:`seated_yaw`). The rules' state (``pose``) ignores it."""

    @classmethod
    def initial(cls, problem: Problem) -> WorldState:
        """The state that the problem file describes."""
        support: dict[str, str] = {}
        pose: dict[str, tuple[float, float, float]] = {}
        for spec in problem.blocks:
            support[spec.name] = TABLE if spec.on is None else spec.on
        by_name = {spec.name: spec for spec in problem.blocks}
        for spec in problem.blocks:
            base = spec
            while base.on is not None:
                base = by_name[base.on]
            assert base.pose is not None
            yaw = spec.pose[2] if spec.pose is not None else _stacked_yaw(spec.name, by_name)
            pose[spec.name] = (base.pose[0], base.pose[1], yaw)
        state = cls(problem=problem, support=support, pose=pose, tool_in_holder=problem.tool is not None)
        state._rebuild_above()
        return state

    def _rebuild_above(self) -> None:
        self.above = {s: b for b, s in self.support.items() if s not in (TABLE, HAND)}

    def copy(self) -> WorldState:
        return WorldState(
            problem=self.problem,
            support=dict(self.support),
            pose=dict(self.pose),
            held=self.held,
            tool_in_holder=self.tool_in_holder,
            above=dict(self.above),
            turned=dict(self.turned),
        )

    # --- queries -------------------------------------------------------------------------------
    def is_tool(self, name: str) -> bool:
        return self.problem.tool is not None and name == self.problem.tool.name

    def is_block(self, name: str) -> bool:
        return name in self.support

    def columns(self) -> list[str]:
        """Names of the table-level blocks, each the base of a column."""
        return [b for b, s in self.support.items() if s == TABLE]

    def column_base(self, block: str) -> str:
        """The table-level block under ``block`` (``block`` itself if it is on the table)."""
        b = block
        while self.support[b] not in (TABLE, HAND):
            b = self.support[b]
        return b

    def left_by_pull(self, block: str) -> bool:
        """Whether ``block`` stands on the table where a pull left it (not taken by the hand since): its
        position is the pull's target only to within the drag's precision
        (:data:`~dlgp_interfaces.hand.PULL_END_SLACK`)."""
        return block in self.turned and self.support.get(block) == TABLE

    def column(self, base: str) -> list[str]:
        """The blocks of the column on ``base``, bottom to top."""
        out = [base]
        while out[-1] in self.above:
            out.append(self.above[out[-1]])
        return out

    def top_of(self, block: str) -> str:
        """The top block of the column that contains ``block``."""
        b = block
        while b in self.above:
            b = self.above[b]
        return b

    def is_clear(self, block: str) -> bool:
        """Nothing is stacked on ``block``."""
        return block not in self.above

    def settled_tower(self) -> int:
        """How many blocks of the goal's tower stand where the goal wants them, from the bottom up: the
        first within ``BASE_TOL`` of the base on the table, each next on the one before (0 for a
        holding goal)."""
        goal = self.problem.goal
        if not isinstance(goal, TowerGoal):
            return 0
        order = goal.order
        for i, name in enumerate(order):
            if i == 0:
                ok = self.support.get(name) == TABLE and (
                    float(np.linalg.norm(self.xy(name) - np.asarray(goal.base))) <= BASE_TOL
                )
            else:
                ok = self.support.get(name) == order[i - 1]
            if not ok:
                return i
        return len(order)

    def top_height(self, block: str) -> float:
        """Height (m) of the top surface of ``block`` above the table."""
        z = 0.0
        b: str | None = block
        while b is not None and b not in (TABLE, HAND):
            z += self.problem.block(b).height
            nxt = self.support[b]
            b = None if nxt in (TABLE, HAND) else nxt
        return z

    def column_height(self, base: str) -> float:
        """top(C): sum of the heights (m) of the column on ``base``."""
        return sum(self.problem.block(b).height for b in self.column(base))

    def xy(self, name: str) -> np.ndarray:
        """Planar position (m) of a block's centre, or of the tool's holder when the tool rests there."""
        if self.is_tool(name):
            assert self.problem.tool is not None
            return np.array(self.problem.tool.holder[:2], dtype=float)
        p = self.pose[name]
        return np.array([p[0], p[1]], dtype=float)

    def yaw(self, name: str) -> float:
        """The block's yaw (rad) by the rules: its own, kept through every action."""
        return self.pose[name][2]

    def seated_yaw(self, name: str) -> float:
        """The yaw (rad) the block has on the robot's table: on the table its own, or, after a pull, the
        one of its four equivalent yaws square with the pull's heading (a block dragged by the hook's
        foot turns flush with it: Tower-Tool-8 seed 5's H, 36 deg off, turned 38 deg); on a column, the
        one of its four equivalent yaws nearest its own, square with the column's base (the controller
        seats a stacked block square on its support, and puts a block down on the table at the yaw the
        plan gives, its own). The hand's rules grasp a block at this yaw. For a block taken from a
        column straight onto another, the controller turns it from its seated yaw rather than from its
        own, which may differ from this by a quarter turn when the two bases are turned by about
        45 degrees to each other."""
        own = self.pose[name][2]
        base = self.column_base(name)
        if self.support[name] == HAND:
            return own
        base_yaw = self.turned.get(base, self.pose[base][2])
        if base == name:
            return base_yaw
        return nearest_equivalent(base_yaw, own, math.pi / 2.0)

    def target_xy(self, target: Target) -> np.ndarray:
        """Planar position (m) of a target."""
        if isinstance(target, TableTarget):
            return np.array(target.pose[:2], dtype=float)
        if isinstance(target, BlockTarget):
            return self.xy(target.block)
        assert self.problem.tool is not None
        return np.array(self.problem.tool.holder[:2], dtype=float)

    # --- transitions ---------------------------------------------------------------------------
    def apply(self, action: Action) -> WorldState:
        """succ(s, a): the state after ``action`` (which the caller has checked to be feasible)."""
        nxt = self.copy()
        obj = action.object
        if action.kind in ("move", "pick"):
            nxt._take(obj)
        if action.kind in ("move", "place"):
            assert action.to is not None
            nxt._put(obj, action.to)
        if action.kind == "pull":
            assert isinstance(action.to, TableTarget)
            x, y, _ = action.to.pose
            x0, y0, _ = self.pose[obj]
            if math.hypot(x - x0, y - y0) > 1e-9:
                heading = math.atan2(y - y0, x - x0)
                nxt.turned[obj] = nearest_equivalent(heading, self.seated_yaw(obj), math.pi / 2.0)
            nxt.pose[obj] = (x, y, self.pose[obj][2])
        return nxt

    def _take(self, obj: str) -> None:
        self.held = obj
        if self.is_tool(obj):
            self.tool_in_holder = False
            return
        below = self.support[obj]
        if below not in (TABLE, HAND):
            del self.above[below]
        self.support[obj] = HAND

    def _put(self, obj: str, target: Target) -> None:
        self.held = None
        if isinstance(target, HolderTarget):
            self.tool_in_holder = True
            return
        if isinstance(target, TableTarget):
            self.turned.pop(obj, None)  # put down at the yaw the plan gives: its own
            self.support[obj] = TABLE
            self.pose[obj] = (target.pose[0], target.pose[1], self.pose[obj][2])
        else:
            s = target.block
            self.support[obj] = s
            self.above[s] = obj
            sx, sy, _ = self.pose[s]
            self.pose[obj] = (sx, sy, self.pose[obj][2])


def _stacked_yaw(name: str, by_name: dict[str, Any]) -> float:
    """A block declared ``on`` S has S's yaw (problem-file rule), recursively down to the table."""
    spec = by_name[name]
    while spec.pose is None:
        spec = by_name[spec.on]
    return float(spec.pose[2])
