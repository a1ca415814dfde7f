"""ROS messages of the launcher and the disturbance client: stamps read from serialised messages, body
states from ground truth, disturbances as ``/sim/teleport`` and ``/sim/wrench`` messages.

Serialised (CDR) messages: a 4-byte encapsulation header, then the fields in order. A message that
starts with a ``std_msgs/Header`` (JointState, Image, CameraInfo) or is a ``rosgraph_msgs/Clock`` has
its stamp (int32 sec, uint32 nanosec, little-endian) at byte 4. Reading only that avoids deserialising 1 kHz joint
states and 0.9 MB images in Python.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass

from dlgp_interfaces.block_poses import WORLD_FRAME, from_marker_array
from dlgp_interfaces.transforms import yaw_quaternion
from geometry_msgs.msg import TransformStamped, WrenchStamped
from visualization_msgs.msg import MarkerArray

from dlgp_bringup.disturbances import (
    BodyState,
    Disturbance,
    PlacedTeleport,
    Push,
    check_body,
    resolve_teleport,
)

_STAMP = struct.Struct("<iI")


def header_stamp(data: bytes) -> float:
    """Stamp (s) of a serialised message that starts with a Header (or a Clock)."""
    sec, nanosec = _STAMP.unpack_from(data, 4)
    return sec + nanosec * 1e-9


def body_states(msg: MarkerArray) -> dict[str, BodyState]:
    """Name -> :class:`BodyState` of every block and the tool in a ground-truth message."""
    poses, _ = from_marker_array(msg)
    return {p.name: BodyState(p.position, p.yaw, p.scale[0], p.scale[2]) for p in poses}


def teleport_message(placed: PlacedTeleport) -> TransformStamped:
    """The ``/sim/teleport`` message of a resolved teleport (``world`` frame, pure yaw)."""
    msg = TransformStamped()
    msg.header.frame_id = WORLD_FRAME
    msg.child_frame_id = placed.body
    t = msg.transform.translation
    t.x, t.y, t.z = placed.position
    q = yaw_quaternion(placed.yaw)
    r = msg.transform.rotation
    r.x, r.y, r.z, r.w = q
    return msg


def wrench_message(body: str, fx: float, fy: float) -> WrenchStamped:
    """The ``/sim/wrench`` message pushing ``body`` with (fx, fy, 0) N, no torque."""
    msg = WrenchStamped()
    msg.header.frame_id = body
    msg.wrench.force.x, msg.wrench.force.y = float(fx), float(fy)
    return msg


@dataclass
class _ActivePush:
    push: Push
    until: float
    next_refresh: float


class DisturbanceSender:
    """Sends disturbances through ``publish(topic, msg)``; call :meth:`tick` with the sim time.

    A push of any duration: ``sim_node`` pushes for its ``wrench_duration`` (``refresh``, 0.2 s) after
    each ``/sim/wrench`` message, so the force is sent again every ``refresh / 2`` s of sim time, and a
    zero wrench ends it at ``duration``; the end is as exact as the ticks (the launcher's: every
    ground-truth message, 1/30 s of sim time).
    """

    def __init__(self, publish: Callable[[str, object], None], refresh: float = 0.2) -> None:
        self._publish = publish
        self._refresh = refresh
        self._pushes: list[_ActivePush] = []

    def send(self, disturbance: Disturbance, bodies: dict[str, BodyState], sim_time: float) -> str:
        """Send ``disturbance`` now; returns what was done. Raises
        :class:`~dlgp_bringup.disturbances.DisturbanceError` (unknown body, no free spot)."""
        if isinstance(disturbance, Push):
            check_body(disturbance.body, bodies)
            self._publish("/sim/wrench", wrench_message(disturbance.body, disturbance.fx, disturbance.fy))
            self._pushes.append(
                _ActivePush(disturbance, sim_time + disturbance.duration, sim_time + self._refresh / 2.0)
            )
            return disturbance.describe()
        placed = resolve_teleport(disturbance, bodies)
        self._publish("/sim/teleport", teleport_message(placed))
        x, y, z = placed.position
        return f"{disturbance.describe()}: {placed.body} at ({x:.3f}, {y:.3f}, {z:.3f}) m yaw {placed.yaw:.3f} rad"

    def tick(self, sim_time: float) -> None:
        """Refresh and end the pushes under way at ``sim_time`` (s)."""
        for active in list(self._pushes):
            body = active.push.body
            if sim_time >= active.until:
                self._publish("/sim/wrench", wrench_message(body, 0.0, 0.0))
                self._pushes.remove(active)
            elif sim_time >= active.next_refresh:
                self._publish("/sim/wrench", wrench_message(body, active.push.fx, active.push.fy))
                active.next_refresh = sim_time + self._refresh / 2.0

    @property
    def busy(self) -> bool:
        """Whether a push is still under way."""
        return bool(self._pushes)
