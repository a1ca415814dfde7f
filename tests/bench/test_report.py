"""Marked sections of shared Markdown files: each benchmark rewrites only its own."""

from __future__ import annotations

from pathlib import Path

from dlgp_bench.report import replace_marked_section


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
