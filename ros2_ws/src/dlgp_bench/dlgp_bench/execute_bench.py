"""``dlgp-execute-bench``: generated problems planned by DTS and carried out in MuJoCo, open loop.

Each problem (``dlgp-gen FAMILY X --seed S``, seeds 0..N-1, unfiltered) is planned by DTS under the
Panda's rules (the hand's footprint and the arm's reach, ``--rules panda``) and, when a plan comes back,
carried out by ``dlgp-execute`` (the controller at 1 kHz on the MuJoCo Panda, ground-truth poses at 30
Hz standing in for perception, no re-planning): carried out = every action done and every block within
2 cm of where the plan puts it. A problem without a plan is counted with the planner's status and
reason (a proof for ``infeasible``), never dropped. Every run is a row of the CSV; the section of
``docs/benchmarks.md`` is made from the CSV.

    dlgp-execute-bench --rows op-6,op-12,tower-8,tower_tool-4,tower_tool-8 --seeds 20 --jobs 2
"""

from __future__ import annotations

import argparse
import csv
import re
import statistics
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from dlgp_bench.report import recorded_command, replace_marked_section

BENCH_BEGIN, BENCH_END = "<!-- execute-bench:begin -->", "<!-- execute-bench:end -->"
DEFAULT_ROWS = "op-6,op-12,tower-8,tower_tool-4,tower_tool-8,adv:op-6,adv:tower-8,adv:tower_tool-4"
"""The rows: ``family-X`` from the generator of the tables, ``adv:family-X`` from the adversarial one
(another layout distribution: :func:`dlgp_planner.generators.generate_adversarial`), ``out:family-X``
from the outside generator (:mod:`dlgp_bench.outside_generator`); :class:`~dlgp_bench.problem_rows.Row`."""


@dataclass
class ExecuteRun:
    """One problem: DTS's status, reason and plan, and how carrying the plan out went."""

    row: str
    seed: int
    status: str
    reason: str
    makespan: int
    plan_s: float
    carried_out: str
    """``yes``, ``no`` or ``-`` (no plan)."""
    failure: str
    sim_s_per_action: float
    wall_s: float


PLAN_TIMEOUT = 60.0
"""DTS's time limit per problem (s of the process's CPU time)."""


def run_one(row_key: str, seed: int) -> ExecuteRun:
    """Plan the draw ``seed`` of the row ``row_key`` (:class:`~dlgp_bench.problem_rows.Row`) with DTS
    (Panda rules) and carry the plan out."""
    from dlgp_planner.dts import dynamic_tree_search

    from dlgp_bench.execute import execute
    from dlgp_bench.problem_rows import Row

    started = time.perf_counter()
    spec = Row.parse(row_key)
    problem = spec.problem(seed)
    # CPU time of this worker process: a wall-clock limit made 'timeout' a measure of the machine's load
    # (Tower-Tool-8 seed 8: 249 states in 60 s of wall time at load 13, 1992 at load 8)
    plan = dynamic_tree_search(problem, timeout=PLAN_TIMEOUT, clock=time.process_time)
    row = spec.title
    if not plan.solved:
        return ExecuteRun(
            row, seed, plan.status, plan.reason, 0, plan.time_s, "-", "", 0.0, time.perf_counter() - started
        )
    run = execute(problem, plan.actions, None)
    done = [o.sim_s for o in run.outcomes if o.state == "done"]
    return ExecuteRun(
        row,
        seed,
        plan.status,
        "",
        plan.makespan,
        plan.time_s,
        "yes" if run.ok else "no",
        run.failure,
        statistics.mean(done) if done else 0.0,
        time.perf_counter() - started,
    )


def _pct(k: int, n: int) -> str:
    return f"{k}/{n} ({100.0 * k / n:.0f} %)" if n else "-"


def markdown(
    runs: list[ExecuteRun], command: str, machine: str, elapsed: float, csv_name: str = "execute.csv"
) -> str:
    """The section: per row, the planner's outcomes and the plans carried out, then every failure."""
    rows = list(dict.fromkeys(r.row for r in runs))
    table = [
        "| row | problems | planned | no plan: infeasible / exhausted / timeout | plans carried out | mean makespan | sim s per action |",
        "|---|---|---|---|---|---|---|",
    ]
    failures, reasons = [], []
    for row in rows:
        rr = [r for r in runs if r.row == row]
        planned = [r for r in rr if r.status == "solved"]
        done = [r for r in planned if r.carried_out == "yes"]
        count = Counter(r.status for r in rr)
        times = [r.sim_s_per_action for r in planned if r.sim_s_per_action > 0]
        mk = statistics.mean(r.makespan for r in planned) if planned else 0.0
        table.append(
            f"| {row} | {len(rr)} | {len(planned)} | {count['infeasible']} / {count['exhausted']} / {count['timeout']} "
            f"| {_pct(len(done), len(planned))} | {mk:.2f} | {statistics.mean(times) if times else 0.0:.1f} |"
        )
        failures += [f"- {row} seed {r.seed}: {r.failure}" for r in planned if r.carried_out != "yes"]
        kinds = Counter(_reason_kind(r.reason) for r in rr if r.status != "solved")
        reasons += [f"- {row}: {n} x {kind}" for kind, n in kinds.most_common()]
    return "\n".join(
        [
            "## Plans carried out in MuJoCo (planner + controller, no ROS)",
            "",
            f"Measured with `{command}` on {time.strftime('%Y-%m-%d')}: {machine}. Each generated problem "
            "(`dlgp-gen FAMILY X --seed S`, seeds 0..N-1, unfiltered; `adv` rows from `dlgp-gen --adversarial`, "
            "layouts the tables' generator does not make; `out` rows from `dlgp-outside-gen`, a generator written "
            "from the documented format alone) is planned by DTS under the Panda's "
            "rules (`dlgp-plan --rules panda`: the hand's footprint, the arm's reach) and its plan carried "
            "out by `dlgp-execute` (the controller at 1 kHz on the MuJoCo Panda, ground-truth poses at 30 Hz "
            "standing in for perception, no re-planning): carried out = every action done and every block "
            "within 2 cm of where the plan puts it. Problems without a plan are counted with the planner's "
            "status; `infeasible` is proved (the reason is the proof); DTS's time limit is "
            f"{PLAN_TIMEOUT:.0f} s of the process's CPU time. Raw runs: "
            f"[benchmarks/{csv_name}](benchmarks/{csv_name}).",
            "",
            *table,
            "",
            "Plans not carried out:" if failures else "Every plan was carried out.",
            *failures,
            "",
            "Problems without a plan, by reason:" if reasons else "Every problem got a plan.",
            *reasons,
            "",
            f"Bench wall time: {elapsed:.0f} s.",
        ]
    )


def _reason_kind(reason: str) -> str:
    """A reason without the names and numbers that differ from problem to problem."""
    head = reason.split(":")[0] if not reason.startswith("proof") else reason.split(",")[0]
    for word in ("can never be taken", "placing", "beyond", "no alternative left"):
        if word in reason:
            return {
                "can never be taken": "proof: a block the goal needs can never be taken (the hand's rules)",
                "placing": "proof: the tower is higher than the arm reaches at its base",
                "beyond": "proof: a block is beyond every reach",
                "no alternative left": "exhausted: every alternative tried",
            }[word]
    return head


def read_runs(path: Path) -> list[ExecuteRun]:
    """The runs of a CSV written by :func:`write_runs`."""
    with path.open() as f:
        return [
            ExecuteRun(
                row=r["row"],
                seed=int(r["seed"]),
                status=r["status"],
                reason=r["reason"],
                makespan=int(r["makespan"]),
                plan_s=float(r["plan_s"]),
                carried_out=r["carried_out"],
                failure=r["failure"],
                sim_s_per_action=float(r["sim_s_per_action"]),
                wall_s=float(r["wall_s"]),
            )
            for r in csv.DictReader(f)
        ]


def write_runs(path: Path, runs: list[ExecuteRun]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=[fl.name for fl in fields(ExecuteRun)])
        writer.writeheader()
        for r in runs:
            writer.writerow(asdict(r))


def _with_held(held: list[ExecuteRun], runs: list[ExecuteRun]) -> list[ExecuteRun]:
    """The CSV's runs (``held``, of any row) in their order, then the new ``runs`` it did not hold."""
    keys = {(r.row, r.seed) for r in held}
    return held + [r for r in runs if (r.row, r.seed) not in keys]


def main(argv: list[str] | None = None) -> int:
    from dlgp_bench.sim.bench import machine

    parser = argparse.ArgumentParser(prog="dlgp-execute-bench", description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--rows",
        default=DEFAULT_ROWS,
        help="family-X, adv:family-X (adversarial generator) or out:family-X (outside generator), comma separated",
    )
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--jobs", type=int, default=1, help="problems run at once (one process each)")
    parser.add_argument("--out", default="docs/benchmarks.md")
    parser.add_argument("--csv", default="docs/benchmarks/execute.csv")
    parser.add_argument(
        "--tag", default="", help="suffix of the section's markers in --out (sections kept apart), e.g. out"
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="keep the runs the CSV already holds for these rows and seeds, run only the others "
        "(the CSV is rewritten after every run, so an interrupted bench loses nothing; its runs of "
        "other rows and seeds are kept as they are)",
    )
    parser.add_argument(
        "--report-only",
        action="store_true",
        help="run nothing: tabulate the runs the CSV holds for these rows and seeds (implies --resume); "
        "the section lists the problems not run",
    )
    args = parser.parse_args(argv)
    args.resume = args.resume or args.report_only
    from dlgp_bench.problem_rows import Row

    try:
        rows = [Row.parse(item) for item in args.rows.split(",")]
    except ValueError as exc:
        parser.error(str(exc))
    started, where = time.perf_counter(), machine()
    tasks = [(row.key, s) for row in rows for s in range(args.seeds)]
    titles = {row.key: row.title for row in rows}
    order = {(titles[key], seed): i for i, (key, seed) in enumerate(tasks)}
    csv_path = Path(args.csv)
    runs: list[ExecuteRun] = []
    held: list[ExecuteRun] = []  # the CSV's runs, of every row and seed: written back where they were
    if args.resume and csv_path.exists():
        held = read_runs(csv_path)
        runs = [r for r in held if (r.row, r.seed) in order]
        print(f"resuming: {len(runs)} of {len(tasks)} runs kept from {csv_path}", file=sys.stderr, flush=True)
    kept = {(r.row, r.seed) for r in runs}
    todo = [t for t in tasks if (titles[t[0]], t[1]) not in kept]
    not_run = list(todo) if args.report_only else []
    if args.report_only:
        todo = []
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = {pool.submit(run_one, *task): task for task in todo}
        for k, future in enumerate(as_completed(futures), len(runs) + 1):
            run = future.result()
            runs.append(run)
            runs.sort(key=lambda r: order[(r.row, r.seed)])
            write_runs(csv_path, _with_held(held, runs))
            what = run.carried_out if run.status == "solved" else f"no plan ({run.status}: {run.reason[:90]})"
            print(
                f"[{k}/{len(tasks)}] {run.row} seed {run.seed}: {what} {run.failure}",
                file=sys.stderr,
                flush=True,
            )
    runs.sort(key=lambda r: order[(r.row, r.seed)])
    write_runs(csv_path, _with_held(held, runs))
    command = recorded_command("dlgp-execute-bench", sys.argv[1:] if argv is None else argv)
    body = markdown(runs, command, where, time.perf_counter() - started, csv_path.name)
    if args.report_only:
        summed = sum(r.wall_s for r in runs)
        body = re.sub(
            r"Bench wall time: \d+ s\.",
            f"Tabulated by `--report-only` from the CSV; the runs' own wall times sum to {summed:.0f} s.",
            body,
        )
    if not_run:
        missing: dict[str, list[int]] = {}
        for key, seed in not_run:
            missing.setdefault(titles[key], []).append(seed)
        listed = "; ".join(f"{row} seeds {', '.join(map(str, seeds))}" for row, seeds in missing.items())
        body += f"\n\nNot run (no machine time left; counted nowhere above): {listed}."
    begin, end = (
        m.replace("execute-bench", f"execute-bench-{args.tag}") if args.tag else m
        for m in (BENCH_BEGIN, BENCH_END)
    )
    replace_marked_section(args.out, begin, end, body)
    print(body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
