"""dlgp-planner-cycle-bench on a small row: both measurements run, the episode reaches the goal with
one plan, and the table reports them."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
from dlgp_bench.planner.cycle_bench import bench, main, table


def test_a_small_row_is_measured_and_reaches_the_goal_with_one_plan() -> None:
    (result,) = bench(["tower-4"], seeds=2, clock=time.process_time)
    assert result.seeds and result.reached == len(result.seeds)
    assert result.plans == [1] * len(result.seeds)  # one plan_id per episode: no flip-flop under 3 mm noise
    assert len(result.loop_ms) > 10 * len(result.seeds) and min(result.loop_ms) >= 0.0
    assert result.replan_ms and max(result.replan_ms) < 5000.0
    text = table([result], "cpu")
    assert text.splitlines()[2].startswith(f"| tower-4 | {len(result.seeds)} (")


def test_the_command_line_writes_the_table_and_the_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "cycles.json"
    assert main(["--rows", "tower-2", "--seeds", "1", "--clock", "cpu", "--json", str(out)]) == 0
    assert "| tower-2 | 1 (" in capsys.readouterr().out
    (row,) = json.loads(out.read_text())
    assert row["row"] == "tower-2" and row["loop_ms"]
    with pytest.raises(SystemExit):
        main(["--seeds", "0"])
