"""Where a pull can start and end: the hand holding the hook must stand where the arm reaches.

The controller drags a block toward the robot with the hook's foot behind the block's far face: the hand
(the hook's grasp point) stands ``cx`` inward of the block's centre along the pull and ``ay`` to its
side, where ``cx = hook_reach - width/2 - e`` (``e``: the block's half extent along the pull, between
size/2 and size/√2 with its yaw) and ``ay`` puts the foot across the block's middle (see
:mod:`dlgp_interfaces.hook`). The hand's TCP is at the hook's drag height, pointing down, turned by
:func:`~dlgp_interfaces.hook.tool_grasp_delta` from the pull's direction. So a pull that ends at radius
``r_to`` puts the hand at ``sqrt((r_to - cx)^2 + ay^2)`` from the base, and one that starts at ``r0``
at ``sqrt((r0 - cx + gap)^2 + ay^2)``; both must lie in the arm's reach annulus from that height up
(the hook comes down there and is lifted off there, :func:`dlgp_interfaces.hand.reach_annulus`)
whatever the block's yaw. The spec only asks ``r_to <= r_max - 0.02``
and ``r0 <= r_max + hook_reach``: these bounds are the project's, stricter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cache

from dlgp_interfaces.actions import TableTarget, Target
from dlgp_interfaces.hand import REACH_MARGIN, reach_annulus
from dlgp_interfaces.hook import DRAG_HEIGHT, HOOK_GAP, HookGeometry, tool_grasp_delta
from dlgp_interfaces.problem import Problem

from dlgp_planner import geometry as geo
from dlgp_planner.feasibility import Conflict
from dlgp_planner.placement import PlacementProblem
from dlgp_planner.state import WorldState

HAND_REL_SPREAD = 0.4
"""The hand's yaw to its own radial direction differs from the pull's by up to this (rad): the hand
stands ``ay`` to the side of the pull line."""


@dataclass(frozen=True)
class PullReach:
    """``r_to_min``: a pull ends at least this far from the base (m); ``r_start_max``: a block further
    than this cannot be pulled (m)."""

    r_to_min: float
    r_start_max: float


@cache
def pull_reach(problem: Problem) -> PullReach:
    """The pull limits of ``problem``'s hook and blocks on this arm."""
    tool = problem.tool
    if tool is None:
        return PullReach(math.inf, -math.inf)
    hook = HookGeometry()
    cx_max = tool.hook_reach - hook.width / 2.0 - problem.size / 2.0
    cx_min = tool.hook_reach - hook.width / 2.0 - problem.size / math.sqrt(2.0)
    ay = (hook.pad / 2.0 + hook.foot) / 2.0
    # the hand drags at the hook's drag height and then lifts the hook straight up: the whole segment
    lo, hi = reach_annulus(hook.height / 2.0 + DRAG_HEIGHT, HAND_REL_SPREAD, REACH_MARGIN, tool_grasp_delta(tool))
    r_to_min = cx_max + math.sqrt(max(0.0, lo * lo - ay * ay))
    r_start_max = cx_min - HOOK_GAP + math.sqrt(max(0.0, hi * hi - ay * ay))
    return PullReach(r_to_min, r_start_max)


def pull_hand_conflicts(state: WorldState, obj: str, to: Target | None = None) -> list[Conflict]:
    """Why the hand holding the hook cannot pull ``obj`` (to ``to``, if given) in ``state``:
    ``pull_hand_unreachable`` (the block is further than the hand reaches behind it, a proof that it can
    never be pulled) or ``pull_end_unreachable`` (``to`` is nearer the base than the hand can follow)."""
    limits = pull_reach(state.problem)
    r0 = geo.radius(state.xy(obj))
    out = []
    if r0 > limits.r_start_max + geo.CHECK_TOL:
        out.append(
            Conflict(
                "pull_hand_unreachable",
                obj,
                detail=f"r={r0:.4f} > {limits.r_start_max:.4f}, where the hand holding the hook reaches behind it",
            )
        )
    if isinstance(to, TableTarget) and geo.radius(to.pose) < limits.r_to_min - geo.CHECK_TOL:
        out.append(
            Conflict(
                "pull_end_unreachable",
                obj,
                detail=f"r(to)={geo.radius(to.pose):.4f} < {limits.r_to_min:.4f}, where the hand with the hook reaches",
            )
        )
    return out


def restrict_pull(prob: PlacementProblem, problem: Problem) -> PlacementProblem:
    """``prob`` (a pull's placement problem) with its end no nearer the base than ``r_to_min``."""
    assert prob.line is not None
    start, direction, s_lo, s_hi = prob.line
    r0 = geo.radius(start)
    s_max = r0 - pull_reach(problem).r_to_min - geo.PLANNER_MARGIN
    return replace(prob, line=(start, direction, s_lo, min(s_hi, s_max)), _halfplanes=None)
