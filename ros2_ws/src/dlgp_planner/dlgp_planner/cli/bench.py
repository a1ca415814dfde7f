"""``dlgp-bench``: the planner benchmark of the paper's rows, written into ``docs/benchmarks.md``."""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

from dlgp_planner.benchmark import FULL_OPT_ROWS, ROWS, markdown, row_label, run_row, write_csv, write_section
from dlgp_planner.cli.common import EXIT_OK, run


def _main() -> int:
    parser = argparse.ArgumentParser(
        prog="dlgp-bench", description="Benchmark DTS and the full optimisation."
    )
    parser.add_argument("--seeds", type=int, default=15, help="seeds per row")
    parser.add_argument("--rows", help="comma-separated subset, e.g. OP-6,Tower-4 (default: all)")
    parser.add_argument(
        "--out", default="docs/benchmarks.md", help="Markdown file whose planner section is rewritten"
    )
    parser.add_argument("--csv", default="docs/benchmarks/planner.csv", help="raw runs (CSV)")
    args = parser.parse_args()
    if args.seeds < 1:
        raise ValueError("--seeds must be >= 1")
    rows = list(ROWS)
    if args.rows:
        wanted = {r.strip() for r in args.rows.split(",")}
        rows = [r for r in ROWS if row_label(*r) in wanted]
        unknown = wanted - {row_label(*r) for r in rows}
        if unknown:
            raise ValueError(f"unknown rows {sorted(unknown)} (known: {[row_label(*r) for r in ROWS]})")
    start = time.perf_counter()
    runs = []
    for k, (family, x) in enumerate(rows):
        print(f"[{k + 1}/{len(rows)}] {row_label(family, x)}", file=sys.stderr, flush=True)
        runs += run_row(family, x, range(args.seeds), (family, x) in FULL_OPT_ROWS)
    command = "dlgp-bench " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    section = markdown(runs, args.seeds, command.strip(), time.perf_counter() - start)
    write_csv(Path(args.csv), runs)
    write_section(Path(args.out), section)
    print(section)
    print(f"wrote {args.out} and {args.csv}", file=sys.stderr)
    return EXIT_OK


def main() -> int:
    return run(_main)


if __name__ == "__main__":
    sys.exit(main())
