"""Shortening a solved plan without changing where it leads.

The tree search can leave a block moved twice in a row (a placement, then a better one found after a
backtrack; a block put on the tower base, then out of a pull's way). ``move(X -> p1), move(X -> p2)``
ends in the same state as ``move(X -> p2)`` alone, so the later actions are untouched; the merged move
is kept only if it is feasible by the planner's own rules in the state where the first one was taken
(the hand's option for the pick at X's first place and the release at p2 must exist together).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from dlgp_interfaces.actions import Action, TableTarget

from dlgp_planner.feasibility import Conflict
from dlgp_planner.state import WorldState

ConflictCheck = Callable[[WorldState, Action], list[Conflict]]


def merge_repeated_moves(
    initial: WorldState, actions: Sequence[Action], conflicts: ConflictCheck
) -> list[Action]:
    """``actions`` with every run of consecutive moves of one block merged into its last move, where
    ``conflicts`` (the planner's feasibility check) finds none for the merged move; a run that puts the
    block back where it was is dropped."""
    out: list[Action] = []
    states = [initial]
    for action in actions:
        if out and action.kind == "move" and out[-1].kind == "move" and out[-1].object == action.object:
            if _stays(states[-2], action):
                out.pop()
                states.pop()
                continue
            if not conflicts(states[-2], action):
                out[-1] = action
                states[-1] = states[-2].apply(action)
                continue
        out.append(action)
        states.append(states[-1].apply(action))
    return out


def _stays(state: WorldState, move: Action) -> bool:
    """Whether ``move`` puts its block back on the table where it stands in ``state``."""
    if not isinstance(move.to, TableTarget) or state.support.get(move.object) != "table":
        return False
    x, y, _ = state.pose[move.object]
    return math.hypot(move.to.pose[0] - x, move.to.pose[1] - y) <= 1e-9
