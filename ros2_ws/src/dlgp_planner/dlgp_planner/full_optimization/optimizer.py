"""The full optimisation's driver: two solves of the skeleton's program, checked by the validator.

1. :func:`~dlgp_planner.full_optimization.slots.build_skeleton`: the slots and the keyframe chain;
   a skeleton without slots is kept as it is (``kept_dts``, gap 0).
2. :func:`~dlgp_planner.full_optimization.domains.domain_bounds`: L_fixed and the detours' lower bounds.
3. Phase A, a trust region: boxes for the budget f_DTS / cos(pi / facets) cut to +-TRUST_RADIUS around
   the DTS placements; the program's result is replayed by the validator and becomes the incumbent if
   it is valid and not longer (exact metric) than the current one.
   Phase B, the global program: boxes for the budget f_inc / cos(pi / facets) of the incumbent after
   phase A, hinted at that incumbent; its result replaces the incumbent under the same test.
   Each phase gets the time left of ``time_limit`` (at least 0.1 s). A phase whose solve ends
   ``infeasible`` or ``no_solution`` (or, with SCIP in phase A only, fails) is skipped.
4. The incumbent's plan is validated once more and returned if it is valid and not longer than DTS.

What is reported: ``ee_displacement`` is always the exact metric of the returned plan (the validator's
replay); ``status`` and ``gap`` are those of the last phase that returned a solution (phase B unless
it was skipped), the solver's own relative gap of the facet program (see :mod:`dlgp_planner.mip_backends`),
even when that phase's candidate was not kept; ``kept_dts`` means the DTS plan is returned (notes say
why) and then ``gap`` is the last phase's gap, inf if no phase returned a solution, 0 if the
skeleton has no slot.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from dlgp_interfaces.actions import Action
from dlgp_interfaces.problem import Problem

from dlgp_planner.full_optimization.domains import DomainBounds, domain_bounds, slot_boxes
from dlgp_planner.full_optimization.milp import SkeletonProgram
from dlgp_planner.full_optimization.slots import Skeleton, build_skeleton, with_values, world_states
from dlgp_planner.grasps import hand_violations
from dlgp_planner.metrics import ee_displacement
from dlgp_planner.mip_backends import MipOutcome, MipSolverError
from dlgp_planner.validate import validate_plan

#: Half-side (m) of the trust region around the DTS placements in phase A.
TRUST_RADIUS = 0.12


@dataclass
class FullOptResult:
    """Outcome of the full optimisation; ``actions`` is the improved plan (or the DTS plan if kept).

    ``ee_displacement`` and ``dts_ee_displacement`` are exact metrics (m); ``status`` is ``optimal``,
    ``time_limit`` or ``kept_dts``; ``gap`` the solver's relative gap (see the module docstring);
    ``time_s`` wall-clock seconds; ``n_binaries`` the last phase's binaries; ``n_variables`` the slots.
    """

    actions: list[Action]
    ee_displacement: float
    dts_ee_displacement: float
    status: str
    gap: float
    time_s: float
    solver: str
    n_binaries: int = 0
    n_variables: int = 0
    notes: list[str] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """The plan file's ``full_optimization`` record (rounded to 1e-6; gap None when not finite)."""
        return {
            "status": self.status,
            "solver": self.solver,
            "time_s": round(self.time_s, 6),
            "gap": None if not math.isfinite(self.gap) else round(self.gap, 6),
            "ee_displacement": round(self.ee_displacement, 6),
            "dts_ee_displacement": round(self.dts_ee_displacement, 6),
            "binaries": self.n_binaries,
            "placement_variables": self.n_variables,
        }


def _replay_disp(skeleton: Skeleton, values: list[np.ndarray]) -> float | None:
    """The exact EE displacement (m) of the skeleton with ``values``, or None if the plan is invalid."""
    report = validate_plan(skeleton.problem, skeleton.with_values(values))
    return report.ee_displacement if report.ok else None


def _solve_phase(
    skeleton: Skeleton,
    bounds: DomainBounds,
    solver: str,
    facets: int,
    budget_total: float,
    start_values: list[np.ndarray],
    radius: float | None,
    time_limit: float,
    hand: bool = False,
) -> tuple[MipOutcome, list[np.ndarray], int] | None:
    """Build and solve the program once, with domains from ``budget_total`` (and a trust region).

    None if the solve ends infeasible or without a solution, or if SCIP fails in a trust-region phase;
    other solver failures (and failures while building) raise :class:`MipSolverError`.
    """
    boxes = slot_boxes(skeleton, bounds, budget_total, start_values, radius)
    program = SkeletonProgram(skeleton, boxes, start_values, solver, facets, hand)
    try:
        outcome = program.solve(time_limit)
    except MipSolverError:
        if solver != "scip" or radius is None:
            raise
        return None
    if outcome.status in ("infeasible", "no_solution"):
        return None
    return outcome, program.values(), program.n_binaries


def full_optimization(
    problem: Problem,
    actions: list[Action],
    solver: str = "highs",
    time_limit: float = 30.0,
    facets: int = 32,
    rules: str = "panda",
) -> FullOptResult:
    """Improve the placements of a feasible skeleton ``actions`` (from DTS) globally.

    ``rules`` as DTS's (:data:`dlgp_planner.task_graph.RULES`): under ``panda`` the program keeps the
    hand's rules at every grasp event with the options DTS's plan uses, and pulls end where the hand
    with the hook follows (:mod:`.hand_rules`); the result is checked against them once more.

    ``solver``: ``highs`` (default), ``scip`` or ``gurobi``; ``time_limit`` (s) is shared by both
    phases; ``facets`` the norm model of the program (0: exact cones, SCIP and Gurobi only). Raises
    :class:`MipSolverError` if the solver is unknown, unavailable, or fails (see :func:`_solve_phase`).
    """
    start = time.perf_counter()
    states = world_states(problem, actions)
    dts_disp = ee_displacement(states[0], actions)

    def kept(status: str, note: str, gap: float = math.inf, n_bin: int = 0, n_var: int = 0) -> FullOptResult:
        return FullOptResult(
            list(actions),
            dts_disp,
            dts_disp,
            status,
            gap,
            time.perf_counter() - start,
            solver,
            n_bin,
            n_var,
            [note],
        )

    hand = rules == "panda"
    skeleton = build_skeleton(problem, actions, states, hand)
    slots = skeleton.slots
    if not slots:
        return kept("kept_dts", "no free placement in the skeleton", 0.0)

    bounds = domain_bounds(skeleton)
    total_time = time_limit
    incumbent = skeleton.dts_values()
    best_disp = dts_disp
    outcome, values, n_bin = None, incumbent, 0
    # phase A: a trust region of TRUST_RADIUS around DTS finds a good incumbent quickly;
    # phase B: the global program, its domains bounded by that incumbent.
    for radius in (TRUST_RADIUS, None):
        budget = best_disp / (math.cos(math.pi / facets) if facets > 0 else 1.0) + 1e-6
        limit = max(0.1, total_time - (time.perf_counter() - start))
        res = _solve_phase(skeleton, bounds, solver, facets, budget, incumbent, radius, limit, hand)
        if res is None:
            continue
        outcome, cand, n_bin = res
        disp = _replay_disp(skeleton, cand)
        if disp is not None and disp <= best_disp:
            best_disp, incumbent, values = disp, cand, cand
    n_var = len(slots)
    if outcome is None:
        return kept("kept_dts", "solver returned no solution", n_var=n_var)

    new_actions = with_values(actions, slots, values)
    report = validate_plan(problem, new_actions)
    if not report.ok:
        return kept(
            "kept_dts", "optimised plan failed validation: " + report.errors[0], outcome.gap, n_bin, n_var
        )
    assert report.ee_displacement is not None
    violations = hand_violations(states[0], new_actions) if hand else []
    if violations:
        return kept(
            "kept_dts", "optimised plan breaks the hand's rules: " + violations[0], outcome.gap, n_bin, n_var
        )
    if report.ee_displacement > dts_disp:
        return kept("kept_dts", "optimised plan not better than DTS", outcome.gap, n_bin, n_var)
    return FullOptResult(
        new_actions,
        report.ee_displacement,
        dts_disp,
        outcome.status,
        outcome.gap,
        time.perf_counter() - start,
        solver,
        n_bin,
        n_var,
    )
