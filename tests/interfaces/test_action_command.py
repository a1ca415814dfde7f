"""dlgp-action/1 and dlgp-action-status/1: building, parsing, rejecting."""

from __future__ import annotations

import json
import math

import pytest
from dlgp_interfaces.action_command import make_action_command, object_targets, parse_action_command
from dlgp_interfaces.action_status import status_document
from dlgp_interfaces.actions import Action, BlockTarget, HolderTarget, TableTarget
from dlgp_interfaces.documents import DocumentError, check_schema
from dlgp_interfaces.problem import resolve_problem

PROBLEM = resolve_problem("fig3")


def text(action_: Action, **changes: object) -> str:
    doc = make_action_command("p", 3, 1.5, action_, PROBLEM).to_dict()
    doc.update(changes)
    return json.dumps(doc)


@pytest.mark.parametrize(
    "action",
    [
        Action("move", "A", TableTarget((0.55, 0.1, 0.2))),
        Action("move", "A", BlockTarget("B")),
        Action("pick", "A"),
        Action("place", "A", BlockTarget("B")),
        Action("pull", "A", TableTarget((0.5, 0.2, 0.0))),
    ],
)
def test_documents_round_trip_and_validate(action: Action) -> None:
    command = parse_action_command(text(action))
    assert command.action == action
    assert (command.plan_id, command.seq, command.stamp, command.problem) == ("p", 3, 1.5, "fig3")
    assert command.targets == object_targets(action, PROBLEM)
    check_schema(command.to_dict(), "action")


def test_targets_are_object_centric() -> None:
    move = object_targets(Action("move", "A", BlockTarget("B")), PROBLEM)
    grasp, goal = move
    assert (grasp.role, grasp.frame, grasp.position) == ("grasp", "A", (0.0, 0.0, 0.0))
    assert (goal.role, goal.frame, goal.position) == ("goal", "B", (0.0, 0.0, 0.05))  # centred on B
    table = object_targets(Action("place", "A", TableTarget((0.5, 0.1, 0.3))), PROBLEM)
    assert table[0].frame == "world" and table[0].position == (0.5, 0.1, 0.025) and table[0].yaw == 0.3
    holder = object_targets(Action("place", "hook", HolderTarget()), PROBLEM)
    assert holder[0].frame == "holder"


@pytest.mark.parametrize(
    ("document", "fragment"),
    [
        ("{not json", "malformed JSON"),
        (text(Action("pick", "A"), format="dlgp-action/2"), "format"),
        (text(Action("pick", "A"), seq=-1), "seq"),
        (text(Action("pick", "A"), action={"kind": "pick", "object": "A", "to": {"on": "B"}}), "action"),
        (text(Action("pick", "A"), targets=[]), "grasp"),
        (
            text(
                Action("pick", "A"),
                targets=[{"role": "grasp", "object": "B", "frame": "B", "position": [0, 0, 0], "yaw": 0}],
            ),
            "targets[0].object",
        ),
        (
            text(Action("pick", "A")).replace('"yaw": 0.0', '"yaw": NaN'),
            "finite",
        ),
        (  # finite but absurd: made the controller's torques overflow before it was refused
            text(
                Action("pick", "A"),
                targets=[{"role": "grasp", "object": "A", "frame": "A", "position": [1e308, 0, 0], "yaw": 0}],
            ),
            "targets[0]: position [1e+308, 0.0, 0.0] is beyond 10 m",
        ),
        (
            text(
                Action("pick", "A"),
                targets=[{"role": "grasp", "object": "A", "frame": "A", "position": [0, 0, 0], "yaw": 1e9}],
            ),
            "yaw 1e+09 is beyond 100 rad",
        ),
        (
            text(Action("move", "A", TableTarget((0.5, 11.0, 0.0)))),
            "action.to.pose: position [0.5, 11.0] is beyond",
        ),
    ],
)
def test_malformed_documents_are_rejected_with_a_reason(document: str, fragment: str) -> None:
    with pytest.raises(DocumentError) as error:
        parse_action_command(document)
    assert fragment in str(error.value)


def test_the_same_task_renumbered_is_still_the_same_task() -> None:
    a = make_action_command("p", 0, 0.0, Action("pick", "A"), PROBLEM)
    b = make_action_command("q", 5, 9.0, Action("pick", "A"), PROBLEM)
    c = make_action_command("p", 0, 0.0, Action("pick", "B"), PROBLEM)
    assert a.same_task(b) and not a.same_task(c)


def test_status_documents_follow_their_schema() -> None:
    command = make_action_command("p", 1, 0.0, Action("move", "A", BlockTarget("B")), PROBLEM)
    doc = status_document(2.5, "executing", "transit", command, "A", 0.0494, ee=(0.4, 0.0, 0.3))
    assert doc["action"] == {"plan_id": "p", "seq": 1, "kind": "move", "object": "A", "to": {"on": "B"}}
    assert doc["hand"] == {"holds": "A", "finger_width": 0.0494}
    with pytest.raises(DocumentError):
        status_document(2.5, "failed", "hold", command, None, 0.08)  # failed needs a reason
    doc = status_document(0.0, "paused", None, None, None, -1e-5, reason="no block poses received yet")
    assert doc["hand"]["finger_width"] == 0.0 and not math.isnan(doc["stamp"])
