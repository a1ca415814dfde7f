"""Benchmark of the baselines on the paper's rows: Table I (DTS vs MBTS-0/1/2) and Table II (DTS with
the MIQP, IPOPT or SLSQP placement solver), beside the paper's figures.

Every run: generate the problem (``dlgp-gen FAMILY X --seed S``), plan it, validate the plan with the
spec's checker. Success = solved, valid, and (Table II) within the NLP time limit. Raw runs are written
to CSV as they finish (a long run that is stopped keeps what it measured); the summary is a Markdown
section of ``docs/benchmarks.md`` between ``<!-- baselines-tableN:begin -->`` and
``<!-- baselines-tableN:end -->``.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import multiprocessing
import sys
import time
from collections.abc import Callable, Collection, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import dlgp_interfaces
import dlgp_planner
from dlgp_interfaces.plan import PlanResult
from dlgp_interfaces.problem import Problem
from dlgp_planner.dts import dynamic_tree_search, placement_solver
from dlgp_planner.generators import generate
from dlgp_planner.mbts import multi_bound_tree_search
from dlgp_planner.validate import validate_plan

from dlgp_bench.tables.planner_runs import (
    ROWS,
    _ms,
    _verb,
    machine,
    paper_table,
    read_dataclass_csv,
    row_label,
)

#: The paper's Table I rows (the same as Table III's planner rows).
TABLE1_ROWS: tuple[tuple[str, int], ...] = ROWS
TABLE2_ROWS: tuple[tuple[str, int], ...] = (("op", 3), *TABLE1_ROWS)
TABLE1_METHODS = ("DTS", "MBTS-0", "MBTS-1", "MBTS-2")
#: Table II's methods: the paper's three, and our default exact planar solver for reference.
TABLE2_METHODS = ("MIQP", "IPOPT", "SLSQP", "planar")
PLACEMENT_OF = {"MIQP": "miqp", "IPOPT": "ipopt", "SLSQP": "slsqp", "planar": "planar"}
#: Defaults: the paper's limits (s).
TABLE1_TIME_LIMIT = 100.0
TABLE2_TIME_LIMIT = 10.0


@dataclass
class BaselineRun:
    """One planner run of Table I or II.

    ``time_s`` is read from the clock named by ``clock`` (``wall``: elapsed time; ``cpu``: the run's
    process CPU time), the clock the time limit was applied to; ``wall_s`` is always the elapsed time.
    ``code`` fingerprints the planner's source (:func:`code_fingerprint`) so that ``--resume`` only
    keeps runs of the same code; ``command`` and ``date`` (YYYY-MM-DD) say which invocation measured it,
    so that a table measured over several sittings, or redrawn, still names its measurements.
    """

    table: str
    row: str
    seed: int
    method: str
    status: str
    time_s: float
    nodes: int
    makespan: int
    valid: bool
    success: bool
    time_limit_s: float
    placements: int = 0
    reason: str = ""
    wall_s: float = 0.0
    clock: str = "wall"
    code: str = ""
    command: str = ""
    date: str = ""


#: Clocks a run's time limit can be read from.
CLOCKS: dict[str, Callable[[], float]] = {"wall": time.perf_counter, "cpu": time.process_time}


#: Planner sources a run's outcome does not depend on: the CLIs and the plan pictures.
HARNESS = frozenset({"plot.py"})


def fingerprint_sources() -> list[tuple[str, Path]]:
    """The sources a run's outcome depends on, each with its name in the fingerprint: every Python file
    of the planner and of the contracts it reads, but :data:`HARNESS` and ``cli/``."""
    out = []
    for package in (dlgp_interfaces, dlgp_planner):
        root = Path(str(package.__file__)).resolve().parent
        for path in sorted(root.rglob("*.py")):
            if path.name in HARNESS or path.relative_to(root).parts[0] == "cli":
                continue
            out.append((f"{package.__name__}/{path.relative_to(root)}", path))
    return out


def code_fingerprint() -> str:
    """Short SHA-256 of :func:`fingerprint_sources` (names and contents), so that editing a report, a
    CLI or this harness does not invalidate the runs kept by ``--resume``."""
    digest = hashlib.sha256()
    for name, path in fingerprint_sources():
        digest.update(name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def _plan(
    table: str, method: str, problem: Problem, seed: int, limit: float, solver: str, clock: str
) -> PlanResult:
    tick = CLOCKS[clock]
    if table == "1":
        if method == "DTS":
            return dynamic_tree_search(problem, timeout=limit, clock=tick, rules="spec")
        variant = "mbts" + method[-1]
        return multi_bound_tree_search(problem, variant, timeout=limit, seed=seed, clock=tick, rules="spec")
    solve = placement_solver(PLACEMENT_OF[method], solver)
    return dynamic_tree_search(problem, placement=solve, timeout=limit, clock=tick, rules="spec")


@functools.lru_cache(maxsize=8)
def _problem(family: str, x: int, seed: int) -> Problem:
    return generate(family, x, seed)


@dataclass(frozen=True)
class RunKey:
    """What identifies one run of a table: row, seed and method."""

    row: str
    seed: int
    method: str


def run_one(
    table: str, family: str, x: int, seed: int, method: str, limit: float, solver: str, clock: str, code: str
) -> BaselineRun:
    """Generate problem ``family``-``x`` of ``seed``, plan it with ``method``, validate the plan."""
    problem = _problem(family, x, seed)
    wall = time.perf_counter()
    res = _plan(table, method, problem, seed, limit, solver, clock)
    wall = time.perf_counter() - wall
    valid = res.solved and validate_plan(problem, res.actions).ok
    success = valid and (table == "1" or res.time_s <= limit)
    return BaselineRun(
        table,
        row_label(family, x),
        seed,
        method,
        res.status,
        res.time_s,
        res.nodes,
        res.makespan if res.solved else 0,
        valid,
        success,
        limit,
        int(res.extra.get("placements_solved", 0)),
        res.reason[:120],
        wall,
        clock,
        code,
    )


def run_table(
    table: str,
    rows: Sequence[tuple[str, int]],
    seeds: Sequence[int],
    time_limit: float,
    methods: Sequence[str] | None = None,
    solver: str = "scip",
    on_run: Callable[[BaselineRun], None] | None = None,
    log: bool = True,
    jobs: int = 1,
    clock: str = "wall",
    skip: Collection[RunKey] = (),
) -> list[BaselineRun]:
    """Run Table ``table`` ("1" or "2") over ``rows`` x ``seeds`` x methods, in that order.

    ``jobs`` > 1 runs that many runs at once, each in its own worker process (one per core: with
    ``clock="cpu"`` the limits and times do not depend on what else the machine runs). Runs in
    ``skip`` are not run (``--resume``). ``on_run`` sees each run as it finishes.
    """
    if clock not in CLOCKS:
        raise ValueError(f"unknown clock {clock!r} ({', '.join(CLOCKS)})")
    if jobs < 1:
        raise ValueError("jobs must be >= 1")
    methods = list(methods or (TABLE1_METHODS if table == "1" else TABLE2_METHODS))
    code = code_fingerprint()
    todo = [
        (family, x, seed, method)
        for family, x in rows
        for seed in seeds
        for method in methods
        if RunKey(row_label(family, x), seed, method) not in skip
    ]
    runs: list[BaselineRun] = []
    start = time.perf_counter()

    def finished(run: BaselineRun) -> None:
        runs.append(run)
        if on_run is not None:
            on_run(run)
        if log:
            flag = " INVALID" if run.status == "solved" and not run.valid else ""
            print(
                f"  [{len(runs)}/{len(todo)}, {time.perf_counter() - start:.0f} s] {run.row} seed "
                f"{run.seed} {run.method}: {run.status}{flag} {run.time_s:.3f} s ({clock}), {run.nodes} nodes",
                file=sys.stderr,
                flush=True,
            )

    if log:
        print(
            f"[table {table}] {len(todo)} runs to do ({len(skip)} kept from earlier), {jobs} at once, "
            f"{clock} clock, limit {time_limit:g} s",
            file=sys.stderr,
            flush=True,
        )
    args = [(table, f, x, s, m, time_limit, solver, clock, code) for f, x, s, m in todo]
    if jobs == 1:
        for a in args:
            finished(run_one(*a))
        return runs
    # fork: the workers inherit the imported planner; each run is one task, submitted in table order.
    with ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("fork")) as pool:
        futures = [pool.submit(run_one, *a) for a in args]
        try:
            for future in as_completed(futures):
                finished(future.result())
        except BaseException:
            for future in futures:
                future.cancel()
            raise
    return runs


class CsvSink:
    """Write runs to a CSV file as they finish (header first, then the runs ``kept`` from earlier)."""

    def __init__(self, path: Path, kept: Sequence[BaselineRun] = ()) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        names = [f.name for f in fields(BaselineRun)]
        self.handle = path.open("w", newline="")
        self.writer = csv.DictWriter(self.handle, fieldnames=names)
        self.writer.writeheader()
        for run in kept:
            self.writer.writerow(asdict(run))
        self.handle.flush()

    def __call__(self, run: BaselineRun) -> None:
        self.writer.writerow(asdict(run))
        self.handle.flush()

    def close(self) -> None:
        self.handle.close()


def read_runs(path: Path) -> list[BaselineRun]:
    """Runs back from a CSV written by :class:`CsvSink`."""
    return read_dataclass_csv(path, BaselineRun)


def resumable(runs: Sequence[BaselineRun], time_limit: float, clock: str, code: str) -> list[BaselineRun]:
    """The runs of ``runs`` that a resumed run keeps: same limit, clock and planner code."""
    return [r for r in runs if r.time_limit_s == time_limit and r.clock == clock and r.code == code]


def _paper_cell(table: str, row: str, method: str, with_nodes: bool) -> str:
    r = paper_table().get((table, row, method))
    if r is None:
        return "not in the paper"
    succ = f"{float(r['success_pct']):g} %"
    if not r["time_mean_s"]:
        return f"- / {succ}"
    t = f"{r['time_mean_s']} ± {r['time_std_s']}"
    if with_nodes:
        return f"{t} / {r['nodes_mean']} ± {r['nodes_std']} / {succ}"
    return f"{t} / {succ}"


def summary(runs: Sequence[BaselineRun], row: str, method: str) -> tuple[float, str, str, int]:
    """Success %, time and nodes of the successful runs (mean ± std), number of runs."""
    rr = [r for r in runs if r.row == row and r.method == method]
    ok = [r for r in rr if r.success]
    succ = 100.0 * len(ok) / len(rr) if rr else float("nan")
    return succ, _ms([r.time_s for r in ok], 3), _ms([r.nodes for r in ok], 1), len(rr)


def markdown(
    table: str,
    runs: Sequence[BaselineRun],
    seeds: int,
    command: str,
    elapsed: float,
    figure: str,
    csv_link: str = "",
    tag: str = "",
) -> str:
    """The Markdown section of Table ``table``, ours beside the paper's."""
    begin, end = markers(table, tag)
    ordered = in_table_order(table, runs)
    methods = list(dict.fromkeys(r.method for r in ordered))
    rows = list(dict.fromkeys(r.row for r in ordered))
    limit = runs[0].time_limit_s if runs else float("nan")
    clock = (
        "wall-clock time"
        if not runs or runs[0].clock == "wall"
        else "each run's process CPU time (limit and times), so that they do not depend on the machine's load"
    )
    if table == "1":
        title = "## Baselines: DTS vs MBTS-0/1/2 (Table I" + (f", {tag})" if tag else ")")
        what = (
            f"MBTS (`dlgp_planner.mbts`, UCB1 c = 0, 0.707, 2; rollout depth 3) and DTS, both with the exact "
            f"planar placement solver as pose bound; time limit {limit:g} s per run (the paper: 100 s), read "
            f"from {clock}. "
            "Cells: time (s) / nodes / success; time and nodes are mean ± std over the *successful* runs, "
            "as in the paper."
        )
        late = [r.time_s - r.time_limit_s for r in runs if r.status == "timeout"]
        if late:
            what += (
                " A search stops at its first clock check past the limit (MBTS checks once per iteration, "
                f"an expansion with its rollout): the latest stop here came {max(late):.1f} s after it."
            )
    else:
        title = "## Baselines: MIQP vs IPOPT vs SLSQP placement inside DTS (Table II" + (
            f", {tag})" if tag else ")"
        )
        what = (
            "DTS with each placement solver (`--placement miqp|ipopt|slsqp|planar`); MIQP = our big-M MIQP "
            "through cvxpy + SCIP (the paper: Gurobi); IPOPT = casadi's bundled IPOPT, SLSQP = SciPy, both "
            "from the documented initial guess (docs/baselines.md). Success = a plan that the checker "
            f"accepts within {limit:g} s of {clock}. Cells: time (s) of the successful runs (mean ± std) / "
            "success."
        )
    lines = [
        begin,
        title,
        "",
        f"{provenance(runs, command)}: {machine()} (shared with other work). "
        f"{seeds} seeds per row (fewer where the seeds column says so), {elapsed:.0f} s of runs in all. "
        f"{what} Paper figures (their machine, not stated) in brackets.",
        "",
        "| row | seeds | " + " | ".join(methods) + " |",
        "|---|---|" + "---|" * len(methods),
    ]
    for row in rows:
        cells = [str(len({r.seed for r in runs if r.row == row}))]
        for m in methods:
            succ, t, n, count = summary(runs, row, m)
            if count == 0:
                cells.append("not run")
                continue
            ours = f"{t} / {n} / {succ:.0f} %" if table == "1" else f"{t} / {succ:.0f} %"
            cells.append(f"{ours} [{_paper_cell('I' if table == '1' else 'II', row, m, table == '1')}]")
        lines.append(f"| {row} | " + " | ".join(cells) + " |")
    failures: dict[tuple[str, str], dict[str, int]] = {}
    for r in runs:
        if not r.success:
            key = "invalid plan" if r.status == "solved" and not r.valid else r.status
            if r.status == "solved" and r.valid:
                key = "over the time limit"
            elif "dead end" in r.reason:
                key = "dead end (a placement failed)"
            failures.setdefault((r.row, r.method), {}).setdefault(key, 0)
            failures[(r.row, r.method)][key] += 1
    if failures:
        lines += ["", "Failures by cause:", ""]
        for (row, m), counts in failures.items():
            lines.append(f"- {row} {m}: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    lines += [
        "",
        f"Raw runs: `{csv_link or f'benchmarks/table{table}.csv'}`; figure: `{figure}`.",
        "",
        f"![Table {'I' if table == '1' else 'II'}]({figure})",
        end,
    ]
    return "\n".join(lines) + "\n"


def provenance(runs: Sequence[BaselineRun], command: str) -> str:
    """Which invocations measured ``runs`` (their ``command`` and ``date``), and ``command``, the one
    writing the section, when it only rebuilt it; runs from CSVs older than the ``command`` field are
    credited to ``command`` as before."""
    today = time.strftime("%Y-%m-%d")
    sources = list(dict.fromkeys((r.command, r.date) for r in runs if r.command))
    if not sources:
        return f"{_verb(command)} `{command}` on {today}"
    counts = {src: sum(1 for r in runs if (r.command, r.date) == src) for src in sources}
    said = " and ".join(
        f"`{c}` on {d}" + (f" ({counts[(c, d)]} runs)" if len(sources) > 1 else "") for c, d in sources
    )
    untold = sum(1 for r in runs if not r.command)
    if untold:
        said += f", {untold} runs by an invocation not recorded"
    rebuilt = "" if (command, today) in counts else f" (section rebuilt with `{command}` on {today})"
    return f"Measured with {said}{rebuilt}"


def in_table_order(table: str, runs: Sequence[BaselineRun]) -> list[BaselineRun]:
    """``runs`` sorted by the table's row order, then its method order, then seed (parallel runs
    finish in any order; sections and figures list rows and methods as the paper does)."""
    own = TABLE1_METHODS if table == "1" else TABLE2_METHODS
    order = {row_label(*x): k for k, x in enumerate(TABLE1_ROWS if table == "1" else TABLE2_ROWS)}
    return sorted(
        runs,
        key=lambda r: (order.get(r.row, 99), own.index(r.method) if r.method in own else 99, r.seed),
    )


def markers(table: str, tag: str = "") -> tuple[str, str]:
    """The section markers of Table ``table`` (``tag``: a run with other settings keeps its own section)."""
    name = f"baselines-table{table}" + (f"-{tag}" if tag else "")
    return f"<!-- {name}:begin -->", f"<!-- {name}:end -->"


def elapsed_of(runs: Sequence[BaselineRun]) -> float:
    """Sum of the runs' elapsed times (s; ``time_s`` for CSVs written before ``wall_s`` existed)."""
    return sum(r.wall_s or r.time_s for r in runs)
