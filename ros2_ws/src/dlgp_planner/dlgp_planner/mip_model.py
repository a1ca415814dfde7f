"""A minimal mixed-integer second-order-cone model over SCIP (pyscipopt) or Gurobi (gurobipy).

Only what the full optimisation needs: bounded continuous and binary variables, linear constraints
written with the solvers' operator overloading, ``t >= |(a, b)|`` cones, a linear objective, a start
solution, a time limit, and the status / objective / bound / gap after solving.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any


class MipSolverError(RuntimeError):
    """The solver is missing, unlicensed for the model's size, or failed."""


@dataclass(frozen=True)
class MipOutcome:
    """``status``: ``optimal``, ``time_limit`` (with an incumbent), ``infeasible`` or ``no_solution``."""

    status: str
    objective: float
    bound: float
    gap: float


class MipModel:
    """A thin facade; ``solver`` is ``scip`` or ``gurobi``."""

    def __init__(self, solver: str = "scip") -> None:
        self.solver = solver
        self.start: list[tuple[Any, float]] = []
        if solver == "scip":
            import pyscipopt

            self.m: Any = pyscipopt.Model()
            self.m.hideOutput()
            self.m.setParam("numerics/feastol", 1e-7)
        elif solver == "gurobi":
            try:
                import gurobipy as gp

                self._gp = gp
                self.env = gp.Env(params={"OutputFlag": 0})
                self.m = gp.Model(env=self.env)
            except Exception as exc:
                raise MipSolverError(f"gurobi unavailable: {exc}") from exc
            self.m.Params.FeasibilityTol = 1e-9
        elif solver == "highs":
            import highspy

            self.m = highspy.Highs()
            self.m.setOptionValue("output_flag", False)
            self.m.setOptionValue("primal_feasibility_tolerance", 1e-9)
            self._objective: Any = None
        else:
            raise MipSolverError(f"unknown solver {solver!r} (scip, gurobi, highs)")

    def continuous(self, lb: float, ub: float, name: str = "") -> Any:
        if self.solver == "highs":
            return self.m.addVariable(lb=lb, ub=ub)
        if self.solver == "scip":
            return self.m.addVar(name=name, lb=lb, ub=ub)
        return self.m.addVar(lb=lb, ub=ub, name=name)

    def binary(self, name: str = "") -> Any:
        if self.solver == "highs":
            return self.m.addBinary()
        if self.solver == "scip":
            return self.m.addVar(name=name, vtype="B")
        return self.m.addVar(vtype=self._gp.GRB.BINARY, name=name)

    def add(self, constraint: Any) -> None:
        if self.solver == "highs":
            self.m.addConstr(constraint)
        elif self.solver == "scip":
            self.m.addCons(constraint)
        else:
            self.m.addConstr(constraint)

    def norm_bound(self, a: Any, b: Any, upper: float, facets: int = 0) -> Any:
        """A variable t with t >= |(a, b)| (a, b linear expressions), t in [0, upper].

        ``facets`` > 0 replaces the cone by its outer polyhedral approximation t >= c_k a + s_k b over
        ``facets`` directions (a MILP instead of a MISOCP), which underestimates the norm by at most a
        factor cos(pi / facets).
        """
        t = self.continuous(0.0, upper)
        if facets > 0:
            for k in range(facets):
                ang = 2.0 * math.pi * k / facets
                c, s = math.cos(ang), math.sin(ang)
                c, s = (0.0 if abs(c) < 1e-12 else c), (0.0 if abs(s) < 1e-12 else s)
                self.add(t >= c * a + s * b)
            return t
        if self.solver == "highs":
            raise MipSolverError("highs solves MILPs only: use a polyhedral norm (facets > 0)")
        ax = self.continuous(-upper, upper)
        ay = self.continuous(-upper, upper)
        self.add(ax == a)
        self.add(ay == b)
        self.add(ax * ax + ay * ay <= t * t)
        return t

    def minimize(self, expr: Any) -> None:
        if self.solver == "highs":
            self._objective = expr
        elif self.solver == "scip":
            self.m.setObjective(expr, "minimize")
        else:
            self.m.setObjective(expr, self._gp.GRB.MINIMIZE)

    def hint(self, var: Any, value: float) -> None:
        """Part of a start solution (the DTS plan)."""
        self.start.append((var, value))

    def solve(self, time_limit: float) -> MipOutcome:
        try:
            if self.solver == "scip":
                return self._solve_scip(time_limit)
            if self.solver == "highs":
                return self._solve_highs(time_limit)
            return self._solve_gurobi(time_limit)
        except MipSolverError:
            raise
        except Exception as exc:
            raise MipSolverError(f"{self.solver} failed: {exc}") from exc

    def _solve_scip(self, time_limit: float) -> MipOutcome:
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

    def _solve_gurobi(self, time_limit: float) -> MipOutcome:
        m = self.m
        m.Params.TimeLimit = time_limit
        for var, value in self.start:
            var.Start = value
        m.optimize()
        grb = self._gp.GRB
        if m.Status == grb.INFEASIBLE:
            return MipOutcome("infeasible", math.inf, math.inf, math.inf)
        if m.SolCount == 0:
            return MipOutcome("no_solution", math.inf, m.ObjBound, math.inf)
        status = "optimal" if m.Status == grb.OPTIMAL else "time_limit"
        return MipOutcome(status, m.ObjVal, m.ObjBound, m.MIPGap)

    def _solve_highs(self, time_limit: float) -> MipOutcome:
        import highspy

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

    def value(self, var: Any) -> float:
        if self.solver == "highs":
            return float(self.m.val(var))
        if self.solver == "scip":
            return float(self.m.getVal(var))
        return float(var.X)
