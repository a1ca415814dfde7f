"""``dlgp-execute``: a planned problem carried out by the controller in MuJoCo."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

BIN = Path(sys.executable).parent


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(BIN / args[0]), *args[1:]], capture_output=True, text=True, timeout=600)


def test_fig3_plan_is_carried_out_with_a_video(tmp_path: Path, fig3_path: Path) -> None:
    plan, video = tmp_path / "plan.json", tmp_path / "fig3.mp4"
    assert _run("dlgp-plan", str(fig3_path), "-o", str(plan)).returncode == 0
    r = _run("dlgp-execute", str(fig3_path), str(plan), "-o", str(video))
    assert r.returncode == 0, r.stdout + r.stderr
    n = len(json.loads(plan.read_text())["actions"])
    assert r.stderr.count(": done after ") == n and "carried out" in r.stdout
    assert video.stat().st_size > 10_000


def test_bad_inputs_exit_2(tmp_path: Path, fig3_path: Path) -> None:
    plan = tmp_path / "plan.json"
    assert _run("dlgp-plan", str(fig3_path), "-o", str(plan)).returncode == 0
    doc = json.loads(plan.read_text())
    doc["actions"] = doc["actions"][1:]  # no longer feasible from the initial state
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    r = _run("dlgp-execute", str(fig3_path), str(bad))
    assert r.returncode == 2 and "not valid" in r.stderr
    assert _run("dlgp-execute", str(fig3_path), str(tmp_path / "missing.json")).returncode == 2


def test_execute_bench_writes_its_section(tmp_path: Path) -> None:
    md = tmp_path / "b.md"
    md.write_text("# B\n\n<!-- other:begin -->\nkept\n<!-- other:end -->\n")
    runs = tmp_path / "execute.csv"

    def bench(rows: str, *extra: str) -> subprocess.CompletedProcess[str]:
        """The bench on ``rows``, seed 0 only, writing ``md`` and ``runs``."""
        return _run(
            "dlgp-execute-bench", "--rows", rows, "--seeds", "1", "--out", str(md), "--csv", str(runs), *extra
        )

    r = bench("tower-2,adv:tower-2")
    assert r.returncode == 0, r.stderr
    text = md.read_text()
    assert "kept" in text and "<!-- execute-bench:begin -->" in text
    assert "| Tower-2 | 1 | 1 | 0 / 0 / 0 | 1/1 (100 %) |" in text and "Tower-2 seed 0: yes" in r.stderr
    rows = runs.read_text().splitlines()
    assert rows[0].startswith("row,seed,status,") and rows[1].startswith("Tower-2,0,solved,")
    # the adversarial generator's row (its base taken by the block that goes last) comes after it
    assert rows[2].startswith("adv Tower-2,0,solved,") and "| adv Tower-2 | 1 | 1 |" in text
    # the recorded command names no path of this machine: --out was outside the directory it ran in
    assert (
        "Measured with `dlgp-execute-bench --rows tower-2,adv:tower-2 --seeds 1 --out $SCRATCH/b.md --csv $SCRATCH/execute.csv`"
        in text
    )
    assert str(tmp_path) not in text
    # resumed, it keeps both runs and runs nothing again; the CSV is what it was
    before = runs.read_text()
    again = bench("tower-2,adv:tower-2", "--resume")
    assert again.returncode == 0, again.stderr
    assert "resuming: 2 of 2 runs kept" in again.stderr and "seed 0: yes" not in again.stderr
    assert runs.read_text() == before
    # a report of only what the CSV holds lists what it lacks and runs nothing
    only = bench("tower-2,tower-3", "--report-only")
    assert only.returncode == 0, only.stderr
    text = md.read_text()
    assert "| Tower-2 | 1 | 1 |" in text and "| Tower-3 |" not in text
    assert "Not run (no machine time left; counted nowhere above): Tower-3 seeds 0." in text
    assert "Tabulated by `--report-only`" in text
    # the CSV keeps the runs of the rows this report did not ask for (adv Tower-2), as they were
    assert runs.read_text() == before
    # a tagged section stands beside the untagged one; the outside generator's rows are named so
    tagged = bench("out:tower-2", "--report-only", "--tag", "out")
    assert tagged.returncode == 0, tagged.stderr
    text = md.read_text()
    assert "<!-- execute-bench-out:begin -->" in text and "<!-- execute-bench:begin -->" in text
    assert "Not run (no machine time left; counted nowhere above): out Tower-2 seeds 0." in text
    bad = bench("new:tower-2", "--report-only")
    assert bad.returncode == 2 and "expected family-X" in bad.stderr
