"""``dlgp-fullopt-bench``: the full optimisation's anytime behaviour and proofs, formulation beside
formulation, on the paper's Table III rows and on a hard set of long obstruction chains.

Rows:

- the Table III rows (:data:`dlgp_bench.tables.planner_runs.FULL_OPT_ROWS`), seeds 0..N-1 of the
  family generator;
- the hard set: OP-12, OP-15, Tower-20 and Tower-50, the N seeds of the family generator with the
  longest DTS plans among seeds 0..POOL-1 (:func:`hard_seeds`; ties by seed). The adversarial
  generator's patterns make short plans on these sizes (makespan <= 6 on OP-12/15, <= 23 on
  Tower-20), the family generator's long tail makes the long chains (up to 8 on OP-12, 9 on OP-15,
  30 on Tower-20).

Every run: DTS under ``--rules`` (spec by default, as Table III), then
:class:`~dlgp_planner.full_optimization.AnytimeFullOptimization` with each ``--formulations`` entry
(``plain`` is the formulation before this bench: no cuts, no start solution; ``pairs`` the default),
its time limit on process CPU seconds (``--clock cpu``, the default) so that figures do not depend
on other work on the machine. Per run it records: the CPU time to the first incumbent better than
DTS, the CPU time at which the solver proved the facet program optimal (status ``optimal``, the
solver's gap <= 1e-4), the certified gap of the exact metric (:attr:`Incumbent.gap`) at 1 s, 5 s and
the time limit, the EE displacement against DTS's, binaries and slots, and the 1-min load average.
``--highs-threads`` sets HiGHS's ``threads`` for every solve of the run (default: the backend's, 1;
0: HiGHS's automatic choice), which HiGHS takes only before its first solve in a thread.

    dlgp-fullopt-bench --out docs/benchmarks-fullopt.md --csv /tmp/fullopt.csv --seeds 15
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import statistics
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.full_optimization import AnytimeFullOptimization
from dlgp_planner.full_optimization.slots import build_skeleton
from dlgp_planner.generators import generate
from dlgp_planner.grasps import hand_violations
from dlgp_planner.mip_backends.highs import HighsBackend
from dlgp_planner.state import WorldState
from dlgp_planner.validate import validate_plan

from dlgp_bench.report import recorded_command
from dlgp_bench.tables.planner_runs import FULL_OPT_ROWS, row_label

#: The hard set's rows (family, X).
HARD_ROWS: tuple[tuple[str, int], ...] = (("op", 12), ("op", 15), ("tower", 20), ("tower", 50))
#: Gap checkpoints (s of the run's clock).
CHECKPOINTS = (1.0, 5.0, 30.0)
#: The certified gap that counts as optimal.
CERTIFIED = 1e-4


@dataclass
class FullOptRun:
    """One full optimisation of one seed: times in s of the run's clock, lengths in m."""

    row: str
    set: str
    seed: int
    formulation: str
    makespan: int
    slots: int
    dts_ee: float
    full_ee: float
    status: str
    solver_gap: float
    certified_gap: float
    t_first_better: float
    t_solver_optimal: float
    t_certified: float
    gap_1s: float
    gap_5s: float
    gap_30s: float
    binaries: int
    valid: bool
    load_1min: float
    clock: str


def hard_seeds(family: str, x: int, n: int, pool: int, rules: str = "spec") -> list[int]:
    """The ``n`` seeds of 0..pool-1 whose DTS plans (under ``rules``) have the most slots, then the
    longest makespan, ties by seed."""
    scored = []
    for seed in range(pool):
        problem = generate(family, x, seed)
        dts = dynamic_tree_search(problem, rules=rules)
        if not dts.solved:
            continue
        slots = len(build_skeleton(problem, dts.actions, hand=rules == "panda").slots)
        scored.append((-slots, -dts.makespan, seed))
    return [seed for _, _, seed in sorted(scored)[:n]]


def gap_at(trace: Sequence[tuple[float, float, float, float]], t: float, cpu: bool) -> float:
    """The certified gap (ee - bound) / ee of the last trace record at or before ``t`` s."""
    gap = math.inf
    for wall, cpu_s, ee, bound in trace:
        if (cpu_s if cpu else wall) <= t + 1e-12:
            gap = max(0.0, (ee - bound) / ee) if ee > 0 else 0.0
    return gap


def run_one(
    family: str, x: int, seed: int, set_name: str, formulation: str, time_limit: float, clock: str, rules: str
) -> FullOptRun:
    """DTS and one full optimisation of ``(family, x, seed)`` (module docstring)."""
    problem = generate(family, x, seed)
    dts = dynamic_tree_search(problem, rules=rules)
    assert dts.solved and dts.ee_displacement is not None, f"{family}-{x} seed {seed}: DTS {dts.status}"
    dts_ee = dts.ee_displacement
    wall0, cpu0 = time.perf_counter(), time.process_time()
    opt = AnytimeFullOptimization(
        problem, dts.actions, time_limit=time_limit, rules=rules, clock=clock, formulation=formulation
    )
    result = opt.run()
    cpu = clock == "cpu"
    index = 1 if cpu else 0
    better = [rec[index] for rec in opt.trace if rec[2] < dts_ee - 1e-12]
    certified = [rec[index] for rec in opt.trace if rec[2] > 0 and (rec[2] - rec[3]) / rec[2] <= CERTIFIED]
    t_end = (time.process_time() - cpu0) if cpu else (time.perf_counter() - wall0)
    t_opt = t_end if result.status == "optimal" else math.inf
    report = validate_plan(problem, result.actions)
    valid = report.ok and (
        rules != "panda" or not hand_violations(WorldState.initial(problem), result.actions)
    )
    return FullOptRun(
        row_label(family, x),
        set_name,
        seed,
        formulation,
        dts.makespan,
        result.n_variables,
        dts_ee,
        result.ee_displacement,
        result.status,
        result.gap,
        result.certified_gap,
        better[0] if better else math.inf,
        t_opt,
        certified[0] if certified else math.inf,
        gap_at(opt.trace, CHECKPOINTS[0], cpu),
        gap_at(opt.trace, CHECKPOINTS[1], cpu),
        gap_at(opt.trace, min(CHECKPOINTS[2], time_limit), cpu),
        result.n_binaries,
        valid,
        os.getloadavg()[0],
        clock,
    )


def _median(values: Sequence[float], digits: int = 2) -> str:
    if not values:
        return "-"
    med = statistics.median(values)  # inf counts as the largest value
    return "inf" if not math.isfinite(med) else f"{med:.{digits}f}"


def _pct(values: Sequence[float]) -> str:
    if not values:
        return "-"
    med = statistics.median(values)
    return "inf" if not math.isfinite(med) else f"{100.0 * med:.2f}"


def markdown(runs: Sequence[FullOptRun], command: str, time_limit: float, clock: str) -> str:
    """The bench's Markdown table: one line per row and formulation."""
    unit = "CPU s" if clock == "cpu" else "s"
    lines = [
        "# Full optimisation: anytime and certified optima",
        "",
        f"Generated by `{command}`. Times in {unit} of the process (the time limit, {time_limit:g} {unit},",
        "is on the same clock); load = the machine's 1-min load average during the row (2 cores).",
        f"HiGHS threads per solve: {HighsBackend.threads} (0: HiGHS's automatic choice).",
        "`t_opt`: median time at which the solver proved the facet program optimal (its gap <= 1e-4;",
        "inf where fewer than half the runs did), with the count of runs that did. `gap@t`: median",
        "certified gap of the exact metric, (EE - lower bound) / EE, the lower bound being the global",
        "phase's dual bound (facets under-estimate norms, so it is a bound of the exact optimum too; with",
        "32 facets it stays up to ~0.5 % below it). `t_first`: median time to the first incumbent better",
        "than DTS (DTS's own plan is the incumbent from time 0). `EE gain`: median (DTS - full) / DTS.",
        "",
        "| set | row | formulation | runs | makespan | slots | binaries | t_first | t_opt [optimal] "
        "| gap@1 (%) | gap@5 (%) | gap@end (%) | EE gain (%) | valid | load |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    keys: list[tuple[str, str, str]] = []
    for r in runs:
        key = (r.set, r.row, r.formulation)
        if key not in keys:
            keys.append(key)
    for key in keys:
        rs = [r for r in runs if (r.set, r.row, r.formulation) == key]
        n_opt = sum(r.status == "optimal" for r in rs)
        lines.append(
            f"| {key[0]} | {key[1]} | {key[2]} | {len(rs)} "
            f"| {_median([float(r.makespan) for r in rs], 1)} | {_median([float(r.slots) for r in rs], 1)} "
            f"| {_median([float(r.binaries) for r in rs], 0)} | {_median([r.t_first_better for r in rs])} "
            f"| {_median([r.t_solver_optimal for r in rs])} [{n_opt}/{len(rs)}] "
            f"| {_pct([r.gap_1s for r in rs])} | {_pct([r.gap_5s for r in rs])} "
            f"| {_pct([r.gap_30s for r in rs])} "
            f"| {_pct([(r.dts_ee - r.full_ee) / r.dts_ee for r in rs])} "
            f"| {sum(r.valid for r in rs)}/{len(rs)} "
            f"| {_median([r.load_1min for r in rs], 1)} |"
        )
    return "\n".join(lines) + "\n"


def write_csv(path: Path, runs: Sequence[FullOptRun]) -> None:
    """The raw runs, one line each."""
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=[f.name for f in fields(FullOptRun)])
        writer.writeheader()
        for r in runs:
            writer.writerow(asdict(r))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="Markdown file to write")
    parser.add_argument("--csv", type=Path, help="raw runs (CSV)")
    parser.add_argument("--seeds", type=int, default=15, help="seeds per hard row")
    parser.add_argument("--table-seeds", type=int, default=15, help="seeds per Table III row")
    parser.add_argument(
        "--pool", type=int, default=60, help="seeds searched for the hard set's longest plans"
    )
    parser.add_argument(
        "--time-limit", type=float, default=30.0, help="time limit of each run (s of --clock)"
    )
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu")
    parser.add_argument("--rules", choices=("spec", "panda"), default="spec")
    parser.add_argument(
        "--formulations", default="plain,pairs", help="comma-separated, from plain, cuts, pairs"
    )
    parser.add_argument("--sets", default="table3,hard", help="comma-separated, from table3, hard")
    parser.add_argument(
        "--rows", default="", help="only these rows (labels, comma-separated, e.g. OP-12,Tower-20)"
    )
    parser.add_argument(
        "--highs-threads",
        type=int,
        default=HighsBackend.threads,
        help="HiGHS's threads option for every solve (0: automatic)",
    )
    args = parser.parse_args(argv)
    if args.highs_threads < 0:
        parser.error("--highs-threads must be >= 0")
    HighsBackend.threads = args.highs_threads
    formulations = [f for f in args.formulations.split(",") if f]
    only = {r for r in args.rows.split(",") if r}
    plan: list[tuple[str, str, int, list[int]]] = []
    if "table3" in args.sets:
        for family, x in sorted(FULL_OPT_ROWS):
            plan.append(("table3", family, x, list(range(args.table_seeds))))
    if "hard" in args.sets:
        for family, x in HARD_ROWS:
            if only and row_label(family, x) not in only:
                continue
            plan.append(("hard", family, x, hard_seeds(family, x, args.seeds, args.pool, args.rules)))
    runs: list[FullOptRun] = []
    for set_name, family, x, seeds in plan:
        if only and row_label(family, x) not in only:
            continue
        for seed in seeds:
            for formulation in formulations:
                t0 = time.perf_counter()
                run = run_one(family, x, seed, set_name, formulation, args.time_limit, args.clock, args.rules)
                runs.append(run)
                print(
                    f"  {set_name} {run.row} s{seed} {formulation}: {run.status} t_opt {run.t_solver_optimal:.2f} "
                    f"gap@end {run.gap_30s:.4f} ee {run.full_ee:.4f}/{run.dts_ee:.4f} "
                    f"({time.perf_counter() - t0:.1f} s wall, load {run.load_1min:.1f})",
                    file=sys.stderr,
                    flush=True,
                )
        if args.csv:
            write_csv(args.csv, runs)
        args.out.write_text(
            markdown(
                runs,
                recorded_command("dlgp-fullopt-bench", sys.argv[1:] if argv is None else argv),
                args.time_limit,
                args.clock,
            )
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
