"""``dlgp-rules-cost``: what the Panda's rules cost DTS against the spec's rules, on one set of draws.

Every draw of :data:`ROWS` (plain and adversarial, unfiltered: a seed for which the adversarial
generator draws no layout is left out, and said so) is planned by DTS (tree search, planar solver)
under the spec's rules and under the Panda's, once each, in this process, timed by its CPU time
(``time.process_time``); then once more under the Panda's rules with :mod:`cProfile` on, to split that
time by stage (:data:`STAGES`: the cumulative time of each stage's entry functions, which the profiler
inflates alike, so only their shares of the profiled total are reported). Plans are not compared;
statuses are counted.

    dlgp-rules-cost [--out MD]   # prints the Markdown; with --out, writes its marked section there

This is the measurement behind docs/planner.md ("What the rules cost"): the Panda's rules' DTS
against the spec's, per row and in all, and where the difference goes.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass

from dlgp_interfaces.problem import Problem
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.generators import GenerationError, generate, generate_adversarial

from dlgp_bench.problem_rows import Row
from dlgp_bench.report import recorded_command, replace_marked_section

ROWS: tuple[tuple[str, int, int, bool], ...] = (
    ("op", 6, 12, False),
    ("tower", 8, 12, False),
    ("tower_tool", 4, 12, False),
    ("op", 6, 12, True),
    ("tower", 8, 12, True),
    ("tower_tool", 4, 12, True),
    ("op", 12, 8, False),
    ("tower", 12, 6, False),
    ("tower_tool", 8, 4, False),
)
"""(family, blocks, seeds 0..N-1, adversarial) of the draws."""

STAGES: dict[str, tuple[tuple[str, str], ...]] = {
    "placements' hand regions": (("hand_regions.py", "placement_options"),),
    "planar solver": (("planar_solver.py", "solve_planar"),),
    "grasp tests": (("grasps.py", "grasp_conflicts"),),
    "hand relaxation (proofs)": (("hand_relaxation.py", "relaxation_proof"),),
    "tower's arm shadow": (("tower_shadow.py", "shadow_conflicts"), ("tower_shadow.py", "shadow_regions")),
}
"""Stage name -> its entry functions (file name, function name) in the profile."""

TIMEOUT_S = 60.0
"""DTS's limit per draw (CPU s)."""

BEGIN, END = "<!-- rules-cost:begin -->", "<!-- rules-cost:end -->"


@dataclass(frozen=True)
class Draw:
    row: str
    seed: int
    problem: Problem


@dataclass(frozen=True)
class Timing:
    row: str
    seed: int
    spec_s: float
    panda_s: float
    spec_status: str
    panda_status: str


def row_name(family: str, blocks: int, adversarial: bool) -> str:
    return Row("adv" if adversarial else "", family, blocks).title


def draws() -> tuple[list[Draw], list[str]]:
    """The draws of :data:`ROWS`, and the adversarial seeds without a layout."""
    out, missing = [], []
    for family, blocks, seeds, adversarial in ROWS:
        name = row_name(family, blocks, adversarial)
        for seed in range(seeds):
            try:
                problem = (
                    generate_adversarial(family, blocks, seed)
                    if adversarial
                    else generate(family, blocks, seed=seed)
                )
            except GenerationError:
                missing.append(f"{name} s{seed}")
                continue
            out.append(Draw(name, seed, problem))
    return out, missing


def _cpu_plan(problem: Problem, rules: str) -> tuple[float, str]:
    start = time.process_time()
    result = dynamic_tree_search(problem, rules=rules, timeout=TIMEOUT_S, clock=time.process_time)
    return time.process_time() - start, result.status


def time_rules(items: Sequence[Draw], progress: bool = True) -> list[Timing]:
    out = []
    for k, d in enumerate(items, 1):
        spec_s, spec_status = _cpu_plan(d.problem, "spec")
        panda_s, panda_status = _cpu_plan(d.problem, "panda")
        out.append(Timing(d.row, d.seed, spec_s, panda_s, spec_status, panda_status))
        if progress:
            print(
                f"[rules-cost] {k}/{len(items)} {d.row} s{d.seed}: spec {1e3 * spec_s:.1f} ms, "
                f"panda {1e3 * panda_s:.1f} ms",
                file=sys.stderr,
            )
    return out


def stage_shares(items: Sequence[Draw]) -> tuple[dict[str, float], float]:
    """Each stage's share of the profiled total (Panda's rules, all draws), and that total (s)."""
    profile = cProfile.Profile()
    profile.enable()
    for d in items:
        dynamic_tree_search(d.problem, rules="panda", timeout=TIMEOUT_S, clock=time.process_time)
    profile.disable()
    stats = pstats.Stats(profile).stats  # type: ignore[attr-defined]
    total = max((v[3] for (f, _, name), v in stats.items() if name == "dynamic_tree_search"), default=0.0)
    shares = {}
    for stage, entries in STAGES.items():
        cum = sum(
            v[3]
            for (path, _, name), v in stats.items()
            if any(path.endswith(file) and name == func for file, func in entries)
        )
        shares[stage] = cum / total if total > 0.0 else 0.0
    return shares, total


def report(
    timings: Sequence[Timing], shares: dict[str, float], missing: Sequence[str], command: str, where: str = ""
) -> str:
    rows: dict[str, list[Timing]] = {}
    for t in timings:
        rows.setdefault(t.row, []).append(t)
    lines = [
        f"Measured with `{command}` on {time.strftime('%Y-%m-%d')}"
        + (f": {where}" if where else "")
        + " (process CPU time, one process; "
        f"DTS tree search, planar solver, {TIMEOUT_S:.0f} s limit). {len(timings)} draws"
        + (f"; no adversarial layout for {', '.join(missing)}" if missing else "")
        + ".",
        "",
        "| row | draws | spec median (ms) | Panda median (ms) | ratio of medians | spec total (s) | Panda total (s) | Panda statuses |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, ts in rows.items():
        spec = statistics.median(t.spec_s for t in ts)
        panda = statistics.median(t.panda_s for t in ts)
        statuses: dict[str, int] = {}
        for t in ts:
            statuses[t.panda_status] = statuses.get(t.panda_status, 0) + 1
        lines.append(
            f"| {name} | {len(ts)} | {1e3 * spec:.1f} | {1e3 * panda:.1f} | {panda / spec:.1f}x | "
            f"{sum(t.spec_s for t in ts):.2f} | {sum(t.panda_s for t in ts):.2f} | "
            + ", ".join(f"{k} {v}" for k, v in sorted(statuses.items()))
            + " |"
        )
    spec_total = sum(t.spec_s for t in timings)
    panda_total = sum(t.panda_s for t in timings)
    lines += [
        f"| all | {len(timings)} | | | {panda_total / spec_total:.1f}x (totals) | {spec_total:.2f} | {panda_total:.2f} | |",
        "",
        "Where the Panda's rules' time goes (cumulative time of each stage's entry functions, share of the "
        "profiled DTS total over all draws; a function that two stages call counts in both):",
        "",
        "| stage | share |",
        "|---|---|",
    ]
    lines += [f"| {stage} | {100 * share:.0f} % |" for stage, share in shares.items()]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="dlgp-rules-cost", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", help="Markdown file whose rules-cost section is rewritten")
    args = parser.parse_args(argv)
    from dlgp_bench.sim.bench import machine

    where = machine()
    items, missing = draws()
    timings = time_rules(items)
    shares, _ = stage_shares(items)
    command = recorded_command("dlgp-rules-cost", sys.argv[1:] if argv is None else argv)
    text = report(timings, shares, missing, command, where)
    print(text)
    if args.out:
        replace_marked_section(args.out, BEGIN, END, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
