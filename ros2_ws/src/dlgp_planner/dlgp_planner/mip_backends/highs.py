"""HiGHS through highspy: a MILP solver, the full optimisation's default.

Norms: only the facets of :meth:`MipBackend.norm_bound`; ``facets`` = 0 raises
:class:`MipSolverError` (HiGHS takes no quadratic constraints). Start solution: the values of
:meth:`hint` are handed to HiGHS (``setSolution``, sparse) before solving; HiGHS keeps them as its
first incumbent if they are feasible (unhinted columns are completed by HiGHS, which fixes the
hinted integers and solves an LP), and ignores them otherwise. Listeners (:meth:`MipBackend.listen`):
HiGHS's improving-solution callback feeds the solution listener, its MIP interrupt callback polls
the stop request (an interrupted solve is ``stopped``). Primal feasibility tolerance 1e-9. Gap: HiGHS's relative ``mip_gap``;
a model without binaries is solved as an LP, for which HiGHS reports no MIP gap or dual bound, so an
optimal LP reports gap 0 and its objective as the bound.

Threads: :attr:`HighsBackend.threads` (1 by default). On this project's 2-core machine one thread
certified the hard OP-15 optima faster than HiGHS's automatic choice, in CPU and in wall time
(docs/benchmarks-fullopt.md), and in the closed loop the background optimisation leaves the other
core to the nodes. HiGHS fixes the thread count of its scheduler once per calling thread, at its
first solve there: every instance must ask for the same count (the bench's ``--highs-threads`` sets
it before anything is solved).
"""

from __future__ import annotations

import math
from typing import Any

import highspy
import numpy as np

from dlgp_planner.mip_backends.base import MipBackend, MipOutcome


class HighsBackend(MipBackend):
    """A highspy model with its output off; the objective is kept until :meth:`solve`."""

    name = "highs"
    takes_cones = False
    #: Whether :meth:`solve` hands the hinted start solution to HiGHS (False: the old behaviour, for benches).
    use_start = True
    takes_listeners = True
    #: HiGHS's ``threads`` option for every instance (0: HiGHS's automatic choice); see the module docstring.
    threads = 1

    def __init__(self) -> None:
        super().__init__()
        self.m: Any = highspy.Highs()
        self.m.setOptionValue("output_flag", False)
        self.m.setOptionValue("primal_feasibility_tolerance", 1e-9)
        self.m.setOptionValue("threads", int(self.threads))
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
        m.setObjective(self._objective, highspy.ObjSense.kMinimize)
        if self.start and self.use_start:
            index = np.array([var.index for var, _ in self.start], dtype=np.int32)
            value = np.array([v for _, v in self.start], dtype=np.float64)
            m.setSolution(len(index), index, value)
        on_solution, stop_requested = self.on_solution, self.stop_requested
        if on_solution is not None:

            def improved(e: Any) -> None:
                on_solution(
                    e.val, float(e.data_out.objective_function_value), float(e.data_out.mip_dual_bound)
                )

            m.cbMipImprovingSolution.subscribe(improved)
        if stop_requested is not None:

            def poll(e: Any) -> None:
                if stop_requested():
                    e.interrupt()

            m.cbMipInterrupt.subscribe(poll)
        m.solve()
        status = m.getModelStatus()
        info = m.getInfo()
        if status == highspy.HighsModelStatus.kInfeasible:
            return MipOutcome("infeasible", math.inf, math.inf, math.inf)
        if info.primal_solution_status != 2:  # no feasible solution
            return MipOutcome("no_solution", math.inf, info.mip_dual_bound, math.inf)
        opt = status == highspy.HighsModelStatus.kOptimal
        gap, bound = info.mip_gap, info.mip_dual_bound
        if opt and not math.isfinite(gap):
            # a model without binaries is an LP: HiGHS reports no MIP gap or dual bound for it
            gap, bound = 0.0, info.objective_function_value
        stopped = status == highspy.HighsModelStatus.kInterrupt
        label = "optimal" if opt else ("stopped" if stopped else "time_limit")
        return MipOutcome(label, info.objective_function_value, bound, gap)
