"""The command-line tools end to end: exit statuses, files written atomically, pictures."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

BIN = Path(sys.executable).parent


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(BIN / args[0]), *args[1:]], capture_output=True, text=True, timeout=300)


def test_gen_plan_validate(tmp_path: Path) -> None:
    prob, plan, png = tmp_path / "p.json", tmp_path / "plan.json", tmp_path / "plan.png"
    assert _run("dlgp-gen", "tower_tool", "4", "--seed", "1", "-o", str(prob)).returncode == 0
    r = _run("dlgp-plan", str(prob), "-o", str(plan), "--full-opt", "--plot", str(png))
    assert r.returncode == 0, r.stderr
    doc = json.loads(plan.read_text())
    assert doc["format"] == "dlgp-plan/1" and doc["status"] == "solved"
    assert doc["full_optimization"]["status"] in ("optimal", "time_limit", "kept_dts")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    v = _run("dlgp-validate", str(prob), str(plan))
    assert v.returncode == 0 and v.stdout.startswith("valid")
    doc["actions"] = doc["actions"][1:]
    doc["makespan"] -= 1
    plan.write_text(json.dumps(doc))
    assert _run("dlgp-validate", str(prob), str(plan)).returncode == 1


def test_bad_problem_exits_2_and_writes_nothing(tmp_path: Path, fig3_doc: dict) -> None:  # type: ignore[type-arg]
    fig3_doc["blocks"][1]["on"] = "Z"
    prob, plan = tmp_path / "p.json", tmp_path / "plan.json"
    prob.write_text(json.dumps(fig3_doc))
    r = _run("dlgp-plan", str(prob), "-o", str(plan))
    assert r.returncode == 2
    assert "blocks[1].on" in r.stderr and "unknown block" in r.stderr
    assert not plan.exists()


def test_infeasible_exits_1(tmp_path: Path, fig3_doc: dict) -> None:  # type: ignore[type-arg]
    fig3_doc["goal"]["tower"]["base"] = [0.8, 0.4]
    prob, plan = tmp_path / "p.json", tmp_path / "plan.json"
    prob.write_text(json.dumps(fig3_doc))
    r = _run("dlgp-plan", str(prob), "-o", str(plan))
    assert r.returncode == 1
    doc = json.loads(plan.read_text())
    assert doc["status"] == "infeasible" and doc["actions"] == []
    assert _run("dlgp-validate", str(prob), str(plan)).returncode == 0
