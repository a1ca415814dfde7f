"""rosbag2 recordings (MCAP storage) written and read without the ``ros2 bag`` CLI.

Messages are serialised by rclpy itself (``rclpy.serialization``: the CDR bytes the middleware sends)
and stored by the ``rosbags`` library, with the message definitions of ROS 2 Jazzy, so the result is
a regular rosbag2 directory (``metadata.yaml`` + ``*.mcap``) that ``ros2 bag info/play`` on a full
install, Foxglove and ``rosbags`` all read. Each message is stored at its own stamp (the header's,
``Clock.clock``, or a MarkerArray's first marker's) so that a recording of a simulation is in sim time;
a message without a stamp takes the time it was written. Times in ns.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

from rclpy.serialization import deserialize_message, serialize_message
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

if TYPE_CHECKING:  # importing ros_graph forces localhost discovery: only for the type here, so that
    # the dlgp command, which reads bags, keeps the environment's ROS_AUTOMATIC_DISCOVERY_RANGE
    from dlgp_bringup.ros_graph import RosGraph

_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def msgtype_name(kind: type) -> str:
    """``sensor_msgs/msg/Image`` of the rclpy message class ``sensor_msgs.msg.Image``."""
    package = kind.__module__.split(".", 1)[0]
    return f"{package}/msg/{kind.__name__}"


def message_class(name: str) -> type:
    """The rclpy message class of ``pkg/msg/Name`` (as ``get_topic_names_and_types`` spells it)."""
    parts = name.split("/")
    if len(parts) != 3 or parts[1] != "msg":
        raise ValueError(f"not a message type name: {name!r} (expected pkg/msg/Name)")
    try:
        kind: type = getattr(importlib.import_module(f"{parts[0]}.msg"), parts[2])
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"message type {name!r} is not installed") from exc
    return kind


def stamp_ns(msg: Any) -> int | None:
    """The message's own stamp in ns: header, ``Clock.clock``, a MarkerArray's first marker; else None."""
    if hasattr(msg, "clock"):
        stamp = msg.clock
    elif hasattr(msg, "header"):
        stamp = msg.header.stamp
    elif hasattr(msg, "markers") and len(msg.markers) > 0:
        stamp = msg.markers[0].header.stamp
    else:
        return None
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


class BagWriter:
    """A rosbag2 directory (MCAP) being written; ``topics`` maps each topic to its message class."""

    def __init__(self, path: str | Path, topics: Mapping[str, type]) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise FileExistsError(f"{self.path} exists: a bag is never overwritten")
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections = {
            topic: self._writer.add_connection(topic, msgtype_name(kind), typestore=_TYPESTORE)
            for topic, kind in topics.items()
        }
        self.counts = dict.fromkeys(topics, 0)

    def write(self, topic: str, msg: Any, t_ns: int | None = None) -> None:
        """Store ``msg`` on ``topic`` at ``t_ns`` (default: its own stamp, else now)."""
        if t_ns is None:
            t_ns = stamp_ns(msg)
        if t_ns is None:
            t_ns = time.time_ns()
        self._writer.write(self._connections[topic], t_ns, serialize_message(msg))
        self.counts[topic] += 1

    def write_raw(self, topic: str, data: bytes, t_ns: int) -> None:
        """Store an already serialised (CDR) message on ``topic`` at ``t_ns``, as received from a raw
        subscription (no deserialisation)."""
        self._writer.write(self._connections[topic], t_ns, data)
        self.counts[topic] += 1

    def close(self) -> None:
        self._writer.close()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


@dataclass(frozen=True)
class BagMessage:
    """One stored message: its topic, its time (ns) in the bag and the rclpy message."""

    topic: str
    t_ns: int
    msg: Any


def bag_topics(path: str | Path) -> dict[str, str]:
    """Topic -> message type name of a bag."""
    with Reader(Path(path)) as reader:
        return {c.topic: c.msgtype for c in reader.connections}


def read_bag(path: str | Path, topics: Sequence[str] | None = None) -> Iterator[BagMessage]:
    """The messages of a bag (all topics, or ``topics``) in time order, deserialised by rclpy."""
    with Reader(Path(path)) as reader:
        wanted = [c for c in reader.connections if topics is None or c.topic in topics]
        missing = set(topics or ()) - {c.topic for c in wanted}
        if missing:
            raise ValueError(
                f"{path}: no topic {sorted(missing)} (it has {sorted(c.topic for c in reader.connections)})"
            )
        kinds = {c.id: message_class(c.msgtype) for c in wanted}
        for connection, t_ns, raw in reader.messages(connections=wanted):
            yield BagMessage(connection.topic, t_ns, deserialize_message(bytes(raw), kinds[connection.id]))


#: The MCAP file's last 8 bytes (and its first).
MCAP_MAGIC = b"\x89MCAP0\r\n"
_FOOTER, _CHUNK_INDEX, _STATISTICS = 0x02, 0x08, 0x0B


@dataclass(frozen=True)
class McapSummary:
    """What the summary section of an MCAP file (written when the recording is closed) says: how many
    chunk indexes it holds, and its statistics' message count and last message time (ns)."""

    chunk_indexes: int
    message_count: int
    message_end_ns: int


def mcap_summary(path: str | Path) -> McapSummary | None:
    """The summary section of the MCAP file ``path`` (spec: mcap.dev/spec): the footer at the file's
    end points at it. None when there is none: the file does not end with the footer and magic (a
    recording killed before it was closed), or its footer points at no summary."""
    with Path(path).open("rb") as f:
        f.seek(0, 2)
        size = f.tell()
        if size < 8 + 29 + 8:
            return None
        f.seek(size - 37)
        tail = f.read(37)
        if tail[29:] != MCAP_MAGIC or tail[0] != _FOOTER:
            return None
        summary_start = int.from_bytes(tail[9:17], "little")
        if summary_start == 0 or summary_start >= size - 37:
            return None
        f.seek(summary_start)
        section = f.read(size - 37 - summary_start)
    chunks, count, end = 0, None, 0
    at = 0
    while at + 9 <= len(section):
        opcode, length = section[at], int.from_bytes(section[at + 1 : at + 9], "little")
        body = section[at + 9 : at + 9 + length]
        if opcode == _CHUNK_INDEX:
            chunks += 1
        elif opcode == _STATISTICS and len(body) >= 42:
            # message_count u64, schema u16, channel, attachment, metadata, chunk counts u32, then
            # message_start_time and message_end_time u64
            count = int.from_bytes(body[0:8], "little")
            end = int.from_bytes(body[34:42], "little")
        at += 9 + length
    return None if count is None else McapSummary(chunks, count, end)


def record(
    graph: RosGraph,
    path: str | Path,
    topics: Mapping[str, type],
    seconds: float,
    on_progress: Callable[[dict[str, int]], None] | None = None,
    every: Callable[[], None] | None = None,
    period: float = 0.1,
) -> dict[str, int]:
    """Record ``topics`` as ``graph`` receives them for ``seconds`` of wall time; returns counts per topic.

    ``on_progress(counts)`` is called about once a second, ``every()`` each ``period`` s (e.g. to keep
    publishing commands to the graph being recorded)."""
    with BagWriter(path, topics) as bag:

        def writer_of(topic: str) -> Callable[[Any], None]:
            return lambda msg: bag.write(topic, msg)

        for topic, kind in topics.items():
            graph.subscribe(topic, kind, keep_all=False, callback=writer_of(topic))
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            left = end - time.monotonic()
            graph.spin_until(lambda: False, min(1.0, max(left, 0.0)), every, period)
            if on_progress is not None:
                on_progress(dict(bag.counts))
        return dict(bag.counts)
