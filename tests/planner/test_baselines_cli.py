"""``dlgp-plan --planner/--placement`` and the smoke version of ``dlgp-bench --table 1|2|3``."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

BIN = Path(sys.executable).parent


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(BIN / args[0]), *args[1:]], capture_output=True, text=True, timeout=900)


@pytest.mark.parametrize(("planner", "placement"), [("mbts0", "planar"), ("dts", "slsqp"), ("dts", "ipopt")])
def test_plan_with_a_baseline(tmp_path: Path, fig3_path: Path, planner: str, placement: str) -> None:
    plan = tmp_path / "plan.json"
    r = _run("dlgp-plan", str(fig3_path), "-o", str(plan), "--planner", planner, "--placement", placement)
    assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads(plan.read_text())
    assert doc["status"] == "solved" and doc["nodes"] > 0
    assert doc["planner"] == (planner if planner != "dts" else f"dts-{placement}")
    assert _run("dlgp-validate", str(fig3_path), str(plan)).returncode == 0


def test_mbts_timeout_exits_4(tmp_path: Path) -> None:
    prob, plan = tmp_path / "p.json", tmp_path / "plan.json"
    assert _run("dlgp-gen", "tower", "12", "--seed", "0", "-o", str(prob)).returncode == 0
    r = _run(
        "dlgp-plan", str(prob), "-o", str(plan), "--planner", "mbts1", "--timeout", "0.5", "--rules", "spec"
    )
    assert r.returncode == 4
    assert json.loads(plan.read_text())["status"] == "timeout"


def test_bench_smoke_of_each_table(tmp_path: Path) -> None:
    docs = tmp_path / "docs"
    docs.mkdir()
    md = docs / "benchmarks.md"
    md.write_text("# Benchmarks\n\n<!-- other:begin -->\nkept\n<!-- other:end -->\n")
    figs = docs / "benchmarks"
    r = _run(
        "dlgp-bench",
        "--table",
        "all",
        "--seeds",
        "2",
        "--rows",
        "OP-3,OP-6,Tower-4",
        "--time-limit",
        "3",
        "--out",
        str(md),
        "--figures",
        str(figs),
        "--csv",
        str(figs / "planner.csv"),
        "--tag",
        "smoke",
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert "[table 1] 16 runs to do" in r.stderr and "[16/16, " in r.stderr  # progress
    assert "OP-6 seed 1 MBTS-2: " in r.stderr
    text = md.read_text()
    assert "kept" in text
    for table in ("1", "2"):
        stem = f"table{table}-smoke"
        assert f"<!-- baselines-{stem}:begin -->" in text and f"<!-- baselines-{stem}:end -->" in text
        assert text.count(f"<!-- baselines-{stem}:begin -->") == 1
        assert (figs / f"{stem}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"](benchmarks/{stem}.png)" in text
    assert "<!-- planner-bench-smoke:begin -->" in text and (figs / "table3-smoke.png").exists()
    t1 = list(csv.DictReader((figs / "table1-smoke.csv").open()))
    assert len(t1) == 2 * 2 * 4  # rows x seeds x methods (OP-3 is not a Table I row)
    assert all(r["success"] == "True" for r in t1 if r["method"] == "DTS")
    t2 = list(csv.DictReader((figs / "table2-smoke.csv").open()))
    assert len(t2) == 3 * 2 * 4
    assert {r["method"] for r in t2} == {"MIQP", "IPOPT", "SLSQP", "planar"}
    assert all(r["success"] == "True" for r in t2 if r["method"] == "planar")
    # the paper's figures stand beside ours
    assert "[0.84 ± 0.93 / 48.2 ± 49.0 / 100 %]" in text  # Table I, OP-6, MBTS-0
    assert "[0.01 ± 0.00 / 100 %]" in text  # Table II, OP-3, SLSQP
    # the sections and figures can be rebuilt from the CSVs without running anything again
    (figs / "table1-smoke.png").unlink()
    again = _run(
        "dlgp-bench",
        "--table",
        "1",
        "--report-only",
        "--tag",
        "smoke",
        "--out",
        str(md),
        "--figures",
        str(figs),
    )
    assert again.returncode == 0, again.stderr[-3000:]
    assert (figs / "table1-smoke.png").exists() and "seed" not in again.stderr  # no progress: nothing ran
    rebuilt = md.read_text()
    assert rebuilt.count("<!-- baselines-table1-smoke:begin -->") == 1
    # The rebuilt section still names the run that measured it, and says it was rebuilt.
    section = rebuilt.split("<!-- baselines-table1-smoke:begin -->", 1)[1].split(
        "<!-- baselines-table1-smoke:end -->"
    )[0]
    assert "Measured with `dlgp-bench --table all --seeds 2" in section
    assert "(section rebuilt with `dlgp-bench " in section and "--report-only" in section
    assert "[0.84 ± 0.93 / 48.2 ± 49.0 / 100 %]" in rebuilt


def test_bench_rejects_unknown_table_rows_and_methods(tmp_path: Path) -> None:
    out = str(tmp_path / "b.md")
    for bad in (
        ["--table", "4"],
        ["--rows", "OP-7"],
        ["--table", "1", "--methods", "MBTS-9"],
        ["--tag", "a/b"],
    ):
        r = _run("dlgp-bench", *bad, "--out", out)
        assert r.returncode == 2, bad
    assert not Path(out).exists()
