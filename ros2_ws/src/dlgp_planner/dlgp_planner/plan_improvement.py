"""The full optimisation in the background of the closed loop: better placements for a followed plan,
adopted only where that is safe. Plain Python (a thread), no ROS.

:class:`PlanImprover` runs :func:`~dlgp_planner.full_optimization.full_optimization` on a new plan in
a worker thread, so that the 10 Hz cycle never waits for it. It takes only plans made from a state that
a problem file can describe (nothing in the hand, the tool in its holder, no pulled block turned:
:func:`problem_at`), one at a time; a plan submitted while another runs waits for nothing (it is
simply not improved).

:func:`merge_improvement` decides, when a result comes back, what is adopted: the optimised actions
replace the plan's only after its current action (``seq + 1`` on: none of them started), only if
every one has the same kind, object and kind of target as the one it replaces, and only if the merged
plan, replayed from the state the plan expects before its current action (its own start state, or the
one the monitor re-based on where an action done left its objects), passes the spec's validator and the
hand's rules and is not longer (EE displacement from there) than the plan it replaces. The caller adopts it only in a cycle where the
world agrees with the plan (verdict keep or advance).
"""

from __future__ import annotations

import dataclasses
import threading
from dataclasses import dataclass

from dlgp_interfaces.actions import Action
from dlgp_interfaces.plan import PlanResult
from dlgp_interfaces.problem import BlockSpec, Problem

from dlgp_planner.full_optimization import FullOptResult, full_optimization
from dlgp_planner.grasps import hand_violations
from dlgp_planner.metrics import ee_displacement
from dlgp_planner.plan_monitor import TrackedPlan, expected_states
from dlgp_planner.state import HAND, TABLE, WorldState
from dlgp_planner.validate import validate_plan


def problem_at(state: WorldState) -> Problem | None:
    """A problem whose initial state is ``state`` (same scene and goal, the blocks where ``state`` has
    them), or None when a problem file cannot say it (something in the hand, the tool out of its
    holder, a pulled block turned). A stacked block takes its column's yaw, as the file format says."""
    problem = state.problem
    if state.held is not None or state.turned or (problem.tool is not None and not state.tool_in_holder):
        return None
    blocks = []
    for spec in problem.blocks:
        support = state.support[spec.name]
        if support == HAND:
            return None
        if support == TABLE:
            blocks.append(dataclasses.replace(spec, pose=state.pose[spec.name], on=None))
        else:
            blocks.append(BlockSpec(spec.name, spec.marker_id, spec.size, spec.height, pose=None, on=support))
    return dataclasses.replace(problem, blocks=tuple(blocks))


def _same_skeleton(a: Action, b: Action) -> bool:
    return a.kind == b.kind and a.object == b.object and type(a.to) is type(b.to)


def merge_improvement(plan: TrackedPlan, improved: list[Action], rules: str = "panda") -> list[Action] | None:
    """The plan's actions up to its current one, then ``improved``'s after it, if that is valid and not
    longer (see the module docstring); None otherwise."""
    old = plan.actions
    if len(improved) != len(old) or not all(_same_skeleton(a, b) for a, b in zip(old, improved, strict=True)):
        return None
    keep = plan.seq + 1
    merged = [*old[:keep], *improved[keep:]]
    if merged == old:
        return None
    # judged from the state before the current action: the plan's own start, or where the monitor
    # re-based it on what an action done left (plan_monitor); the actions before it are the same
    start, rest = plan.states[plan.seq], merged[plan.seq :]
    if not validate_plan(start.problem, rest, initial=start).ok:
        return None
    if rules == "panda" and hand_violations(start, rest):
        return None
    if ee_displacement(start, rest) > ee_displacement(start, old[plan.seq :]) + 1e-9:
        return None
    return merged


def adopt_improvement(plan: TrackedPlan, merged: list[Action], summary: dict[str, object]) -> None:
    """Make ``merged`` (from :func:`merge_improvement`) the plan's actions, under the same plan_id."""
    start = plan.states[0]
    old = plan.result
    plan.result = PlanResult(
        status=old.status,
        actions=merged,
        planner=old.planner if old.planner.endswith("+full-opt") else f"{old.planner}+full-opt",
        time_s=old.time_s,
        nodes=old.nodes,
        ee_displacement=ee_displacement(start, merged),
        reason=old.reason,
        extra={**old.extra, "full_optimization": summary},
    )
    plan.states = [*plan.states[: plan.seq], *expected_states(plan.states[plan.seq], merged[plan.seq :])]
    plan.revision += 1


@dataclass
class _Job:
    plan_id: str
    thread: threading.Thread
    result: FullOptResult | None = None
    error: str = ""


class PlanImprover:
    """One full optimisation at a time, in a daemon thread (``solver``, ``time_limit`` s, ``rules``)."""

    def __init__(self, solver: str = "highs", time_limit: float = 10.0, rules: str = "panda") -> None:
        self.solver, self.time_limit, self.rules = solver, time_limit, rules
        self._job: _Job | None = None
        self._lock = threading.Lock()
        self.errors: list[str] = []

    @property
    def busy(self) -> bool:
        return self._job is not None and self._job.thread.is_alive()

    def submit(self, plan: TrackedPlan) -> bool:
        """Start improving ``plan`` unless a job runs or the plan cannot be improved; True if started."""
        if self.busy or len(plan.actions) < 2:
            return False
        problem = problem_at(plan.states[0])
        if problem is None:
            return False
        actions = list(plan.actions)
        job = _Job(plan.plan_id, threading.Thread(daemon=True, name=f"full-opt {plan.plan_id}"))

        def work() -> None:
            try:
                result = full_optimization(
                    problem, actions, solver=self.solver, time_limit=self.time_limit, rules=self.rules
                )
            except Exception as exc:  # a solver failure must not end the loop
                with self._lock:
                    job.error = f"{type(exc).__name__}: {exc}"
                return
            with self._lock:
                job.result = result

        job.thread = threading.Thread(target=work, daemon=True, name=f"full-opt {plan.plan_id}")
        self._job = job
        job.thread.start()
        return True

    def poll(self) -> tuple[str, FullOptResult | None, str] | None:
        """A finished job as (plan_id, result or None, error), once; None while running or idle."""
        job = self._job
        if job is None or job.thread.is_alive():
            return None
        self._job = None
        with self._lock:
            if job.error:
                self.errors.append(job.error)
            return job.plan_id, job.result, job.error

    def close(self, timeout: float = 1.0) -> None:
        """Wait a little for a running job (it is a daemon thread: it never holds the process)."""
        job = self._job
        if job is not None:
            job.thread.join(timeout)
