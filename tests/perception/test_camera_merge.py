"""camera_merge: per object the camera that measured it last, the main camera within the grace."""

from __future__ import annotations

from dlgp_perception.camera_merge import SIDE_GRACE_S, freshest, side_config, stacked_beliefs
from dlgp_perception.estimator import EstimatorConfig
from dlgp_perception.fusion import FlatPose
from dlgp_perception.tracker import TrackedBlock


def _track(name: str, x: float, last_seen: float | None) -> TrackedBlock:
    return TrackedBlock(name, 0, 0.05, 0.04, FlatPose(x, 0.0, 0.02, 0.0), "table", last_seen, True)


def test_the_later_measurement_wins_and_within_the_grace_the_main_camera() -> None:
    g = SIDE_GRACE_S
    assert 1.0 / 30.0 < g < 0.1  # more than one frame, less than a planner cycle
    main = [_track("A", 0.1, 2.0), _track("B", 0.2, 1.0), _track("C", 0.3, 2.0), _track("D", 0.4, None)]
    side = [
        _track("A", 0.11, 1.5),
        _track("B", 0.21, 1.0 + 1.01 * g),
        _track("C", 0.31, 2.0 + 0.99 * g),
        _track("D", 0.41, 0.5),
    ]
    merged = freshest(main, side)
    assert [t.name for t in merged] == ["A", "B", "C", "D"]  # the main camera's order
    assert [t.pose.x for t in merged] == [0.1, 0.21, 0.3, 0.41]
    assert [t.pose.x for t in freshest(main, side, grace=0.0)] == [0.1, 0.21, 0.31, 0.41]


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
