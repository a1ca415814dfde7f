"""The hand's rules (:mod:`dlgp_planner.grasps`) as forbidden regions of a table placement.

A table placement of block b at centre u, released with grasp option k, is clear for the hand iff

- no column touches the hand at u: for a column c whose top is above the palm's (the fingers')
  floor, u lies outside ``square(c) ⊕ palm(k)`` (``⊕ fingers(k)``): the centres at which the hand's
  rectangle, centred at u, meets c's footprint; and no column touches the arm: u lies outside c's arm
  shadow (:func:`~dlgp_interfaces.hand.arm_shadow`: the TCP positions, beyond c as seen from the base,
  at which the wrist or the forearm comes down on c) (:func:`release_regions`);
- the arm reaches u: its radius is within the reach annulus at the TCP's height
  (:func:`reach_floor_region`; the annulus's outer radius exceeds the spec's ``r_max`` at table
  heights), and the hand's yaw stays within :data:`~dlgp_planner.grasps.PLACE_REL_MAX` of radial:
  u outside the cone of azimuths where it would not (:func:`wedge_region`);
- b at u blocks no grasp the plan may still need (:func:`future_grasp_regions`): the pick of every
  block on top of a column (any of them may have to move out of another's way) and of the goal's
  blocks not in place yet (the grasp axes the arm reaches), the next place on the tower base, the
  hook's holder. A site keeps
  at least one of its two grasp axes: when both are clear now, b may not block both (u outside the
  intersection of the two regions); when one is, b may not block it; when neither is (the site must be
  cleared first anyway), b may not block the axis with fewer columns in the way, the one the TaskGraph
  clears.

Every region is an open convex polygon (Minkowski sums of convex polygons, their intersections, a cone
of angle π/2), the form the placement solvers take exactly (:mod:`dlgp_planner.placement`). The rules
are conjunctions for one option k; the choice of k is a disjunction, which the TaskGraph solves by
solving one placement per option and keeping the best (:func:`placement_options`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np
from dlgp_interfaces.actions import Action
from dlgp_interfaces.hand import (
    AXES,
    PLACE_REL_MAX,
    PLAN_SLACK,
    REL_MIN,
    GraspSite,
    Neighbour,
    arm_shadow,
    grasp_depth,
    grasp_opening,
    grasp_reachable,
    minkowski_sum,
    reach_annulus,
    rectangle,
)
from dlgp_interfaces.problem import HoldingGoal, TowerGoal
from dlgp_interfaces.transforms import nearest_equivalent

from dlgp_planner import geometry as geo
from dlgp_planner import polygons as pg
from dlgp_planner.grasps import (
    blockers,
    column_neighbours,
    hand_yaw,
    pick_options,
    pick_rel_max,
    pick_site,
    site_slack,
    tool_site,
)
from dlgp_planner.placement import N_RMIN, ForbiddenRegion, PlacementProblem
from dlgp_planner.state import HAND, WorldState

WEDGE_RADIUS = 5.0
"""Radius (m) of the cone polygon of :func:`wedge_region`: beyond any workspace."""


def without(state: WorldState, obj: str) -> WorldState:
    """``state`` with block ``obj`` lifted off (in the hand): the scene its placement is made in."""
    if state.support.get(obj) == HAND or state.held == obj:
        return state
    return state.apply(Action("pick", obj))


def release_regions(state: WorldState, obj: str, option: int) -> list[ForbiddenRegion]:
    """Centres of a table placement of ``obj`` at which the hand, releasing it with ``option``, would
    touch a column of ``state`` (``obj`` lifted off)."""
    scene = without(state, obj)
    spec = state.problem.block(obj)
    origin = GraspSite(
        0.0,
        0.0,
        hand_yaw(state.yaw(obj), option),
        spec.height - grasp_depth(spec.height),
        grasp_opening(spec.size),
        PLAN_SLACK,
    )
    out: list[ForbiddenRegion] = []
    for base, n in column_neighbours(scene, (obj,)):
        out += _release_regions_of(base, n, origin)
    return out


@functools.lru_cache(maxsize=65536)
def _release_regions_of(base: str, n: Neighbour, origin: GraspSite) -> tuple[ForbiddenRegion, ...]:
    """:func:`release_regions` of one column (memoised: a column that did not move, met again in
    another state of the search, has the same regions; the regions are never modified)."""
    out = []
    shadow = arm_shadow(n, origin.tcp_z, PLAN_SLACK)
    if shadow is not None:
        out.append(ForbiddenRegion.from_polygon(f"arm({base})", shadow))
    rect = origin.hand_reach_of(n.top)
    if rect is not None:
        square = rectangle(n.x, n.y, n.yaw, n.size / 2.0, n.size / 2.0)
        out.append(ForbiddenRegion.from_polygon(f"hand({base})", minkowski_sum(square, rect)))
    return tuple(out)


def wedge_region(hand_yaw_: float, max_rel: float = PLACE_REL_MAX) -> ForbiddenRegion:
    """Centres at whose azimuth a hand at ``hand_yaw_`` is outside the wrist's window
    (:func:`~dlgp_interfaces.hand.wrist_allows`: ``hand_yaw_ - azimuth`` from ``max(-max_rel, REL_MIN)``
    to ``max_rel``): an open cone at the origin, of angle 2π minus the window's width, at most π (convex)."""
    low = max(-max_rel, REL_MIN)
    assert max_rel - low >= math.pi, "the wedge is convex only for a window of at least π"
    angles = np.linspace(hand_yaw_ - low, hand_yaw_ - max_rel + 2.0 * math.pi, 5)
    far = WEDGE_RADIUS * np.column_stack([np.cos(angles), np.sin(angles)])
    return ForbiddenRegion.from_polygon("wedge", np.vstack([np.zeros((1, 2)), far]))


def reach_floor_region(state: WorldState, obj: str) -> ForbiddenRegion | None:
    """The disk (circumscribed polygon) inside which the arm does not reach the TCP releasing ``obj``
    on the table, when it is larger than the spec's ``r_min`` disk."""
    spec = state.problem.block(obj)
    lo, _ = reach_annulus(spec.height - grasp_depth(spec.height))
    if lo <= state.problem.r_min:
        return None
    disk = pg.circumscribed_polygon(np.zeros(2), lo + geo.PLANNER_MARGIN, N_RMIN)
    return ForbiddenRegion.from_polygon("reach", disk)


def _needed_sites(scene: WorldState, obj: str) -> list[tuple[str, list[GraspSite], list[list[str]]]]:
    """The grasps the plan still needs in ``scene`` (``obj`` lifted off), each as (name, one site per
    grasp axis, the columns in the way of each axis)."""
    p = scene.problem
    out: list[tuple[str, list[GraspSite], list[list[str]]]] = []

    picks: set[str] = set()

    def add_pick(name: str) -> None:
        if name == obj or name in picks or scene.support.get(name) == HAND or not scene.is_block(name):
            return
        picks.add(name)
        base = scene.column_base(name)
        by_axis: dict[int, GraspSite] = {}
        for k in pick_options(scene, name):
            site = pick_site(scene, name, k)
            if grasp_reachable(site, pick_rel_max(scene, name)):
                by_axis.setdefault(k % 2, site)
        # an axis the arm does not reach is no grasp to keep: the one it reaches is the last one
        sites = [by_axis[a] for a in AXES if a in by_axis]
        if sites:
            out.append((f"pick {name}", sites, [blockers(scene, s, (base,)) for s in sites]))

    for base in scene.columns():
        add_pick(scene.top_of(base))
    if isinstance(p.goal, TowerGoal):
        order = p.goal.order
        settled = scene.settled_tower()
        for name in order[settled:]:
            add_pick(name)
        if settled < len(order):
            nxt = p.block(order[settled])
            below = 0.0 if settled == 0 else scene.top_height(order[settled - 1])
            yaw = scene.seated_yaw(nxt.name)
            if settled > 0:
                yaw = nearest_equivalent(scene.seated_yaw(order[settled - 1]), yaw, math.pi / 2.0)
            tcp_z = below + nxt.height - grasp_depth(nxt.height)
            bx, by = p.goal.base
            slack = site_slack(scene, order[settled - 1]) if settled > 0 else PLAN_SLACK
            sites = [GraspSite(bx, by, hand_yaw(yaw, a), tcp_z, grasp_opening(nxt.size), slack) for a in AXES]
            skip = (order[0],) if settled > 0 else ()
            out.append(("tower base", sites, [blockers(scene, s, skip) for s in sites]))
    elif isinstance(p.goal, HoldingGoal):
        add_pick(p.goal.block)
    if p.tool is not None:
        site = tool_site(scene)
        out.append(("hook", [site], [blockers(scene, site, ())]))
    return out


def grasp_keep_regions(state: WorldState, obj: str, sites: Sequence[GraspSite]) -> list[ForbiddenRegion]:
    """Centres of a table placement of ``obj`` at which it would be in the way of the hand at one of
    ``sites`` (grasps that moving ``obj`` clears: it must not go back into their way)."""
    spec = state.problem.block(obj)
    square = rectangle(0.0, 0.0, state.yaw(obj), spec.size / 2.0, spec.size / 2.0)
    out = []
    for site in sites:
        for rect in site.reach_of(spec.height):
            out.append(ForbiddenRegion.from_polygon("keep grasp", minkowski_sum(rect, square)))
    return out


def future_grasp_regions(state: WorldState, obj: str) -> list[ForbiddenRegion]:
    """Centres of a table placement of ``obj`` at which it would take from a grasp the plan still needs
    its last clear axis (see the module docstring)."""
    scene = without(state, obj)
    spec = state.problem.block(obj)
    square = rectangle(0.0, 0.0, state.yaw(obj), spec.size / 2.0, spec.size / 2.0)
    out = []
    for name, sites, in_the_way in _needed_sites(scene, obj):
        regions = [[minkowski_sum(rect, square) for rect in site.reach_of(spec.height)] for site in sites]
        clear = [a for a, blocked in enumerate(in_the_way) if not blocked]
        if len(clear) >= 2:
            # b blocks both axes: it is in one of the first's polygons and in one of the second's
            for first in regions[clear[0]]:
                for second in regions[clear[1]]:
                    normals, offsets = pg.outward_halfplanes(second)
                    both = first
                    for n, o in zip(normals, offsets, strict=True):
                        both = pg.clip(both, n, o)
                    if len(both) >= 3:
                        out.append(ForbiddenRegion.from_polygon(f"keep({name})", both))
            continue
        keep = clear[0] if clear else min(range(len(sites)), key=lambda a: (len(in_the_way[a]), a))
        for region in regions[keep]:
            out.append(ForbiddenRegion.from_polygon(f"keep({name})", region))
    return out


def placement_options(
    state: WorldState, obj: str, base: PlacementProblem, options: list[int] | None, held_yaw: bool = True
) -> list[tuple[int | None, PlacementProblem]]:
    """The placement problems of ``obj``, one per grasp option in ``options`` (the options usable at its
    pick), each ``base`` with the hand's regions for that option; ``options`` None: ``obj`` is in the
    hand with an unknown option, so both axes must be clear (one problem, no yaw cone).

    ``held_yaw`` False (a pull's end, where the block is not let go by the hand but picked up later
    with whichever option suits): the options stand for grasp axes, without the yaw cone."""
    common = future_grasp_regions(state, obj)
    floor = reach_floor_region(state, obj)
    if floor is not None:
        common.append(floor)
    if options is None:
        forbidden = base.forbidden + common + release_regions(state, obj, 0) + release_regions(state, obj, 1)
        return [(None, replace(base, forbidden=forbidden, _halfplanes=None))]
    out: list[tuple[int | None, PlacementProblem]] = []
    for k in options:
        extra = release_regions(state, obj, k)
        if held_yaw:
            extra.append(wedge_region(hand_yaw(state.yaw(obj), k)))
        out.append((k, replace(base, forbidden=base.forbidden + common + extra, _halfplanes=None)))
    return out
