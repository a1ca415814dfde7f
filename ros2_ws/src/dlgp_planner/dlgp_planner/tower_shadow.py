"""The tower under construction must not put the arm over a goal block it still needs (rules panda).

The arm comes down toward the robot's base from a top-down grasp (:meth:`dlgp_interfaces.hand.GraspSite.arm`):
a goal block standing beyond the tower, as seen from the base, is in the tower's *shadow* once the
tower is taller than the wrist and the forearm above that block's pick (a few blocks), and then it can
no longer be picked without taking the tower apart. A search that builds the tower first and reaches
that block afterwards must undo its own work (Tower-8 seed 18: H at 0.12 m beyond a tower of 7 blocks).
Two look-ahead rules of the TaskGraph keep it from getting there:

- the tower's bottom block put on the base, or a move (or place) onto the tower, whose new top would
  put the pending pick of a goal block in the arm's way, where it was not before, or leave that
  block no usable grasp option with one of them blocked by the tower alone (the others by other
  columns: outside Tower-4 seed 117, D put on the base took B's one free axis, C beside B held the
  other, and C waited for B) is a
  conflict (:func:`shadow_conflicts`, kind ``tower_shadow``, blocker the goal block) whose sub-goal is
  to move that block first;
- the block so moved is put down on the table out of the shadow that the tower will cast when its
  turn comes (the tower then stands up to the block below it in the goal's order): :func:`shadow_regions`,
  an exact convex region for the placement solvers (:func:`dlgp_interfaces.hand.arm_shadow`). (Put on
  every table placement of a goal block, the region steers the search's other sub-goals off the
  placements they need: Tower-Tool-4 seed 18 then exhausts its 2000 states.)

Lengths in m, world frame.
"""

from __future__ import annotations

from dlgp_interfaces.actions import Action
from dlgp_interfaces.hand import PLAN_SLACK, Neighbour, arm_shadow, grasp_depth, grasp_reachable
from dlgp_interfaces.problem import TowerGoal

from dlgp_planner.feasibility import Conflict
from dlgp_planner.grasps import blockers, pick_options, pick_rel_max, pick_site
from dlgp_planner.placement import ForbiddenRegion
from dlgp_planner.state import HAND, WorldState
from dlgp_planner.tower_obstruction import raised_tower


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


def _in_the_way(state: WorldState, block: str, stop_at_usable: bool = False) -> dict[int, list[str]]:
    """For each grasp option of ``block``'s pick where it stands that the arm reaches, the columns in
    the hand's or the arm's way (:func:`~dlgp_planner.grasps.blockers`, tallest first). With
    ``stop_at_usable``, it stops at the first usable option (nothing in its way)."""
    base = state.column_base(block)
    max_rel = pick_rel_max(state, block)
    out = {}
    for k in pick_options(state, block):
        site = pick_site(state, block, k)
        if grasp_reachable(site, max_rel):
            out[k] = blockers(state, site, (base,))
            if stop_at_usable and not out[k]:
                break
    return out


def _tower_takes(before: WorldState, after: WorldState, block: str, tower: str) -> bool:
    """Whether raising the column ``tower`` (from ``before`` to ``after``) takes goal block ``block``'s
    pick from it (the columns in each option's way by :func:`_in_the_way`):

    - *shadow*: every reachable option has the tower in its way after, not before (none reachable: no
      grasp to keep);
    - *last grasp*: no option is usable after, and one of them is blocked by the tower alone, which
      was not in its way before (the others are blocked by other columns, which may themselves wait
      for this block)."""
    now = _in_the_way(after, block, stop_at_usable=True)
    shadowed = bool(now) and all(tower in b for b in now.values())
    stuck = bool(now) and all(now.values())
    if not shadowed and not stuck:
        return False  # the common case, decided without the state before
    was = _in_the_way(before, block)
    if shadowed and not (was and all(tower in b for b in was.values())):
        return True
    return stuck and any(b == [tower] and k in was and tower not in was[k] for k, b in now.items())


def shadow_conflicts(state: WorldState, action: Action) -> list[Conflict]:
    """``tower_shadow`` conflicts of ``action`` (the tower's bottom block put on the base, or a block
    moved or placed onto the tower's column in ``state``): a goal block still to be placed, on the
    table or on a column other than the tower's, whose pick the grown tower would newly put in the
    arm's way, or whose last usable grasp option it would take. Empty for any other action."""
    tower = raised_tower(state, action, at_base=False)
    if tower is None:
        return []
    after = state.apply(action)
    out = []
    for name in _pending(after):
        if name == action.object or after.support.get(name) == HAND or after.column_base(name) == tower:
            continue
        if _tower_takes(state, after, name, tower):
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
