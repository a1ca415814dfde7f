"""Grasps the Panda can carry out: the hand's footprint and the arm's reach at every pick and place.

The spec's rules know blocks, not the hand; these rules are the project's, stricter than the spec (a
plan that satisfies them satisfies the spec too). The hand goes down top-down (:mod:`dlgp_interfaces.hand`):

- a block is grasped with one of its hand yaws ``yaw + k π/2`` (an *option* k = 0..3) whose angle to the
  radial direction (from the robot's base to the block) is at most
  :data:`~dlgp_interfaces.hand.PICK_REL_MAX`; the hand keeps that yaw relative to the block until it
  lets go, so a move's place uses the same k (on a block S the held block turns to the nearest of S's
  four equivalent yaws, and the hand with it), and there the angle to the radial direction must stay
  within :data:`~dlgp_interfaces.hand.PLACE_REL_MAX`;
- an option is *usable* at a site when no other column blocks the palm or the fingers there
  (:meth:`~dlgp_interfaces.hand.GraspSite.blocked_by`) and the arm reaches the TCP: its radius lies in
  the reach annulus at the TCP's height for those angles
  (:func:`~dlgp_interfaces.hand.grasp_reachable`, from :mod:`dlgp_description.reach`);
- the hook is grasped at its grasp point at half its height, with the hand turned by
  :func:`~dlgp_interfaces.hook.tool_grasp_delta` to the tool, from its holder and back into it.

:func:`grasp_conflicts` turns a grasp with no usable option into conflicts naming the columns in the
way of each reachable option, for the TaskGraph to clear one of them. Lengths in m, angles in rad,
world frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from dlgp_interfaces.actions import Action, BlockTarget, TableTarget
from dlgp_interfaces.hand import (
    PICK_REL_MAX,
    PLACE_REL_MAX,
    PLAN_SLACK,
    PULL_END_SLACK,
    PULL_YAW_MARGIN,
    GraspSite,
    Neighbour,
    grasp_depth,
    grasp_opening,
    grasp_reachable,
    radial_angle,
    wrist_allows,
)
from dlgp_interfaces.hook import HookGeometry, tool_grasp_delta
from dlgp_interfaces.transforms import nearest_equivalent

from dlgp_planner.feasibility import Conflict
from dlgp_planner.state import HAND, WorldState

OPTIONS = (0, 1, 2, 3)
"""Hand yaws ``object yaw + k π/2`` of a top-down grasp of a square block."""


def hand_yaw(object_yaw: float, option: int) -> float:
    """Hand yaw (rad) of grasp ``option`` on an object at ``object_yaw``."""
    return object_yaw + option * math.pi / 2.0


def column_size(state: WorldState, base: str) -> float:
    """Side (m) of the square the hand's rules keep clear of the column on ``base``: the blocks' size,
    grown by :data:`~dlgp_interfaces.hand.PULL_END_SLACK` on every side where a pull left the base
    (:meth:`~dlgp_planner.state.WorldState.left_by_pull`)."""
    grow = 2.0 * PULL_END_SLACK if state.left_by_pull(base) else 0.0
    return state.problem.size + grow


def _on_pulled_column(state: WorldState, obj: str) -> bool:
    """Whether ``obj`` stands in a column whose base a pull left where it is."""
    return state.support.get(obj) not in (None, HAND) and state.left_by_pull(state.column_base(obj))


def site_slack(state: WorldState, obj: str) -> float:
    """The room (m) a grasp site of ``obj`` keeps beyond the clearance: :data:`PLAN_SLACK`, plus
    :data:`~dlgp_interfaces.hand.PULL_END_SLACK` when ``obj``'s column stands where a pull left it."""
    return PLAN_SLACK + (PULL_END_SLACK if _on_pulled_column(state, obj) else 0.0)


def column_neighbours(state: WorldState, exclude: Sequence[str] = ()) -> list[tuple[str, Neighbour]]:
    """Every column on the table but those whose base is in ``exclude``, as hand neighbours (with its
    base's name): centre and seated yaw of its base, top = the column's height, side
    :func:`column_size`."""
    out = []
    for base in state.columns():
        if base in exclude:
            continue
        x, y, _ = state.pose[base]
        size = column_size(state, base)
        out.append((base, Neighbour(x, y, state.seated_yaw(base), size, state.column_height(base))))
    return out


def tool_site(state: WorldState) -> GraspSite:
    """The hand grasping the hook in its holder (or putting it back)."""
    tool = state.problem.tool
    assert tool is not None
    hook = HookGeometry()
    x, y, yaw = tool.holder
    return GraspSite(
        x, y, yaw + tool_grasp_delta(tool), hook.height / 2.0, grasp_opening(hook.width), PLAN_SLACK
    )


def pick_site(state: WorldState, obj: str, option: int) -> GraspSite:
    """The hand grasping block ``obj`` (the top of its column) with ``option``."""
    spec = state.problem.block(obj)
    x, y, _ = state.pose[obj]
    yaw = state.seated_yaw(obj)
    tcp_z = state.top_height(obj) - grasp_depth(spec.height)
    return GraspSite(x, y, hand_yaw(yaw, option), tcp_z, grasp_opening(spec.size), site_slack(state, obj))


def place_site(
    state: WorldState,
    obj: str,
    target: TableTarget | BlockTarget,
    option: int,
    picked_yaw: float | None = None,
) -> GraspSite:
    """The hand letting block ``obj`` go at ``target`` with ``option`` (the option it was picked with).
    ``picked_yaw``: the block's seated yaw where it was picked (rad; default its seated yaw in
    ``state``): on a column it turns from there to the nearest yaw square with the column."""
    spec = state.problem.block(obj)
    if isinstance(target, TableTarget):
        x, y, yaw = target.pose
        base = 0.0
    else:
        x, y, _ = state.pose[target.block]
        own = state.seated_yaw(obj) if picked_yaw is None else picked_yaw
        yaw = nearest_equivalent(state.seated_yaw(target.block), own, math.pi / 2.0)
        base = state.top_height(target.block)
    tcp_z = base + spec.height - grasp_depth(spec.height)
    slack = PLAN_SLACK if isinstance(target, TableTarget) else site_slack(state, target.block)
    return GraspSite(x, y, hand_yaw(yaw, option), tcp_z, grasp_opening(spec.size), slack)


def blockers(state: WorldState, site: GraspSite, exclude: Sequence[str]) -> list[str]:
    """Bases of the columns (those in ``exclude`` aside) that the hand at ``site`` would touch, tallest first."""
    hit = [(n.top, base) for base, n in column_neighbours(state, exclude) if site.blocked_by(n)]
    return [base for _, base in sorted(hit, reverse=True)]


@dataclass(frozen=True)
class OptionCheck:
    """One grasp option of an action: the columns in the hand's way at the pick and at the place, and
    whether the arm reaches both."""

    option: int
    at_pick: tuple[str, ...]
    at_place: tuple[str, ...]
    reachable: bool

    @property
    def usable(self) -> bool:
        return self.reachable and not self.at_pick and not self.at_place

    @property
    def in_the_way(self) -> set[str]:
        return set(self.at_pick) | set(self.at_place)


def pick_rel_max(state: WorldState, obj: str) -> float:
    """The wrist's window (rad from radial) the planner allows for a pick of ``obj`` where it stands:
    :data:`PICK_REL_MAX`, less :data:`~dlgp_interfaces.hand.PULL_YAW_MARGIN` where a pull left its
    column (its azimuth and yaw are known only to the drag's precision)."""
    return PICK_REL_MAX - (PULL_YAW_MARGIN if _on_pulled_column(state, obj) else 0.0)


def pick_options(state: WorldState, obj: str) -> list[int]:
    """The options of picking block ``obj`` where it stands whose hand yaw is within
    :func:`pick_rel_max` of radial (two or three of the four)."""
    max_rel = pick_rel_max(state, obj)
    return [k for k in OPTIONS if wrist_allows(radial_angle(pick_site(state, obj, k)), max_rel)]


def option_checks(
    state: WorldState, obj: str, target: TableTarget | BlockTarget | None, options: Sequence[int]
) -> list[OptionCheck]:
    """The given grasp ``options`` of moving block ``obj`` from where it stands (the top of its
    column) to ``target`` (None: only the pick is checked). At the place, the scene is the one with
    ``obj`` lifted off: the column it came from is a neighbour there like any other."""
    base = state.column_base(obj)
    lifted = state.apply(Action("pick", obj)) if target is not None else state
    out = []
    for k in options:
        pick = pick_site(state, obj, k)
        at_pick = tuple(blockers(state, pick, (base,)))
        reachable = grasp_reachable(pick, pick_rel_max(state, obj))
        at_place: tuple[str, ...] = ()
        if target is not None:
            place = place_site(lifted, obj, target, k, state.seated_yaw(obj))
            under = (lifted.column_base(target.block),) if isinstance(target, BlockTarget) else ()
            at_place = tuple(blockers(lifted, place, under))
            reachable = reachable and grasp_reachable(place, PLACE_REL_MAX)
        out.append(OptionCheck(k, at_pick, at_place, reachable))
    return out


def _conflicts_of(obj: str, checks: Sequence[OptionCheck], what: str) -> list[Conflict]:
    """No conflict if an option is usable; else, for every reachable option (fewest columns in the way
    first), the columns in its way, with ``detail`` naming the option (the TaskGraph clears one option)."""
    if any(c.usable for c in checks):
        return []
    reachable = sorted((c for c in checks if c.reachable), key=lambda c: (len(c.in_the_way), c.option))
    if not reachable:
        return [Conflict("grasp_unreachable", obj, detail=f"the arm reaches no top-down grasp of {what}")]
    out = []
    for c in reachable:
        out += [Conflict("hand_blocked", obj, b, f"option {c.option}") for b in c.at_pick]
        out += [Conflict("target_hand_blocked", obj, b, f"option {c.option}") for b in c.at_place]
    return out


def grasp_conflicts(state: WorldState, action: Action) -> list[Conflict]:
    """Why the hand cannot carry out ``action`` in ``state`` (empty: some grasp option can), for an
    action whose spec preconditions hold (:func:`dlgp_planner.feasibility.action_conflicts`).

    ``hand_blocked`` (at the pick) and ``target_hand_blocked`` (at the place) name a column in the way
    of a reachable option (``detail`` "option k"; the options with the fewest first);
    ``grasp_unreachable`` says that the arm reaches no option. A move to
    an open table target (``to`` None) is checked at the pick only. A ``place`` of a block already in
    the hand (the planner does not know which option the hand took) needs both grasp axes clear at the
    place and one option within reach. Pulls are the pull's own rules (:mod:`dlgp_planner.pull_reach`).
    """
    obj = action.object
    if action.kind == "pull":
        return []
    if state.is_tool(obj):
        site = tool_site(state)
        if not grasp_reachable(site, PICK_REL_MAX):
            return [
                Conflict("grasp_unreachable", obj, detail="the arm does not reach the hook in its holder")
            ]
        return [Conflict("hand_blocked", obj, b) for b in blockers(state, site, ())]
    target = action.to if isinstance(action.to, TableTarget | BlockTarget) else None
    if action.kind in ("pick", "move"):
        return _conflicts_of(obj, option_checks(state, obj, target, pick_options(state, obj)), obj)
    assert target is not None and state.support[obj] == HAND
    sites = [place_site(state, obj, target, k) for k in OPTIONS]
    under = (state.column_base(target.block),) if isinstance(target, BlockTarget) else ()
    in_the_way = sorted({b for site in sites[:2] for b in blockers(state, site, under)})
    if in_the_way:
        return [Conflict("target_hand_blocked", obj, b) for b in in_the_way]
    if not any(grasp_reachable(site, PLACE_REL_MAX) for site in sites):
        return [Conflict("grasp_unreachable", obj, detail="the arm reaches no top-down place there")]
    return []


def hand_violations(initial: WorldState, actions: Sequence[Action]) -> list[str]:
    """Every action of ``actions`` (replayed from ``initial``; each must satisfy the spec) that breaks
    the hand's or the pull's rules: the project's stricter check of a plan (``dlgp-validate --rules panda``)."""
    from dlgp_planner.pull_reach import pull_hand_conflicts

    state = initial
    out = []
    for i, action in enumerate(actions):
        if action.kind == "pull":
            conflicts = pull_hand_conflicts(state, action.object, action.to)
        else:
            conflicts = grasp_conflicts(state, action)
        out += [f"actions[{i}] {action}: {c}" for c in conflicts]
        state = state.apply(action)
    return out
