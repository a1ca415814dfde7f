"""camera_merge: the main camera's poses, confirmed by the side camera's later ones or corrected by them."""

from __future__ import annotations

import math

from dlgp_perception.camera_merge import (
    SIDE_AGREE_M,
    SIDE_GRACE_S,
    freshest,
    side_config,
    stacked_beliefs,
)
from dlgp_perception.estimator import EstimatorConfig
from dlgp_perception.fusion import FlatPose
from dlgp_perception.tracker import TrackedBlock


def _track(name: str, x: float, last_seen: float | None, yaw: float = 0.0) -> TrackedBlock:
    return TrackedBlock(name, 0, 0.05, 0.04, FlatPose(x, 0.0, 0.02, yaw), "table", last_seen, True)


def test_a_later_side_measurement_confirms_the_main_pose_or_corrects_it() -> None:
    g, d = SIDE_GRACE_S, SIDE_AGREE_M
    assert 1.0 / 30.0 < g < 0.1  # more than one frame, less than a planner cycle
    main = [
        _track("A", 0.1, 2.0),  # side older: main's
        _track("B", 0.2, 1.0),  # side later, 5 mm off: main's pose, side's time
        _track("C", 0.3, 2.0),  # side later, but within the grace: main's
        _track("D", 0.4, None),  # never seen by main: side's
        _track("E", 0.5, 1.0),  # side later and moved (more than the agreement distance): side's
        _track("F", 0.6, 1.0),  # side later, in place but turned 30 deg: side's
    ]
    side = [
        _track("A", 0.11, 1.5),
        _track("B", 0.205, 1.0 + 1.01 * g),
        _track("C", 0.31, 2.0 + 0.99 * g),
        _track("D", 0.41, 0.5),
        _track("E", 0.5 + 1.01 * d, 3.0),
        _track("F", 0.6, 3.0, yaw=math.radians(30.0)),
    ]
    merged = freshest(main, side)
    assert [t.name for t in merged] == ["A", "B", "C", "D", "E", "F"]  # the main camera's order
    assert [t.pose.x for t in merged] == [0.1, 0.2, 0.3, 0.41, 0.5 + 1.01 * d, 0.6]
    assert [t.last_seen for t in merged] == [2.0, 1.0 + 1.01 * g, 2.0, 0.5, 3.0, 3.0]
    assert merged[5].pose.yaw == math.radians(30.0)
    assert freshest(main, side, grace=0.0)[2].last_seen == 2.0 + 0.99 * g  # C confirmed without the grace


def test_never_seen_by_either_camera_keeps_the_main_track_and_missing_side_objects_are_main() -> None:
    main = [_track("A", 0.1, None), _track("B", 0.2, 3.0)]
    side = [_track("A", 0.5, None)]
    merged = freshest(main, side)
    assert merged == main
    assert freshest(main, []) == main


def test_beliefs_are_the_boxes_of_the_tracks() -> None:
    beliefs = stacked_beliefs([_track("A", 0.1, 1.0)])
    box = beliefs["A"]
    assert (box.x, box.y, box.z, box.height) == (0.1, 0.0, 0.02, 0.04)


def test_the_side_cameras_settings_need_a_support_and_look_for_it_along_the_rays() -> None:
    base = EstimatorConfig()
    side = side_config(base)
    assert base.free_height and not base.supports_along_ray
    assert not side.free_height and side.supports_along_ray
    assert side.snap_tolerance_m == base.snap_tolerance_m and side.tracker == base.tracker
