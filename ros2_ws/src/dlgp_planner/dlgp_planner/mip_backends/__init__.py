"""MILP backends: one class per solver behind the small interface of :class:`MipBackend`.

| solver   | module      | norm bound, ``facets`` > 0 | ``facets`` = 0       | start solution (``hint``) | listeners (``listen``) |
|----------|-------------|----------------------------|----------------------|---------------------------|------------------------|
| ``highs``  | ``highs.py``  | facets (MILP)              | refused              | ``setSolution`` (sparse)  | callbacks              |
| ``scip``   | ``scip.py``   | facets (MILP)              | exact cone (MISOCP)  | partial solution          | ignored                |
| ``gurobi`` | ``gurobi.py`` | facets (MILP)              | exact cone (MISOCP)  | ``Start`` attributes      | callbacks              |

Each reports its own solver's relative gap (see the modules). A backend module is imported only when
its solver is asked for, so a missing solver package matters only to those who use it.
"""

from __future__ import annotations

import importlib

from dlgp_planner.mip_backends.base import (
    MipBackend,
    MipOutcome,
    MipSolverError,
    SolutionListener,
    StopRequest,
    facet_directions,
)

#: Solver name -> (module, class) of its backend.
BACKENDS: dict[str, tuple[str, str]] = {
    "scip": ("dlgp_planner.mip_backends.scip", "ScipBackend"),
    "gurobi": ("dlgp_planner.mip_backends.gurobi", "GurobiBackend"),
    "highs": ("dlgp_planner.mip_backends.highs", "HighsBackend"),
}


def make_backend(solver: str) -> MipBackend:
    """A new, empty model of ``solver`` (``highs``, ``scip`` or ``gurobi``).

    Raises :class:`MipSolverError` for an unknown name, and for Gurobi when it is missing or unlicensed.
    """
    if solver not in BACKENDS:
        raise MipSolverError(f"unknown solver {solver!r} (scip, gurobi, highs)")
    module, cls = BACKENDS[solver]
    backend: MipBackend = getattr(importlib.import_module(module), cls)()
    return backend


__all__ = [
    "BACKENDS",
    "MipBackend",
    "MipOutcome",
    "MipSolverError",
    "SolutionListener",
    "StopRequest",
    "facet_directions",
    "make_backend",
]
