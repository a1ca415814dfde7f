"""Planned executions for the camera benches: a generated problem, its DTS plan, carried out by the
controller in MuJoCo on ground truth with a callback at every control step (bench only).

Used by :mod:`dlgp_bench.perception.side_view` and :mod:`dlgp_bench.perception.arm_shadow`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence

from dlgp_interfaces.actions import Action
from dlgp_interfaces.problem import Problem
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.generators import generate

from dlgp_bench.control.sim_runner import ClosedLoop

#: Seconds of sim time one action may take before the execution stops.
ACTION_TIMEOUT_S = 40.0


def planned(spec: str, log: Callable[[str], None]) -> tuple[Problem, list[Action]] | None:
    """Problem ``spec`` (``FAMILY:X:SEED`` of ``dlgp-gen``) and its DTS plan under the Panda's rules;
    None (and a log line) when DTS finds none."""
    family, x, seed = spec.split(":")
    problem = generate(family, int(x), int(seed))
    plan = dynamic_tree_search(problem, timeout=60.0, clock=time.process_time)
    if plan.status != "solved":
        log(f"{spec}: no plan ({plan.status}), not counted")
        return None
    return problem, list(plan.actions)


def carry_out(
    loop: ClosedLoop,
    actions: Sequence[Action],
    on_step: Callable[[], bool],
    spec: str,
    log: Callable[[str], None],
) -> None:
    """Each action of ``actions`` in turn, ``on_step`` called at every step (it returns whether the
    action is over); stops at the first action not done."""
    for action in actions:
        loop.command(action)
        loop.step()
        loop.run(ACTION_TIMEOUT_S, on_step)
        if (loop.controller.status() or {}).get("state") != "done":
            log(f"{spec}: action {action} not done; counted up to there")
            break


def covered(truth: Mapping[str, Sequence[float]], names: Sequence[str], name: str) -> bool:
    """Whether another block of ``names`` stands on ``name`` (true positions, world, m): within 2 cm of
    its centre in xy and higher."""
    px, py, pz = truth[name][:3]
    return any(
        o != name and math.hypot(truth[o][0] - px, truth[o][1] - py) < 0.02 and truth[o][2] > pz
        for o in names
    )


__all__ = ["ACTION_TIMEOUT_S", "carry_out", "covered", "planned"]
