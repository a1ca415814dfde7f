"""The planner's world state: the yaw by the rules and the yaw a stacked block is seated at."""

from __future__ import annotations

import math
from typing import Any

import pytest
from dlgp_interfaces.actions import Action, BlockTarget, TableTarget
from dlgp_interfaces.problem import parse_problem
from dlgp_interfaces.transforms import wrap_angle
from dlgp_planner.state import WorldState
from support.problems import problem_document


def _two_blocks() -> dict[str, Any]:
    blocks = [
        {"name": "A", "height": 0.05, "pose": [0.5, 0.2, 0.5]},
        {"name": "B", "height": 0.05, "pose": [0.5, -0.2, -0.4]},
    ]
    return problem_document("two", "tower", blocks, {"tower": {"base": [0.5, 0.2], "order": ["A", "B"]}})


def test_a_stacked_block_is_seated_square_with_its_column_and_keeps_its_own_yaw() -> None:
    state = WorldState.initial(parse_problem(_two_blocks()))
    base, top = "A", "B"
    assert state.seated_yaw(top) == pytest.approx(-0.4)  # on the table: its own
    stacked = state.apply(Action("move", top, BlockTarget(base)))
    assert stacked.yaw(top) == pytest.approx(-0.4)  # by the rules it keeps its yaw
    seated = stacked.seated_yaw(top)
    k = (seated - 0.5) / (math.pi / 2.0)
    assert k == pytest.approx(round(k), abs=1e-9)  # square with the column's base
    assert abs(wrap_angle(seated - -0.4)) <= math.pi / 4.0 + 1e-9  # the quarter turn nearest its own
    back = stacked.apply(Action("move", top, TableTarget((0.5, -0.3, -0.4))))
    assert back.seated_yaw(top) == pytest.approx(-0.4)  # put down at its own yaw again


def test_a_pulled_block_turns_square_with_the_pull_and_its_column_follows() -> None:
    doc = _two_blocks()
    doc["blocks"][1]["pose"] = [0.62, 0.49, -0.042]  # H of Tower-Tool-8 seed 5, 36 deg off its pull
    state = WorldState.initial(parse_problem(doc))
    to = (0.431, 0.341, -0.042)
    pulled = state.apply(Action("pull", "B", TableTarget(to)))
    assert pulled.yaw("B") == pytest.approx(-0.042)  # the rules' yaw is kept
    heading = math.atan2(0.341 - 0.49, 0.431 - 0.62)
    k = (pulled.seated_yaw("B") - heading) / (math.pi / 2.0)
    assert k == pytest.approx(round(k), abs=1e-9)
    assert pulled.seated_yaw("B") == pytest.approx(0.668, abs=0.01)  # as MuJoCo turned it
    on_it = pulled.apply(Action("move", "A", BlockTarget("B")))
    k = (on_it.seated_yaw("A") - pulled.seated_yaw("B")) / (math.pi / 2.0)
    assert k == pytest.approx(round(k), abs=1e-9)  # seated square with the turned base
    put_down = pulled.apply(Action("move", "B", TableTarget((0.5, -0.2, -0.042))))
    assert put_down.seated_yaw("B") == pytest.approx(-0.042)  # put down at its own yaw again
