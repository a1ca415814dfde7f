"""The way a top-down hand turns to a new yaw (``dlgp_control.hand_turn``): the way joint 7 can go, a
quarter turn at a time, with the numbers of adversarial OP-6 seed 0 (the hand at +83.9 deg, its grasp at
-96.9 deg, joint 7 at -0.65 rad: the shortest way, +179.2 deg, would take joint 7 to -3.78 rad)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_control.hand_turn import MAX_TURN, turn_needed, turn_target, yaw_of
from dlgp_description.panda import ARM_LOWER, ARM_UPPER
from dlgp_interfaces.transforms import wrap_angle


def down(yaw: float) -> np.ndarray:
    """A hand pointing down (z axis to -z world), its x axis at ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])


def test_the_way_round_of_op6_seed0_is_the_one_joint7_can_go() -> None:
    now, target = math.radians(83.9), math.radians(-96.9)
    assert math.degrees(wrap_angle(target - now)) == pytest.approx(179.2)
    turn = turn_needed(now, target, -0.65)
    assert math.degrees(turn) == pytest.approx(-180.8)
    assert ARM_LOWER[6] < -0.65 - turn < ARM_UPPER[6]


def test_the_shortest_way_when_joint7_allows_it() -> None:
    assert turn_needed(0.0, 2.5, 0.785) == pytest.approx(2.5)  # joint 7 to -1.7: fine
    assert turn_needed(0.0, -2.5, 0.785) == pytest.approx(
        -2.5
    )  # joint 7 to 3.3: over, but so is the other way
    assert turn_needed(0.0, -2.5, -0.5) == pytest.approx(-2.5)  # joint 7 to 2.0


def test_a_large_turn_is_commanded_a_quarter_turn_at_a_time_and_keeps_the_hand_down() -> None:
    current, target = down(math.radians(83.9)), down(math.radians(-96.9))
    step = turn_target(current, target, -0.65)
    assert math.degrees(wrap_angle(yaw_of(step) - yaw_of(current))) == pytest.approx(-math.degrees(MAX_TURN))
    assert step[:, 2] == pytest.approx(target[:, 2])
    assert np.allclose(step @ step.T, np.eye(3)) and np.linalg.det(step) == pytest.approx(1.0)


@pytest.mark.parametrize("degrees", [0.0, 30.0, -89.0, 89.0])
def test_a_turn_within_a_quarter_is_the_target_itself(degrees: float) -> None:
    current = down(0.4)
    target = down(0.4 + math.radians(degrees))
    assert turn_target(current, target, 0.785) is target


def test_a_hand_not_pointing_down_is_left_to_the_osc() -> None:
    side = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    target = down(3.0)
    assert turn_target(side, target, 0.785) is target
