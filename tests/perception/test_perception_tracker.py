"""Tracking: jumps from one bad detection rejected, teleports confirmed, reappearance and stacks."""

from __future__ import annotations

import math

from dlgp_perception.fusion import FlatPose
from dlgp_perception.stacking import TABLE, StackedBlock, snap_to_support, support_candidates
from dlgp_perception.tracker import Measurement, TrackedBlock, Tracker

HOME = FlatPose(0.5, 0.1, 0.025, 0.3)


def _tracker() -> Tracker:
    return Tracker(
        [
            TrackedBlock("A", 0, 0.05, 0.05, HOME, TABLE, None, False),
            TrackedBlock("B", 1, 0.05, 0.04, FlatPose(0.3, -0.2, 0.02, 0.0), TABLE, None, False),
        ]
    )


def _seen(pose: FlatPose, strong: bool = True) -> dict[str, Measurement]:
    return {"A": Measurement(pose, TABLE, 0.1, strong)}


def test_a_single_bad_detection_does_not_move_a_block() -> None:
    tr = _tracker()
    for k in range(5):
        tr.update(k / 30, _seen(HOME))
    tr.update(5 / 30, _seen(FlatPose(0.62, 0.1, 0.025, 0.3)))  # one wrong frame, 12 cm away
    assert tr.block("A").pose.x == 0.5 and not tr.block("A").seen and tr.rejected == 1
    tr.update(6 / 30, _seen(HOME))
    a = tr.block("A")
    assert a.pose.x == 0.5 and a.seen and a.last_seen == 6 / 30


def test_a_teleported_block_is_followed_on_the_second_frame() -> None:
    tr = _tracker()
    for k in range(5):
        tr.update(k / 30, _seen(HOME))
    there = FlatPose(0.7, -0.3, 0.025, 1.0)
    tr.update(5 / 30, _seen(there))
    tr.update(6 / 30, _seen(there))
    a = tr.block("A")
    assert (a.pose.x, a.pose.y, a.pose.yaw) == (0.7, -0.3, 1.0) and a.last_seen == 6 / 30


def test_a_block_reappearing_elsewhere_is_updated_at_once() -> None:
    tr = _tracker()
    tr.update(0.0, _seen(HOME))
    for k in range(1, 10):  # under the gripper: not seen, keeps its pose and time last seen
        tr.update(k / 30, {})
        assert tr.block("A").pose == HOME and tr.block("A").last_seen == 0.0
    there = FlatPose(0.2, 0.4, 0.025, -1.0)
    tr.update(10 / 30, _seen(there))
    assert tr.block("A").pose == there and tr.block("A").last_seen == 10 / 30


def test_first_sight_replaces_the_problem_files_pose() -> None:
    tr = _tracker()
    assert tr.block("A").last_seen is None
    tr.update(0.5, _seen(FlatPose(0.52, 0.12, 0.025, 0.3)))
    assert tr.block("A").pose.x == 0.52 and tr.block("A").last_seen == 0.5
    assert tr.block("B").last_seen is None and tr.block("B").pose.x == 0.3


def test_a_side_marker_only_measurement_needs_confirmation() -> None:
    tr = _tracker()
    tr.update(0.0, _seen(HOME))
    tr.update(1 / 30, {})
    far = FlatPose(0.5, 0.2, 0.025, 0.3)
    tr.update(2 / 30, _seen(far, strong=False))
    assert tr.block("A").pose == HOME
    tr.update(3 / 30, _seen(far, strong=False))
    assert tr.block("A").pose == far


def test_stack_inference_snaps_to_the_block_below() -> None:
    below = {
        "C": StackedBlock(0.45, -0.25, 0.025, 0.05),  # top at 0.05
        "B": StackedBlock(0.45, -0.25, 0.075, 0.05),  # on C, top at 0.10
        "far": StackedBlock(0.9, 0.0, 0.06, 0.12),
    }
    cands = support_candidates(0.452, -0.249, 0.05, below)
    assert {c.name for c in cands} == {TABLE, "C", "B"}
    snap = snap_to_support(0.118, 0.04, cands, tolerance=0.02)  # free height 2 mm off B's top + h/2
    assert snap is not None and snap[0].name == "B" and math.isclose(snap[1], 0.12)
    assert snap_to_support(0.25, 0.04, cands, tolerance=0.02) is None  # in the air (held)
    table = snap_to_support(0.013, 0.04, support_candidates(0.1, 0.1, 0.05, below), tolerance=0.02)
    assert table is not None and table[0].name == TABLE and math.isclose(table[1], 0.02)
