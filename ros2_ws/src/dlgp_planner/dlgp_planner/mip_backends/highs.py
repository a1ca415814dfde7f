"""HiGHS through highspy: a MILP solver, the full optimisation's default.

Norms: only the facets of :meth:`MipBackend.norm_bound`; ``facets`` = 0 raises
:class:`MipSolverError` (HiGHS takes no quadratic constraints). Start solution: ignored; :meth:`hint`
records the values in :attr:`MipBackend.start` but they are not passed to HiGHS, which finds its own
incumbents. Primal feasibility tolerance 1e-9. Gap: HiGHS's relative ``mip_gap``;
a model without binaries is solved as an LP, for which HiGHS reports no MIP gap, so an optimal LP
reports gap 0.
"""

from __future__ import annotations

import math
from typing import Any

import highspy

from dlgp_planner.mip_backends.base import MipBackend, MipOutcome


class HighsBackend(MipBackend):
    """A highspy model with its output off; the objective is kept until :meth:`solve`."""

    name = "highs"
    takes_cones = False

    def __init__(self) -> None:
        super().__init__()
        self.m: Any = highspy.Highs()
        self.m.setOptionValue("output_flag", False)
        self.m.setOptionValue("primal_feasibility_tolerance", 1e-9)
        self._objective: Any = None

    def continuous(self, lb: float, ub: float, name: str = "") -> Any:
        return self.m.addVariable(lb=lb, ub=ub)

    def binary(self, name: str = "") -> Any:
        return self.m.addBinary()

    def add(self, constraint: Any) -> None:
        self.m.addConstr(constraint)

    def minimize(self, expr: Any) -> None:
        self._objective = expr

    def value(self, var: Any) -> float:
        return float(self.m.val(var))

    def _solve(self, time_limit: float) -> MipOutcome:
        m = self.m
        m.setOptionValue("time_limit", float(time_limit))
        m.minimize(self._objective)
        status = m.getModelStatus()
        info = m.getInfo()
        if status == highspy.HighsModelStatus.kInfeasible:
            return MipOutcome("infeasible", math.inf, math.inf, math.inf)
        if info.primal_solution_status != 2:  # no feasible solution
            return MipOutcome("no_solution", math.inf, info.mip_dual_bound, math.inf)
        opt = status == highspy.HighsModelStatus.kOptimal
        gap = info.mip_gap
        if opt and not math.isfinite(gap):
            gap = 0.0  # a model without binaries is an LP: HiGHS reports no MIP gap for it
        return MipOutcome(
            "optimal" if opt else "time_limit", info.objective_function_value, info.mip_dual_bound, gap
        )
