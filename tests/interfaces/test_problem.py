"""Problem files: loading, and clear errors for bad input."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from dlgp_interfaces.documents import DocumentError
from dlgp_interfaces.problem import HoldingGoal, TowerGoal, load_problem, parse_problem
from dlgp_planner.state import WorldState


def test_fig3_loads(fig3_path: Path) -> None:
    p = load_problem(fig3_path)
    assert isinstance(p.goal, TowerGoal) and p.goal.order == ("C", "B", "A")
    s = WorldState.initial(p)
    assert s.support["B"] == "C" and s.column("C") == ["C", "B"]
    assert s.column_height("C") == pytest.approx(0.10)
    assert list(s.xy("B")) == list(s.xy("C"))


def test_round_trip(fig3_path: Path) -> None:
    p = load_problem(fig3_path)
    assert parse_problem(p.to_dict()) == p


@pytest.mark.parametrize(
    ("mutate", "field", "reason"),
    [
        (lambda d: d.pop("reach"), "", "reach"),
        (lambda d: d["blocks"][1].update({"on": "Z"}), "blocks[1].on", "unknown block"),
        (lambda d: d["blocks"][0].update({"marker_id": 1}), "blocks[1].marker_id", "duplicate"),
        (lambda d: d["blocks"][0].update({"size": 0.06}), "blocks[1].size", "same size"),
        (lambda d: d["blocks"][0].update({"height": -1}), "blocks[0].height", ""),
        (lambda d: d["goal"]["tower"].update({"order": ["C", "X"]}), "goal.tower.order[1]", "unknown block"),
        (lambda d: d["reach"].update({"r_min": 0.9}), "reach", "below"),
        (lambda d: d["blocks"][2].update({"on": "B"}), "blocks[2]", ""),
        (lambda d: d.update({"family": "op"}), "goal", "holding"),
        (lambda d: d.update({"format": "dlgp-problem/2"}), "format", ""),
    ],
)
def test_bad_problem_names_field(fig3_doc: dict[str, Any], mutate: Any, field: str, reason: str) -> None:
    mutate(fig3_doc)
    with pytest.raises(DocumentError) as info:
        parse_problem(fig3_doc)
    assert info.value.field.startswith(field)
    assert reason in str(info.value)


def test_malformed_json(tmp_path: Path) -> None:
    f = tmp_path / "bad.json"
    f.write_text("{ not json")
    with pytest.raises(DocumentError, match="malformed JSON"):
        load_problem(f)


def test_holding_goal(fig3_doc: dict[str, Any]) -> None:
    fig3_doc["family"] = "op"
    fig3_doc["goal"] = {"holding": "A"}
    assert parse_problem(fig3_doc).goal == HoldingGoal("A")
    json.dumps(fig3_doc)
