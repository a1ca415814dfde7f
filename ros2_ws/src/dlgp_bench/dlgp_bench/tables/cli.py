"""``dlgp-bench``: the paper's three tables on our problems, written into ``docs/benchmarks.md``.

``--table 3`` (default): DTS and the full optimisation (Table III, and the DTS columns of Table I);
``--table 1``: DTS vs MBTS-0/1/2 (100 s limit per run unless ``--time-limit``); ``--table 2``: DTS with
the MIQP, IPOPT, SLSQP (and planar) placement solvers (10 s unless ``--time-limit``); ``--table all``.
Each table writes its CSV and PNG under ``--figures`` and its own marked section of ``--out``; progress
goes to stderr, one line per run.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from dlgp_planner.cli.common import EXIT_OK, run

from dlgp_bench.report import recorded_command
from dlgp_bench.tables import baseline_runs as bb
from dlgp_bench.tables.planner_runs import (
    FULL_OPT_ROWS,
    ROWS,
    Run,
    figure_runs,
    markdown,
    markers,
    paper_table,
    read_dataclass_csv,
    row_label,
    run_row,
    write_csv,
    write_section,
)
from dlgp_bench.tables.plot import paper_cells, plot_table

ROWS_OF = {"1": bb.TABLE1_ROWS, "2": bb.TABLE2_ROWS, "3": ROWS}


def _select(table: str, wanted: set[str] | None) -> list[tuple[str, int]]:
    rows = list(ROWS_OF[table])
    return rows if wanted is None else [r for r in rows if row_label(*r) in wanted]


def _link(path: Path, args: argparse.Namespace) -> str:
    """``path`` relative to the Markdown file's directory (how the section links it)."""
    return os.path.relpath(
        path, Path(args.out).resolve().parent if Path(args.out).is_absolute() else Path(args.out).parent
    )


def _table3(rows: list[tuple[str, int]], args: argparse.Namespace, command: str) -> None:
    start = time.perf_counter()
    runs: list[Run] = []
    if args.report_only:
        labels = {row_label(*x) for x in rows}
        runs = [r for r in read_dataclass_csv(Path(args.csv), Run) if r.row in labels]
        if not runs:
            raise ValueError(f"--report-only: no runs of these rows in {args.csv}")
        args.seeds = len({r.seed for r in runs})
    for k, (family, x) in enumerate([] if args.report_only else rows):
        print(f"[table 3: {k + 1}/{len(rows)}] {row_label(family, x)}", file=sys.stderr, flush=True)
        runs += run_row(
            family, x, range(args.seeds), (family, x) in FULL_OPT_ROWS, rules=args.rules, clock=args.clock
        )
    figure = Path(args.figures) / ("table3" + (f"-{args.tag}" if args.tag else "") + ".png")
    plot_table(
        figure,
        "Table III: DTS and full optimisation (this machine)",
        figure_runs(runs),
        paper=paper_cells(paper_table(), "III"),
    )
    section = markdown(
        runs,
        args.seeds,
        command,
        sum(r.dts_time_s + (r.full_time_s if r.full_status else 0.0) for r in runs)
        if args.report_only
        else time.perf_counter() - start,
        _link(figure, args),
        _link(Path(args.csv), args),
        args.rules,
        args.tag or "",
    )
    if not args.report_only:
        write_csv(Path(args.csv), runs)
    write_section(Path(args.out), section, *markers(args.tag or ""))
    print(section)


def _baseline(table: str, rows: list[tuple[str, int]], args: argparse.Namespace, command: str) -> None:
    limit = args.time_limit or (bb.TABLE1_TIME_LIMIT if table == "1" else bb.TABLE2_TIME_LIMIT)
    own = bb.TABLE1_METHODS if table == "1" else bb.TABLE2_METHODS
    methods = [m.strip() for m in args.methods.split(",") if m.strip() in own] if args.methods else None
    if methods == []:
        return
    stem = f"table{table}" + (f"-{args.tag}" if args.tag else "")
    csv_path = Path(args.figures) / f"{stem}.csv"
    start = time.perf_counter()
    if args.report_only:
        runs = [
            r for r in read_dataclass_csv(csv_path, bb.BaselineRun) if r.row in {row_label(*x) for x in rows}
        ]
        if not runs:
            raise ValueError(f"--report-only: no runs of these rows in {csv_path}")
        limit = runs[0].time_limit_s
        args.seeds = len({r.seed for r in runs})
        runs = bb.in_table_order(table, runs)
    else:
        kept: list[bb.BaselineRun] = []
        if args.resume and csv_path.exists():
            earlier = bb.read_runs(csv_path)
            kept = bb.resumable(earlier, limit, args.clock, bb.code_fingerprint())
            print(
                f"--resume: keeping {len(kept)} of the {len(earlier)} runs in {csv_path} "
                f"(the others ran another limit, clock or planner code)",
                file=sys.stderr,
                flush=True,
            )
        sink = bb.CsvSink(csv_path, kept)
        today = time.strftime("%Y-%m-%d")

        def record(run: bb.BaselineRun) -> None:
            run.command, run.date = command, today
            sink(run)

        skip = {bb.RunKey(r.row, r.seed, r.method) for r in kept}
        try:
            new = bb.run_table(
                table,
                rows,
                range(args.seeds),
                limit,
                methods,
                args.solver,
                on_run=record,
                jobs=args.jobs,
                clock=args.clock,
                skip=skip,
            )
        finally:
            sink.close()
        runs = bb.in_table_order(table, kept + new)
        args.seeds = max((r.seed for r in runs), default=-1) + 1
    figure = Path(args.figures) / f"{stem}.png"
    name = "Table I: DTS vs MBTS" if table == "1" else "Table II: placement solvers inside DTS"
    plot_table(
        figure,
        f"{name} ({args.seeds} seeds, {limit:g} s limit, this machine)",
        [(r.row, r.method, r.time_s, r.success) for r in runs],
        paper=paper_cells(paper_table(), "I" if table == "1" else "II"),
    )
    section = bb.markdown(
        table,
        runs,
        args.seeds,
        command,
        bb.elapsed_of(runs) if args.report_only or args.resume else time.perf_counter() - start,
        _link(figure, args),
        _link(csv_path, args),
        args.tag,
    )
    begin, end = bb.markers(table, args.tag)
    write_section(Path(args.out), section, begin, end)
    print(section)


def _main() -> int:
    parser = argparse.ArgumentParser(prog="dlgp-bench", description="The paper's Tables I, II and III.")
    parser.add_argument("--table", default="3", help="1, 2, 3, a comma list, or all (default 3)")
    parser.add_argument("--seeds", type=int, default=15, help="seeds per row")
    parser.add_argument("--rows", help="comma-separated subset, e.g. OP-6,Tower-4 (default: the table's)")
    parser.add_argument("--methods", help="Tables I/II: subset of methods, e.g. DTS,MBTS-0 or MIQP,SLSQP")
    parser.add_argument("--time-limit", type=float, help="per run (s); default 100 (Table I), 10 (Table II)")
    parser.add_argument("--solver", choices=("scip", "gurobi"), default="scip", help="Table II's MIQP solver")
    parser.add_argument(
        "--jobs", type=int, default=1, help="Tables I/II: runs at once, one worker process each (default 1)"
    )
    parser.add_argument(
        "--clock",
        choices=tuple(bb.CLOCKS),
        default="wall",
        help="the clock of the time limit and of the times (Table III: of DTS's times): wall (default) or cpu (each run's "
        "process CPU time, which does not depend on the machine's load)",
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="Tables I/II: keep the runs already in the table's CSV that ran the same limit, clock and "
        "planner code, and run only the missing ones",
    )
    parser.add_argument(
        "--report-only",
        action="store_true",
        help="run nothing: rebuild the figures and sections from the CSVs of an earlier run",
    )
    parser.add_argument(
        "--tag",
        default="",
        help="Tables I/II: suffix of the CSV/PNG names and of the section markers, so that runs with other "
        "limits or seeds keep their own section (e.g. --tag 100s)",
    )
    parser.add_argument(
        "--out", default="docs/benchmarks.md", help="Markdown file whose sections are rewritten"
    )
    parser.add_argument("--csv", default="docs/benchmarks/planner.csv", help="Table III's raw runs (CSV)")
    parser.add_argument(
        "--rules",
        choices=("spec", "panda"),
        default="spec",
        help="Table III's rules: the spec's (the paper's domain, default) or the Panda's (hand and reach); "
        "Tables I and II always plan under the spec's, as their MBTS and NLP baselines do",
    )
    parser.add_argument("--figures", default="docs/benchmarks", help="directory of tableN.csv and tableN.png")
    args = parser.parse_args()
    if args.seeds < 1:
        raise ValueError("--seeds must be >= 1")
    if args.tag and not args.tag.replace("-", "").replace("_", "").isalnum():
        raise ValueError("--tag: letters, digits, - and _ only")
    if args.jobs < 1:
        raise ValueError("--jobs must be >= 1")
    if args.time_limit is not None and args.time_limit <= 0:
        raise ValueError("--time-limit must be positive")
    tables = ["1", "2", "3"] if args.table == "all" else [t.strip() for t in args.table.split(",")]
    if not tables or any(t not in ROWS_OF for t in tables):
        raise ValueError(f"--table: {args.table!r} (choose 1, 2, 3 or all)")
    wanted = {r.strip() for r in args.rows.split(",")} if args.rows else None
    if wanted is not None:
        known = {row_label(*r) for t in tables for r in ROWS_OF[t]}
        if wanted - known:
            raise ValueError(f"unknown rows {sorted(wanted - known)} (known: {sorted(known)})")
    if args.methods:
        allowed = {
            m for t in tables if t != "3" for m in (bb.TABLE1_METHODS if t == "1" else bb.TABLE2_METHODS)
        }
        bad = {m.strip() for m in args.methods.split(",")} - allowed
        if bad:
            raise ValueError(f"unknown methods {sorted(bad)} (known: {sorted(allowed)})")
    command = recorded_command("dlgp-bench", sys.argv[1:])
    for table in tables:
        rows = _select(table, wanted)
        if not rows:
            continue
        if table == "3":
            _table3(rows, args, command)
        else:
            _baseline(table, rows, args, command)
    print(f"wrote {args.out} and {args.figures}/", file=sys.stderr)
    return EXIT_OK


def main() -> int:
    return run(_main)


if __name__ == "__main__":
    sys.exit(main())
