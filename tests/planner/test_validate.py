"""The validator rejects plans that break the spec's rules and checks the reported metrics."""

from __future__ import annotations

from pathlib import Path

from dlgp_interfaces.actions import Action, BlockTarget, HolderTarget, TableTarget
from dlgp_interfaces.problem import load_problem
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.validate import validate_plan


def test_rejects_rule_breaking_plans(fig3_path: Path) -> None:
    p = load_problem(fig3_path)
    cases = {
        "not_clear": [Action("move", "C", TableTarget((0.6, 0.0, 0.0)))],
        "target_yaw": [Action("move", "B", TableTarget((0.5, -0.4, 0.5)))],
        "target_in_keepout": [Action("move", "B", TableTarget((0.46, 0.22, 0.0)))],
        "target_in_base_keepout": [Action("move", "B", TableTarget((0.62, 0.02, 0.0)))],
        "target_unreachable": [Action("move", "B", TableTarget((0.8, 0.4, 0.0)))],
        "holder_is_for_the_tool": [Action("move", "B", HolderTarget())],
        "not_holding_tool": [Action("pull", "A", TableTarget((0.4, 0.22, 0.0)))],
        "not_held": [Action("place", "A", BlockTarget("B"))],
        "goal": [],
    }
    for kind, actions in cases.items():
        report = validate_plan(p, actions)
        assert not report.ok
        assert any(kind in e for e in report.errors), (kind, report.errors)


def test_checks_reported_metrics(fig3_path: Path) -> None:
    p = load_problem(fig3_path)
    r = dynamic_tree_search(p)
    doc = r.to_dict(p.name)
    assert validate_plan(p, r.actions, doc).ok
    doc["ee_displacement"] += 0.01
    assert any("ee_displacement" in e for e in validate_plan(p, r.actions, doc).errors)
    doc = r.to_dict(p.name)
    doc["makespan"] = 3
    assert any("makespan" in e for e in validate_plan(p, r.actions, doc).errors)
