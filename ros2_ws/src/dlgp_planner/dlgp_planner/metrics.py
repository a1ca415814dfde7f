"""Plan metrics of docs/spec/geometry.md: end-effector keyframes, EE displacement and makespan."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
from dlgp_interfaces.actions import Action

from dlgp_planner.state import WorldState


def action_keyframes(state: WorldState, action: Action, ee: np.ndarray) -> list[np.ndarray]:
    """The end-effector's xy keyframes (m) of ``action`` executed in ``state`` with the EE at ``ee``.

    move/place: the object's position, then the target's; pick: the object's position; pull: the
    object's position, then ``to``. A held object is where the end-effector is.
    """
    obj_xy = ee.copy() if state.held == action.object else state.xy(action.object)
    frames = [obj_xy]
    if action.to is not None:
        frames.append(state.target_xy(action.to))
    return frames


def keyframes(initial: WorldState, actions: Sequence[Action]) -> list[np.ndarray]:
    """All keyframes of a plan, starting at ``ee_home`` (assumes the actions are feasible)."""
    ee = np.asarray(initial.problem.ee_home, dtype=float)
    frames = [ee]
    state = initial
    for action in actions:
        new = action_keyframes(state, action, frames[-1])
        frames += new
        state = state.apply(action)
    return frames


def path_length(frames: Sequence[np.ndarray]) -> float:
    """sum of |k_{i+1} - k_i| (m)."""
    return float(sum(np.linalg.norm(b - a) for a, b in itertools.pairwise(frames)))


def ee_displacement(initial: WorldState, actions: Sequence[Action]) -> float:
    """EE displacement (m) of a plan executed from ``initial``."""
    return path_length(keyframes(initial, actions))
