"""The full optimisation's driver: phases solving the skeleton's program, checked by the validator,
anytime (:class:`AnytimeFullOptimization`) or to the end (:func:`full_optimization`).

1. :func:`~dlgp_planner.full_optimization.slots.build_skeleton`: the slots and the keyframe chain;
   a skeleton without slots is kept as it is (``kept_dts``, gap 0).
2. :func:`~dlgp_planner.full_optimization.domains.domain_bounds`: L_fixed and the detours' lower bounds.
3. Phases, each solving the program (:class:`~dlgp_planner.full_optimization.milp.SkeletonProgram`)
   from the incumbent (its slots, binaries and norms: HiGHS, SCIP and Gurobi all get it as a start):
   a. the trust region: boxes for the budget f_DTS / cos(pi / facets) cut to +-TRUST_RADIUS around
      the DTS placements, within TRUST_SHARE of the time left;
   b. formulation ``pairs`` only, the probe: the global program (boxes for the budget
      f_inc / cos(pi / facets) of the incumbent) with the detour cuts, within PROBE_SHARE of the time
      left; a proof of optimality ends the optimisation here;
   c. the global program, under ``pairs`` with the pair cuts of :mod:`.group_cuts` (computed within
      PAIR_SHARE of the time left), for the rest of the time.
   Formulation ``cuts`` has no probe and no pair cuts, ``plain`` (the formulation before the cuts)
   neither cuts nor a start solution. A phase whose solve ends ``infeasible`` or ``no_solution`` (or,
   with SCIP in the trust region only, fails) is skipped. Each phase's solution is replayed by the
   validator (and under ``panda`` the hand's check) and becomes the incumbent if it passes and is
   shorter (exact metric); one that does not pass is noted in ``notes`` and dropped.
4. The incumbent's plan is validated once more and returned if it is valid and not longer than DTS.

Anytime: the incumbent starts as DTS's plan (exact metric, time 0), so it is never worse than DTS.
With a backend that takes listeners (HiGHS, Gurobi) every improving solution the solver finds during a
phase is replayed at once (validator, and under ``panda`` the hand's check) and becomes the incumbent
if valid and shorter; with SCIP the incumbent changes at the end of a phase. :meth:`~AnytimeFullOptimization.stop`
ends the running solve (HiGHS, Gurobi) or the next phase boundary (SCIP); the result is then ``stopped``.

Lower bound (m) on the exact length of every plan the program allows, :attr:`Incumbent.bound`: at the
start L_fixed + the detours' lower bounds (:class:`~dlgp_planner.full_optimization.domains.DomainBounds`);
during and after the global phases, the larger of that and the solver's dual bounds of their facet
programs (facets never overestimate a norm, and a global phase's boxes hold every plan not longer
than the incumbent, so its dual bound is a lower bound of the exact optimum). :attr:`Incumbent.gap`
is then a certified relative gap of the exact metric; it may exceed the true gap by up to the facets'
error, 1 - cos(pi / facets) (0.48 % with 32), unless ``norm_precision`` sharpens the norms.

What :class:`FullOptResult` reports: ``ee_displacement`` is always the exact metric of the returned
plan (the validator's replay); ``status`` and ``gap`` are those of the last phase that returned a
solution (the last global phase unless it was skipped), the solver's own relative gap of the facet program (see
:mod:`dlgp_planner.mip_backends`), even when that phase's candidate was not kept; ``kept_dts`` means
the DTS plan is returned (notes say why) and then ``gap`` is the last phase's gap, inf if no phase
returned a solution, 0 if the skeleton has no slot. ``certified_gap`` and ``bound`` are the exact
ones above.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from dlgp_interfaces.actions import Action
from dlgp_interfaces.problem import Problem

from dlgp_planner.full_optimization.domains import DomainBounds, domain_bounds, slot_boxes
from dlgp_planner.full_optimization.group_cuts import pair_cuts
from dlgp_planner.full_optimization.milp import SkeletonProgram
from dlgp_planner.full_optimization.slots import Skeleton, build_skeleton, with_values, world_states
from dlgp_planner.grasps import hand_violations
from dlgp_planner.metrics import ee_displacement
from dlgp_planner.mip_backends import BACKENDS, MipBackend, MipOutcome, MipSolverError
from dlgp_planner.validate import validate_plan

#: Half-side (m) of the trust region around the DTS placements in phase A.
TRUST_RADIUS = 0.12
#: The program's formulations: ``pairs`` (the default: detour cuts, a start solution and pair cuts,
#: see :mod:`.group_cuts`), ``cuts`` (without the pair cuts) and ``plain`` (none of them).
FORMULATIONS = ("pairs", "cuts", "plain")
#: Share of the time left that the global phase may spend on pair cuts before its solve.
PAIR_SHARE = 0.3
#: Share of the time left that the trust-region phase may use (the global phase gets the rest).
TRUST_SHARE = 0.25
#: Share of the time left that formulation ``pairs`` first gives the global program without pair
#: cuts (the probe: most skeletons are proved optimal within it, and pair cuts would only cost).
PROBE_SHARE = 0.1


@dataclass
class FullOptResult:
    """Outcome of the full optimisation; ``actions`` is the improved plan (or the DTS plan if kept).

    ``ee_displacement`` and ``dts_ee_displacement`` are exact metrics (m); ``status`` is ``optimal``,
    ``time_limit``, ``stopped`` (by :meth:`AnytimeFullOptimization.stop`) or ``kept_dts``; ``gap`` the
    solver's relative gap (see the module docstring); ``time_s`` wall-clock seconds; ``n_binaries`` the
    last phase's binaries; ``n_variables`` the slots; ``bound`` (m) the certified lower bound of the
    exact metric and ``certified_gap`` = (ee_displacement - bound) / ee_displacement (module docstring).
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
    bound: float = 0.0
    certified_gap: float = math.inf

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


@dataclass(frozen=True)
class Incumbent:
    """The best plan found so far: ``actions`` (valid; DTS's until something shorter is found), its exact
    ``ee_displacement`` (m), the certified lower ``bound`` (m, module docstring) at that moment,
    ``time_s`` wall-clock and ``cpu_s`` process CPU seconds since the optimisation started, and
    ``source``: ``dts``, ``trust_region`` (the trust region) or ``global`` (the probe or the global program)."""

    actions: list[Action]
    ee_displacement: float
    bound: float
    time_s: float
    cpu_s: float
    source: str

    @property
    def gap(self) -> float:
        """(ee_displacement - bound) / ee_displacement, >= 0 (0 for an empty path)."""
        if self.ee_displacement <= 0.0:
            return 0.0
        return max(0.0, (self.ee_displacement - self.bound) / self.ee_displacement)


def make_backend_class(solver: str) -> type[MipBackend]:
    """The backend class of ``solver`` (imports its module; raises :class:`MipSolverError` if unknown)."""
    import importlib

    if solver not in BACKENDS:
        raise MipSolverError(f"unknown solver {solver!r} (scip, gurobi, highs)")
    module, cls = BACKENDS[solver]
    backend: type[MipBackend] = getattr(importlib.import_module(module), cls)
    return backend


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
    follow: Callable[[SkeletonProgram], None] | None = None,
    formulation: str = "pairs",
    pair_time: Callable[[], float] = lambda: 0.0,
    norm_precision: float = 0.0,
) -> tuple[MipOutcome, list[np.ndarray], int] | None:
    """Build and solve the program once, with domains from ``budget_total`` (and a trust region).

    ``formulation`` ``cuts`` adds the detours' lower bounds as cuts and starts the solver at
    ``start_values``; ``pairs`` also the pair cuts of :mod:`.group_cuts` (in the global phase only,
    while ``pair_time()`` s are left); ``plain`` none of these (the formulation before them, kept for
    benches). ``norm_precision`` > 0 sharpens the norms (not with ``plain``; see
    :meth:`~dlgp_planner.full_optimization.milp.SkeletonProgram._sharpen`).
    ``follow(program)`` is called after building and before solving (to attach listeners). None if
    the solve ends infeasible or without a solution, or if SCIP fails in a trust-region phase; other
    solver failures (and failures while building) raise :class:`MipSolverError`.
    """
    boxes = slot_boxes(skeleton, bounds, budget_total, start_values, radius)
    plain = formulation == "plain"
    precision = 0.0 if plain else norm_precision
    program = SkeletonProgram(
        skeleton, boxes, start_values, solver, facets, hand, None if plain else bounds, None, precision
    )
    if plain:
        program.backend.start.clear()
    if formulation == "pairs" and radius is None:
        t0 = time.perf_counter()
        pair_cuts(program, bounds, solver, facets, hand, pair_time, precision)
        time_limit = max(0.1, time_limit - (time.perf_counter() - t0))
    if follow is not None:
        follow(program)
    try:
        outcome = program.solve(time_limit)
    except MipSolverError:
        if solver != "scip" or radius is None:
            raise
        return None
    if outcome.status in ("infeasible", "no_solution"):
        return None
    return outcome, program.values(), program.n_binaries


class AnytimeFullOptimization:
    """The full optimisation of :func:`full_optimization`, whose best plan can be read at any time.

    Build it, then either :meth:`run` it (blocking, returns the :class:`FullOptResult`) or
    :meth:`start` it in a daemon thread and poll :meth:`best` (thread-safe, never worse than DTS), call
    :meth:`stop` to end it early and :meth:`wait` for the result. ``history`` holds every incumbent in
    the order found. Arguments as :func:`full_optimization`, and ``clock``: ``wall`` (the default)
    measures ``time_limit`` in wall-clock seconds, ``cpu`` in this process's CPU seconds (so that a
    bench does not depend on other work on the machine): the solver then gets no wall-clock limit of
    its own and is stopped by the stop request when the CPU time is spent (backends with listeners;
    SCIP gets the CPU time left as its wall-clock limit); ``formulation`` one of :data:`FORMULATIONS`;
    ``norm_precision`` > 0 (e.g. 2e-5) adds dense facets where a step's directions are known from
    the boxes, so that the certified gap can get below the 32 facets' error (slower; 0 by default).
    """

    def __init__(
        self,
        problem: Problem,
        actions: list[Action],
        solver: str = "highs",
        time_limit: float = 30.0,
        facets: int = 32,
        rules: str = "panda",
        clock: str = "wall",
        formulation: str = "pairs",
        norm_precision: float = 0.0,
    ) -> None:
        if clock not in ("wall", "cpu"):
            raise ValueError(f"unknown clock {clock!r} (wall, cpu)")
        if formulation not in FORMULATIONS:
            raise ValueError(f"unknown formulation {formulation!r} ({', '.join(FORMULATIONS)})")
        self.formulation = formulation
        self.norm_precision = norm_precision
        self.clock = clock
        self._out_of_time = False
        self._phase_end = math.inf
        self.problem = problem
        self.actions = list(actions)
        self.solver = solver
        self.time_limit = time_limit
        self.facets = facets
        self.hand = rules == "panda"
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._done = threading.Event()
        self._thread: threading.Thread | None = None
        self._result: FullOptResult | None = None
        self._error: BaseException | None = None
        self._wall0 = time.perf_counter()
        self._cpu0 = time.process_time()
        self.states = world_states(problem, self.actions)
        self.dts_disp = ee_displacement(self.states[0], self.actions)
        self._best = Incumbent(self.actions, self.dts_disp, 0.0, 0.0, 0.0, "dts")
        self.history: list[Incumbent] = [self._best]
        #: Every change of the incumbent or of the bound: (wall s, CPU s, ee_displacement m, bound m).
        self.trace: list[tuple[float, float, float, float]] = [(0.0, 0.0, self.dts_disp, 0.0)]

    # --- what a poller sees ---------------------------------------------------------------------
    def best(self) -> Incumbent:
        """The best valid plan so far (DTS's until a shorter one is found)."""
        with self._lock:
            return self._best

    def stop(self) -> None:
        """Ask the optimisation to end: the running solve stops (HiGHS, Gurobi) or the next phase does
        not start (SCIP); :meth:`best` stays valid."""
        self._stop.set()

    @property
    def done(self) -> bool:
        """Whether :meth:`run` has finished."""
        return self._done.is_set()

    def start(self) -> AnytimeFullOptimization:
        """Run :meth:`run` in a daemon thread; returns self."""
        self._thread = threading.Thread(target=self._run_in_thread, name="full-optimization", daemon=True)
        self._thread.start()
        return self

    def wait(self, timeout: float | None = None) -> FullOptResult | None:
        """The result once :meth:`run` has finished (None if ``timeout`` s pass first); re-raises its error."""
        self._done.wait(timeout)
        if self._error is not None:
            raise self._error
        return self._result

    def _run_in_thread(self) -> None:
        try:
            self.run()
        except BaseException as exc:  # handed to wait()
            self._error = exc
            self._done.set()

    def _now(self) -> float:
        """Seconds since the start on the optimisation's clock (wall or process CPU)."""
        wall, cpu = self._elapsed()
        return cpu if self.clock == "cpu" else wall

    def _stop_requested(self) -> bool:
        """The solver's stop request: :meth:`stop` was called, or the phase's time is spent."""
        if self._stop.is_set():
            return True
        if self._now() >= self._phase_end:
            self._out_of_time = True
            return True
        return False

    # --- incumbents -----------------------------------------------------------------------------
    def _elapsed(self) -> tuple[float, float]:
        return time.perf_counter() - self._wall0, time.process_time() - self._cpu0

    def _raise_bound(self, bound: float) -> None:
        with self._lock:
            if bound > self._best.bound:
                wall, cpu = self._elapsed()
                b = self._best
                self._best = Incumbent(
                    b.actions, b.ee_displacement, min(bound, b.ee_displacement), wall, cpu, b.source
                )
                self.trace.append((wall, cpu, self._best.ee_displacement, self._best.bound))

    def _offer(self, skeleton: Skeleton, values: list[np.ndarray], source: str) -> bool:
        """Make the plan with ``values`` the incumbent if it is valid (and keeps the hand's rules under
        ``panda``) and shorter than the incumbent; whether it did."""
        actions = skeleton.with_values(values)
        report = validate_plan(self.problem, actions)
        if not report.ok or report.ee_displacement is None:
            return False
        if self.hand and hand_violations(self.states[0], actions):
            return False
        with self._lock:
            if report.ee_displacement >= self._best.ee_displacement:
                return False
            wall, cpu = self._elapsed()
            bound = min(self._best.bound, report.ee_displacement)
            self._best = Incumbent(actions, report.ee_displacement, bound, wall, cpu, source)
            self.history.append(self._best)
            self.trace.append((wall, cpu, self._best.ee_displacement, self._best.bound))
        return True

    # --- the optimisation -----------------------------------------------------------------------
    def run(self) -> FullOptResult:
        """The two phases (module docstring), following each solve; returns and keeps the result."""
        try:
            result = self._run()
        finally:
            self._done.set()
        self._result = result
        return result

    def _result_of(
        self,
        actions: list[Action],
        disp: float,
        status: str,
        gap: float,
        n_bin: int,
        n_var: int,
        notes: list[str],
    ) -> FullOptResult:
        bound = self.best().bound
        cert = max(0.0, (disp - bound) / disp) if disp > 0.0 else 0.0
        return FullOptResult(
            list(actions),
            disp,
            self.dts_disp,
            status,
            gap,
            self._elapsed()[0],
            self.solver,
            n_bin,
            n_var,
            notes,
            bound,
            cert,
        )

    def _run(self) -> FullOptResult:
        actions, dts_disp, facets = self.actions, self.dts_disp, self.facets

        def kept(
            status: str, note: str, gap: float = math.inf, n_bin: int = 0, n_var: int = 0
        ) -> FullOptResult:
            return self._result_of(actions, dts_disp, status, gap, n_bin, n_var, [note])

        skeleton = build_skeleton(self.problem, actions, self.states, self.hand)
        slots = skeleton.slots
        if not slots:
            self._raise_bound(dts_disp)
            return kept("kept_dts", "no free placement in the skeleton", 0.0)

        bounds = domain_bounds(skeleton)
        self._raise_bound(bounds.l_fixed + bounds.total_lower)
        incumbent = skeleton.dts_values()
        best_disp = dts_disp
        outcome, values, n_bin = None, incumbent, 0
        stopped = False
        notes: list[str] = []
        # the trust region of TRUST_RADIUS around DTS finds a good incumbent quickly; the probe and the
        # global program (with pair cuts) have their domains bounded by the incumbent (module docstring)
        base = "cuts" if self.formulation == "pairs" else self.formulation
        phases: list[tuple[str, float | None, str, float]] = [
            ("trust_region", TRUST_RADIUS, base, TRUST_SHARE)
        ]
        if self.formulation == "pairs":
            phases.append(("global", None, "cuts", PROBE_SHARE))
        phases.append(("global", None, self.formulation, 1.0))
        for source, radius, formulation, share in phases:
            if self._stop.is_set():
                stopped = True
                break
            now = self._now()
            if now >= self.time_limit:
                break
            left = self.time_limit - now
            self._phase_end = now + share * left
            self._out_of_time = False

            def follow(
                program: SkeletonProgram, source: str = source, is_global: bool = radius is None
            ) -> None:
                def on_solution(value_of: Callable[[Any], float], objective: float, bound: float) -> None:
                    cand = [np.array([value_of(v.x), value_of(v.y)]) for v in program.variables]
                    self._offer(skeleton, cand, source)
                    if is_global:
                        self._raise_bound(bound)

                program.backend.listen(on_solution, self._stop_requested)

            budget = best_disp / (math.cos(math.pi / facets) if facets > 0 else 1.0) + 1e-6
            limit = max(0.1, self._phase_end - now)
            if self.clock == "cpu" and make_backend_class(self.solver).takes_listeners:
                limit = 1e6  # the stop request ends the solve when the CPU time is spent
            pair_end = now + PAIR_SHARE * left

            def pair_time(pair_end: float = pair_end) -> float:
                return -1.0 if self._stop_requested() else pair_end - self._now()

            res = _solve_phase(
                skeleton,
                bounds,
                self.solver,
                facets,
                budget,
                incumbent,
                radius,
                limit,
                self.hand,
                follow,
                formulation,
                pair_time,
                self.norm_precision,
            )
            if res is None:
                continue
            outcome, cand, n_bin = res
            if radius is None:
                self._raise_bound(outcome.bound)  # a dual bound, valid wherever the solve stopped
            stopped = outcome.status == "stopped" and not self._out_of_time
            if outcome.status == "stopped" and self._out_of_time:
                outcome = MipOutcome("time_limit", outcome.objective, outcome.bound, outcome.gap)
            why = self._check(skeleton, cand)
            if why is not None:
                notes.append(f"the {source} phase's solution was not kept: {why}")
            else:
                self._offer(skeleton, cand, source)
            # the incumbent: this phase's solution, or a better one the listener kept during the solve
            b = self.best()
            if b.source != "dts" and b.ee_displacement <= best_disp:
                best_disp, incumbent = b.ee_displacement, self._values_of(skeleton, b.actions)
                values = incumbent
            if stopped or (radius is None and outcome.status == "optimal"):
                break
        n_var = len(slots)
        if outcome is None:
            return kept("stopped" if stopped else "kept_dts", "solver returned no solution", n_var=n_var)

        new_actions = with_values(actions, slots, values)
        report = validate_plan(self.problem, new_actions)
        if not report.ok:
            return kept(
                "kept_dts", "optimised plan failed validation: " + report.errors[0], outcome.gap, n_bin, n_var
            )
        assert report.ee_displacement is not None
        violations = hand_violations(self.states[0], new_actions) if self.hand else []
        if violations:
            return kept(
                "kept_dts",
                "optimised plan breaks the hand's rules: " + violations[0],
                outcome.gap,
                n_bin,
                n_var,
            )
        if report.ee_displacement > dts_disp:
            return kept("kept_dts", "optimised plan not better than DTS", outcome.gap, n_bin, n_var)
        status = "stopped" if stopped else outcome.status
        return self._result_of(new_actions, report.ee_displacement, status, outcome.gap, n_bin, n_var, notes)

    def _check(self, skeleton: Skeleton, values: list[np.ndarray]) -> str | None:
        """Why the plan with ``values`` cannot be kept (the validator's first error, or under ``panda``
        the hand's first violation), or None if it can."""
        actions = skeleton.with_values(values)
        report = validate_plan(skeleton.problem, actions)
        if not report.ok:
            return "it fails validation: " + report.errors[0]
        violations = hand_violations(self.states[0], actions) if self.hand else []
        if violations:
            return "it breaks the hand's rules: " + violations[0]
        return None

    @staticmethod
    def _values_of(skeleton: Skeleton, actions: list[Action]) -> list[np.ndarray]:
        """The slots' values (m) in ``actions`` (a plan of this skeleton)."""
        out = []
        for slot in skeleton.slots:
            to = actions[slot.action].to
            assert to is not None and hasattr(to, "pose")
            out.append(np.asarray(to.pose[:2], dtype=float))
        return out


def full_optimization(
    problem: Problem,
    actions: list[Action],
    solver: str = "highs",
    time_limit: float = 30.0,
    facets: int = 32,
    rules: str = "panda",
    clock: str = "wall",
) -> FullOptResult:
    """Improve the placements of a feasible skeleton ``actions`` (from DTS) globally.

    ``rules`` as DTS's (:data:`dlgp_planner.task_graph.RULES`): under ``panda`` the program keeps the
    hand's rules at every grasp event with the options DTS's plan uses, and pulls end where the hand
    with the hook follows (:mod:`.hand_rules`); the result is checked against them once more.

    ``solver``: ``highs`` (default), ``scip`` or ``gurobi``; ``time_limit`` (s, wall clock) is shared by
    both phases (``clock`` ``cpu``: process CPU seconds, see :class:`AnytimeFullOptimization`); ``facets`` the norm model of the program (0: exact cones, SCIP and Gurobi only). Raises
    :class:`MipSolverError` if the solver is unknown, unavailable, or fails (see :func:`_solve_phase`).
    The same as ``AnytimeFullOptimization(...).run()``, for a caller that only wants the end result.
    """
    return AnytimeFullOptimization(problem, actions, solver, time_limit, facets, rules, clock).run()
