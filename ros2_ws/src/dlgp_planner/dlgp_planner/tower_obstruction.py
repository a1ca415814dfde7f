"""The tower under construction must not obstruct a goal block it still needs (both rules).

The spec's obstruction (:func:`~dlgp_planner.feasibility.obstructing_neighbours`): a column closer than
``clearance`` to a block and taller than the block's top keeps the block from being picked, and a pull
cannot take it away either (the tower's centre is within the sweep's clearance of the block's). A
tower only grows, so once it stands taller than a goal block that waits beside it, that block can be
taken only after the tower is taken apart again; a search that builds first must undo its own work,
and the greedy chain meets the state it left (a layout of the outside generator,
``dlgp-outside-gen tower_tool 4 --seed 3``: the base block B in place from the start, A beside it and
lower, D on A; DTS stacked D on B, unstacked it for A, and looped; the plan moves B and A apart first).

One look-ahead rule of the TaskGraph keeps it from getting there: an action that puts the tower's
bottom block on the base or a block on the tower, after which a goal block still to be placed is
obstructed by the tower, is a conflict (:func:`obstruction_conflicts`, kind ``tower_obstruction``,
blocker that goal block) whose sub-goal is to move that block first; its table placement keeps out
of the base's keep-out square already (the spec's rule for every block but the tower's bottom one).
A planning rule, not one of the spec's: plans that break it stay valid, DTS only does not propose them.
"""

from __future__ import annotations

import numpy as np
from dlgp_interfaces.actions import Action, BlockTarget, TableTarget
from dlgp_interfaces.problem import TowerGoal

from dlgp_planner import geometry as geo
from dlgp_planner.feasibility import Conflict, obstructing_neighbours
from dlgp_planner.state import HAND, TABLE, WorldState


def pending_blocks(state: WorldState) -> list[str]:
    """The goal's blocks not yet in their place in the tower (in the goal's order), none if the goal is
    not a tower."""
    goal = state.problem.goal
    if not isinstance(goal, TowerGoal):
        return []
    return list(goal.order[state.settled_tower() :])


def raised_tower(state: WorldState, action: Action, at_base: bool = True) -> str | None:
    """The tower's bottom block if ``action`` puts it on the base (within ``BASE_TOL``) or puts a block
    on its column, else None. ``at_base``: the column counts only while the bottom block stands at the
    base (the tower is begun); else any column whose base is the bottom block counts."""
    goal = state.problem.goal
    if not isinstance(goal, TowerGoal) or action.kind not in ("move", "place"):
        return None
    bottom = goal.order[0]
    if isinstance(action.to, TableTarget):
        near = float(np.hypot(action.to.pose[0] - goal.base[0], action.to.pose[1] - goal.base[1]))
        return bottom if action.object == bottom and near <= geo.BASE_TOL else None
    if isinstance(action.to, BlockTarget) and state.support.get(bottom) == TABLE:
        begun = not at_base or state.settled_tower() >= 1
        return bottom if begun and state.column_base(action.to.block) == bottom else None
    return None


def obstruction_conflicts(state: WorldState, action: Action) -> list[Conflict]:
    """``tower_obstruction`` conflicts of ``action`` in ``state``: the goal blocks still to be placed
    (not in the hand, not in the tower's column) that the tower would obstruct once ``action`` is done.
    Empty for an action that does not raise the tower."""
    bottom = raised_tower(state, action)
    if bottom is None:
        return []
    after = state.apply(action)
    out = []
    for name in pending_blocks(after):
        if name == action.object or after.support.get(name) == HAND or after.column_base(name) == bottom:
            continue
        if bottom in obstructing_neighbours(after, name):
            height = after.column_height(bottom)
            out.append(
                Conflict(
                    "tower_obstruction", name, name, f"the tower at {height:.3f} m would obstruct {name}"
                )
            )
    return out


__all__ = ["obstruction_conflicts", "pending_blocks", "raised_tower"]
