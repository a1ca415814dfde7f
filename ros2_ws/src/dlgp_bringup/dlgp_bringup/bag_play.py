"""``dlgp bag play``: publish a rosbag2 (MCAP) recording again at its recorded times, like ``ros2 bag play``.

Messages go out in time order, paced so that the gap between two of them is their stamps' gap divided
by ``rate``; with ``clock`` a ``rosgraph_msgs/Clock`` carrying the recorded time is published on
``/clock`` before each message whose time moved on (the bag's own ``/clock`` messages, if any, are
then not played, so the clock is published once). No ROS import at module level.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from dlgp_bringup.bag import bag_topics, message_class, read_bag


def play(
    path: Path,
    publish: Callable[[str, Any], None],
    topics: Sequence[str] | None = None,
    rate: float = 1.0,
    clock: bool = False,
    sleep: Callable[[float], None] = time.sleep,
    now: Callable[[], float] = time.monotonic,
) -> dict[str, int]:
    """Publish the messages of ``path`` (all topics or ``topics``) through ``publish(topic, msg)``, at
    ``rate`` x their recorded pace; returns the count per topic (``/clock`` included when ``clock``)."""
    if rate <= 0.0:
        raise ValueError(f"rate must be positive, got {rate}")
    counts: dict[str, int] = {}
    start_wall: float | None = None
    start_t = 0
    last_clock: int | None = None
    for item in read_bag(path, topics):
        if clock and item.topic == "/clock":
            continue
        if start_wall is None:
            start_wall, start_t = now(), item.t_ns
        ahead = start_wall + (item.t_ns - start_t) * 1e-9 / rate - now()
        if ahead > 0.0:
            sleep(ahead)
        if clock and item.t_ns != last_clock:
            from builtin_interfaces.msg import Time
            from rosgraph_msgs.msg import Clock

            stamp = Time(sec=item.t_ns // 1_000_000_000, nanosec=item.t_ns % 1_000_000_000)
            publish("/clock", Clock(clock=stamp))
            counts["/clock"] = counts.get("/clock", 0) + 1
            last_clock = item.t_ns
        publish(item.topic, item.msg)
        counts[item.topic] = counts.get(item.topic, 0) + 1
    return counts


def topic_classes(path: Path, topics: Sequence[str] | None, clock: bool) -> dict[str, type]:
    """Topic -> rclpy message class of what :func:`play` will publish."""
    found = bag_topics(path)
    missing = sorted(set(topics or ()) - set(found))
    if missing:
        raise ValueError(f"{path}: no topic {missing} (it has {sorted(found)})")
    kinds = {t: message_class(k) for t, k in found.items() if topics is None or t in topics}
    if clock:
        from rosgraph_msgs.msg import Clock

        kinds["/clock"] = Clock
    return kinds
