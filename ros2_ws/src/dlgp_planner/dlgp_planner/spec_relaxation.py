"""A proof that no plan exists under the spec's rules: the removal relaxation of the spec's domain.

The spec's counterpart of :mod:`dlgp_planner.hand_relaxation` (which holds for the Panda's stricter
rules only). Relax the problem: a block vanishes from the table for good as soon as it can be

- *taken* (``move``/``pick``): it is the clear top of its column, reachable (``r_min <= r <= r_max``)
  and has no obstructing neighbour (a taller column nearer than ``clearance``), or
- *pulled*: the hook can be had (it is in the hand, or its holder is reachable), the block is a single
  clear table-level block at ``r <= r_max + hook_reach``, and no other column's centre is nearer than
  the sweep clearance ``2·size/√2 + clearance`` (less :data:`PROOF_SLACK`) to the part of its ray that
  every pull sweeps (:func:`~dlgp_planner.feasibility.unavoidable_pull_segment`: from the centre to
  ``r_max - 0.02``, the farthest a pull may end),

and this is repeated until nothing changes. If a block that every plan must take
(:func:`~dlgp_planner.hand_relaxation.needed_blocks`) never vanishes, no plan exists.

Why this is sound. Let R be the set the relaxation removes, and suppose a plan touches (takes or
pulls) a block outside R; look at the first action that does, on block b. Every block the plan touched
before is in R; b and every other block outside R is untouched, so it stands where it stood, on what it
stood on. Then every column of the relaxation's final scene (a base outside R with the blocks outside R
on it) stands in the plan's state at the same place and is at least as tall there (blocks of R may have
been put on it), b's column below b is the same (nothing under an untouched block can have been taken),
and what is on b in the final scene is on b in the plan's state too. So:

- if b can be taken in the plan's state, it is clear there, hence in the final scene; its reach is the
  same; an obstructing neighbour of the final scene is a column at the same place, at least as tall, in
  the plan's state, so it would obstruct there too: b can be taken in the final scene;
- if b can be pulled in the plan's state, the hook is in the hand (so it can be had), b is a single
  clear table-level block (in the final scene too) within ``r_max + hook_reach``, and every other
  column's centre keeps the sweep clearance (less ``CHECK_TOL``) from the pull's segment ``[b, to]``,
  which passes within ``2·PULL_LINE_TOL + CHECK_TOL`` of every point of the unavoidable part of the
  ray (:func:`~dlgp_planner.feasibility.unavoidable_pull_segment`): the final scene's columns (a
  subset, at the same places) keep the clearance less :data:`PROOF_SLACK` from that part.

Either way the relaxation would have removed b: a contradiction. So every block a plan touches is in R,
and a plan must take each needed block. The relaxation asks less than the rules (no targets, no hand,
blocks vanish instead of landing somewhere): a failure to find a proof says nothing. It is what proves
the adversarial ``far_pair`` and ``chain`` draws of Tower-Tool that cannot be built: two blocks beyond
reach one 0.062 m behind the other along the pull (each in the way of the other's every pull), or the
short end of an obstruction chain whose tall end is a block beyond reach with the chain in its pull.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

from dlgp_interfaces.actions import Action

from dlgp_planner import geometry as geo
from dlgp_planner.feasibility import (
    obstructing_neighbours,
    reach_conflicts,
    unavoidable_sweep_conflicts,
)
from dlgp_planner.hand_relaxation import needed_blocks
from dlgp_planner.state import TABLE, WorldState

PROOF_SLACK = 2.0 * geo.PULL_LINE_TOL + 2.0 * geo.CHECK_TOL
"""How much nearer (m) than the sweep clearance a column's centre must be to the unavoidable part of a
pull's ray to block it in the proof: a valid pull's segment passes within ``2·PULL_LINE_TOL +
CHECK_TOL`` of every point of that part (its ``to`` may lie ``PULL_LINE_TOL`` off the ray and, along
it, that much and ``CHECK_TOL`` short of ``r_max - 0.02``), and the validator's sweep check allows
``CHECK_TOL``."""


@dataclass(frozen=True)
class SpecRelaxation:
    """The blocks the relaxation removes, in order, and the scene it leaves (what stands for good)."""

    removed: tuple[str, ...]
    stuck: WorldState

    def why(self, block: str) -> str:
        """Why ``block`` can be neither taken nor pulled in the final scene."""
        scene = self.stuck
        if not scene.is_clear(block):
            return f"{scene.top_of(block)} stays on top of it"
        reasons = [str(c) for c in reach_conflicts(scene, block)]
        obstructing = obstructing_neighbours(scene, block)
        if obstructing:
            reasons.append(f"obstructed by {', '.join(obstructing)}")
        if scene.support[block] != TABLE:
            reasons.append("it is stacked, so it cannot be pulled")
        elif not _tool_available(scene):
            reasons.append("the hook cannot be had")
        else:
            p = scene.problem
            assert p.tool is not None
            r = geo.radius(scene.xy(block))
            if r > p.r_max + p.tool.hook_reach + geo.CHECK_TOL:
                reasons.append(f"r = {r:.3f} m is beyond the hook's reach")
            blockers = [c.blocker for c in unavoidable_sweep_conflicts(scene, block, PROOF_SLACK)]
            if blockers:
                reasons.append(f"{', '.join(b for b in blockers if b)} in the way of every pull of it")
        return "; ".join(reasons)


def _tool_available(scene: WorldState) -> bool:
    """The hook can be had: it is in the hand, or in its holder and the holder is reachable (a tool's
    pick needs only the hand empty and the holder reachable)."""
    p = scene.problem
    if p.tool is None:
        return False
    if scene.held is not None and scene.is_tool(scene.held):
        return True
    return scene.tool_in_holder and not reach_conflicts(scene, p.tool.name)


def _takeable(scene: WorldState, block: str, gaps: dict[tuple[str, str], float]) -> bool:
    return (
        scene.is_clear(block)
        and not reach_conflicts(scene, block)
        and not obstructing_neighbours(scene, block, gaps)
    )


def _pullable(scene: WorldState, block: str) -> bool:
    p = scene.problem
    if p.tool is None or scene.support[block] != TABLE or not scene.is_clear(block):
        return False
    if not _tool_available(scene):
        return False
    if geo.radius(scene.xy(block)) > p.r_max + p.tool.hook_reach + geo.CHECK_TOL:
        return False
    return not unavoidable_sweep_conflicts(scene, block, PROOF_SLACK)


def relax_spec(state: WorldState, wanted: Collection[str] = ()) -> SpecRelaxation:
    """Remove every block that can be taken or pulled under the spec's rules, until nothing changes or
    (given ``wanted``) every block of ``wanted`` is removed: then no proof can come of it, and a
    holding goal's block is often free after a few. A block in the hand counts as removed; the hook
    in the hand stays there."""
    missing = set(wanted)
    gaps: dict[tuple[str, str], float] = {}  # the columns never move here, they only vanish
    scene = state.copy()
    if scene.held is not None and not scene.is_tool(scene.held):
        scene.support.pop(scene.held, None)
        scene.held = None
    removed: list[str] = []
    changed = True
    while changed:
        changed = False
        for base in list(scene.columns()):
            top = scene.top_of(base)
            if _takeable(scene, top, gaps) or _pullable(scene, top):
                removed.append(top)
                missing.discard(top)
                held = scene.held
                scene = scene.apply(Action("pick", top))
                scene.support.pop(top, None)
                scene.held = held
                changed = True
                if wanted and not missing:
                    return SpecRelaxation(tuple(removed), scene)
    return SpecRelaxation(tuple(removed), scene)


def spec_relaxation_proof(state: WorldState) -> str | None:
    """A proof that no plan exists from ``state`` under the spec's rules (so under the Panda's too,
    which only add conditions), or None if the relaxation allows one."""
    needed = needed_blocks(state)
    if not needed:
        return None
    relaxation = relax_spec(state, needed)
    for block in needed:
        if block not in relaxation.removed:
            return (
                f"proof (the spec's rules): {block} can never be taken, even with every block that can be "
                f"taken or pulled gone: {relaxation.why(block)}"
            )
    return None


__all__ = ["PROOF_SLACK", "SpecRelaxation", "relax_spec", "spec_relaxation_proof"]
