"""The interface every MILP backend implements, and what a solve reports.

A backend is a minimal modelling layer over one solver: bounded continuous and binary variables,
linear constraints written with the solver's own operator overloading (``x + 2 * y >= 1``), norm bounds
``t >= |(a, b)|``, a linear objective to minimise, a start solution, a time limit (s), and the status,
objective, dual bound and relative gap after solving. The full optimisation is written against this
interface only; :func:`dlgp_planner.mip_backends.make_backend` picks the backend from a solver name.

Norm bounds: with ``facets`` > 0 every backend writes the same outer polyhedral approximation (linear
constraints, so the program stays a MILP); with ``facets`` = 0 a backend whose solver takes quadratic
constraints writes the exact cone ``a^2 + b^2 <= t^2`` (a MISOCP), the others refuse.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

#: Called by a listening backend with each improving solution found during a solve:
#: ``(value_of, objective, dual_bound)``, ``value_of(var)`` the variable's value in that solution.
SolutionListener = Callable[[Callable[[Any], float], float, float], None]
#: Polled by a listening backend during a solve; True asks the solver to stop (status ``stopped``).
StopRequest = Callable[[], bool]


class MipSolverError(RuntimeError):
    """The solver is missing, unlicensed for the model's size, or failed."""


@dataclass(frozen=True)
class MipOutcome:
    """What a solve found.

    ``status``: ``optimal`` (proved within the solver's gap tolerance), ``time_limit`` (stopped with an
    incumbent at the time limit), ``stopped`` (stopped with an incumbent because :meth:`MipBackend.listen`'s
    stop request said so), ``infeasible`` or ``no_solution`` (stopped without one). ``objective`` is the
    incumbent's objective (inf without one), ``bound`` the solver's dual bound, ``gap`` the solver's own
    relative gap (inf without an incumbent).
    """

    status: str
    objective: float
    bound: float
    gap: float


def facet_directions(facets: int) -> list[tuple[float, float]]:
    """The unit directions (cos, sin) of ``facets`` angles 2 pi k / facets, k = 0 .. facets - 1.

    Components below 1e-12 in magnitude are written as exact zeros so that axis-aligned facets give
    clean rows. ``max_k c_k a + s_k b`` lies in [cos(pi / facets) |(a, b)|, |(a, b)|].
    """
    out = []
    for k in range(facets):
        ang = 2.0 * math.pi * k / facets
        c, s = math.cos(ang), math.sin(ang)
        out.append(((0.0 if abs(c) < 1e-12 else c), (0.0 if abs(s) < 1e-12 else s)))
    return out


class MipBackend(abc.ABC):
    """One solver's model. Subclasses implement the variable, constraint and solve primitives.

    Variables and expressions are the solver's own objects (typed ``Any``): build constraints with
    ``+ - * >= <= ==`` on them as the solver's Python API allows, then pass them to :meth:`add`.
    """

    #: The solver name that :func:`~dlgp_planner.mip_backends.make_backend` maps to this class.
    name: ClassVar[str]
    #: Whether :meth:`norm_bound` with ``facets`` = 0 can write the exact quadratic cone.
    takes_cones: ClassVar[bool]
    #: Whether the solver calls :meth:`listen`'s listener and stop request during a solve (if not, a
    #: solve runs to its time limit and only its final result is seen).
    takes_listeners: ClassVar[bool] = False

    def __init__(self) -> None:
        #: The start solution given by :meth:`hint`, as (variable, value) pairs in call order.
        self.start: list[tuple[Any, float]] = []
        self.on_solution: SolutionListener | None = None
        self.stop_requested: StopRequest | None = None

    def listen(
        self, on_solution: SolutionListener | None = None, stop_requested: StopRequest | None = None
    ) -> None:
        """Follow the next :meth:`solve`: ``on_solution`` gets each improving solution, ``stop_requested``
        is polled and ends the solve when True (only where :attr:`takes_listeners`; others ignore both)."""
        self.on_solution = on_solution
        self.stop_requested = stop_requested

    @abc.abstractmethod
    def continuous(self, lb: float, ub: float, name: str = "") -> Any:
        """A continuous variable in [lb, ub]."""

    @abc.abstractmethod
    def binary(self, name: str = "") -> Any:
        """A binary variable."""

    @abc.abstractmethod
    def add(self, constraint: Any) -> None:
        """Add a linear (or, for the cone, quadratic) constraint built from this model's variables."""

    @abc.abstractmethod
    def minimize(self, expr: Any) -> None:
        """Set the objective: minimise the linear expression ``expr``."""

    @abc.abstractmethod
    def value(self, var: Any) -> float:
        """The value of ``var`` in the incumbent after :meth:`solve`."""

    @abc.abstractmethod
    def _solve(self, time_limit: float) -> MipOutcome:
        """Solve with a time limit (s); exceptions are wrapped by :meth:`solve`."""

    def hint(self, var: Any, value: float) -> None:
        """Record ``var = value`` as part of a start solution (whether the solver uses it: see the backend)."""
        self.start.append((var, value))

    def norm_bound(self, a: Any, b: Any, upper: float, facets: int = 0) -> Any:
        """A variable t in [0, upper] with t >= |(a, b)| (a, b linear expressions).

        ``facets`` > 0: the outer polyhedral approximation t >= c_k a + s_k b over the ``facets``
        directions of :func:`facet_directions` (a MILP). At the smallest feasible t it underestimates
        the norm by at most a factor cos(pi / facets): cos(pi / facets) |(a, b)| <= t <= |(a, b)|.
        ``facets`` = 0: the exact cone, through auxiliaries ax = a, ay = b in [-upper, upper] and
        ax^2 + ay^2 <= t^2, where the solver takes it (:attr:`takes_cones`); otherwise
        :class:`MipSolverError`.
        """
        t = self.continuous(0.0, upper)
        if facets > 0:
            for c, s in facet_directions(facets):
                self.add(t >= c * a + s * b)
            return t
        if not self.takes_cones:
            raise MipSolverError(f"{self.name} solves MILPs only: use a polyhedral norm (facets > 0)")
        ax = self.continuous(-upper, upper)
        ay = self.continuous(-upper, upper)
        self.add(ax == a)
        self.add(ay == b)
        self.add(ax * ax + ay * ay <= t * t)
        return t

    def solve(self, time_limit: float) -> MipOutcome:
        """Solve within ``time_limit`` seconds; any solver failure becomes :class:`MipSolverError`."""
        try:
            return self._solve(time_limit)
        except MipSolverError:
            raise
        except Exception as exc:
            raise MipSolverError(f"{self.name} failed: {exc}") from exc
