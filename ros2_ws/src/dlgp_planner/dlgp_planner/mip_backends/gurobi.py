"""Gurobi through gurobipy.

Norms: the facets of :meth:`MipBackend.norm_bound`, or with ``facets`` = 0 the exact cone as a
quadratic constraint (Gurobi solves it as a second-order cone). Start solution: every :meth:`hint`
sets the variable's ``Start`` attribute (a partial MIP start that Gurobi tries to complete).
Listeners (:meth:`MipBackend.listen`): a ``MIPSOL`` callback feeds the solution listener, ``MIP``
callbacks poll the stop request (``terminate``: the solve is ``stopped``). Feasibility tolerance 1e-9. Gap: Gurobi's ``MIPGap``, |primal - dual| / |primal|; a model without
integer variables has no ``MIPGap``, so solving one raises :class:`MipSolverError`.

The bundled pip licence is size-limited (small models only); a model beyond it, a missing licence
or a missing gurobipy all raise :class:`MipSolverError`.
"""

from __future__ import annotations

import math
from typing import Any

from dlgp_planner.mip_backends.base import MipBackend, MipOutcome, MipSolverError


class GurobiBackend(MipBackend):
    """A gurobipy model in its own silent environment."""

    name = "gurobi"
    takes_cones = True
    takes_listeners = True

    def __init__(self) -> None:
        super().__init__()
        try:
            import gurobipy as gp

            self._gp: Any = gp
            self.env: Any = gp.Env(params={"OutputFlag": 0})
            self.m: Any = gp.Model(env=self.env)
        except Exception as exc:
            raise MipSolverError(f"gurobi unavailable: {exc}") from exc
        self.m.Params.FeasibilityTol = 1e-9

    def continuous(self, lb: float, ub: float, name: str = "") -> Any:
        return self.m.addVar(lb=lb, ub=ub, name=name)

    def binary(self, name: str = "") -> Any:
        return self.m.addVar(vtype=self._gp.GRB.BINARY, name=name)

    def add(self, constraint: Any) -> None:
        self.m.addConstr(constraint)

    def minimize(self, expr: Any) -> None:
        self.m.setObjective(expr, self._gp.GRB.MINIMIZE)

    def value(self, var: Any) -> float:
        return float(var.X)

    def _solve(self, time_limit: float) -> MipOutcome:
        m = self.m
        m.Params.TimeLimit = time_limit
        for var, value in self.start:
            var.Start = value
        grb = self._gp.GRB
        on_solution, stop_requested = self.on_solution, self.stop_requested

        def callback(model: Any, where: int) -> None:
            if where == grb.Callback.MIPSOL and on_solution is not None:
                on_solution(
                    model.cbGetSolution,
                    float(model.cbGet(grb.Callback.MIPSOL_OBJ)),
                    float(model.cbGet(grb.Callback.MIPSOL_OBJBND)),
                )
            elif where == grb.Callback.MIP and stop_requested is not None and stop_requested():
                model.terminate()

        if on_solution is not None or stop_requested is not None:
            m.optimize(callback)
        else:
            m.optimize()
        if m.Status == grb.INFEASIBLE:
            return MipOutcome("infeasible", math.inf, math.inf, math.inf)
        if m.SolCount == 0:
            return MipOutcome("no_solution", math.inf, m.ObjBound, math.inf)
        status = {grb.OPTIMAL: "optimal", grb.INTERRUPTED: "stopped"}.get(m.Status, "time_limit")
        return MipOutcome(status, m.ObjVal, m.ObjBound, m.MIPGap)
