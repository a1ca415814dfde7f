"""``dlgp-rules-cost`` on two small rows: both rules timed per draw, the stage shares from a profile,
and the report written into its marked section of a Markdown file."""

from __future__ import annotations

from pathlib import Path

import pytest
from dlgp_bench.planner import rules_cost


def test_the_report_times_both_rules_and_splits_the_pandas_time(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setattr(rules_cost, "ROWS", (("op", 6, 2, False), ("tower_tool", 4, 1, True)))
    out = tmp_path / "doc.md"
    out.write_text("# doc\n\nkept\n")
    assert rules_cost.main(["--out", str(out)]) == 0
    text = out.read_text()
    assert text.startswith("# doc\n\nkept\n") and rules_cost.BEGIN in text and rules_cost.END in text
    assert "| OP-6 | 2 |" in text and "| adv Tower-Tool-4 | 1 |" in text
    assert "| all | 3 |" in text
    shares = [line for line in text.splitlines() if line.startswith("| planar solver |")]
    assert len(shares) == 1 and shares[0].endswith(" % |")
    assert str(tmp_path) not in text  # the recorded command names no machine path


def test_stage_shares_are_fractions_of_the_profiled_search() -> None:
    draws, _ = rules_cost.draws()
    shares, total = rules_cost.stage_shares(draws[:1])
    assert total > 0.0
    assert set(shares) == set(rules_cost.STAGES)
    assert all(0.0 <= s <= 1.0 for s in shares.values())
    assert shares["planar solver"] > 0.0
