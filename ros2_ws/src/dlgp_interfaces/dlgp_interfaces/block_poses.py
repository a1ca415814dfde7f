"""Block poses as ``visualization_msgs/MarkerArray`` (docs/spec/ros-graph.md) <-> plain Python records.

The one place where the stack's block-pose messages are made and read: ``/dlgp/block_poses``
(perception) and ``/sim/ground_truth`` (simulator). One ``Marker`` per block and per tool:
``header.frame_id = "world"``, ``header.stamp`` = time the object was last seen (s, sim time),
``ns = "block"`` or ``"tool"``, ``id`` = ArUco id (the tool: :data:`TOOL_ID`), ``text`` = name from the
problem file, ``type = CUBE``, ``action = ADD``, ``pose`` = world pose of the object's centre (m,
unit quaternion), ``scale`` = (size, size, height) in m.

Importing this module does not import ROS (the record is usable anywhere); the conversion functions
import ``visualization_msgs`` when called.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

from dlgp_interfaces.transforms import quaternion_yaw

if TYPE_CHECKING:
    from builtin_interfaces.msg import Time
    from visualization_msgs.msg import Marker, MarkerArray

WORLD_FRAME = "world"
TOOL_ID = 1000
"""``Marker.id`` of the tool."""
Kind = Literal["block", "tool"]
_COLOURS: dict[str, tuple[float, float, float, float]] = {
    "block": (0.9, 0.6, 0.2, 0.8),
    "tool": (0.85, 0.35, 0.1, 0.8),
}


@dataclass(frozen=True)
class BlockPose:
    """A block's (or the tool's) world pose as carried by a ``Marker``.

    ``position`` (x, y, z) of the centre in m; ``orientation`` unit quaternion in ROS order (x, y, z, w);
    ``scale`` (size, size, height) in m; ``stamp`` time last seen, s of sim time.
    """

    name: str
    marker_id: int
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    scale: tuple[float, float, float]
    stamp: float
    kind: Kind = "block"

    @property
    def yaw(self) -> float:
        """Rotation about world z (rad) of the object's x axis (exact for objects resting flat)."""
        return quaternion_yaw(self.orientation)


class MessageError(ValueError):
    """A marker that cannot be accepted; the message says why."""


def stamp_to_seconds(stamp: Time) -> float:
    """``builtin_interfaces/Time`` as float seconds."""
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def seconds_to_stamp(seconds: float) -> Time:
    """Float seconds (>= 0) as ``builtin_interfaces/Time``."""
    from builtin_interfaces.msg import Time

    if not math.isfinite(seconds) or seconds < 0.0:
        raise MessageError(f"time {seconds} is not a finite non-negative number of seconds")
    sec = math.floor(seconds)
    nanosec = min(round((seconds - sec) * 1e9), 999_999_999)
    return Time(sec=int(sec), nanosec=int(nanosec))


def to_marker(pose: BlockPose) -> Marker:
    """One record as a ``Marker`` (see the module docstring for the field meanings)."""
    from visualization_msgs.msg import Marker

    marker = Marker()
    marker.header.frame_id = WORLD_FRAME
    marker.header.stamp = seconds_to_stamp(pose.stamp)
    marker.ns = pose.kind
    marker.id = int(pose.marker_id)
    marker.type = Marker.CUBE
    marker.action = Marker.ADD
    marker.text = pose.name
    p, q = marker.pose.position, marker.pose.orientation
    p.x, p.y, p.z = (float(v) for v in pose.position)
    q.x, q.y, q.z, q.w = (float(v) for v in pose.orientation)
    marker.scale.x, marker.scale.y, marker.scale.z = (float(v) for v in pose.scale)
    r, g, b, a = _COLOURS[pose.kind]
    marker.color.r, marker.color.g, marker.color.b, marker.color.a = r, g, b, a
    return marker


def to_marker_array(poses: list[BlockPose]) -> MarkerArray:
    """Records as a ``MarkerArray``, in the given order."""
    from visualization_msgs.msg import MarkerArray

    return MarkerArray(markers=[to_marker(pose) for pose in poses])


def from_marker(marker: Marker) -> BlockPose:
    """One ``Marker`` as a record; :class:`MessageError` if it breaks the contract.

    Checked: frame ``world``, ``ns`` block/tool, ``action`` ADD, a name, finite pose and positive scale,
    a quaternion of norm 1 (within 1e-3, then normalised).
    """
    from visualization_msgs.msg import Marker

    what = f"marker {marker.ns}/{marker.id} ({marker.text!r})"
    if marker.header.frame_id != WORLD_FRAME:
        raise MessageError(f"{what}: frame {marker.header.frame_id!r}, expected {WORLD_FRAME!r}")
    if marker.ns not in ("block", "tool"):
        raise MessageError(f"{what}: ns must be 'block' or 'tool'")
    if marker.action != Marker.ADD:
        raise MessageError(f"{what}: action {marker.action}, expected ADD")
    if not marker.text:
        raise MessageError(f"{what}: no name in text")
    p, o, s = marker.pose.position, marker.pose.orientation, marker.scale
    position = (float(p.x), float(p.y), float(p.z))
    quat = (float(o.x), float(o.y), float(o.z), float(o.w))
    scale = (float(s.x), float(s.y), float(s.z))
    if not all(math.isfinite(v) for v in (*position, *quat, *scale)):
        raise MessageError(f"{what}: pose or scale not finite")
    if min(scale) <= 0.0:
        raise MessageError(f"{what}: scale {scale} must be positive")
    norm = math.sqrt(sum(v * v for v in quat))
    if abs(norm - 1.0) > 1e-3:
        raise MessageError(f"{what}: quaternion norm {norm:.4f}, expected 1")
    orientation = (
        quat if abs(norm - 1.0) < 1e-12 else (quat[0] / norm, quat[1] / norm, quat[2] / norm, quat[3] / norm)
    )
    kind: Kind = "tool" if marker.ns == "tool" else "block"
    return BlockPose(
        name=marker.text,
        marker_id=int(marker.id),
        position=position,
        orientation=orientation,
        scale=scale,
        stamp=stamp_to_seconds(marker.header.stamp),
        kind=kind,
    )


def from_marker_array(msg: MarkerArray) -> tuple[list[BlockPose], list[str]]:
    """The valid markers of ``msg`` as records, and one reason per rejected marker (to be logged)."""
    poses: list[BlockPose] = []
    errors: list[str] = []
    for marker in msg.markers:
        try:
            poses.append(from_marker(marker))
        except MessageError as exc:
            errors.append(str(exc))
    return poses, errors
