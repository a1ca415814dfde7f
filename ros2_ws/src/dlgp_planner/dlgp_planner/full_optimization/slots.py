"""The variables of a skeleton and the keyframe chain written in them.

Given a skeleton a_1..a_K (from DTS), every keyframe of the plan (the end-effector's xy, m, world
frame; see :mod:`dlgp_planner.metrics`) is fixed except where the skeleton lets a placement move:

- a table placement that the goal does not fix (the tower base is fixed) is a *slot* with two free
  coordinates u = (x, y), the placed block's centre;
- a pull (of an object at a fixed position) is a slot with one free stop s (m) along its ray,
  u = p0 + s d with d the unit direction toward the origin and s in [s_lo, s_hi]; a pull of a block
  whose position is itself a slot keeps its DTS target.

Every keyframe is then either a fixed point or exactly one slot's u: a block placed by a slot's
action is at u until it is moved again, a block stacked on it at its column's position (stacked blocks
share the column's xy), a held object is where the hand is. So the keyframes are affine in the
variables (u itself, or p0 + s d), which is what lets the objective sum_t |k_{t+1} - k_t| and the
placement rules be written on them directly.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from dlgp_interfaces.actions import Action, BlockTarget, TableTarget
from dlgp_interfaces.problem import Problem, TowerGoal

from dlgp_planner import geometry as geo
from dlgp_planner.placement import (
    PULL_CORRIDOR_EXTRA,
    ForbiddenRegion,
    keepout_square,
    pull_placement_problem,
    static_regions,
)
from dlgp_planner.pull_reach import restrict_pull
from dlgp_planner.state import WorldState

#: A pull's ray: (p0, unit direction d, s_lo, s_hi); the stop is p0 + s d (m) with s in [s_lo, s_hi].
PullLine = tuple[np.ndarray, np.ndarray, float, float]


@dataclass(eq=False)
class Slot:
    """A variable keyframe: a table placement (2 free coordinates) or a pull stop (1 along a ray).

    ``index`` is the slot's position in :attr:`Skeleton.slots` (and in every list of slot values),
    ``action`` the index of its action in the skeleton, ``dts`` the DTS placement (m, world xy),
    ``line`` the pull's ray (None for a table placement), ``relaxation`` the forbidden regions fixed at
    its time: the static regions (r_min, holder, hook, tower base; with the planner margin) and the
    keep-outs K(c) of the columns standing at fixed positions (without it). Together with P they are
    the relaxed feasible set on which domain reduction bounds the slot's detour (the program itself
    keeps out of K(c) plus the margin, and of variable columns too). Slots compare by identity.
    """

    index: int
    action: int
    dts: np.ndarray
    line: PullLine | None = None
    relaxation: list[ForbiddenRegion] = field(default_factory=list)

    def point(self, s: float) -> np.ndarray:
        """The pull stop p0 + s d (m) of a pull slot."""
        assert self.line is not None
        p0, d, _, _ = self.line
        return np.asarray(p0 + s * d)

    def stop_of(self, u: np.ndarray) -> float:
        """The s (m along the ray) of the point u of a pull slot: (u - p0) . d."""
        assert self.line is not None
        p0, d, _, _ = self.line
        return float((u - p0) @ d)


#: A keyframe of the chain: a fixed point (m, world xy) or the position of a slot.
Keyframe = np.ndarray | Slot


@dataclass
class Skeleton:
    """A skeleton's keyframe chain written in its slots.

    ``states[i]`` is the world before action i (``states[K]`` after the last); ``frames`` are the
    keyframes from ``ee_home`` on, as in :func:`dlgp_planner.metrics.keyframes`; ``slot_of_action``
    maps an action index to its slot.
    """

    problem: Problem
    actions: list[Action]
    states: list[WorldState]
    frames: list[Keyframe]
    slots: list[Slot]
    slot_of_action: dict[int, Slot]

    def keyframes_at(self, values: Sequence[np.ndarray]) -> list[np.ndarray]:
        """The keyframes (m) with every slot at ``values[slot.index]``."""
        return [values[f.index] if isinstance(f, Slot) else f for f in self.frames]

    def with_values(self, values: Sequence[np.ndarray]) -> list[Action]:
        """The skeleton's actions with every slot's target at ``values[slot.index]`` (yaw kept)."""
        return with_values(self.actions, self.slots, values)

    def dts_values(self) -> list[np.ndarray]:
        """The slots' DTS placements, in slot order."""
        return [slot.dts for slot in self.slots]


def with_values(actions: list[Action], slots: list[Slot], values: Sequence[np.ndarray]) -> list[Action]:
    """``actions`` with each slot's table target moved to its value (m, world xy; the yaw is kept)."""
    out = list(actions)
    for slot, u in zip(slots, values, strict=True):
        a = actions[slot.action]
        assert isinstance(a.to, TableTarget)
        out[slot.action] = Action(a.kind, a.object, TableTarget((float(u[0]), float(u[1]), a.to.pose[2])))
    return out


def is_goal_fixed(problem: Problem, action: Action) -> bool:
    """Whether ``action`` puts the tower's bottom block on the goal's base (a keyframe fixed by the goal)."""
    if not isinstance(action.to, TableTarget) or action.kind == "pull":
        return False
    goal = problem.goal
    return (
        isinstance(goal, TowerGoal)
        and action.object == goal.order[0]
        and float(np.linalg.norm(np.asarray(action.to.pose[:2]) - np.asarray(goal.base))) <= geo.BASE_TOL
    )


def world_states(problem: Problem, actions: Sequence[Action]) -> list[WorldState]:
    """The world before each action and after the last (K + 1 states)."""
    states = [WorldState.initial(problem)]
    for a in actions:
        states.append(states[-1].apply(a))
    return states


def build_skeleton(
    problem: Problem, actions: list[Action], states: list[WorldState] | None = None, hand: bool = False
) -> Skeleton:
    """The slots of ``actions`` and its keyframe chain (``states`` from :func:`world_states` if given).

    A pull slot's range [s_lo, s_hi] is the pull's valid range (with ``hand``: ending where the hand
    with the hook follows, :func:`dlgp_planner.pull_reach.restrict_pull`), its upper end cut to the
    corridor the planner reserves (r >= r_max - PULL_MARGIN - PULL_CORRIDOR_EXTRA), and widened to
    contain the DTS stop.
    """
    if states is None:
        states = world_states(problem, actions)
    init = states[0]
    a_plain = geo.keepout_half_side(problem.size, problem.clearance)
    slots: list[Slot] = []
    slot_of_action: dict[int, Slot] = {}
    pos: dict[str, Keyframe] = {b: init.xy(b) for b in init.support}
    frames: list[Keyframe] = [np.asarray(problem.ee_home, dtype=float)]
    for i, a in enumerate(actions):
        s = states[i]
        obj_pos: Keyframe = (
            frames[-1] if s.held == a.object else (pos[a.object] if s.is_block(a.object) else s.xy(a.object))
        )
        frames.append(obj_pos)
        if a.to is None:
            continue
        target: Keyframe
        if isinstance(a.to, TableTarget) and not is_goal_fixed(problem, a):
            line = None
            if a.kind == "pull":
                if isinstance(pos[a.object], Slot):
                    target = np.asarray(a.to.pose[:2], dtype=float)
                    pos[a.object] = target
                    frames.append(target)
                    continue
                prob = pull_placement_problem(s, a.object, [s.xy(a.object)], resting_hook=hand)
                if hand:
                    prob = restrict_pull(prob, problem, s, a.object)
                assert prob.line is not None
                p0, d, s_lo, s_hi = prob.line
                r0 = geo.radius(p0)
                corridor = r0 - (problem.r_max - geo.PULL_MARGIN - PULL_CORRIDOR_EXTRA)
                s_dts = float((np.asarray(a.to.pose[:2]) - p0) @ d)
                line = (p0, d, min(s_lo, s_dts), max(min(s_hi, corridor), s_dts))
            slot = Slot(len(slots), i, np.asarray(a.to.pose[:2], dtype=float), line)
            slot.relaxation = static_regions(s, a.object, resting_hook=hand) + [
                ForbiddenRegion.from_polygon(c, keepout_square(xy, s.yaw(c), a_plain))
                for c in s.columns()
                if c != a.object and not isinstance(xy := pos[c], Slot)
            ]
            slots.append(slot)
            slot_of_action[i] = slot
            target = slot
        elif isinstance(a.to, BlockTarget):
            target = pos[a.to.block]
        else:
            target = s.target_xy(a.to)
        frames.append(target)
        if s.is_block(a.object):
            pos[a.object] = target
    return Skeleton(problem, list(actions), states, frames, slots, slot_of_action)


def event_positions(skeleton: Skeleton) -> dict[tuple[object, ...], Keyframe]:
    """Where things are in the skeleton's keyframes: ``(i, "pick")`` the object picked by action i (a
    move or pick), ``(i, "place")`` where action i lets it go (a move or place), and
    ``("column", i, c)`` the base of column c before action i (a place's columns: with the object lifted
    off). Each is a fixed point or a slot."""
    problem, states = skeleton.problem, skeleton.states
    init = states[0]
    pos: dict[str, Keyframe] = {b: init.xy(b) for b in init.support}
    out: dict[tuple[object, ...], Keyframe] = {}
    for i, a in enumerate(skeleton.actions):
        s = states[i]
        for c in s.columns():
            out[("column", i, c)] = pos[c]
        if s.is_block(a.object) and a.kind in ("move", "pick"):
            out[(i, "pick")] = pos[a.object]
        if a.to is None:
            continue
        here = skeleton.slot_of_action.get(i)
        target: Keyframe
        if here is not None:
            target = here
        elif isinstance(a.to, BlockTarget):
            target = pos[a.to.block]
        else:
            target = s.target_xy(a.to)
        if a.kind in ("move", "place"):
            out[(i, "place")] = target
        if s.is_block(a.object):
            pos[a.object] = target
    del problem
    return out
