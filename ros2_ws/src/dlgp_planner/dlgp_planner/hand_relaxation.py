"""A proof that the hand can never carry out a problem: the removal relaxation.

Relax the problem: a block that can be taken (within the spec's reach, picked with a usable grasp
option, :mod:`dlgp_planner.grasps`, and not obstructed under the spec's rule) or pulled (a clear
table-level block the hand holding the hook reaches, far enough out for a pull to end where the hand
follows, :mod:`dlgp_planner.pull_reach`, while the hook can be taken, with a stop left along its ray
by the columns still standing, :func:`~dlgp_planner.pull_stops.stops_left`, a sweep of the hand and
the hook that meets none of them before the block is in reach,
:func:`~dlgp_planner.pull_reach.pull_hand_conflicts`, and a stop that DTS's placement problem of it
allows, :func:`_has_stop`) vanishes
from the table for good. Vanishing is more than any
plan can do: a plan puts every block it takes somewhere, where it can only get in the way. And the hand's
rules are monotone: removing a column never blocks a grasp (it only frees sites and lowers columns).
The pull's conditions are monotone too: a column takes stops away and meets the sweep wherever
it stands, taller or not, and in any plan's state the columns that the relaxation leaves standing
stand where they stood, at least as tall (the argument of :mod:`dlgp_planner.spec_relaxation`).
So the set of blocks that the relaxation removes, by repeating this until nothing changes, contains
every block that any plan can ever take or pull. If a block that the goal must take is not in it, no
plan exists: :func:`relaxation_proof` says which block and what holds it.

Which blocks the goal must take: for a holding goal, the held block; for a tower, every block of the
order that is not already stacked in place from the base up (an already built prefix may stay).
"""

from __future__ import annotations

from dataclasses import dataclass

from dlgp_interfaces.actions import Action
from dlgp_interfaces.hand import PICK_REL_MAX, PLACE_REL_MAX, grasp_depth, grasp_reachable, reach_annulus
from dlgp_interfaces.problem import HoldingGoal, TowerGoal

from dlgp_planner import geometry as geo
from dlgp_planner.feasibility import obstructing_neighbours, reach_conflicts
from dlgp_planner.grasps import (
    blockers,
    option_checks,
    pick_options,
    tool_site,
)
from dlgp_planner.placement import pull_placement_problem
from dlgp_planner.planar_solver import solve_planar
from dlgp_planner.pull_reach import pull_hand_conflicts, pull_reach, restrict_pull
from dlgp_planner.pull_stops import pull_stop_conflicts, stops_left
from dlgp_planner.state import HAND, TABLE, WorldState


@dataclass(frozen=True)
class Relaxation:
    """The blocks the relaxation removes, in order, and what is left standing."""

    removed: tuple[str, ...]
    stuck: WorldState
    tool_in_hand: bool = False
    """Whether the hook was in the hand (it stays there for every pull)."""

    def why(self, block: str) -> str:
        """Why ``block`` can be neither taken nor pulled in the relaxation's final scene."""
        taken = self._why_not_taken(block)
        pulled = self._why_not_pulled(block)
        return taken if pulled is None else f"{taken}; no pull: {pulled}"

    def _why_not_pulled(self, block: str) -> str | None:
        """Why a pull of ``block`` is not possible (None: the problem has no hook, or the block is not a
        clear table-level block, which :meth:`_why_not_taken` says)."""
        scene = self.stuck
        p = scene.problem
        if p.tool is None or scene.support.get(block) != TABLE or not scene.is_clear(block):
            return None
        if not _tool_available(scene, self.tool_in_hand):
            return "the hook cannot be taken"
        if not _pull_in_range(scene, block):
            return f"at r = {geo.radius(scene.xy(block)):.3f} m it is no block a pull can bring into reach"
        if stops_left(scene, block) <= 0.0:
            takers = [c.blocker for c in pull_stop_conflicts(scene, block) if c.blocker]
            return f"{', '.join(takers) or 'the window'} leave{'s' if len(takers) < 2 else ''} no stop on its ray"
        hand = pull_hand_conflicts(scene, block)
        if hand:
            return "; ".join(
                c.detail if not c.blocker else f"the hand or the hook would meet {c.blocker}" for c in hand
            )
        if not _has_stop(scene, block):
            return "no stop on its ray clear of the holder, the resting hook, the tower base and the columns left"
        return None

    def _why_not_taken(self, block: str) -> str:
        scene = self.stuck
        if block not in scene.support or scene.support[block] == HAND:
            return f"{block} is not on the table"
        if not scene.is_clear(block):
            return f"{scene.top_of(block)} stays on top of it"
        reach = reach_conflicts(scene, block)
        if reach:
            return "; ".join(str(c) for c in reach)
        obstructing = obstructing_neighbours(scene, block)
        if obstructing:
            return f"{', '.join(obstructing)} obstruct{'s' if len(obstructing) == 1 else ''} it"
        checks = option_checks(scene, block, None, pick_options(scene, block))
        reachable = [c for c in checks if c.reachable]
        if not reachable:
            return "the arm reaches no top-down grasp of it"
        parts = [f"grasp {c.option} is blocked by {', '.join(c.at_pick)}" for c in reachable]
        return "; ".join(parts)


def _tool_available(scene: WorldState, in_hand: bool) -> bool:
    p = scene.problem
    if p.tool is None:
        return False
    if in_hand:
        return True
    site = tool_site(scene)
    return scene.tool_in_holder and grasp_reachable(site, PICK_REL_MAX) and not blockers(scene, site, ())


def _takeable(scene: WorldState, block: str) -> bool:
    # the spec's reach first: the arm's own reach at table heights goes beyond r_max, but no pick may
    # (outside Tower-Tool-8 seed 1: D at r = 0.771 m counted as taken, so no proof, and DTS ran out of time)
    if reach_conflicts(scene, block) or obstructing_neighbours(scene, block):
        return False
    return any(c.usable for c in option_checks(scene, block, None, pick_options(scene, block)))


def _pull_in_range(scene: WorldState, block: str) -> bool:
    """A pull moves the block toward the base and must end where the hand still follows."""
    p = scene.problem
    assert p.tool is not None
    r = geo.radius(scene.xy(block))
    limits = pull_reach(p)
    return (
        limits.r_to_min - geo.CHECK_TOL
        <= r
        <= min(p.r_max + p.tool.hook_reach, limits.r_start_max) + geo.CHECK_TOL
    )


def _pullable(scene: WorldState, block: str, tool_in_hand: bool) -> bool:
    if (
        scene.support.get(block) != TABLE
        or not scene.is_clear(block)
        or not _tool_available(scene, tool_in_hand)
        or not _pull_in_range(scene, block)
    ):
        return False
    # with the columns still standing: a stop left along the ray, and a sweep of the hand and the hook
    # that meets none of them before the block is in reach (both only get easier as columns go)
    return (
        stops_left(scene, block) > 0.0 and not pull_hand_conflicts(scene, block) and _has_stop(scene, block)
    )


def _has_stop(scene: WorldState, block: str) -> bool:
    """Whether a pull of ``block`` has a stop in ``scene`` as DTS would place it (the placement problem
    of its stop, :func:`~dlgp_planner.placement.pull_placement_problem` with the resting hook's
    footprint, cut where the hand can follow and where its sweep meets a column or a fixture,
    :func:`~dlgp_planner.pull_reach.restrict_pull`; without the hand's regions of the grasp options,
    which only take stops away). Columns only take stops away, so none here means none in any state
    where these columns stand (outside Tower-Tool-4 seeds 40, 144, 193: every stop of the far block's
    ray lay on the resting hook, and the search ran to its time limit)."""
    p = scene.problem
    assert p.tool is not None
    with_hook = scene if scene.held == p.tool.name else scene.apply(Action("pick", p.tool.name))
    prob = pull_placement_problem(with_hook, block, [with_hook.xy(block)], resting_hook=True)
    return solve_planar(restrict_pull(prob, p, with_hook, block)).ok


def relax(state: WorldState) -> Relaxation:
    """Remove every block that can be taken or pulled, until nothing changes."""
    scene = state.copy()
    # the hook in the hand stays there for every pull (removing a block must not drop it: a state in
    # the middle of a tool episode was proved infeasible so)
    tool_in_hand = scene.held is not None and scene.is_tool(scene.held)
    if scene.held is not None:
        if not tool_in_hand:
            scene.support.pop(scene.held, None)  # a block in the hand is as good as removed
        scene.held = None
    removed: list[str] = []
    changed = True
    while changed:
        changed = False
        for base in list(scene.columns()):
            top = scene.top_of(base)
            if _takeable(scene, top) or _pullable(scene, top, tool_in_hand):
                removed.append(top)
                scene = scene.apply(Action("pick", top))
                scene.support.pop(top, None)
                scene.held = None
                changed = True
    return Relaxation(tuple(removed), scene, tool_in_hand)


def needed_blocks(state: WorldState) -> list[str]:
    """The blocks that every plan of ``state``'s goal must take."""
    p = state.problem
    if isinstance(p.goal, HoldingGoal):
        return [] if state.held == p.goal.block else [p.goal.block]
    assert isinstance(p.goal, TowerGoal)
    return [b for b in p.goal.order[state.settled_tower() :] if state.held != b]


def tower_reach_proof(state: WorldState) -> str | None:
    """A proof that the arm cannot build the goal's tower: a level whose place puts the TCP where the
    arm reaches no top-down pose at the base (heights are fixed by the order), or None."""
    p = state.problem
    if not isinstance(p.goal, TowerGoal):
        return None
    r = geo.radius(p.goal.base)
    below = 0.0
    for name in p.goal.order:
        spec = p.block(name)
        tcp_z = below + spec.height - grasp_depth(spec.height)
        lo, hi = reach_annulus(tcp_z, PLACE_REL_MAX)
        if not lo <= r <= hi:
            return (
                f"proof (the arm's reach): placing {name} on the tower puts the TCP {tcp_z:.3f} m high at "
                f"r = {r:.3f} m from the base, where the arm reaches r in [{lo:.3f}, {hi:.3f}] m"
            )
        below += spec.height
    return None


def relaxation_proof(state: WorldState) -> str | None:
    """A proof that no plan exists for the hand from ``state``, or None if the relaxation allows one."""
    reach = tower_reach_proof(state)
    if reach is not None:
        return reach
    relaxation = relax(state)
    for block in needed_blocks(state):
        if block not in relaxation.removed:
            return (
                f"proof (the hand's rules): {block} can never be taken, even with every block that can be "
                f"taken or pulled gone: {relaxation.why(block)}"
            )
    return None
