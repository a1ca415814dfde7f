"""``dlgp-dts-bench``'s draws: a run stopped half-way loses nothing (the journal), and ``--resume``
plans only the draws missing for the same code, limit and clock."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from dlgp_bench.dts_bench import DrawRun, _write, journal_path, main, read_draws
from dlgp_bench.tables.baseline_runs import code_fingerprint


def _args(tmp_path: Path, draws: int, *extra: str) -> list[str]:
    return [
        "--draws", str(draws), "--rows", "tower-2", "--rules", "spec", "--timeout", "5",
        "--csv-dir", str(tmp_path), "--out", str(tmp_path / "bench.md"), *extra,
    ]  # fmt: skip


def test_resume_keeps_the_journal_of_a_stopped_run_and_plans_the_rest(tmp_path: Path) -> None:
    assert main(_args(tmp_path, 1)) == 0
    path = tmp_path / "dts.csv"
    first = read_draws(path)
    assert [(r.seed, r.search) for r in first] == [(0, "tree"), (0, "greedy")]
    assert all(r.code == code_fingerprint() and r.clock == "cpu" and r.timeout_s == 5.0 for r in first)
    assert not journal_path(path).exists()  # a finished run leaves its CSV only
    # a later call was stopped after seed 1 (its journal), with a marker time to tell kept runs apart;
    # seed 2's runs come from other code: planned again
    marked = [replace(r, seed=1, time_s=123.0) for r in first]
    other = [replace(r, seed=2, time_s=456.0, code="0" * 12) for r in first]
    _write(journal_path(path), marked + other)
    assert main(_args(tmp_path, 3, "--resume")) == 0
    runs = read_draws(path)
    assert sorted((r.seed, r.search) for r in runs) == sorted(
        (s, m) for s in range(3) for m in ("tree", "greedy")
    )
    by_seed = {(r.seed, r.search): r.time_s for r in runs}
    assert by_seed[(1, "tree")] == by_seed[(1, "greedy")] == 123.0  # kept, not planned again
    assert by_seed[(2, "tree")] != 456.0 and by_seed[(0, "tree")] == first[0].time_s
    assert "kept from earlier calls" in (tmp_path / "bench.md").read_text()


def test_a_fresh_run_does_not_take_an_old_journal(tmp_path: Path) -> None:
    path = tmp_path / "dts.csv"
    stale = DrawRun("tower-2", 0, "spec", "tree", "solved", 99.0, 1, 1, "", 5.0, "cpu", code_fingerprint())
    _write(journal_path(path), [stale, replace(stale, search="greedy")])
    assert main(_args(tmp_path, 1)) == 0
    assert all(r.time_s != 99.0 for r in read_draws(path))
