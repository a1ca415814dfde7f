"""The planner's world state: the yaw by the rules and the yaw a stacked block is seated at."""

from __future__ import annotations

import math
from typing import Any

import pytest
from dlgp_interfaces.actions import Action, BlockTarget, TableTarget
from dlgp_interfaces.problem import parse_problem
from dlgp_interfaces.transforms import wrap_angle
from dlgp_planner.state import WorldState


def _two_blocks() -> dict[str, Any]:
    blocks = [
        {"name": "A", "marker_id": 0, "size": 0.05, "height": 0.05, "pose": [0.5, 0.2, 0.5]},
        {"name": "B", "marker_id": 1, "size": 0.05, "height": 0.05, "pose": [0.5, -0.2, -0.4]},
    ]
    return {
        "format": "dlgp-problem/1",
        "name": "two",
        "family": "tower",
        "workspace": {"x": [0.15, 0.85], "y": [-0.6, 0.6]},
        "reach": {"r_min": 0.25, "r_max": 0.75},
        "clearance": 0.02,
        "ee_home": [0.4, 0.0],
        "blocks": blocks,
        "goal": {"tower": {"base": [0.5, 0.2], "order": ["A", "B"]}},
    }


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
