"""``dlgp-dts-bench``: DTS on unfiltered draws, the tree search beside the paper's greedy chain, and DTS
held to the complete reference search on small problems.

Two measurements, each a marked section of ``docs/benchmarks.md`` with its raw runs in a CSV:

- ``--draws N``: N unfiltered draws (seeds 0..N-1) of every row (the paper's Table I rows and the
  adversarial generator's), planned by DTS with ``--search tree`` and ``--search greedy`` under the
  spec's rules and the Panda's: the count of each status (solved, exhausted, infeasible, timeout) and
  the median, p95 and max planning time, and the mean makespan of the plans;
- ``--reference N``: N small problems (2-4 blocks, every family, plain and adversarial draws), each
  searched by :func:`dlgp_planner.reference_search.reference_search` and by DTS under both rules:
  wherever the reference finds a plan DTS must find one, and wherever DTS says infeasible the reference
  must find none (a *violation* otherwise; the goal is none).

    dlgp-dts-bench --draws 1000 --reference 300 --jobs 2
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import time
from collections import Counter
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any, TypeVar

from dlgp_interfaces.problem import Problem
from dlgp_planner.dts import MAX_STATES

from dlgp_bench.report import recorded_command, replace_marked_section

DRAW_ROWS = (
    "op-6,op-9,op-12,op-15,op-50,tower-4,tower-8,tower-12,tower-50,tower_tool-4,tower_tool-8,"
    "adv:op-6,adv:tower-8,adv:tower_tool-4"
)
RULES = ("spec", "panda")
SEARCHES = ("tree", "greedy")
SMALL = (
    ("op", 2),
    ("op", 3),
    ("op", 4),
    ("tower", 2),
    ("tower", 3),
    ("tower", 4),
    ("tower_tool", 3),
    ("tower_tool", 4),
)
DRAWS_BEGIN, DRAWS_END = "<!-- dts-bench:begin -->", "<!-- dts-bench:end -->"
REF_BEGIN, REF_END = "<!-- dts-reference:begin -->", "<!-- dts-reference:end -->"


@dataclass
class DrawRun:
    """One problem planned once: row, seed, rules, search, status, time (s), makespan, states expanded."""

    row: str
    seed: int
    rules: str
    search: str
    status: str
    time_s: float
    makespan: int
    states: int
    reason: str
    timeout_s: float = 0.0
    clock: str = ""
    code: str = ""
    """The planner's source fingerprint (:func:`~dlgp_bench.tables.baseline_runs.code_fingerprint`):
    ``--resume`` keeps only runs of the same code, time limit and clock."""


@dataclass
class ReferenceRun:
    """One small problem under one rule set: the reference's and DTS's statuses and plan lengths."""

    problem: str
    rules: str
    reference: str
    reference_len: int
    reference_s: float
    dts: str
    dts_len: int
    dts_s: float

    @property
    def violation(self) -> bool:
        return (self.reference == "solved" and self.dts != "solved") or (
            self.dts == "infeasible" and self.reference == "solved"
        )


def _problem(row: str, seed: int) -> Problem:
    from dlgp_bench.problem_rows import Row

    return Row.parse(row).problem(seed)


CLOCKS: dict[str, Callable[[], float]] = {"wall": time.perf_counter, "cpu": time.process_time}
"""The clocks a run's time limit and time can be read from: elapsed time, or the process's CPU time
(which does not depend on what else the machine runs)."""


def plan_draw(row: str, seed: int, rules: str, search: str, timeout: float, clock: str = "cpu") -> DrawRun:
    """One draw planned by DTS, its time limit and time on ``clock`` (a key of :data:`CLOCKS`)."""
    return plan_draws(row, seed, (rules,), (search,), timeout, clock)[0]


def plan_draws(
    row: str,
    seed: int,
    rules: Sequence[str],
    searches: Sequence[str],
    timeout: float,
    clock: str = "cpu",
    code: str = "",
) -> list[DrawRun]:
    """One draw, generated once (drawing a large layout costs more than planning it), planned by DTS
    under each of ``rules`` with each of ``searches``; time limits and times on ``clock``."""
    from dlgp_planner.dts import dynamic_tree_search

    from dlgp_bench.problem_rows import NO_DRAW

    try:
        problem = _problem(row, seed)
    except NO_DRAW as exc:  # the generator found no layout of its pattern: no problem, no plan
        return [
            DrawRun(row, seed, rule, search, "no_draw", 0.0, 0, 0, str(exc)[:160], timeout, clock, code)
            for rule in rules
            for search in searches
        ]
    out = []
    for rule in rules:
        for search in searches:
            r = dynamic_tree_search(problem, rules=rule, search=search, timeout=timeout, clock=CLOCKS[clock])
            out.append(
                DrawRun(
                    row,
                    seed,
                    rule,
                    search,
                    r.status,
                    r.time_s,
                    r.makespan,
                    int(r.extra.get("states", 0)),
                    r.reason[:160],
                    timeout,
                    clock,
                    code,
                )
            )
    return out


def compare_with_reference(row: str, seed: int, rules: str, timeout: float = 60.0) -> ReferenceRun:
    """One small problem (draw ``seed`` of ``row``, :class:`~dlgp_bench.problem_rows.Row`): the
    reference's verdict beside DTS's (see :attr:`ReferenceRun.violation`)."""
    from dlgp_planner.dts import dynamic_tree_search
    from dlgp_planner.reference_search import reference_search

    problem = _problem(row, seed)
    ref = reference_search(problem, rules, timeout=timeout)
    dts = dynamic_tree_search(problem, rules=rules, timeout=timeout)
    return ReferenceRun(
        problem.name, rules, ref.status, len(ref.actions), ref.time_s, dts.status, dts.makespan, dts.time_s
    )


SOURCE_NAMES = {"plain": "", "adv": "adv", "out": "out"}
"""``--reference-sources`` names of the generators (:data:`dlgp_bench.problem_rows.SOURCES`)."""


def small_problems(count: int, sources: Sequence[str] = ("", "adv")) -> list[tuple[str, int]]:
    """``count`` small problems (row, seed): every size of :data:`SMALL`, from each of ``sources``
    (:data:`dlgp_bench.problem_rows.SOURCES`) in turn, seeds 0, 1, ..."""
    from dlgp_bench.problem_rows import Row

    out: list[tuple[str, int]] = []
    seed = 0
    while len(out) < count:
        for family, x in SMALL:
            for source in sources:
                if len(out) < count:
                    out.append((Row(source, family, x).key, seed))
        seed += 1
    return out


def _percentile(values: list[float], q: float) -> float:
    values = sorted(values)
    if not values:
        return float("nan")
    k = min(len(values) - 1, max(0, round(q * (len(values) - 1))))
    return values[k]


def draws_markdown(
    runs: list[DrawRun],
    command: str,
    machine: str,
    elapsed: float,
    csv_link: str,
    clock: str = "cpu",
    tag: str = "",
) -> str:
    clock_text = (
        "Times and the time limit are the process's CPU time (`--clock cpu`), so they do not depend on "
        "other work on the machine. "
        if clock == "cpu"
        else "Times and the time limit are wall-clock time. "
    )
    lines = [
        "## DTS on unfiltered draws: the tree search and the paper's greedy chain"
        + (f" ({tag})" if tag else ""),
        "",
        f"Measured with `{command}` on {time.strftime('%Y-%m-%d')}: {machine}; {elapsed:.0f} s in all. "
        "Seeds 0..N-1 of each row, drawn without asking any planner (`dlgp-gen`, `--adversarial` for the "
        "`adv:` rows, `dlgp-outside-gen` for the `out:` rows); every draw planned by DTS with `--search tree` (a limited discrepancy search "
        "over the TaskGraph's alternatives) and `--search greedy` (the paper's chain), under the spec's "
        "rules and under the "
        "Panda's (`--rules spec|panda`). `infeasible` is proved (the reason is the proof); `exhausted` "
        f"means every alternative (or the search's bound of {MAX_STATES} states) was tried without a plan and "
        "without a proof; `no layout drawn`: the generator found no layout of its pattern "
        f"for that seed (no problem, counted apart). {clock_text}Raw runs: [{csv_link}]({csv_link}).",
        "",
        "| row | rules | search | draws | solved | exhausted | infeasible | timeout | no layout drawn | time median / p95 / max (ms) | mean makespan |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    keys = list(dict.fromkeys((r.row, r.rules, r.search) for r in runs))
    for row, rules, search in keys:
        rr = [r for r in runs if (r.row, r.rules, r.search) == (row, rules, search)]
        c = Counter(r.status for r in rr)
        drawn = [r for r in rr if r.status != "no_draw"]
        times = [1000.0 * r.time_s for r in drawn] or [float("nan")]
        mk = [r.makespan for r in rr if r.status == "solved"]
        lines.append(
            f"| {row} | {rules} | {search} | {len(rr)} | {c['solved']} | {c['exhausted']} | {c['infeasible']} "
            f"| {c['timeout']} | {c['no_draw']} | {statistics.median(times):.1f} / {_percentile(times, 0.95):.1f} / {max(times):.1f} "
            f"| {statistics.mean(mk) if mk else float('nan'):.2f} |"
        )
    return "\n".join(lines)


def reference_markdown(
    runs: list[ReferenceRun],
    command: str,
    machine: str,
    elapsed: float,
    csv_link: str,
    sources: Sequence[str] = ("", "adv"),
) -> str:
    names = {"": "plain", "adv": "adversarial", "out": "the outside generator's"}
    drawn = " and ".join(names[s] for s in sources)
    lines = [
        "## DTS held to the complete reference search (small problems)",
        "",
        f"Measured with `{command}` on {time.strftime('%Y-%m-%d')}: {machine}; {elapsed:.0f} s in all. "
        f"Problems of 2-4 blocks of every family, {drawn} draws; the reference "
        "(`dlgp_planner.reference_search`) is a best-first search complete over a set of parking spots "
        "and pull stops. A violation is a problem where the reference finds a plan and DTS does not, or "
        "where DTS says infeasible and the reference finds a plan. "
        f"Raw runs: [{csv_link}]({csv_link}).",
        "",
        "| rules | problems | violations | both solved | reference none, DTS infeasible | reference none, DTS solved (off the spots) | reference none, DTS exhausted | reference stopped (bound) | mean plan length DTS / reference |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for rules in RULES:
        rr = [r for r in runs if r.rules == rules]
        if not rr:
            continue
        both = [r for r in rr if r.reference == "solved" and r.dts == "solved"]
        lines.append(
            f"| {rules} | {len(rr)} | {sum(r.violation for r in rr)} | {len(both)} "
            f"| {sum(r.reference == 'none' and r.dts == 'infeasible' for r in rr)} "
            f"| {sum(r.reference == 'none' and r.dts == 'solved' for r in rr)} "
            f"| {sum(r.reference == 'none' and r.dts == 'exhausted' for r in rr)} "
            f"| {sum(r.reference == 'limit' for r in rr)} "
            f"| {statistics.mean(r.dts_len for r in both) if both else float('nan'):.2f} / "
            f"{statistics.mean(r.reference_len for r in both) if both else float('nan'):.2f} |"
        )
    bad = [r for r in runs if r.violation]
    if bad:
        lines += [
            "",
            "Violations:",
            *[f"- {r.problem} ({r.rules}): reference {r.reference}, DTS {r.dts}" for r in bad],
        ]
    return "\n".join(lines)


T = TypeVar("T")


def _run_all(
    pool: ProcessPoolExecutor,
    fn: Callable[..., T],
    tasks: Sequence[tuple[Any, ...]],
    what: str,
    on_result: Callable[[T], None] | None = None,
) -> list[T]:
    """``fn`` over ``tasks`` in the pool, results in the tasks' order, progress on stderr; ``on_result``
    is called with each result as it comes (the journal of a resumable run)."""
    futures = {pool.submit(fn, *task): i for i, task in enumerate(tasks)}
    out: list[T | None] = [None for _ in tasks]
    step = max(1, len(tasks) // 50)
    for k, future in enumerate(as_completed(futures), 1):
        out[futures[future]] = future.result()
        if on_result is not None:
            on_result(out[futures[future]])  # type: ignore[arg-type]
        if k % step == 0 or k == len(tasks):
            print(f"[{what}] {k}/{len(tasks)}", file=sys.stderr, flush=True)
    return [r for r in out if r is not None]


def _write(path: Path, rows: list[DrawRun] | list[ReferenceRun]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=[fl.name for fl in fields(type(rows[0]))])
        writer.writeheader()
        for r in rows:
            writer.writerow(asdict(r))


def read_draws(path: Path) -> list[DrawRun]:
    """The runs of a draws CSV (or of its journal); none if the file does not exist."""
    from dlgp_bench.tables.planner_runs import read_dataclass_csv

    return read_dataclass_csv(path, DrawRun) if path.exists() else []


def journal_path(path: Path) -> Path:
    """Where a draws run appends each draw as it is planned (``dts-TAG.csv`` -> ``dts-TAG.partial.csv``),
    so that a run stopped half-way loses nothing and ``--resume`` goes on from there."""
    return path.with_name(path.stem + ".partial.csv")


class _Journal:
    """Appends the runs of each finished draw to a CSV, header first if the file is new."""

    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        new = not path.exists() or path.stat().st_size == 0
        self.file = path.open("a", newline="")
        self.writer = csv.DictWriter(self.file, fieldnames=[fl.name for fl in fields(DrawRun)])
        if new:
            self.writer.writeheader()

    def __call__(self, runs: list[DrawRun]) -> None:
        for r in runs:
            self.writer.writerow(asdict(r))
        self.file.flush()

    def close(self) -> None:
        self.file.close()


def main(argv: list[str] | None = None) -> int:
    from dlgp_bench.sim.bench import machine

    parser = argparse.ArgumentParser(prog="dlgp-dts-bench", description=__doc__.split("\n\n")[0])
    parser.add_argument("--draws", type=int, default=0, help="draws per row (0: skip)")
    parser.add_argument(
        "--rows",
        default=DRAW_ROWS,
        help="rows of --draws (adv: for the adversarial generator, out: for the outside generator)",
    )
    parser.add_argument("--rules", default="spec,panda")
    parser.add_argument("--timeout", type=float, default=10.0, help="per DTS run (s)")
    parser.add_argument(
        "--reference", type=int, default=0, help="small problems held to the reference (0: skip)"
    )
    parser.add_argument(
        "--reference-sources",
        default="plain,adv",
        help="generators of the reference's small problems, comma separated: plain, adv, out",
    )
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument(
        "--clock", choices=tuple(CLOCKS), default="cpu", help="clock of the draws' time limit and times"
    )
    parser.add_argument(
        "--tag", default="", help="suffix of the draws' CSV name and section markers (runs kept apart)"
    )
    parser.add_argument("--out", default="docs/benchmarks.md")
    parser.add_argument("--csv-dir", default="docs/benchmarks")
    parser.add_argument(
        "--resume",
        action="store_true",
        help="keep the draws already in the CSV and its journal (same rows, rules, searches, time limit, "
        "clock and planner code) and plan only the missing ones",
    )
    args = parser.parse_args(argv)
    command = recorded_command("dlgp-dts-bench", sys.argv[1:] if argv is None else argv)
    where = machine()
    rules = [r for r in args.rules.split(",") if r]
    suffix = f"-{args.tag}" if args.tag else ""
    unknown = [name for name in args.reference_sources.split(",") if name not in SOURCE_NAMES]
    if unknown:
        parser.error(f"--reference-sources: unknown {', '.join(unknown)} (plain, adv, out)")
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        if args.draws:
            from dlgp_bench.tables.baseline_runs import code_fingerprint

            started = time.perf_counter()
            code = code_fingerprint()
            path = Path(args.csv_dir) / f"dts{suffix}.csv"
            journal = journal_path(path)
            row_names = args.rows.split(",")
            wanted = {(row, seed) for row in row_names for seed in range(args.draws)}
            kept: list[DrawRun] = []
            if args.resume:
                runs_of: dict[tuple[str, int], list[DrawRun]] = {}
                for run in read_draws(path) + read_draws(journal):
                    same = (run.timeout_s, run.clock, run.code) == (args.timeout, args.clock, code)
                    if (
                        same
                        and (run.row, run.seed) in wanted
                        and run.rules in rules
                        and run.search in SEARCHES
                    ):
                        runs_of.setdefault((run.row, run.seed), []).append(run)
                for runs in runs_of.values():
                    if len({(r.rules, r.search) for r in runs}) == len(rules) * len(SEARCHES):
                        kept += list({(r.rules, r.search): r for r in runs}.values())
                print(f"[draws] {len(kept)} runs kept from {path} and its journal", file=sys.stderr)
            elif journal.exists():
                journal.unlink()  # a fresh run: an old journal is not this run's
            done = {(r.row, r.seed) for r in kept}
            tasks = [
                (row, seed, tuple(rules), SEARCHES, args.timeout, args.clock, code)
                for row in row_names
                for seed in range(args.draws)
                if (row, seed) not in done
            ]
            rows_of = {row: i for i, row in enumerate(row_names)}
            log = _Journal(journal)
            try:
                fresh = [run for runs in _run_all(pool, plan_draws, tasks, "draws", log) for run in runs]
            finally:
                log.close()
            draws = sorted(
                kept + fresh,
                key=lambda r: (rows_of[r.row], rules.index(r.rules), SEARCHES.index(r.search), r.seed),
            )
            _write(path, draws)
            journal.unlink()
            link = f"{Path(args.csv_dir).name}/{path.name}"
            body = draws_markdown(
                draws, command, where, time.perf_counter() - started, link, args.clock, args.tag
            )
            if kept:
                body = body.replace(
                    " s in all.",
                    f" s in all ({len(kept)} of the {len(draws)} runs kept from earlier calls "
                    "of the same command with `--resume`: the seconds are this call's).",
                    1,
                )
            begin, end = (m.replace("dts-bench", f"dts-bench{suffix}") for m in (DRAWS_BEGIN, DRAWS_END))
            replace_marked_section(args.out, begin, end, body)
            print(body)
        if args.reference:
            started = time.perf_counter()
            sources = [SOURCE_NAMES[name] for name in args.reference_sources.split(",")]
            tasks2 = [(*p, rule) for p in small_problems(args.reference, sources) for rule in rules]
            refs = _run_all(pool, compare_with_reference, tasks2, "reference")
            path = Path(args.csv_dir) / f"dts-reference{suffix}.csv"
            _write(path, refs)
            link = f"{Path(args.csv_dir).name}/{path.name}"
            body = reference_markdown(refs, command, where, time.perf_counter() - started, link, sources)
            begin, end = (m.replace("dts-reference", f"dts-reference{suffix}") for m in (REF_BEGIN, REF_END))
            replace_marked_section(args.out, begin, end, body)
            print(body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
