"""Planned executions for the camera benches: a generated problem, its DTS plan, carried out by the
controller in MuJoCo on ground truth with a callback at every control step (bench only).

Used by :mod:`dlgp_bench.perception.side_view` and :mod:`dlgp_bench.perception.arm_shadow`.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable, Mapping, Sequence

from dlgp_interfaces.actions import Action
from dlgp_interfaces.problem import Problem
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.generators import generate

from dlgp_bench.control.sim_runner import ClosedLoop

PROBLEMS = (
    "tower:8:3",
    "tower:8:7",
    "tower:8:9",
    "tower:4:5",
    "tower_tool:4:5",
    "tower_tool:4:8",
    "op:6:1",
)
"""The default problems: planned executions with the slow closed-loop responses among them."""
#: Seconds of sim time one action may take before the execution stops.
ACTION_TIMEOUT_S = 40.0


def planned(spec: str, log: Callable[[str], None]) -> tuple[Problem, list[Action], ClosedLoop] | None:
    """Problem ``spec`` (``FAMILY:X:SEED`` of ``dlgp-gen``), its DTS plan under the Panda's rules and the
    controller in MuJoCo at its start; None (and a log line) when DTS finds no plan."""
    family, x, seed = spec.split(":")
    problem = generate(family, int(x), int(seed))
    plan = dynamic_tree_search(problem, timeout=60.0, clock=time.process_time)
    if plan.status != "solved":
        log(f"{spec}: no plan ({plan.status}), not counted")
        return None
    return problem, list(plan.actions), ClosedLoop(problem)


def carry_out(
    loop: ClosedLoop,
    actions: Sequence[Action],
    rate: float,
    on_frame: Callable[[], None],
    spec: str,
    log: Callable[[str], None],
) -> None:
    """Each action of ``actions`` in turn, ``on_frame`` called ``rate`` times per s of sim time (from
    t = 0); stops at the first action not done."""
    next_frame = 0.0

    def on_step() -> bool:
        nonlocal next_frame
        if loop.time >= next_frame:
            next_frame += 1.0 / rate
            on_frame()
        return loop.controller.executor.finished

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


def bench_main(
    doc: str | None,
    table: Callable[[Sequence[str], float, Callable[[str], None]], list[str]],
    argv: list[str] | None,
) -> None:
    """A camera bench's command line: ``--problems FAMILY:X:SEED ...`` (default :data:`PROBLEMS`) and
    ``--rate`` (frames per s of sim time); prints ``table``'s Markdown, progress lines as they come."""
    parser = argparse.ArgumentParser(description=(doc or "").split("\n")[0])
    parser.add_argument("--problems", nargs="+", default=list(PROBLEMS), help="FAMILY:X:SEED ...")
    parser.add_argument("--rate", type=float, default=5.0, help="frames per s of sim time (default 5)")
    args = parser.parse_args(argv)
    print("\n".join(table(args.problems, args.rate, lambda line: print(line, flush=True))))


__all__ = ["ACTION_TIMEOUT_S", "PROBLEMS", "bench_main", "carry_out", "covered", "planned"]
