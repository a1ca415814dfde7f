"""Marked sections of shared Markdown files: each benchmark rewrites only its own."""

from __future__ import annotations

import csv
import shlex
import subprocess
import sys
from pathlib import Path

from dlgp_bench.report import OUTSIDE, recorded_command, replace_marked_section


def test_replace_marked_section_keeps_the_rest(tmp_path: Path) -> None:
    f = tmp_path / "bench.md"
    replace_marked_section(f, "<!-- a:begin -->", "<!-- a:end -->", "A1")
    replace_marked_section(f, "<!-- b:begin -->", "<!-- b:end -->", "B1")
    replace_marked_section(f, "<!-- a:begin -->", "<!-- a:end -->", "A2\n")
    text = f.read_text()
    assert text.startswith("# Benchmarks")
    assert "A2" in text and "A1" not in text and "B1" in text
    assert text.index("<!-- a:begin -->") < text.index("<!-- b:begin -->")
    assert list(tmp_path.iterdir()) == [f]  # no temporary file left behind


def test_recorded_command_makes_absolute_paths_relative_to_where_it_ran(tmp_path: Path) -> None:
    run_in = tmp_path / "checkout"
    argv = [
        "--table",
        "1",
        "--out",
        str(run_in / "docs" / "benchmarks.md"),
        f"--figures={run_in / 'docs' / 'benchmarks'}",
        "--csv",
        "docs/benchmarks/planner.csv",
        str(run_in),
    ]
    assert recorded_command("dlgp-bench", argv, cwd=run_in) == (
        "dlgp-bench --table 1 --out docs/benchmarks.md --figures=docs/benchmarks "
        "--csv docs/benchmarks/planner.csv ."
    )


def test_recorded_command_names_a_directory_elsewhere_by_a_placeholder(tmp_path: Path) -> None:
    elsewhere = tmp_path / "t1-cont"
    argv = ["--out", str(elsewhere / "benchmarks.md"), "--figures", str(elsewhere / "my figs")]
    line = recorded_command("dlgp-bench", argv, cwd=tmp_path / "checkout")
    assert line == f"dlgp-bench --out {OUTSIDE}/benchmarks.md --figures {OUTSIDE}/'my figs'"
    assert str(tmp_path) not in line
    # the placeholder stays expandable: the line splits into the words that were recorded
    assert shlex.split(line) == [
        "dlgp-bench",
        "--out",
        "$SCRATCH/benchmarks.md",
        "--figures",
        "$SCRATCH/my figs",
    ]


def test_recorded_command_quotes_and_keeps_relative_arguments(tmp_path: Path) -> None:
    argv = ["--rows", "OP-6,Tower-4", "--tag", "a b", "../elsewhere/x.md", "--rtf", "1", "0.5"]
    line = recorded_command("dlgp-x", argv, cwd=tmp_path)
    assert line == "dlgp-x --rows OP-6,Tower-4 --tag 'a b' ../elsewhere/x.md --rtf 1 0.5"
    assert shlex.split(line)[1:] == argv


def test_dlgp_bench_records_no_absolute_path(tmp_path: Path) -> None:
    """The command that a table's CSV and its section record, with absolute paths on the command line."""
    (tmp_path / "out").mkdir()
    out, figures = tmp_path / "out" / "benchmarks.md", tmp_path / "out" / "benchmarks"
    result = subprocess.run(
        [
            str(Path(sys.executable).parent / "dlgp-bench"),
            *("--table", "1", "--rows", "OP-6", "--seeds", "1", "--methods", "DTS"),
            *("--out", str(out), "--figures", str(figures)),
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp_path / "out",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    commands = {row["command"] for row in csv.DictReader((figures / "table1.csv").open())}
    assert commands == {
        "dlgp-bench --table 1 --rows OP-6 --seeds 1 --methods DTS --out benchmarks.md --figures benchmarks"
    }
    section = out.read_text()
    assert (
        "Measured with `dlgp-bench --table 1 --rows OP-6 --seeds 1 --methods DTS --out benchmarks.md"
        in section
    )
    assert str(tmp_path) not in section
