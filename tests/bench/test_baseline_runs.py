"""The table runner of ``dlgp_bench.tables.baseline_runs``: parallel workers, clocks, resume."""

from __future__ import annotations

import csv
import time
from dataclasses import asdict, fields, replace
from pathlib import Path

import pytest
from dlgp_bench.tables import baseline_runs as bb
from dlgp_bench.tables.planner_runs import paper_table, write_section
from dlgp_bench.tables.plot import paper_cells
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.generators import generate
from dlgp_planner.mbts import multi_bound_tree_search
from dlgp_planner.placement import PlacementProblem, PlacementResult
from dlgp_planner.planar_solver import solve_planar

ROWS = (("op", 6), ("tower", 4))


def _keys(runs: list[bb.BaselineRun]) -> set[bb.RunKey]:
    return {bb.RunKey(r.row, r.seed, r.method) for r in runs}


def test_parallel_runs_are_the_serial_runs() -> None:
    """Two worker processes run the same runs, with the same outcomes, as one process."""
    serial = bb.run_table("1", ROWS, range(2), 5.0, ("DTS", "MBTS-0"), log=False)
    parallel = bb.run_table("1", ROWS, range(2), 5.0, ("DTS", "MBTS-0"), log=False, jobs=2)
    assert len(serial) == len(parallel) == 2 * 2 * 2
    assert _keys(serial) == _keys(parallel)
    outcome = {bb.RunKey(r.row, r.seed, r.method): (r.status, r.nodes, r.makespan) for r in serial}
    for r in parallel:
        # Same seed, same search: the node counts agree exactly, whichever process ran it.
        assert outcome[bb.RunKey(r.row, r.seed, r.method)] == (r.status, r.nodes, r.makespan)
        assert r.success and r.code == bb.code_fingerprint() and r.wall_s > 0


def test_skip_runs_only_the_missing_runs() -> None:
    first = bb.run_table("1", ROWS[:1], range(1), 5.0, ("DTS",), log=False)
    more = bb.run_table("1", ROWS[:1], range(3), 5.0, ("DTS",), log=False, skip=_keys(first))
    assert sorted(r.seed for r in more) == [1, 2]


def test_cpu_clock_does_not_count_time_off_the_cpu() -> None:
    """With the CPU clock, time the process spends waiting (here: sleeping in each placement) is not
    counted, so that a loaded machine does not eat into a run's limit."""
    pause = 0.02
    calls = 0

    def slow_placement(problem: PlacementProblem) -> PlacementResult:
        nonlocal calls
        calls += 1
        time.sleep(pause)
        return solve_planar(problem)

    problem = generate("op", 6, 0)
    wall = time.perf_counter()
    res = dynamic_tree_search(problem, placement=slow_placement, clock=time.process_time)
    wall = time.perf_counter() - wall
    assert res.solved and calls > 0
    assert wall >= calls * pause
    assert res.time_s < wall - 0.5 * calls * pause
    # A limit is applied on either clock.
    for clock in (time.process_time, time.perf_counter):
        res = multi_bound_tree_search(generate("tower", 8, 0), "mbts1", timeout=0.2, clock=clock)
        assert res.status == "timeout" and 0.2 <= res.time_s < 1.0


def test_cpu_runs_record_both_clocks() -> None:
    (run,) = bb.run_table("1", ROWS[:1], range(1), 5.0, ("MBTS-1",), log=False, clock="cpu")
    assert run.clock == "cpu" and run.success
    assert run.time_s <= run.wall_s * 1.05 + 0.01  # one thread: CPU time cannot exceed elapsed time much


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="unknown clock"):
        bb.run_table("1", ROWS, range(1), 1.0, clock="sundial", log=False)
    with pytest.raises(ValueError, match="jobs"):
        bb.run_table("1", ROWS, range(1), 1.0, jobs=0, log=False)


def test_csv_round_trip_and_old_csvs(tmp_path: Path) -> None:
    runs = bb.run_table("1", ROWS[:1], range(1), 5.0, ("DTS",), log=False, clock="cpu")
    path = tmp_path / "t.csv"
    sink = bb.CsvSink(path)
    for r in runs:
        sink(r)
    sink.close()
    assert bb.read_runs(path) == runs
    # A CSV from before wall_s/clock/code/command/date existed reads back with their defaults ...
    old = tmp_path / "old.csv"
    names = [f.name for f in fields(bb.BaselineRun)][:-5]
    with old.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=names)
        writer.writeheader()
        writer.writerow({k: v for k, v in asdict(runs[0]).items() if k in names})
    (back,) = bb.read_runs(old)
    assert (back.clock, back.code, back.wall_s) == ("wall", "", 0.0)
    # ... and is not resumed: it ran another clock and unknown code.
    assert bb.resumable([back], 5.0, "cpu", bb.code_fingerprint()) == []
    assert bb.resumable(runs, 5.0, "cpu", bb.code_fingerprint()) == runs
    assert bb.resumable(runs, 10.0, "cpu", bb.code_fingerprint()) == []
    # Kept runs are written back first when the sink reopens the file.
    sink = bb.CsvSink(path, kept=runs)
    sink.close()
    assert bb.read_runs(path) == runs


def test_fingerprint_ignores_the_harness_only() -> None:
    counted = {name for name, _ in bb.fingerprint_sources()}
    for source in ("dts.py", "mbts.py", "planar_solver.py", "task_graph.py", "placement.py"):
        assert f"dlgp_planner/{source}" in counted
    assert {"dlgp_interfaces/problem.py", "dlgp_interfaces/actions.py"} <= counted
    assert not any(name.endswith("/plot.py") or "/cli/" in name for name in counted)
    assert not any(name.startswith("dlgp_bench") for name in counted)
    assert len(bb.code_fingerprint()) == 12


def test_paper_cells_of_the_figures() -> None:
    table = paper_table()
    one = paper_cells(table, "I")
    assert one[("OP-6", "MBTS-0")] == (0.84, 100.0)
    assert one[("OP-15", "MBTS-1")] == (None, 0.0)  # the paper: no successful run, no time
    three = paper_cells(table, "III")
    assert three[("OP-6", "full optimisation")] == (0.22, None)
    assert ("OP-6", "MBTS-0") not in three


def test_rebuilt_section_keeps_the_measuring_command(tmp_path: Path) -> None:
    md = tmp_path / "b.md"
    begin, end = bb.markers("1", "x")
    measured = "## T\n\nMeasured with `dlgp-bench --table 1 --seeds 15` on 2026-01-02: machine. 15 seeds.\n"
    write_section(md, begin + "\n" + measured + end, begin, end)
    rebuilt = "## T\n\nRebuilt from the raw runs of an earlier measurement with `dlgp-bench --report-only` on 2026-03-04: m.\n"
    write_section(md, begin + "\n" + rebuilt + end, begin, end)
    text = md.read_text()
    assert "Measured with `dlgp-bench --table 1 --seeds 15` on 2026-01-02 (figure and section rebuilt" in text
    assert "with `dlgp-bench --report-only` on 2026-03-04): m." in text
    # Rebuilt once more: still the measuring command, and the newest rebuild.
    write_section(md, begin + "\n" + rebuilt.replace("03-04", "03-05") + end, begin, end)
    text = md.read_text()
    assert "Measured with `dlgp-bench --table 1 --seeds 15` on 2026-01-02 (figure and section rebuilt" in text
    assert "on 2026-03-05): m." in text and "03-04" not in text
    # A new measurement replaces the old one's provenance.
    write_section(md, begin + "\n" + measured.replace("01-02", "05-06") + end, begin, end)
    assert "2026-05-06:" in md.read_text() and "2026-01-02" not in md.read_text()


def test_provenance_names_every_measuring_invocation() -> None:
    (a,) = bb.run_table("1", ROWS[:1], range(1), 5.0, ("DTS",), log=False)
    b = replace(a, seed=1, command="dlgp-bench --table 1 --resume", date="2026-02-01")
    a.command, a.date = "dlgp-bench --table 1", "2026-01-01"
    text = bb.provenance([a, b], "dlgp-bench --table 1 --report-only")
    assert text.startswith("Measured with `dlgp-bench --table 1` on 2026-01-01 (1 runs) and ")
    assert "`dlgp-bench --table 1 --resume` on 2026-02-01 (1 runs)" in text
    assert "(section rebuilt with `dlgp-bench --table 1 --report-only` on " in text
    # Runs of an old CSV carry no command: the writing command is credited, as before.
    old = replace(a, command="", date="")
    assert bb.provenance([old], "dlgp-bench --table 1").startswith("Measured with `dlgp-bench --table 1` on ")
    assert "not recorded" in bb.provenance([a, old], "x")


def test_section_states_how_late_a_timeout_stopped() -> None:
    (a,) = bb.run_table("1", ROWS[:1], range(1), 5.0, ("DTS",), log=False)
    section = bb.markdown("1", [a], 1, "dlgp-bench --table 1", 1.0, "t.png")
    assert "latest stop" not in section  # nothing timed out
    late = replace(a, method="MBTS-0", status="timeout", success=False, time_s=5.0 + 2.31, time_limit_s=5.0)
    section = bb.markdown("1", [a, late], 1, "dlgp-bench --table 1", 1.0, "t.png")
    assert "the latest stop here came 2.3 s after it." in section


def test_table3_times_dts_on_the_clock_asked_for_and_says_so() -> None:
    from dlgp_bench.tables.planner_runs import markdown, run_row

    runs = run_row("tower", 3, range(2), full=False, log=False, clock="cpu")
    assert [r.dts_clock for r in runs] == ["cpu", "cpu"]
    assert all(r.dts_status == "solved" and 0.0 <= r.dts_time_s < 5.0 for r in runs)
    assert "process CPU time" in markdown(runs, 2, "dlgp-bench --table 3 --clock cpu", 1.0)
    wall = run_row("tower", 3, range(1), full=False, log=False)
    assert wall[0].dts_clock == "wall"
    assert "process CPU time" not in markdown(wall, 1, "dlgp-bench --table 3", 1.0)


def test_dts_bench_draws_time_on_the_clock_asked_for_and_say_so() -> None:
    from dlgp_bench.dts_bench import draws_markdown, plan_draw

    cpu = plan_draw("tower-4", 0, "spec", "tree", 10.0, "cpu")
    assert cpu.status == "solved" and 0.0 <= cpu.time_s < 5.0
    text = draws_markdown([cpu], "dlgp-dts-bench --draws 1", "here", 1.0, "x.csv", "cpu", "spec")
    assert "CPU time" in text and "(spec)" in text
    assert "CPU time" not in draws_markdown([cpu], "c", "here", 1.0, "x.csv", "wall")


def test_dts_bench_counts_a_seed_the_generator_cannot_draw_apart() -> None:
    """The adversarial op-6 chain pattern has no layout for seed 38: the draw is counted as such, it
    does not stop the bench."""
    from dlgp_bench.dts_bench import draws_markdown, plan_draws

    runs = plan_draws("adv:op-6", 38, ("spec",), ("tree",), 10.0)
    assert [r.status for r in runs] == ["no_draw"] and "no adversarial" in runs[0].reason
    text = draws_markdown(runs, "c", "here", 1.0, "x.csv")
    assert "| adv:op-6 | spec | tree | 1 | 0 | 0 | 0 | 0 | 1 |" in text
