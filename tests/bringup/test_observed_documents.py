"""The launcher's checks of the documents it reads off the graph (``dlgp_bringup.observed_documents``):
hostile or malformed documents on /dlgp/action_status, /dlgp/action and /dlgp/plan are counted as
rejected, never as actions, plans or re-plans, and never stop the run."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from dlgp_bringup.launcher import _Tracker
from dlgp_bringup.observed_documents import MAX_REASON, observed_document
from dlgp_bringup.run_report import RunReport
from dlgp_interfaces.action_command import make_action_command
from dlgp_interfaces.action_status import State, status_document
from dlgp_interfaces.actions import Action
from dlgp_interfaces.plan import PlanResult
from dlgp_interfaces.problem import load_problem

STATUS, ACTION, PLAN = "/dlgp/action_status", "/dlgp/action", "/dlgp/plan"


def good_documents(fig3_path: Path) -> dict[str, dict[str, Any]]:
    problem = load_problem(fig3_path)
    command = make_action_command("p-1", 0, 1.5, Action("pick", "A"), problem)
    plan = PlanResult("solved", [Action("pick", "A")], "dts", 0.01, 2).to_dict(problem.name)
    plan.update(plan_id="p-1", seq=0, stamp=1.5, poses={"stale": [], "unseen": [], "shadowed": []})
    return {
        STATUS: status_document(2.0, State.DONE, "hold", command, "A", 0.05),
        ACTION: command.to_dict(),
        PLAN: plan,
    }


HOSTILE: list[tuple[str, str]] = [
    (STATUS, "not json"),
    (STATUS, "[1, 2, 3]"),
    (STATUS, "[" * 100_000 + "]" * 100_000),
    (STATUS, json.dumps({"format": "dlgp-action-status/1", "hand": "x", "action": "y"})),
    (ACTION, json.dumps({"format": "dlgp-action/1", "plan_id": 7, "seq": "0", "stamp": 0.0})),
    (
        ACTION,
        '{"format": "dlgp-action/1", "plan_id": "p", "seq": 0, "stamp": NaN, "action": {}, "targets": []}',
    ),
    (PLAN, json.dumps({"format": "dlgp-plan/1", "status": "bogus"})),
    (PLAN, "x" * 1_000_000),
    (PLAN, "null"),
]


@pytest.mark.parametrize(("topic", "text"), HOSTILE, ids=range(len(HOSTILE)))
def test_a_hostile_document_is_rejected_and_counted_not_tracked(topic: str, text: str) -> None:
    tracker = _Tracker(problem="fig3")
    assert tracker.on_document(topic, text, 3.0) is None
    assert (tracker.done, tracker.failed, tracker.plan_ids, tracker.action_changes) == ([], [], [], [])
    assert tracker.freshness.cycles == 0 and tracker.state == "-"
    rejected = tracker.rejected[topic]
    assert rejected.count == 1 and 0 < len(rejected.first) <= MAX_REASON


def test_a_non_finite_or_absurd_stamp_is_refused_even_where_the_schema_takes_any_number(
    fig3_path: Path,
) -> None:
    for topic, doc in good_documents(fig3_path).items():
        text = json.dumps({**doc, "stamp": float("inf")})  # json.dumps writes Infinity, json.loads reads it
        with pytest.raises(ValueError, match="stamp: must be finite"):
            observed_document(topic, text)
        # 1e300 s would overflow the bag's integer nanoseconds; a schema may refuse -1 first
        for stamp in (1e300, -1.0):
            with pytest.raises(ValueError, match="stamp"):
                observed_document(topic, json.dumps({**doc, "stamp": stamp}))


def test_the_nodes_own_documents_are_accepted_and_tracked(fig3_path: Path) -> None:
    tracker = _Tracker(problem="fig3")
    docs = good_documents(fig3_path)
    for topic in (ACTION, PLAN, STATUS):
        assert tracker.on_document(topic, json.dumps(docs[topic]), 2.0) is not None
    assert tracker.rejected == {}
    assert tracker.plan_ids == ["p-1"] and tracker.freshness.cycles == 1
    assert [(a["kind"], a["object"]) for a in tracker.done] == [("pick", "A")] and tracker.holds == "A"


def test_rejections_keep_the_first_reason_and_reach_the_report(tmp_path: Path, fig3_path: Path) -> None:
    tracker = _Tracker(problem="fig3")
    good = json.dumps(good_documents(fig3_path)[STATUS])
    for text in ("{", good, json.dumps({"format": "dlgp-action-status/1"}), good):
        tracker.on_document(STATUS, text, 1.0)
    assert tracker.rejected[STATUS].count == 2 and "malformed JSON" in tracker.rejected[STATUS].first
    assert len(tracker.done) == 1  # the good status, once
    rejected = {t: r.to_dict() for t, r in tracker.rejected.items()}
    report = RunReport(
        "fig3", "goal reached", True, 1.0, 2.0, {}, [], [], [], [], [], [], rejected_documents=rejected
    )
    json_path, md_path = report.write(tmp_path)
    assert json.loads(json_path.read_text())["rejected_documents"][STATUS]["count"] == 2
    assert (
        "documents rejected: `/dlgp/action_status` 2 (first: <document>: malformed JSON"
        in md_path.read_text()
    )
