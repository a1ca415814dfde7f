"""The hand's rules (:mod:`dlgp_planner.grasps`) as constraints of the skeleton's program (rules panda).

The skeleton fixes every action, the order, and so at each action which columns stand where and how
tall they are; the program moves the slots. Each *grasp event* of the skeleton (a block picked, put
down on the table or on a block, the hook taken from or put back into its holder) happens at a keyframe
that is fixed or one slot's position, with the hand's option fixed to one that DTS's plan allows there
(:func:`event_options`; a block keeps the option it was picked with until it is let go). For each event
and each column c standing then (the object's own column, and the one it goes onto, aside), the hand
must keep clear of c: the event's position p and c's position q satisfy ``p - q`` outside the polygon
``square(c) ⊕ hand(event, top of c)`` (:meth:`~dlgp_interfaces.hand.GraspSite.hand_reach_of`, with the
planner's slack), a disjunction over its edges as the keep-outs are. The arm's footprint depends on
where the event is (it lies along the radial line), so it is a constraint when exactly one of the two
positions is a slot (:func:`arm_polygon`: an absolute polygon); when both are, the optimised plan's
check (:func:`~dlgp_planner.grasps.hand_violations`) keeps DTS's plan if the arm would touch. A slot event also keeps within
the arm's reach from its height up (a disk outside, like r_min) and, when the block is let go there
with a known option, within the yaw cone (:func:`~dlgp_planner.hand_regions.wedge_region`). These are
exactly the rules a plan must keep (:func:`dlgp_planner.grasps.hand_violations`), for the options DTS
chose: the program cannot pick other options, so its optimum is the best over those.

The future-grasp regions that DTS puts on a placement (:func:`dlgp_planner.hand_regions.future_grasp_regions`)
are a look-ahead for a search that does not know the rest of the plan; here every later grasp is an
event of its own, so they are not needed.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from dlgp_interfaces.actions import Action, BlockTarget, HolderTarget, TableTarget
from dlgp_interfaces.hand import (
    PLAN_SLACK,
    GraspSite,
    Neighbour,
    arm_shadow,
    grasp_depth,
    grasp_opening,
    minkowski_sum,
    reach_annulus,
    rectangle,
)
from dlgp_interfaces.hook import HOOK_GAP
from dlgp_interfaces.transforms import nearest_equivalent

from dlgp_planner import geometry as geo
from dlgp_planner import polygons as pg
from dlgp_planner.grasps import column_size, hand_yaw, option_checks, pick_options, site_slack, tool_site
from dlgp_planner.hand_regions import wedge_region, without
from dlgp_planner.placement import N_RMIN
from dlgp_planner.pull_reach import pull_sweep
from dlgp_planner.state import WorldState


@dataclass(frozen=True)
class GraspEvent:
    """The hand going down at action ``action``: ``kind`` pick or place, the object, the site with its
    position at the origin (the event's keyframe gives the position), the state whose columns count,
    and the columns that do not (the object's own, the one it goes onto)."""

    action: int
    kind: str
    object: str
    site: GraspSite
    scene: WorldState
    skip: tuple[str, ...]
    option: int | None


def event_options(actions: list[Action], states: list[WorldState]) -> dict[int, int]:
    """The grasp option of every move, pick and place of a block in the skeleton: for a move, the first
    usable one at its pick and place (the one DTS's plan keeps); a place uses the option of the pick
    before it; a pick without a usable option (a plan that does not keep the rules) gets none."""
    out: dict[int, int] = {}
    held: dict[str, int] = {}
    for i, a in enumerate(actions):
        s = states[i]
        if s.is_tool(a.object) or a.kind == "pull":
            continue
        if a.kind in ("move", "pick"):
            target = a.to if isinstance(a.to, TableTarget | BlockTarget) else None
            checks = option_checks(s, a.object, target, pick_options(s, a.object))
            usable = [c.option for c in checks if c.usable]
            if usable:
                out[i] = usable[0]
                held[a.object] = usable[0]
        elif a.kind == "place" and a.object in held:
            out[i] = held.pop(a.object)
    return out


def grasp_events(actions: list[Action], states: list[WorldState]) -> Iterator[GraspEvent]:
    """The grasp events of the skeleton, each with its site at the origin (see the module docstring)."""
    options = event_options(actions, states)
    for i, a in enumerate(actions):
        s = states[i]
        if a.kind == "pull":
            continue
        if s.is_tool(a.object):
            site = tool_site(s)
            yield GraspEvent(i, a.kind, a.object, _at_origin(site), s, (), None)
            continue
        k = options.get(i)
        if k is None:
            continue
        spec = s.problem.block(a.object)
        if a.kind in ("move", "pick"):
            yaw = s.seated_yaw(a.object)
            tcp_z = s.top_height(a.object) - grasp_depth(spec.height)
            slack = site_slack(s, a.object)
            site = GraspSite(0.0, 0.0, hand_yaw(yaw, k), tcp_z, grasp_opening(spec.size), slack)
            yield GraspEvent(i, "pick", a.object, site, s, (s.column_base(a.object),), k)
        if a.kind in ("move", "place") and not isinstance(a.to, HolderTarget):
            scene = without(s, a.object)
            yaw = s.yaw(a.object)
            base = 0.0
            skip: tuple[str, ...] = ()
            slack = PLAN_SLACK
            if isinstance(a.to, BlockTarget):
                yaw = nearest_equivalent(s.seated_yaw(a.to.block), s.seated_yaw(a.object), np.pi / 2.0)
                base, skip = scene.top_height(a.to.block), (scene.column_base(a.to.block),)
                slack = site_slack(scene, a.to.block)
            tcp_z = base + spec.height - grasp_depth(spec.height)
            site = GraspSite(0.0, 0.0, hand_yaw(yaw, k), tcp_z, grasp_opening(spec.size), slack)
            yield GraspEvent(i, "place", a.object, site, scene, skip, k)


def _at_origin(site: GraspSite) -> GraspSite:
    return GraspSite(0.0, 0.0, site.hand_yaw, site.tcp_z, site.opening, site.slack)


def clearance_polygon(event: GraspEvent, column: str) -> np.ndarray | None:
    """The polygon of ``p - q`` (event position minus ``column``'s) in which the hand touches the
    column, or None if the column passes under the hand."""
    scene = event.scene
    rect = event.site.hand_reach_of(scene.column_height(column))
    if rect is None:
        return None
    size = column_size(scene, column)
    square = rectangle(0.0, 0.0, scene.seated_yaw(column), size / 2.0, size / 2.0)
    return minkowski_sum(square, rect)


def arm_polygon(
    event: GraspEvent, column: str, at: np.ndarray | None, column_at: np.ndarray | None
) -> np.ndarray | None:
    """The absolute polygon (m) in which the arm at the event touches ``column`` (its top as it stands
    in the event's scene), for the one of the two positions that is a slot: with the event's position
    ``at`` fixed, the column's centres there (the arm's footprint at ``at`` ⊕ the column's square);
    with the column's ``column_at`` fixed, the event's positions (its arm shadow,
    :func:`~dlgp_interfaces.hand.arm_shadow`). None if the arm passes over the column."""
    scene = event.scene
    top = scene.column_height(column)
    size = column_size(scene, column)
    yaw = scene.seated_yaw(column)
    if at is not None:
        site = GraspSite(
            float(at[0]),
            float(at[1]),
            event.site.hand_yaw,
            event.site.tcp_z,
            event.site.opening,
            event.site.slack,
        )
        rect = site.arm(top)
        if rect is None:
            return None
        return minkowski_sum(rectangle(0.0, 0.0, yaw, size / 2.0, size / 2.0), rect)
    assert column_at is not None
    n = Neighbour(float(column_at[0]), float(column_at[1]), yaw, size, top)
    return arm_shadow(n, event.site.tcp_z, event.site.slack)


def reach_disk(event: GraspEvent) -> np.ndarray | None:
    """The disk (circumscribed polygon, m) inside which the arm does not reach the event's TCP, when it
    is larger than the spec's r_min disk."""
    lo, _ = reach_annulus(event.site.tcp_z)
    if lo <= event.scene.problem.r_min:
        return None
    return pg.circumscribed_polygon(np.zeros(2), lo + geo.PLANNER_MARGIN, N_RMIN)


def event_wedge(event: GraspEvent) -> np.ndarray | None:
    """The cone of azimuths where the hand letting the block go would turn too far from radial."""
    if event.kind != "place" or event.option is None:
        return None
    return wedge_region(event.site.hand_yaw).polygon


def pull_hand_sweep(state: WorldState, obj: str, s_stop: float) -> list[tuple[np.ndarray, float]]:
    """Where another column's centre must not stand during a pull of ``obj`` (at its place in
    ``state``) that stops at ``s_stop`` (m): one world rectangle (ccw, m) per band of the hand's and the
    hook's sweep (:class:`~dlgp_planner.pull_reach.PullSweep`), with the band's floor (m: only a column
    taller than it counts). A centre inside the rectangle is one that
    :meth:`~dlgp_planner.pull_reach.PullSweep.reached_at` gives a stop <= ``s_stop``: the rectangle
    spans e in [-ay - half_e - rho, -ay + half_e + rho] across the pull and t (from the base) in
    [r0 - cx - below - rho - s_stop, r0 - cx + HOOK_GAP + above + rho] along it, rho the block's
    circumscribed radius."""
    sweep = pull_sweep(state, obj)
    u = np.array(sweep.u)
    v = np.array([-u[1], u[0]])
    rho = state.problem.size / np.sqrt(2.0)
    start = sweep.r0 - sweep.cx + HOOK_GAP
    out = []
    for half_e, below, above, floor in sweep.bands:
        t_lo = sweep.r0 - sweep.cx - below - rho - s_stop
        t_hi = start + above + rho
        e_lo, e_hi = -sweep.ay - half_e - rho, -sweep.ay + half_e + rho
        corners = [(t_lo, e_lo), (t_hi, e_lo), (t_hi, e_hi), (t_lo, e_hi)]
        out.append((np.array([t * u + e * v for t, e in corners]), floor))
    return out
