"""Feasibility of actions and goals (the table of docs/spec/geometry.md), as lists of conflicts.

A conflict says why an action is infeasible in a state and names the block responsible, which is what
the conflict-driven TaskGraph needs for its sub-goal reasoning. The validator uses the same functions:
there is one implementation of the rules.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from dlgp_interfaces.actions import Action, HolderTarget, TableTarget, Target
from dlgp_interfaces.problem import HoldingGoal, TowerGoal
from dlgp_interfaces.transforms import angle_difference

from dlgp_planner import geometry as geo
from dlgp_planner.state import HAND, TABLE, WorldState


@dataclass(frozen=True)
class Conflict:
    """Why an action is infeasible: ``kind``, the ``object`` concerned and the ``blocker`` responsible."""

    kind: str
    object: str | None = None
    blocker: str | None = None
    detail: str = ""

    def __str__(self) -> str:
        parts = [self.kind]
        if self.object:
            parts.append(f"object={self.object}")
        if self.blocker:
            parts.append(f"blocker={self.blocker}")
        if self.detail:
            parts.append(self.detail)
        return " ".join(parts)


def obstructing_neighbours(
    state: WorldState, block: str, gaps: dict[tuple[str, str], float] | None = None
) -> list[str]:
    """Bases of the columns that obstruct picking ``block`` (the top of its column).

    Another column C obstructs iff gap(C_b, C) < clearance and top(C) > z_b (strictly taller).
    ``gaps`` memoises the footprint gaps (m) between column bases, for a caller whose columns do not
    move between calls (the removal relaxations).
    """
    p = state.problem
    base = state.column_base(block)
    z_b = state.top_height(block)
    c_b = state.pose[base]
    out = []
    reach = p.size * geo.SQRT2 + p.clearance
    for other in state.columns():
        if other == base:
            continue
        c = state.pose[other]
        if math.hypot(c[0] - c_b[0], c[1] - c_b[1]) >= reach:
            continue  # circumscribed circles are further apart than the clearance
        if state.column_height(other) <= z_b + geo.CHECK_TOL:
            continue
        gap = None if gaps is None else gaps.get((base, other))
        if gap is None:
            gap = geo.footprint_gap(c_b[:2], c_b[2], c[:2], c[2], p.size)
            if gaps is not None:
                gaps[(base, other)] = gaps[(other, base)] = gap
        if gap < p.clearance - geo.CHECK_TOL:
            out.append(other)
    return out


def reach_conflicts(state: WorldState, name: str, kind_prefix: str = "") -> list[Conflict]:
    """Conflicts of ``name``'s position with the reach annulus."""
    p = state.problem
    r = geo.radius(state.xy(name))
    if r > p.r_max + geo.CHECK_TOL:
        return [Conflict(f"{kind_prefix}too_far", name, detail=f"r={r:.4f} > r_max={p.r_max}")]
    if r < p.r_min - geo.CHECK_TOL:
        return [Conflict(f"{kind_prefix}too_close", name, detail=f"r={r:.4f} < r_min={p.r_min}")]
    return []


def pick_conflicts(state: WorldState, obj: str) -> list[Conflict]:
    """Preconditions of picking ``obj`` (``move`` and ``pick``)."""
    if not (state.is_block(obj) or state.is_tool(obj)):
        return [Conflict("unknown_object", obj)]
    out: list[Conflict] = []
    if state.held is not None:
        out.append(Conflict("hand_not_empty", obj, state.held))
    if state.is_tool(obj):
        if not state.tool_in_holder:
            out.append(Conflict("tool_not_in_holder", obj))
        else:
            out += reach_conflicts(state, obj)
        return out
    if state.support[obj] == HAND:
        return [Conflict("already_held", obj)]
    if not state.is_clear(obj):
        out.append(Conflict("not_clear", obj, state.above[obj]))
    out += reach_conflicts(state, obj)
    out += [Conflict("obstructed", obj, base) for base in obstructing_neighbours(state, obj)]
    return out


def table_target_conflicts(
    state: WorldState, obj: str, target: TableTarget, check_yaw: bool = True
) -> list[Conflict]:
    """Validity of a table target for ``obj``: reach, shrunk workspace, holder, keep-out squares, yaw."""
    p = state.problem
    u = np.array(target.pose[:2], dtype=float)
    out: list[Conflict] = []
    if check_yaw and angle_difference(target.pose[2], state.yaw(obj)) > geo.YAW_TOL:
        out.append(Conflict("target_yaw", obj, detail=f"yaw {target.pose[2]:.4f} != {state.yaw(obj):.4f}"))
    r = geo.radius(u)
    if not geo.is_reachable(u, p.r_min, p.r_max):
        out.append(Conflict("target_unreachable", obj, detail=f"r={r:.4f}"))
    bx, by = geo.shrunk_workspace(p.workspace_x, p.workspace_y, p.size)
    if not geo.in_box(u, bx, by):
        out.append(Conflict("target_outside_workspace", obj, detail=f"({u[0]:.4f}, {u[1]:.4f})"))
    if p.tool is not None:
        d = float(np.linalg.norm(u - np.asarray(p.tool.holder[:2])))
        if d < geo.HOLDER_CLEARANCE - geo.CHECK_TOL:
            out.append(Conflict("target_near_holder", obj, detail=f"{d:.4f} m from the holder"))
    a = geo.keepout_half_side(p.size, p.clearance)
    for base in state.columns():
        if base == obj:
            continue
        c = state.pose[base]
        if not geo.clear_of_keepout(u, c[:2], c[2], a):
            out.append(Conflict("target_in_keepout", obj, base))
    if isinstance(p.goal, TowerGoal):
        at_base = (
            obj == p.goal.order[0] and float(np.linalg.norm(u - np.asarray(p.goal.base))) <= geo.BASE_TOL
        )
        if not at_base and not geo.clear_of_keepout(u, p.goal.base, 0.0, a):
            out.append(Conflict("target_in_base_keepout", obj))
    return out


def target_conflicts(state: WorldState, obj: str, target: Target) -> list[Conflict]:
    """Validity of ``target`` for ``obj`` (``move``, ``place``)."""
    if isinstance(target, HolderTarget):
        return [] if state.is_tool(obj) else [Conflict("holder_is_for_the_tool", obj)]
    if state.is_tool(obj):
        return [Conflict("tool_only_to_holder", obj)]
    if isinstance(target, TableTarget):
        return table_target_conflicts(state, obj, target)
    s = target.block
    if not state.is_block(s):
        return [Conflict("unknown_target", obj, s)]
    if s == obj:
        return [Conflict("target_is_object", obj)]
    if state.support[s] == HAND:
        return [Conflict("target_held", obj, s)]
    out: list[Conflict] = []
    if not state.is_clear(s) and state.above[s] != obj:
        out.append(Conflict("target_not_clear", s, state.above[s]))
    out += reach_conflicts(state, s, "target_")
    return out


def pull_conflicts(state: WorldState, obj: str, target: Target | None) -> list[Conflict]:
    """Preconditions of pulling ``obj`` with the hook to ``target``."""
    p = state.problem
    if not state.is_block(obj):
        return [Conflict("unknown_object", obj)]
    out: list[Conflict] = []
    if p.tool is None or state.held != p.tool.name:
        out.append(Conflict("not_holding_tool", obj))
    if state.support[obj] != TABLE:
        out.append(Conflict("pull_not_on_table", obj, state.support[obj]))
    if not state.is_clear(obj):
        out.append(Conflict("not_clear", obj, state.above[obj]))
    hook = p.tool.hook_reach if p.tool is not None else 0.0
    r = geo.radius(state.xy(obj))
    if r > p.r_max + hook + geo.CHECK_TOL:
        out.append(Conflict("pull_too_far", obj, detail=f"r={r:.4f} > r_max + hook_reach"))
    if not isinstance(target, TableTarget):
        out.append(Conflict("pull_needs_table_target", obj))
        return out
    start = state.xy(obj)
    to = np.array(target.pose[:2], dtype=float)
    if geo.point_segment_distance(to, start, np.zeros(2)) > geo.PULL_LINE_TOL:
        out.append(Conflict("pull_off_line", obj))
    if geo.radius(to) > p.r_max - geo.PULL_MARGIN + geo.CHECK_TOL:
        out.append(Conflict("pull_target_too_far", obj, detail=f"r(to)={geo.radius(to):.4f}"))
    out += table_target_conflicts(state, obj, target)
    d_min = geo.pull_sweep_clearance(p.size, p.clearance)
    for base in state.columns():
        if base == obj:
            continue
        if geo.point_segment_distance(state.xy(base), start, to) < d_min - geo.CHECK_TOL:
            out.append(Conflict("pull_sweep_blocked", obj, base))
    return out


def unavoidable_pull_segment(state: WorldState, obj: str) -> tuple[np.ndarray, np.ndarray]:
    """The part (ends in m) of the segment that every pull of ``obj`` sweeps: from its centre toward the
    origin to where it first lies at ``r_max - PULL_MARGIN`` (the farthest a pull may end; just the centre
    when the block is there already). Every valid ``to`` lies within ``PULL_LINE_TOL`` of the ray and at
    ``r(to) <= r_max - PULL_MARGIN + CHECK_TOL``, so the pull's segment ``[centre, to]`` passes within
    ``2·PULL_LINE_TOL + CHECK_TOL`` (m) of every point of this one."""
    p = state.problem
    start = state.xy(obj)
    r0 = geo.radius(start)
    far = p.r_max - geo.PULL_MARGIN
    end = start * (far / r0) if r0 > far else start
    return start, end


def unavoidable_sweep_conflicts(state: WorldState, obj: str, slack: float = geo.CHECK_TOL) -> list[Conflict]:
    """``pull_sweep_blocked`` for every other column whose centre is nearer than the sweep clearance
    (``2·size/√2 + clearance``) minus ``slack`` (m) to :func:`unavoidable_pull_segment`: while it stands
    there no pull of ``obj`` is feasible, wherever it ends. With ``slack >= 2·PULL_LINE_TOL +
    2·CHECK_TOL`` this holds for every ``to`` the validator accepts (the proofs of
    :mod:`dlgp_planner.spec_relaxation`); by default it is the validator's own ``CHECK_TOL``, for pulls
    that end on the ray."""
    p = state.problem
    start, end = unavoidable_pull_segment(state, obj)
    d_min = geo.pull_sweep_clearance(p.size, p.clearance) - slack
    return [
        Conflict("pull_sweep_blocked", obj, base, "in the way of every pull")
        for base in state.columns()
        if base != obj and geo.point_segment_distance(state.xy(base), start, end) < d_min
    ]


def action_conflicts(state: WorldState, action: Action) -> list[Conflict]:
    """All reasons why ``action`` is infeasible in ``state`` (empty: feasible)."""
    obj = action.object
    if action.kind == "pull":
        return pull_conflicts(state, obj, action.to)
    if action.kind == "place":
        if state.held != obj:
            return [Conflict("not_held", obj, state.held)]
        assert action.to is not None
        return target_conflicts(state, obj, action.to)
    out = pick_conflicts(state, obj)
    if action.kind == "move":
        assert action.to is not None
        if not (state.is_block(obj) or state.is_tool(obj)):
            return out
        out += target_conflicts(state, obj, action.to)
    return out


def goal_conflicts(state: WorldState) -> list[Conflict]:
    """What keeps ``state`` from satisfying the problem's goal (empty: goal reached)."""
    p = state.problem
    out: list[Conflict] = []
    if isinstance(p.goal, TowerGoal):
        order = p.goal.order
        b0 = order[0]
        if state.support[b0] != TABLE:
            out.append(Conflict("goal_base_not_on_table", b0))
        elif float(np.linalg.norm(state.xy(b0) - np.asarray(p.goal.base))) > geo.BASE_TOL + geo.CHECK_TOL:
            out.append(Conflict("goal_base_misplaced", b0))
        for lower, upper in itertools.pairwise(order):
            if state.support[upper] != lower:
                out.append(Conflict("goal_not_stacked", upper, lower))
        if state.held is not None:
            out.append(Conflict("goal_hand_not_empty", state.held))
    elif isinstance(p.goal, HoldingGoal) and state.held != p.goal.block:
        out.append(Conflict("goal_not_holding", p.goal.block, state.held))
    if p.tool is not None and not state.tool_in_holder:
        out.append(Conflict("goal_tool_not_in_holder", p.tool.name))
    return out
