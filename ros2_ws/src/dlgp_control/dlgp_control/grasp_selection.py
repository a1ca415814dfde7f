"""How the hand takes an object from above: the hand's yaw relative to the object, and how much higher
than usual it closes so that the palm and fingers clear the neighbours.

Pure functions of plain inputs (no executor state). The options are the object's symmetries: for a
square block the yaws 90 degrees apart within :data:`~dlgp_interfaces.hand.PICK_REL_MAX` of the arm's
neutral heading (the direction from the base to the object), for the hook the one turn the planner
assumes too (:func:`dlgp_interfaces.hook.tool_grasp_delta`). An option is *usable* when the hand's rules
that the planner plans with hold (:func:`dlgp_interfaces.hand.site_usable`): at the usual grasp depth
no neighbour meets the palm, the fingers or the arm's links above them (a tall column between the
base and the grasp: the wrist and the forearm come down toward the base) and the arm reaches the TCP, at the grasp and, when the
goal is known, at the goal. The usable options are scored by how far the wrist turns from neutral at
the grasp and at the goal, by how much the pads' closing axis points at close neighbours as tall as
the pads' height, and, for a block, by how far it must be raised to clear the neighbours' tops
(:func:`dlgp_interfaces.hand.lowest_tcp`). When no option is usable the choice says why
(:attr:`GraspChoice.blocked`) and the pick is refused at once rather than tried.
Lengths in m, angles in rad, world frame (x forward, y left, z up).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from dlgp_description.panda import MAX_OPENING
from dlgp_interfaces.hand import (
    PICK_REL_MAX,
    PLACE_REL_MAX,
    GraspSite,
    Neighbour,
    blockers,
    grasp_reachable,
    lowest_tcp,
    wrist_allows,
)
from dlgp_interfaces.transforms import wrap_angle

PAD_REACH_MARGIN = 0.01
"""A neighbour whose top is within this of the pads' height (below it) still counts as in their way."""
NEAR = 0.07
"""A neighbour closer than the object's width plus this (centre to centre) steers the closing axis."""
NEAR_COST = 3.0
"""Cost per unit of |cos| between the closing axis and the direction to a near neighbour."""
RAISE_COST = 10.0
"""Cost per m of raising the grasp above its usual depth."""
UNREACHABLE_COST = 100.0
"""Cost of a grasp axis whose neighbours stay in the way even at the highest grasp allowed."""


@dataclass(frozen=True)
class GraspedObject:
    """The object to grasp: centre (x, y, z) in world (m), yaw (rad), ``width`` across the pads (m),
    ``height`` (m), and whether it is the tool (grasped at its frame's origin, never raised)."""

    x: float
    y: float
    z: float
    yaw: float
    width: float
    height: float
    is_tool: bool = False

    @property
    def top(self) -> float:
        """Height of the object's top face (m)."""
        return self.z + self.height / 2.0


@dataclass(frozen=True)
class NearbyObject:
    """Another block or the tool, as last seen: centre (x, y) in world (m), yaw (rad), ``width`` (m),
    ``top`` height (m), whether it is the tool (it then steers the closing axis but is not one of the
    :class:`dlgp_interfaces.hand.Neighbour` the hand must clear)."""

    x: float
    y: float
    yaw: float
    width: float
    top: float
    is_tool: bool = False
    name: str = ""
    under: bool = False
    """It stands under the object grasped (its own column): no neighbour of the grasp, but one of the
    place once the object is lifted off it."""


@dataclass(frozen=True)
class GoalHint:
    """Where the object goes after the grasp: its yaw there (rad), centre (x, y) in world (m), and, when
    known, the height of its centre there (m) and the objects it will stand on (not neighbours there)."""

    yaw: float
    x: float
    y: float
    z: float | None = None
    below: tuple[str, ...] = ()


@dataclass(frozen=True)
class GraspDepth:
    """``grasp_depth``: the pads close this far below a block's top (at most half its height);
    ``min_grasp_depth``: a raised grasp keeps the TCP at least this far below the top; ``open_margin``:
    opening beyond the object's width while approaching (m)."""

    grasp_depth: float
    min_grasp_depth: float
    open_margin: float


@dataclass(frozen=True)
class GraspChoice:
    """``yaw``: the hand's yaw relative to the object's (rad, one of its symmetries); ``raise_by``: how
    much higher than the usual depth the TCP closes (m, >= 0); ``blocked``: why no option is usable
    (None when the choice is one)."""

    yaw: float
    raise_by: float
    blocked: str | None = None


def grasp_height(height: float, is_tool: bool, grasp_depth: float) -> float:
    """Height (m) of the TCP above an object's centre for the usual top-down grasp: ``grasp_depth``
    below a block's top (at most down to its centre), the tool at its frame's origin."""
    return 0.0 if is_tool else height / 2.0 - min(grasp_depth, height / 2.0)


def grasp_options(is_tool: bool) -> list[float]:
    """Hand yaws relative to the object (rad) that grasp it alike: the symmetries of its cross-section."""
    return [0.0, math.pi] if is_tool else [k * math.pi / 2.0 for k in range(4)]


def wrist_turn(hand_yaw: float, x: float, y: float) -> float:
    """How far (rad) a hand at ``hand_yaw`` over (x, y) is turned from the arm's neutral wrist there
    (its x axis pointing away from the base)."""
    return abs(wrap_angle(hand_yaw - math.atan2(y, x)))


def _usability(
    obj: GraspedObject,
    psi: float,
    neighbours: Sequence[Neighbour],
    names: Sequence[str],
    at_place: Sequence[Neighbour],
    place_names: Sequence[str],
    goal: GoalHint | None,
    delta: float,
    depth: GraspDepth,
    opening: float,
) -> str | None:
    """None if the hand's rules hold for the hand yaw ``psi`` at the grasp and at ``goal``; else why not."""
    tcp_z = obj.z + grasp_height(obj.height, obj.is_tool, depth.grasp_depth)
    site = GraspSite(obj.x, obj.y, psi, tcp_z, opening)
    if not grasp_reachable(site, PICK_REL_MAX, margin=0.0):
        return "out of the arm's reach"
    hit = blockers(site, neighbours)
    if hit and not obj.is_tool:
        return (
            f"the {_parts(site, [neighbours[i] for i in hit])} would touch {', '.join(names[i] for i in hit)}"
        )
    if goal is None or goal.z is None or obj.is_tool:
        return None
    place = GraspSite(
        goal.x, goal.y, goal.yaw + delta, goal.z + grasp_height(obj.height, False, depth.grasp_depth), opening
    )
    if not grasp_reachable(place, PLACE_REL_MAX, margin=0.0):
        return "its place is out of the arm's reach"
    there = [(n, name) for n, name in zip(at_place, place_names, strict=True) if name not in goal.below]
    hit = blockers(place, [n for n, _ in there])
    if hit:
        parts = _parts(place, [there[i][0] for i in hit])
        return f"the {parts} would touch {', '.join(there[i][1] for i in hit)} at its place"
    return None


def _parts(site: GraspSite, touched: Sequence[Neighbour]) -> str:
    """ "hand", "arm" or "hand and arm": which parts at ``site`` touch the ``touched`` neighbours (the
    arm: its wrist or forearm over a tall column between the base and the grasp)."""
    parts = {site.part_touching(n) for n in touched}
    return " and ".join(p for p in ("hand", "arm") if p in parts) or "hand"


def choose_grasp(
    obj: GraspedObject,
    nearby: Sequence[NearbyObject],
    goal: GoalHint | None,
    depth: GraspDepth,
    options: Sequence[float] | None = None,
) -> GraspChoice:
    """The grasp of least cost among the usable ``options`` (default: :func:`grasp_options` within
    :data:`~dlgp_interfaces.hand.PICK_REL_MAX` of the neutral wrist for a block), the first one of them
    on a tie; if none is usable, the least cost of all, with :attr:`GraspChoice.blocked` saying why.

    Cost of a hand yaw ``psi = obj.yaw + delta``: the larger wrist turn at the grasp and at ``goal``
    (:func:`wrist_turn`); plus ``NEAR_COST`` * |cos| of the angle between the closing axis and each
    nearby object closer than ``obj.width + NEAR`` whose top reaches the pads; plus, for a block,
    ``RAISE_COST`` * the raise needed to clear the neighbours and ``UNREACHABLE_COST`` if the highest
    grasp allowed does not clear them (the raise is then capped there)."""
    centre = np.array([obj.x, obj.y])
    top = obj.top
    solid = [n for n in nearby if not n.is_tool]
    at_grasp = [n for n in solid if not n.under]
    neighbours = [Neighbour(n.x, n.y, n.yaw, n.width, n.top) for n in at_grasp]
    names = [n.name for n in at_grasp]
    # at the place the column the object came from stands, lowered by the object
    lowered = [
        Neighbour(n.x, n.y, n.yaw, n.width, min(n.top, obj.z - obj.height / 2.0) if n.under else n.top)
        for n in solid
    ]
    lowered_names = [n.name for n in solid]
    nominal = grasp_height(obj.height, obj.is_tool, depth.grasp_depth) + obj.z
    highest = top - depth.min_grasp_depth
    opening = min(MAX_OPENING, obj.width + depth.open_margin)
    if options is None:
        options = [
            d
            for d in grasp_options(obj.is_tool)
            if obj.is_tool or wrist_allows(wrap_angle(obj.yaw + d - math.atan2(obj.y, obj.x)), PICK_REL_MAX)
        ]
    scored: list[tuple[bool, float, GraspChoice]] = []
    reasons: list[str] = []
    for delta in options:
        psi = obj.yaw + delta
        cost = wrist_turn(psi, obj.x, obj.y)
        if goal is not None:
            cost = max(cost, wrist_turn(goal.yaw + delta, goal.x, goal.y))
        axis = np.array([math.sin(psi), -math.cos(psi)])  # the TCP's y axis: where the pads go
        for n in nearby:
            offset = np.array([n.x, n.y]) - centre
            distance = float(np.linalg.norm(offset))
            reaches_pads = n.top > top - depth.grasp_depth - PAD_REACH_MARGIN
            if 1e-6 < distance < obj.width + NEAR and reaches_pads:
                cost += NEAR_COST * abs(float(axis @ offset)) / distance
        raise_by = 0.0
        if not obj.is_tool:
            lowest, _ = lowest_tcp(obj.x, obj.y, psi, opening, neighbours)
            raise_by = max(0.0, min(lowest, highest) - nominal)
            cost += RAISE_COST * raise_by + (UNREACHABLE_COST if lowest > highest else 0.0)
        why = _usability(obj, psi, neighbours, names, lowered, lowered_names, goal, delta, depth, opening)
        if why is not None:
            reasons.append(f"yaw {math.degrees(delta):+.0f} deg: {why}")
        scored.append((why is None, cost, GraspChoice(delta, raise_by)))
    usable = [(cost, choice) for ok, cost, choice in scored if ok]
    if usable:
        return min(usable, key=lambda item: item[0])[1]
    _, choice = min(((cost, choice) for _, cost, choice in scored), key=lambda item: item[0])
    return GraspChoice(choice.yaw, choice.raise_by, "; ".join(reasons))
