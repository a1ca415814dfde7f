"""Benchmark of the planner on the paper's rows (Tables I and III), beside the paper's figures
(``dlgp-bench --table 3``; the baselines of Tables I and II are in ``baseline_runs``).

For each row (family, X) and seed: generate the problem, run DTS, validate the plan, and for the rows
of the paper's Table III run the full optimisation on DTS's skeleton. Raw runs go to CSV; the summary
is a Markdown section of ``docs/benchmarks.md`` between ``<!-- planner-bench:begin -->`` and
``<!-- planner-bench:end -->`` (the rest of the file belongs to the other packages' benchmarks).
"""

from __future__ import annotations

import csv
import os
import platform
import re
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any, TypeVar

from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.full_optimization import full_optimization
from dlgp_planner.generators import generate
from dlgp_planner.validate import validate_plan

from dlgp_bench.report import replace_marked_section

ROWS: tuple[tuple[str, int], ...] = (
    ("op", 6),
    ("op", 9),
    ("op", 12),
    ("op", 15),
    ("op", 50),
    ("tower", 4),
    ("tower", 8),
    ("tower", 12),
    ("tower", 50),
    ("tower_tool", 4),
    ("tower_tool", 8),
)
#: Rows of the paper's Table III, where the full optimisation is run too.
FULL_OPT_ROWS = {
    ("op", 6),
    ("op", 9),
    ("op", 12),
    ("tower", 4),
    ("tower", 8),
    ("tower", 12),
    ("tower_tool", 4),
    ("tower_tool", 8),
}
LABEL = {"op": "OP", "tower": "Tower", "tower_tool": "Tower-Tool"}
BEGIN, END = "<!-- planner-bench:begin -->", "<!-- planner-bench:end -->"


@dataclass
class Run:
    row: str
    seed: int
    dts_status: str
    dts_time_s: float
    nodes: int
    makespan: int
    dts_ee: float
    valid: bool
    full_status: str = ""
    full_time_s: float = float("nan")
    full_ee: float = float("nan")
    full_gap: float = float("nan")
    full_valid: bool = False
    dts_clock: str = "wall"
    """The clock of ``dts_time_s``: ``wall`` (elapsed) or ``cpu`` (the process's CPU time)."""


def row_label(family: str, x: int) -> str:
    return f"{LABEL[family]}-{x}"


def paper_table() -> dict[tuple[str, str, str], dict[str, str]]:
    """The paper's tables (transcribed), keyed by (table, row, method)."""
    text = resources.files("dlgp_bench").joinpath("tables", "data", "paper_tables.csv").read_text()
    return {(r["table"], r["row"], r["method"]): r for r in csv.DictReader(text.splitlines())}


def run_row(
    family: str,
    x: int,
    seeds: Sequence[int],
    full: bool,
    log: bool = True,
    rules: str = "spec",
    clock: str = "wall",
) -> list[Run]:
    """DTS (and the full optimisation if ``full``) on ``seeds`` of one row, under ``rules`` (the paper's
    abstract domain by default; ``panda`` for the robot's). DTS's time is read from ``clock`` (``wall`` or
    ``cpu``: the process's CPU time, which does not depend on what else the machine runs); the full
    optimisation's is always wall-clock time (its solver's time limit is)."""
    tick = {"wall": time.perf_counter, "cpu": time.process_time}[clock]
    runs = []
    label = row_label(family, x)
    for seed in seeds:
        problem = generate(family, x, seed)
        dts = dynamic_tree_search(problem, rules=rules, clock=tick)
        report = validate_plan(problem, dts.actions) if dts.solved else None
        run = Run(
            label,
            seed,
            dts.status,
            dts.time_s,
            dts.nodes,
            dts.makespan,
            dts.ee_displacement or float("nan"),
            bool(report and report.ok),
            dts_clock=clock,
        )
        if full and dts.solved:
            f = full_optimization(problem, dts.actions, rules=rules)
            run.full_status, run.full_time_s, run.full_ee, run.full_gap = (
                f.status,
                f.time_s,
                f.ee_displacement,
                f.gap,
            )
            run.full_valid = validate_plan(problem, f.actions).ok
        runs.append(run)
        if log:
            extra = f", full {run.full_time_s:.3f} s {run.full_status}" if full else ""
            print(
                f"  {label} seed {seed}: DTS {run.dts_status} {run.dts_time_s:.3f} s{extra}",
                file=sys.stderr,
                flush=True,
            )
    return runs


def _ms(values: Sequence[float], digits: int = 2) -> str:
    vals = [v for v in values if v == v]
    if not vals:
        return "-"
    sd = statistics.pstdev(vals) if len(vals) > 1 else 0.0
    return f"{statistics.mean(vals):.{digits}f} ± {sd:.{digits}f}"


def _med(values: Sequence[float], digits: int = 3) -> str:
    vals = [v for v in values if v == v]
    return f"{statistics.median(vals):.{digits}f}" if vals else "-"


def _paper(p: dict[tuple[str, str, str], dict[str, str]], table: str, row: str, method: str, key: str) -> str:
    r = p.get((table, row, method))
    mean, std = _PAPER_COLUMNS[key]
    if r is None or not r[mean]:
        return "-" if r is None else ("- (0 %)" if r.get("success_pct") == "0" else "-")
    return f"{r[mean]} ± {r[std]}"


_PAPER_COLUMNS = {
    "time": ("time_mean_s", "time_std_s"),
    "nodes": ("nodes_mean", "nodes_std"),
    "ee_disp": ("ee_disp_mean_m", "ee_disp_std_m"),
    "makespan": ("makespan_mean", "makespan_std"),
}


def _verb(command: str) -> str:
    """How a section says where its figures come from (a measuring run, or a report of its CSV)."""
    return (
        "Rebuilt from the raw runs of an earlier measurement with"
        if "--report-only" in command
        else "Measured with"
    )


def machine() -> str:
    cpu = platform.processor() or "unknown CPU"
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, timeout=10).stdout
        cpu = next(
            (ln.split(":", 1)[1].strip() for ln in out.splitlines() if ln.startswith("Model name")), cpu
        )
    except OSError:
        pass
    import pyscipopt

    return (
        f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"SCIP {pyscipopt.Model().version()} (pyscipopt {pyscipopt.__version__}), {platform.system()}"
    )


def markers(tag: str = "") -> tuple[str, str]:
    """The section markers of Table III's runs (``tag``: another set of runs, e.g. ``panda``)."""
    name = "planner-bench" + (f"-{tag}" if tag else "")
    return f"<!-- {name}:begin -->", f"<!-- {name}:end -->"


def markdown(
    runs: list[Run],
    seeds: int,
    command: str,
    elapsed: float,
    figure: str = "",
    csv_link: str = "benchmarks/planner.csv",
    rules: str = "spec",
    tag: str = "",
) -> str:
    p = paper_table()
    begin, end = markers(tag)
    domain = (
        "the spec's rules alone (`--rules spec`: the paper's abstract domain)"
        if rules == "spec"
        else "the Panda's rules (`--rules panda`: the hand's footprint and the arm's reach, stricter than "
        "the spec; `infeasible` problems are proved so, not failures of the search)"
    )
    lines = [
        begin,
        "## Planner: Dynamic Tree Search and full optimisation (Tables I and III)"
        + ("" if rules == "spec" else ", under the Panda's rules"),
        "",
        f"Planned under {domain}.",
        "",
        f"{_verb(command)} `{command}` on {time.strftime('%Y-%m-%d')}: {machine()}. "
        f"{seeds} seeds per row (problems from `dlgp-gen FAMILY X --seed S`), {elapsed:.0f} s in all. "
        + (
            "DTS times are process CPU time (`--clock cpu`: independent of the machine's load), the full "
            "optimisation's wall-clock time. "
            if runs and runs[0].dts_clock == "cpu"
            else ""
        )
        + "DTS uses the exact planar placement solver; the full optimisation is one MILP over all keyframes "
        "(HiGHS, the default of `--full-opt-solver`; 32-facet norms; 30 s limit). Paper figures (mean ± std, Gurobi, machine not stated) in brackets.",
        "",
        "| row | DTS success | DTS time median (s) | DTS time mean ± std (s) [paper] | nodes [paper] | DTS EE (m) [paper] "
        "| full-opt time median (s) | full-opt time (s) [paper] | full-opt EE (m) [paper] | EE gain | makespan [paper] |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    rows = dict.fromkeys(r.row for r in runs)
    summary_rows = []
    for row in rows:
        rr = [r for r in runs if r.row == row]
        ok = [r for r in rr if r.dts_status == "solved" and r.valid]
        succ = 100.0 * len(ok) / len(rr)
        full = [r for r in ok if r.full_status]
        gain = (
            statistics.mean((r.dts_ee - r.full_ee) / r.dts_ee for r in full if r.full_valid) * 100
            if full
            else float("nan")
        )
        lines.append(
            f"| {row} | {succ:.0f} % | {_med([r.dts_time_s for r in rr])} | {_ms([r.dts_time_s for r in rr], 3)} "
            f"[{_paper(p, 'I', row, 'DTS', 'time')}] | {_ms([r.nodes for r in rr], 1)} [{_paper(p, 'I', row, 'DTS', 'nodes')}] "
            f"| {_ms([r.dts_ee for r in ok])} [{_paper(p, 'III', row, 'DTS', 'ee_disp')}] "
            f"| {_med([r.full_time_s for r in full]) if full else '-'} "
            f"| {_ms([r.full_time_s for r in full], 3) if full else '-'} [{_paper(p, 'III', row, 'FullOpt', 'time')}] "
            f"| {_ms([r.full_ee for r in full]) if full else '-'} [{_paper(p, 'III', row, 'FullOpt', 'ee_disp')}] "
            f"| {gain:.1f} % | {_ms([r.makespan for r in ok], 1)} [{_paper(p, 'III', row, 'Total', 'makespan')}] |"
            if full
            else f"| {row} | {succ:.0f} % | {_med([r.dts_time_s for r in rr])} | {_ms([r.dts_time_s for r in rr], 3)} "
            f"[{_paper(p, 'I', row, 'DTS', 'time')}] | {_ms([r.nodes for r in rr], 1)} [{_paper(p, 'I', row, 'DTS', 'nodes')}] "
            f"| {_ms([r.dts_ee for r in ok])} | - | - | - | - | {_ms([r.makespan for r in ok], 1)} |"
        )
        summary_rows.append((row, rr, ok, full))
    lines += [
        "",
        "Full-optimisation outcomes (status counts; `kept_dts` = the MILP found nothing better than DTS):",
        "",
    ]
    for row, _rr, _ok, full in summary_rows:
        if full:
            counts: dict[str, int] = {}
            for r in full:
                counts[r.full_status] = counts.get(r.full_status, 0) + 1
            worse = sum(1 for r in full if r.full_ee > r.dts_ee + 1e-9)
            lines.append(
                f"- {row}: "
                + ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
                + f"; EE above DTS's in {worse} runs; all valid: {all(r.full_valid for r in full)}"
            )
    lines += ["", f"Raw runs: `{csv_link}`."]
    if figure:
        lines += [f"Figure: `{figure}`.", "", f"![Table III]({figure})"]
    lines.append(end)
    return "\n".join(lines) + "\n"


def figure_runs(runs: Sequence[Run]) -> list[tuple[str, str, float, bool]]:
    """Table III's runs for :func:`bench_plot.plot_table`: DTS and full-optimisation times."""
    out = [(r.row, "DTS", r.dts_time_s, r.dts_status == "solved" and r.valid) for r in runs]
    out += [(r.row, "full optimisation", r.full_time_s, r.full_valid) for r in runs if r.full_status]
    return out


_MEASURED = re.compile(r"Measured with `([^`]*)` on (\d{4}-\d{2}-\d{2})(?: \([^)]*\))?:")
_REBUILT = re.compile(
    r"Rebuilt from the raw runs of an earlier measurement with `([^`]*)` on (\d{4}-\d{2}-\d{2}):"
)


def keep_provenance(old: str, new: str) -> str:
    """``new`` section, rebuilt by ``--report-only``, with the measuring command and date of the ``old``
    section it replaces (a rebuilt figure must still say which run measured it)."""
    measured, rebuilt = _MEASURED.search(old), _REBUILT.search(new)
    if measured is None or rebuilt is None:
        return new
    sentence = (
        f"Measured with `{measured[1]}` on {measured[2]} (figure and section rebuilt from its raw runs "
        f"with `{rebuilt[1]}` on {rebuilt[2]}):"
    )
    return new[: rebuilt.start()] + sentence + new[rebuilt.end() :]


def write_section(path: Path, section: str, begin: str = BEGIN, end: str = END) -> None:
    """Replace the section between ``begin`` and ``end`` of ``path`` (or append it), leaving the rest
    untouched; ``section`` includes its markers. A section rebuilt with ``--report-only`` keeps the
    measuring command of the one it replaces (:func:`keep_provenance`)."""
    body = section.split(begin, 1)[1].rsplit(end, 1)[0] if begin in section else section
    text = path.read_text() if path.exists() else ""
    if begin in text and end in text:
        body = keep_provenance(text.split(begin, 1)[1].split(end, 1)[0], body)
    replace_marked_section(path, begin, end, body)


_PARSE: dict[str, Callable[[str], Any]] = {
    "str": str,
    "int": int,
    "float": float,
    "bool": lambda v: v == "True",
}

T = TypeVar("T")


def read_dataclass_csv(path: Path, cls: type[T]) -> list[T]:
    """Rows of a CSV written from dataclass ``cls`` (fields of type str, int, float, bool) back as ``cls``.

    A column missing from the file (a CSV written before the field existed) takes the field's default.
    """
    with path.open(newline="") as handle:
        return [
            cls(
                **{
                    f.name: _PARSE[str(f.type)](r[f.name])
                    for f in fields(cls)  # type: ignore[arg-type]
                    if r.get(f.name) is not None
                }
            )
            for r in csv.DictReader(handle)
        ]


def write_csv(path: Path, runs: list[Run]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(asdict(runs[0]).keys()))
        writer.writeheader()
        for r in runs:
            writer.writerow(asdict(r))
