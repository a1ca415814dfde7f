"""SCIP through pyscipopt.

Norms: the facets of :meth:`MipBackend.norm_bound`, or with ``facets`` = 0 the exact cone as a
quadratic constraint (SCIP detects it as a second-order cone). Start solution: every :meth:`hint` goes
into one partial solution handed to SCIP before solving (SCIP completes it if it can). Feasibility
tolerance 1e-7. Gap: SCIP's ``getGap()``, |primal - dual| / min(|primal|, |dual|).
"""

from __future__ import annotations

import math
from typing import Any

import pyscipopt

from dlgp_planner.mip_backends.base import MipBackend, MipOutcome


class ScipBackend(MipBackend):
    """A pyscipopt model with its output hidden."""

    name = "scip"
    takes_cones = True

    def __init__(self) -> None:
        super().__init__()
        self.m: Any = pyscipopt.Model()
        self.m.hideOutput()
        self.m.setParam("numerics/feastol", 1e-7)

    def continuous(self, lb: float, ub: float, name: str = "") -> Any:
        return self.m.addVar(name=name, lb=lb, ub=ub)

    def binary(self, name: str = "") -> Any:
        return self.m.addVar(name=name, vtype="B")

    def add(self, constraint: Any) -> None:
        self.m.addCons(constraint)

    def minimize(self, expr: Any) -> None:
        self.m.setObjective(expr, "minimize")

    def value(self, var: Any) -> float:
        return float(self.m.getVal(var))

    def _solve(self, time_limit: float) -> MipOutcome:
        m = self.m
        m.setParam("limits/time", time_limit)
        if self.start:
            sol = m.createPartialSol()
            for var, value in self.start:
                m.setSolVal(sol, var, value)
            m.addSol(sol)
        m.optimize()
        status = m.getStatus()
        if status == "infeasible":
            return MipOutcome("infeasible", math.inf, math.inf, math.inf)
        if m.getNSols() == 0:
            return MipOutcome("no_solution", math.inf, m.getDualbound(), math.inf)
        obj, bound = m.getObjVal(), m.getDualbound()
        gap = m.getGap()
        return MipOutcome("optimal" if status == "optimal" else "time_limit", obj, bound, gap)
