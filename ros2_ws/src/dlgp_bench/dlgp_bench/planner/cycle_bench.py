"""``dlgp-planner-cycle-bench``: the planner node's cycle time (perceived state + plan monitor + DTS when
it re-plans) on replayed states, in plain Python (no ROS), one process.

Per row (``tower-8``, ``op-12`` by default) and seed, on problems DTS solves from their initial state:

- **closed loop**: :class:`~dlgp_planner.closed_loop.ClosedLoopPlanner` against a scripted world and
  controller (:class:`~dlgp_bench.planner.scripted_world.ScriptedWorld`: each action takes
  ``--cycles-per-action`` cycles, poses with ``--noise-mm`` of uniform noise): every cycle of the
  episode, from the first plan to the goal, is timed as the node times it. Also counted: DTS runs
  (more than one when DTS fails on a noisy first state: a problem at the margin of a rule), plans
  followed (distinct plan_ids; 1 = no flip-flop) and whether the goal was reached;
- **re-plan every cycle**: the same states along the solved plan (the world after each action, with
  the same noise), each planned by DTS from scratch as a re-plan cycle does: the worst case of a cycle.

The cycle goal is p95 <= 50 ms. Times are wall clock (``--clock wall``, what the node sees) or this
process's CPU time (``--clock cpu``, steadier on a shared machine). Prints a Markdown table; ``--json``
writes every cycle's time.

    dlgp-planner-cycle-bench --rows tower-8,op-12 --seeds 10
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from dlgp_interfaces.problem import Problem
from dlgp_planner.closed_loop import ClosedLoopPlanner, CycleOutput, LoopConfig
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.feasibility import goal_conflicts
from dlgp_planner.generators import generate
from dlgp_planner.perceived_state import perceive_state, poses_of_state
from dlgp_planner.plan_monitor import expected_states
from dlgp_planner.state import WorldState

from dlgp_bench.planner.scripted_world import ScriptedWorld, noisy, run

GOAL_P95_MS = 50.0


@dataclass
class RowResult:
    """Cycle times (ms) of one row over its seeds."""

    row: str
    seeds: list[int] = field(default_factory=list)
    skipped: list[tuple[int, str]] = field(default_factory=list)
    loop_ms: list[float] = field(default_factory=list)
    replan_ms: list[float] = field(default_factory=list)
    replans: list[int] = field(default_factory=list)
    plans: list[int] = field(default_factory=list)
    reached: int = 0


def _percentiles(values: list[float]) -> tuple[float, float, float]:
    if not values:
        return (float("nan"),) * 3
    arr = np.asarray(values)
    return float(np.percentile(arr, 50)), float(np.percentile(arr, 95)), float(arr.max())


def _problem(row: str, seed: int) -> Problem:
    family, size = row.rsplit("-", 1)
    return generate(family, int(size), seed)


def bench_problem(
    problem: Problem,
    result: RowResult,
    clock: Callable[[], float],
    cycles_per_action: int,
    noise_m: float,
    noise_deg: float,
    seed: int,
    dts_timeout: float,
) -> None:
    """Both measurements on one problem, appended to ``result``."""
    config = LoopConfig(dts_timeout=dts_timeout)
    loop = ClosedLoopPlanner(problem, config, clock=clock)
    world = ScriptedWorld(problem, cycles_per_action, noise_m, noise_deg, seed)
    limit = 20 + (cycles_per_action + 3) * (6 * len(problem.blocks) + 20)
    outputs: list[CycleOutput] = []
    t0 = 1.0
    while len(outputs) < limit:
        outputs += run(loop, world, 20, t0=t0 + 0.1 * len(outputs))
        if not goal_conflicts(world.state) and outputs[-1].action is None:
            break
    result.loop_ms += [1e3 * o.cycle_s for o in outputs]
    result.replans.append(loop.replans)
    result.plans.append(len({o.plan["plan_id"] for o in outputs} - {None}))
    result.reached += int(not goal_conflicts(world.state))

    plan = dynamic_tree_search(problem, timeout=dts_timeout)
    rng = np.random.default_rng(seed)
    for k, state in enumerate(expected_states(WorldState.initial(problem), plan.actions)):
        poses = noisy(poses_of_state(state, float(k)), rng, noise_m, noise_deg)
        start = clock()
        perceived = perceive_state(problem, poses, float(k), state.held, config.perception)
        if perceived.state is not None:
            dynamic_tree_search(problem, initial=perceived.state, timeout=dts_timeout, rules=config.rules)
        result.replan_ms.append(1e3 * (clock() - start))


def bench(
    rows: Sequence[str],
    seeds: int,
    clock: Callable[[], float],
    cycles_per_action: int = 3,
    noise_mm: float = 3.0,
    noise_deg: float = 1.0,
    dts_timeout: float = 1.0,
    max_seed: int = 100,
) -> list[RowResult]:
    """``seeds`` solved problems per row (the first seeds DTS solves, up to ``max_seed``)."""
    out = []
    for row in rows:
        result = RowResult(row)
        seed = 0
        while len(result.seeds) < seeds and seed < max_seed:
            problem = _problem(row, seed)
            first = dynamic_tree_search(problem, timeout=dts_timeout)
            if not first.solved:
                result.skipped.append((seed, first.status))
            else:
                result.seeds.append(seed)
                bench_problem(
                    problem, result, clock, cycles_per_action, noise_mm * 1e-3, noise_deg, seed, dts_timeout
                )
            seed += 1
        out.append(result)
    return out


def table(results: list[RowResult], clock_name: str) -> str:
    """The Markdown table of the results."""
    lines = [
        f"| row | solved seeds (skipped) | closed loop: cycles, p50 / p95 / max ({clock_name}, ms) | "
        "DTS runs / plans per episode | goal reached | re-plan every cycle: states, p50 / p95 / max (ms) | "
        f"p95 <= {GOAL_P95_MS:g} ms |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in results:
        lp, rp = _percentiles(r.loop_ms), _percentiles(r.replan_ms)
        ok = "yes" if lp[1] <= GOAL_P95_MS and rp[1] <= GOAL_P95_MS else "no"
        replans = f"{min(r.replans)}-{max(r.replans)} / {min(r.plans)}-{max(r.plans)}" if r.replans else "-"
        lines.append(
            f"| {r.row} | {len(r.seeds)} ({len(r.skipped)}) | {len(r.loop_ms)}: {lp[0]:.2f} / {lp[1]:.2f} / "
            f"{lp[2]:.1f} | {replans} | {r.reached}/{len(r.seeds)} | {len(r.replan_ms)}: {rp[0]:.2f} / "
            f"{rp[1]:.2f} / {rp[2]:.1f} | {ok} |"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="dlgp-planner-cycle-bench", description=__doc__.split("\n")[0])
    parser.add_argument("--rows", default="tower-8,op-12", help="family-size rows, comma-separated")
    parser.add_argument("--seeds", type=int, default=5, help="solved problems per row")
    parser.add_argument(
        "--cycles-per-action", type=int, default=3, help="cycles the scripted controller takes per action"
    )
    parser.add_argument("--noise-mm", type=float, default=3.0, help="uniform pose noise (mm, on x, y, z)")
    parser.add_argument("--noise-deg", type=float, default=1.0, help="uniform yaw noise (deg)")
    parser.add_argument("--dts-timeout", type=float, default=1.0, help="DTS time limit per search (s)")
    parser.add_argument(
        "--clock", choices=("wall", "cpu"), default="wall", help="what the cycle times measure"
    )
    parser.add_argument("--json", help="write every cycle's time (ms) to this JSON file")
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.cycles_per_action < 1 or args.dts_timeout <= 0.0:
        parser.error("--seeds, --cycles-per-action must be >= 1 and --dts-timeout > 0")
    clock = time.perf_counter if args.clock == "wall" else time.process_time
    rows = [r.strip() for r in args.rows.split(",") if r.strip()]
    try:
        results = bench(
            rows, args.seeds, clock, args.cycles_per_action, args.noise_mm, args.noise_deg, args.dts_timeout
        )
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(table(results, args.clock))
    if args.json:
        with open(args.json, "w") as f:
            json.dump([r.__dict__ for r in results], f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
