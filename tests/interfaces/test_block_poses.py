"""dlgp_interfaces.block_poses: block-pose records <-> visualization_msgs/MarkerArray."""

from __future__ import annotations

import math

import pytest
from dlgp_interfaces.block_poses import (
    TOOL_ID,
    BlockPose,
    MessageError,
    from_marker,
    from_marker_array,
    seconds_to_stamp,
    stamp_to_seconds,
    to_marker,
    to_marker_array,
)
from visualization_msgs.msg import Marker, MarkerArray

POSE = BlockPose(
    "A", 4, (0.5, -0.1, 0.025), (0.0, 0.0, math.sin(0.15), math.cos(0.15)), (0.05, 0.05, 0.05), 12.25
)


def test_round_trip_keeps_every_field() -> None:
    tool = BlockPose(
        "hook", TOOL_ID, (0.3, -0.55, 0.015), (0.0, 0.0, 0.0, 1.0), (0.35, 0.03, 0.03), 3.0, "tool"
    )
    msg = to_marker_array([POSE, tool])
    assert isinstance(msg, MarkerArray) and len(msg.markers) == 2
    marker = msg.markers[0]
    assert (marker.header.frame_id, marker.ns, marker.id, marker.text) == ("world", "block", 4, "A")
    assert marker.type == Marker.CUBE and marker.action == Marker.ADD
    assert (marker.header.stamp.sec, marker.header.stamp.nanosec) == (12, 250_000_000)
    assert msg.markers[1].ns == "tool" and msg.markers[1].id == 1000
    poses, errors = from_marker_array(msg)
    assert errors == [] and poses == [POSE, tool]
    assert poses[0].yaw == pytest.approx(0.3)


@pytest.mark.parametrize(
    ("edit", "reason"),
    [
        (lambda m: setattr(m.header, "frame_id", "map"), "frame"),
        (lambda m: setattr(m, "ns", "other"), "ns"),
        (lambda m: setattr(m, "action", Marker.DELETE), "action"),
        (lambda m: setattr(m, "text", ""), "name"),
        (lambda m: setattr(m.pose.position, "x", math.nan), "finite"),
        (lambda m: setattr(m.scale, "z", 0.0), "scale"),
        (lambda m: setattr(m.pose.orientation, "w", 0.5), "quaternion"),
    ],
)
def test_bad_markers_are_rejected_with_a_reason(edit: object, reason: str) -> None:
    marker = to_marker(POSE)
    edit(marker)  # type: ignore[operator]
    with pytest.raises(MessageError, match=reason):
        from_marker(marker)
    poses, errors = from_marker_array(MarkerArray(markers=[marker, to_marker(POSE)]))
    assert poses == [POSE] and len(errors) == 1 and reason in errors[0]


def test_stamps() -> None:
    assert stamp_to_seconds(seconds_to_stamp(1.000000001)) == pytest.approx(1.000000001, abs=1e-9)
    assert seconds_to_stamp(2.9999999999).nanosec <= 999_999_999
    with pytest.raises(MessageError):
        seconds_to_stamp(-1.0)
