"""The tower under construction must not put the arm over a goal block it still needs (rules panda).

The arm comes down toward the robot's base from a top-down grasp (:meth:`dlgp_interfaces.hand.GraspSite.arm`):
a goal block standing beyond the tower, as seen from the base, is in the tower's *shadow* once the
tower is taller than the wrist and the forearm above that block's pick (a few blocks), and then it can
no longer be picked without taking the tower apart. A search that builds the tower first and reaches
that block afterwards must undo its own work (Tower-8 seed 18: H at 0.12 m beyond a tower of 7 blocks).
Two look-ahead rules of the TaskGraph keep it from getting there:

- a move (or place) onto the tower whose new top would put the pending pick of a goal block in the
  arm's way, where it was not before, is a conflict (:func:`shadow_conflicts`, kind ``tower_shadow``,
  blocker the goal block) whose sub-goal is to move that block first;
- the block so moved is put down on the table out of the shadow that the tower will cast when its
  turn comes (the tower then stands up to the block below it in the goal's order): :func:`shadow_regions`,
  an exact convex region for the placement solvers (:func:`dlgp_interfaces.hand.arm_shadow`). (Put on
  every table placement of a goal block, the region steers the search's other sub-goals off the
  placements they need: Tower-Tool-4 seed 18 then exhausts its 2000 states.)

Lengths in m, world frame.
"""

from __future__ import annotations

from dlgp_interfaces.actions import Action, BlockTarget
from dlgp_interfaces.hand import PLAN_SLACK, Neighbour, arm_shadow, grasp_depth, grasp_reachable
from dlgp_interfaces.problem import TowerGoal

from dlgp_planner.feasibility import Conflict
from dlgp_planner.grasps import blockers, pick_options, pick_rel_max, pick_site
from dlgp_planner.placement import ForbiddenRegion
from dlgp_planner.state import HAND, WorldState


def _pending(state: WorldState) -> list[str]:
    """The goal's blocks not yet in their place in the tower (in the goal's order), none if the goal is
    not a tower."""
    goal = state.problem.goal
    if not isinstance(goal, TowerGoal):
        return []
    order = goal.order
    for i, name in enumerate(order[1:], start=1):
        if state.support.get(name) != order[i - 1]:
            return list(order[i:])
    return []


def _tower_base(state: WorldState) -> str | None:
    goal = state.problem.goal
    return goal.order[0] if isinstance(goal, TowerGoal) else None


def _shadowed(state: WorldState, block: str, tower: str) -> bool:
    """Whether every grasp option of ``block``'s pick where it stands that the arm reaches has the
    column ``tower`` in its way (False when no option is reachable: no grasp to keep)."""
    base = state.column_base(block)
    reachable = [
        s
        for s in (pick_site(state, block, k) for k in pick_options(state, block))
        if grasp_reachable(s, pick_rel_max(state, block))
    ]
    return bool(reachable) and all(tower in blockers(state, s, (base,)) for s in reachable)


def shadow_conflicts(state: WorldState, action: Action) -> list[Conflict]:
    """``tower_shadow`` conflicts of ``action`` (a move or place of a block onto the tower's column in
    ``state``): a goal block still to be placed, on the table or on a column other than the tower's,
    whose pick the grown tower would newly put in the arm's way. Empty for any other action."""
    tower = _tower_base(state)
    if (
        tower is None
        or action.kind not in ("move", "place")
        or not isinstance(action.to, BlockTarget)
        or state.column_base(action.to.block) != tower
    ):
        return []
    after = state.apply(action)
    out = []
    for name in _pending(after):
        if name == action.object or after.support.get(name) == HAND or after.column_base(name) == tower:
            continue
        if _shadowed(after, name, tower) and not _shadowed(state, name, tower):
            height = after.column_height(tower)
            out.append(
                Conflict("tower_shadow", name, name, f"the tower at {height:.3f} m puts the arm over {name}")
            )
    return out


def shadow_regions(state: WorldState, obj: str) -> list[ForbiddenRegion]:
    """Table placements of goal block ``obj`` at which the tower, when ``obj``'s turn comes (standing
    up to the block below it in the goal's order), would put the arm over its pick: the arm shadow of
    that column for a TCP at ``obj``'s grasp height on the table. Empty if ``obj`` is not a goal block
    above the tower's second."""
    goal = state.problem.goal
    if not isinstance(goal, TowerGoal) or obj not in goal.order:
        return []
    i = goal.order.index(obj)
    if i < 2:
        return []
    p = state.problem
    top = sum(p.block(b).height for b in goal.order[:i])
    spec = p.block(obj)
    bx, by = goal.base
    shadow = arm_shadow(
        Neighbour(bx, by, 0.0, p.size, top), spec.height - grasp_depth(spec.height), PLAN_SLACK
    )
    return [] if shadow is None else [ForbiddenRegion.from_polygon(f"tower shadow({obj})", shadow)]
