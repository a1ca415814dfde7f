"""``dlgp-loop-bench``: the closed-loop benchmark (issue 16; docs/closed-loop-bench.md).

    dlgp-loop-bench [--rows Tower-4 OP-6 ...] [--seeds N | A-B | a,b] [--conditions none knock ...]
                    [--budget SIM_S] [--timeout WALL_S] [--runs DIR] [--out MD] [--csv CSV]
                    [--rerun | --report-only] [--previous CSV]

Each episode is one ``dlgp run PROBLEM [--disturb SCHEDULE]`` (a subprocess, in its own
``ROS_DOMAIN_ID``, ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``), run one at a time, on the problem
``dlgp-gen FAMILY X --seed S`` draws (unfiltered; ``--adversarial`` for the ``adv:`` rows) and the schedule
:func:`dlgp_bench.loop.schedules.schedule_for` generates from it. Its folder ``RUNS/ROW-sSEED-CONDITION``
keeps the problem, the schedule, ``report.json`` and the nodes' logs; an episode whose folder already
holds a ``report.json`` is read, not run again (unless ``--rerun``), so a bench can be resumed and its
table rebuilt; ``--previous`` takes the episodes of an earlier run's CSV for the cells whose folder
RUNS lacks (a table over runs whose folders are gone). The Markdown section (between :data:`BEGIN` and :data:`END`) goes to ``--out``, one CSV
line per episode to ``--csv``; progress on stderr.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import platform
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from dlgp_interfaces.plan import PlanResult
from dlgp_interfaces.problem import Problem, save_problem

from dlgp_bench.loop.conditions import ADVERSARIAL_ROWS, ALL_ROWS, CONDITIONS
from dlgp_bench.loop.metrics import EpisodeMetrics, Response, read_episode
from dlgp_bench.loop.schedules import NotApplicableError, schedule_for
from dlgp_bench.report import recorded_command, replace_marked_section

BEGIN = "<!-- loop-bench:begin -->"
END = "<!-- loop-bench:end -->"
#: The first episode's ROS_DOMAIN_ID; episode k runs in DOMAIN_BASE + k (mod 100).
DOMAIN_BASE = 20


@dataclass(frozen=True)
class Episode:
    """One cell entry: a row, a seed, a condition, and what came of it (``metrics`` None: n/a or not
    run; ``note`` says which)."""

    row: str
    seed: int
    condition: str
    metrics: EpisodeMetrics | None
    note: str = ""
    infeasible: str = ""
    """The offline planner's proof that the problem cannot be solved from the start (then not run)."""


def problem_of(row: str, seed: int) -> Problem:
    """The problem of ``row`` and ``seed``: ``dlgp-gen FAMILY X --seed SEED`` (with ``--adversarial``
    for the rows of :data:`~dlgp_bench.loop.conditions.ADVERSARIAL_ROWS`), unfiltered. Raises
    :class:`~dlgp_planner.generators.GenerationError` where the adversarial generator draws no layout."""
    from dlgp_planner.generators import generate, generate_adversarial

    family, size = ALL_ROWS[row]
    if row in ADVERSARIAL_ROWS:
        return generate_adversarial(family, size, seed)
    return generate(family, size, seed)


def episode_folder(runs: Path, row: str, seed: int, condition: str) -> Path:
    """``RUNS/ROW-sSEED-CONDITION`` (the ``:`` of an adversarial row's name as ``-``)."""
    return runs / f"{row.replace(':', '-')}-s{seed}-{condition}"


def offline_plan(problem: Problem) -> PlanResult:
    """The offline DTS's plan of ``problem`` (panda rules, as planner_node plans): its actions place
    the disturbances; an ``infeasible`` status (a proof) means the episode is not run."""
    from dlgp_planner.dts import dynamic_tree_search

    return dynamic_tree_search(problem, timeout=30.0)


def episode_command(problem_file: Path, schedule_file: Path | None, budget: float, out: Path) -> list[str]:
    """The ``dlgp run`` command of an episode (as ``python -m dlgp_bringup.cli``)."""
    command = [sys.executable, "-m", "dlgp_bringup.cli", "run", str(problem_file), "--budget", f"{budget:g}"]
    if schedule_file is not None:
        command += ["--disturb", str(schedule_file)]
    return [*command, "--out", str(out)]


def run_episode(
    row: str,
    seed: int,
    condition: str,
    runs: Path,
    budget: float,
    domain: int,
    rerun: bool = False,
    report_only: bool = False,
    timeout: float | None = None,
) -> Episode:
    """Run (or read back) one episode of the bench's table; n/a where the condition does not apply."""
    from dlgp_planner.generators import GenerationError

    run_args = () if timeout is None else ("--timeout", f"{timeout:g}")
    try:
        problem = problem_of(row, seed)
    except GenerationError:
        return Episode(row, seed, condition, None, "n/a: the adversarial generator drew no layout")
    return run_problem_episode(
        row, seed, problem, condition, runs, budget, domain, rerun, run_args, report_only
    )


def run_problem_episode(
    row: str,
    seed: int,
    problem: Problem,
    condition: str,
    runs: Path,
    budget: float,
    domain: int,
    rerun: bool = False,
    run_args: Sequence[str] = (),
    report_only: bool = False,
) -> Episode:
    """Run (or read back) ``condition`` on ``problem`` in folder ``RUNS/ROW-sSEED-CONDITION``, in ROS
    domain ``domain``; ``run_args`` go to ``dlgp run`` as they are (e.g. ``--ground-truth-poses``)."""
    plan = offline_plan(problem)
    if plan.status == "infeasible":
        return Episode(row, seed, condition, None, "not run: infeasible from the start", plan.reason)
    try:
        schedule = schedule_for(problem, condition, plan.actions if plan.solved else ())
    except NotApplicableError as exc:
        return Episode(row, seed, condition, None, f"n/a: {exc}")
    folder = episode_folder(runs, row, seed, condition)
    if (folder / "report.json").exists() and not rerun:
        return Episode(row, seed, condition, read_episode(folder), "read back")
    if report_only:
        return Episode(row, seed, condition, None, "not run (no machine time)")
    folder.mkdir(parents=True, exist_ok=True)
    for stale in ("report.json", "report.md"):
        (folder / stale).unlink(missing_ok=True)
    problem_file = folder / "problem.json"
    save_problem(problem, problem_file)
    schedule_file = None
    if schedule is not None:
        schedule_file = folder / "schedule.json"
        schedule_file.write_text(json.dumps(schedule, indent=2) + "\n")
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    command = episode_command(problem_file, schedule_file, budget, folder) + list(run_args)
    with open(folder / "dlgp-run.log", "w") as log:
        status = subprocess.run(command, env=env, stdout=log, stderr=subprocess.STDOUT).returncode
    if not (folder / "report.json").exists():
        return Episode(row, seed, condition, None, f"no report (dlgp run exit status {status})")
    return Episode(row, seed, condition, read_episode(folder))


def _float(text: str) -> float | None:
    return None if text in ("", "-") else float(text)


def read_csv_episodes(path: Path) -> dict[tuple[str, int, str], Episode]:
    """The episodes that ran in an earlier bench's CSV (:func:`write_csv`), by (row, seed, condition),
    note ``from CSV``: its numbers as written (the responses' sim times and descriptions are not in
    the CSV; nor are the re-plans' reasons). A file that is not such a CSV raises ValueError naming
    the file and the line."""
    out: dict[tuple[str, int, str], Episode] = {}
    with open(path, newline="") as handle:
        reader = csv.DictReader(handle)
        missing = [f for f in CSV_FIELDS if f not in (reader.fieldnames or [])]
        if missing:
            raise ValueError(f"{path}: not a dlgp-loop-bench CSV (no column {', '.join(missing)})")
        for line, record in enumerate(reader, start=2):
            try:
                episode = _csv_episode(record)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"{path}, line {line}: {exc}") from exc
            if episode is not None:
                out[(episode.row, episode.seed, episode.condition)] = episode
    return out


def _csv_episode(r: dict[str, str]) -> Episode | None:
    """One line of :func:`write_csv` as an episode that ran (None: a cell that did not run)."""
    short = [k for k in CSV_FIELDS if r.get(k) is None]
    if short:
        raise ValueError(f"no value for {', '.join(short)}")
    if not r["outcome"]:
        return None
    latencies = [_float(t) for t in r["response_sim_s"].split(";") if t]
    metrics = EpisodeMetrics(
        success=r["success"] == "True",
        outcome=r["outcome"],
        sim_time=float(r["sim_time_s"]),
        wall_time=float(r["wall_time_s"]),
        rtf=_float(r["rtf"]),
        replans=int(r["replans"]),
        actions_done=int(r["actions_done"]),
        responses=[Response(math.nan, "", latency) for latency in latencies],
        returns=int(r["plan_returns"]),
        unprovoked_replans=int(r["unprovoked_replans"]),
        failure=r["failure"],
        visible_fresh=_float(r["visible_fresh"]),
    )
    return Episode(r["row"], int(r["seed"]), r["condition"], metrics, "from CSV")


def _number(value: float | None, digits: int = 1) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _response_text(m: EpisodeMetrics) -> str:
    if not m.responses:
        return "-"
    return ", ".join(
        "no new plan" if r.latency is None else f"{r.latency:.2f} s ({r.cycles:.0f} cyc)" for r in m.responses
    )


def csv_rows(episodes: Sequence[Episode]) -> list[dict[str, object]]:
    """One CSV record per episode (n/a and not-run ones with their note)."""
    out: list[dict[str, object]] = []
    for e in episodes:
        m = e.metrics
        record: dict[str, object] = {"row": e.row, "seed": e.seed, "condition": e.condition, "note": e.note}
        if e.infeasible:
            record.update(success=False, failure=f"infeasible from the start: {e.infeasible}")
        if m is not None:
            record.update(
                success=m.success,
                outcome=m.outcome,
                sim_time_s=round(m.sim_time, 2),
                wall_time_s=round(m.wall_time, 1),
                rtf=m.rtf,
                replans=m.replans,
                actions_done=m.actions_done,
                response_sim_s=";".join(_number(r.latency, 3) for r in m.responses),
                response_cycles=";".join(_number(r.cycles, 1) for r in m.responses),
                plan_returns=m.returns,
                unprovoked_replans=m.unprovoked_replans,
                flip_flops=m.flip_flops,
                visible_fresh=_number(m.visible_fresh, 4),
                failure=m.failure,
            )
        out.append(record)
    return out


CSV_FIELDS = [
    "row", "seed", "condition", "success", "outcome", "sim_time_s", "wall_time_s", "rtf", "replans",
    "actions_done", "response_sim_s", "response_cycles", "plan_returns", "unprovoked_replans",
    "flip_flops", "visible_fresh", "failure", "note",
]  # fmt: skip


def write_csv(path: Path, episodes: Sequence[Episode]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=CSV_FIELDS)
        writer.writeheader()
        writer.writerows(csv_rows(episodes))


def table(episodes: Sequence[Episode]) -> str:
    """The Markdown table: one line per row x condition, over the seeds run."""
    lines = [
        "| row | condition | seeds run | success | sim s to goal (mean) | wall s (mean) | rtf (mean) | "
        "re-plans (mean) | disturbance -> new plan: sim s (cycles) | flip-flops | "
        "cycles with every visible pose fresh (mean) | infeasible from the start | n/a | not run (machine time) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    keys = list(dict.fromkeys((e.row, e.condition) for e in episodes))
    for row, condition in keys:
        cell = [e for e in episodes if (e.row, e.condition) == (row, condition)]
        ran = [e for e in cell if e.metrics is not None]
        na = [e for e in cell if e.note.startswith("n/a")]
        skipped = [e for e in cell if e.metrics is None and not e.infeasible and not e.note.startswith("n/a")]
        proved = [e for e in cell if e.infeasible]
        ms = [e.metrics for e in ran if e.metrics is not None]
        won = [m for m in ms if m.success]

        def mean(values: list[float]) -> str:
            return "-" if not values else f"{sum(values) / len(values):.1f}"

        responses = "; ".join(
            f"s{e.seed}: {_response_text(e.metrics)}" for e in ran if e.metrics and e.metrics.responses
        )
        lines.append(
            f"| {row} | {condition} | {', '.join(str(e.seed) for e in ran) or '-'} | {len(won)}/{len(ms)} | "
            f"{mean([m.sim_time for m in won])} | {mean([m.wall_time for m in ms])} | "
            f"{'-' if not ms else f'{sum(m.rtf or 0.0 for m in ms) / len(ms):.3f}'} | "
            f"{mean([float(m.replans) for m in ms])} | {responses or '-'} | "
            f"{sum(m.flip_flops for m in ms)} | {_share([m.visible_fresh for m in ms])} | "
            f"{', '.join(f's{e.seed}' for e in proved) or '-'} | "
            f"{', '.join(f's{e.seed}' for e in na) or '-'} | {', '.join(f's{e.seed}' for e in skipped) or '-'} |"
        )
    return "\n".join(lines)


def _share(values: list[float | None]) -> str:
    """The mean of the known shares, in %, with how many episodes had one."""
    known = [v for v in values if v is not None]
    if not known:
        return "-"
    return f"{100.0 * sum(known) / len(known):.0f} % ({len(known)} of {len(values)})"


def section(episodes: Sequence[Episode], command: str, minutes: float) -> str:
    """The marked Markdown section: command, machine, table, the episodes one by one, the failures."""
    load = os.getloadavg()
    machine = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    lines = [
        "## Closed-loop episodes (dlgp-loop-bench)",
        "",
        f"`{command}` -- {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, this call took {minutes:.1f} min "
        f"on {machine}; load average at the end {load[0]:.2f}, {load[1]:.2f}, {load[2]:.2f}.",
        "",
        table(episodes),
        "",
        "### Episodes",
        "",
        "| episode | outcome | sim s | wall s | rtf | actions done | re-plans | response | returns | unprovoked |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for e in episodes:
        m = e.metrics
        name = f"{e.row} s{e.seed} {e.condition}"
        if m is None:
            lines.append(f"| {name} | {e.note} | | | | | | | | |")
            continue
        lines.append(
            f"| {name} | {m.outcome} | {m.sim_time:.1f} | {m.wall_time:.0f} | {_number(m.rtf, 3)} | "
            f"{m.actions_done} | {m.replans} | {_response_text(m)} | {m.returns} | {m.unprovoked_replans} |"
        )
    failures = [e for e in episodes if e.metrics is not None and not e.metrics.success]
    lines += ["", "### Failures", ""]
    lines += [f"- {e.row} s{e.seed} {e.condition}: {e.metrics.failure}" for e in failures if e.metrics]
    proved = dict.fromkeys((e.row, e.seed, e.infeasible) for e in episodes if e.infeasible)
    lines += [
        f"- {row} s{seed} (every condition): not run, infeasible from the start: {why}"
        for row, seed, why in proved
    ]
    if lines[-1] == "":
        lines.append("none")
    return "\n".join(lines)


def parse_seeds(text: str) -> list[int]:
    """``N``: seeds 0..N-1; ``A-B``: A..B; ``a,b,c``: those."""
    if "," in text:
        return [int(s) for s in text.split(",") if s]
    if "-" in text:
        first, last = text.split("-", 1)
        return list(range(int(first), int(last) + 1))
    return list(range(int(text)))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="dlgp-loop-bench", description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--rows", nargs="+", choices=list(ALL_ROWS), default=list(ALL_ROWS))
    parser.add_argument("--seeds", default="10", help="N (seeds 0..N-1), a range A-B or a list a,b,c")
    parser.add_argument("--conditions", nargs="+", choices=CONDITIONS, default=list(CONDITIONS))
    parser.add_argument("--budget", type=float, default=300.0, help="sim-time budget per episode (s)")
    parser.add_argument(
        "--timeout", type=float, help="wall-time limit per episode (s; dlgp run --timeout; default none)"
    )
    parser.add_argument("--runs", type=Path, default=Path("runs/loop-bench"), help="episode folders")
    parser.add_argument("--out", type=Path, help="Markdown file whose marked section is rewritten")
    parser.add_argument("--csv", type=Path, help="CSV file, one line per episode")
    parser.add_argument("--rerun", action="store_true", help="run episodes again that have a report")
    parser.add_argument(
        "--previous",
        type=Path,
        help="an earlier run's CSV: its episodes stand for the cells RUNS has no report of (not run again)",
    )
    parser.add_argument(
        "--report-only", action="store_true", help="run nothing: tabulate the episodes RUNS holds"
    )
    args = parser.parse_args(argv)
    start = time.monotonic()
    episodes: list[Episode] = []
    try:
        previous = read_csv_episodes(args.previous) if args.previous is not None else {}
    except (OSError, ValueError) as exc:
        parser.error(f"--previous: {exc}")
    plan = [(r, s, c) for r in args.rows for s in parse_seeds(args.seeds) for c in args.conditions]
    for k, (row, seed, condition) in enumerate(plan):
        print(f"[loop-bench] {k + 1}/{len(plan)} {row} s{seed} {condition} ...", file=sys.stderr, flush=True)
        t0 = time.monotonic()
        domain = DOMAIN_BASE + k % 100
        earlier = previous.get((row, seed, condition))
        if (
            earlier is not None
            and not args.rerun
            and not (episode_folder(args.runs, row, seed, condition) / "report.json").exists()
        ):
            episodes.append(earlier)
            print("[loop-bench]   from the CSV of --previous", file=sys.stderr, flush=True)
            continue
        episode = run_episode(
            row, seed, condition, args.runs, args.budget, domain, args.rerun, args.report_only, args.timeout
        )
        episodes.append(episode)
        m = episode.metrics
        said = episode.note if m is None else f"{m.outcome}, sim {m.sim_time:.1f} s, {m.replans} re-plans"
        print(f"[loop-bench]   {said} ({time.monotonic() - t0:.0f} s wall)", file=sys.stderr, flush=True)
        if args.csv is not None:
            write_csv(args.csv, episodes)
    given = sys.argv[1:] if argv is None else list(argv)
    body = section(episodes, recorded_command("dlgp-loop-bench", given), (time.monotonic() - start) / 60)
    if args.out is not None:
        replace_marked_section(args.out, BEGIN, END, body)
    print(body)
    return 0 if all(e.metrics is None or e.metrics.success for e in episodes) else 1


if __name__ == "__main__":
    sys.exit(main())
