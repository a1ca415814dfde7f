"""Group cuts: lower bounds of the steps of one or two slots, each from a program of those alone.

The program's LP relaxation is weak where slots compete for the same free space (two blocks moved
out of the way both want the spot next to the cluster): with the binaries fractional, every slot can
sit at its own best place, and the per-slot detour cuts (:meth:`SkeletonProgram._detour_cuts`) do
not see the competition either. For a group G of slots (one, or a pair that a disjunction links),
the *group program* is the skeleton's program with only the constraints among G and fixed things
(the other slots, and every constraint with one of them, left out) and only the steps whose
keyframes are fixed or in G (a step with another slot dropped: its norm is >= 0). It is a relaxation
of the full program on those steps, so its dual bound v_G is a valid lower bound (facets
under-estimate norms, so also of the exact metric):

    sum over the steps of G of t_k >= v_G,

which the full program gets as a cut (:meth:`SkeletonProgram.add_group_cut`); its LP relaxation then
combines the cuts of overlapping groups by itself.

Which groups (:func:`pair_cuts`): first every slot alone (small programs; their optima are where each
slot would go without the others), then the pairs whose single optima break a disjunction between
them: the pairs that really compete. A group program is solved within a CPU-time limit; stopped
early it still gives its dual bound, a weaker but valid cut.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from dlgp_planner.full_optimization.domains import Box, DomainBounds
from dlgp_planner.full_optimization.milp import SkeletonProgram
from dlgp_planner.full_optimization.slots import Skeleton
from dlgp_planner.mip_backends import MipSolverError

#: Process CPU seconds that one group's program may use.
GROUP_CPU_LIMIT = 0.5


@dataclass(frozen=True)
class GroupCut:
    """A valid cut: the norms of ``steps`` (step k: keyframes k -> k + 1) sum to at least ``bound`` (m).

    ``group`` the slot indices, ``optimal`` whether the group's program was solved to optimality,
    ``values`` the group's slot positions (m) in its program's incumbent (None without one).
    """

    group: tuple[int, ...]
    steps: tuple[int, ...]
    bound: float
    optimal: bool
    values: tuple[np.ndarray, ...] | None


def group_cut(
    skeleton: Skeleton,
    boxes: Sequence[Box],
    start_values: Sequence[np.ndarray],
    solver: str,
    facets: int,
    hand: bool,
    bounds: DomainBounds,
    group: Sequence[int],
    cpu_limit: float = GROUP_CPU_LIMIT,
    stop: Callable[[], bool] = lambda: False,
    norm_precision: float = 0.0,
) -> GroupCut | None:
    """The cut of the slots ``group`` (module docstring), or None if its program gives no finite bound.

    The solve ends after ``cpu_limit`` process CPU seconds or when ``stop()`` says so (backends with
    listeners; others get ``cpu_limit`` as their wall-clock limit)."""
    try:
        program = SkeletonProgram(
            skeleton, boxes, start_values, solver, facets, hand, bounds, frozenset(group)
        )
    except MipSolverError:
        return None
    if not program.step_terms:
        return None
    cpu0 = time.process_time()
    program.backend.listen(None, lambda: stop() or time.process_time() - cpu0 >= cpu_limit)
    wall_limit = 10.0 * cpu_limit + 1.0 if program.backend.takes_listeners else cpu_limit
    try:
        outcome = program.solve(wall_limit)
    except MipSolverError:
        return None
    if outcome.status == "infeasible" or not math.isfinite(outcome.bound):
        return None
    values = None
    if outcome.status not in ("no_solution",):
        all_values = program.values()
        values = tuple(all_values[i] for i in group)
    return GroupCut(
        tuple(sorted(group)),
        tuple(sorted(program.step_terms)),
        outcome.bound,
        outcome.status == "optimal",
        values,
    )


def pair_cuts(
    program: SkeletonProgram,
    bounds: DomainBounds,
    solver: str,
    facets: int,
    hand: bool,
    time_left: Callable[[], float],
    norm_precision: float = 0.0,
) -> list[GroupCut]:
    """The cuts of the single slots and of the competing pairs (module docstring), added to ``program``.

    Each group's program gets min(GROUP_CPU_LIMIT, ``time_left()``) CPU seconds; the loop ends when
    ``time_left()`` is <= 0 (it may also say stop). Returns the cuts added, singles first.
    """
    linked = sorted({i for pair in program.pairs for i in pair})
    cuts: list[GroupCut] = []
    single: dict[int, np.ndarray] = {}

    def solve(group: tuple[int, ...]) -> GroupCut | None:
        left = time_left()
        if left <= 0.0:
            return None
        cut = group_cut(
            program.skeleton,
            program.boxes,
            program.start_values,
            solver,
            facets,
            hand,
            bounds,
            group,
            min(GROUP_CPU_LIMIT, max(0.02, left)),
            lambda: time_left() <= 0.0,
            norm_precision,
        )
        if cut is not None and program.add_group_cut(cut.steps, cut.bound):
            cuts.append(cut)
        return cut

    for i in linked:
        cut = solve((i,))
        if cut is not None and cut.values is not None:
            single[i] = cut.values[0]
    for i, j in sorted(program.pairs):
        if time_left() <= 0.0:
            break
        if i in single and j in single and program.pair_holds(i, j, single[i], single[j]):
            continue  # their own optima do not compete: the pair's cut is the sum of the singles'
        solve((i, j))
    return cuts
