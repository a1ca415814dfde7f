"""An rclpy node inside a test or bench process that records and publishes on a ROS graph.

The nodes under test run as subprocesses (:class:`dlgp_bringup.node_process.NodeProcess`); this is the
observer beside them, on its own rclpy context and ``ROS_DOMAIN_ID`` so that several graphs can live in
one process one after another. Used by the sim, perception and control tests and benches; not by the
nodes themselves. Importing it sets localhost-only discovery and Fast DDS for this process, as every
graph of the project must.
"""

from __future__ import annotations

import itertools
import os
import time
from collections.abc import Callable, Iterator
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"


class DomainPool:
    """Fresh ``ROS_DOMAIN_ID`` values in ``[first, first + size)`` for the graphs of one process.

    The pool starts at an offset chosen by the process id, so that two test sessions running at once
    are unlikely to share a domain, and wraps around within its range: every process gets all ``size``
    domains, whatever its id (it used to start near the range's end for some ids and run out after a few).
    """

    def __init__(self, first: int, size: int, stride: int = 10) -> None:
        if first < 0 or first + size > 233:
            raise ValueError(f"domains {first}..{first + size - 1} are outside 0..232")
        self.first, self.size = first, size
        self._offset = (os.getpid() % max(1, size // stride)) * stride
        self._ids: Iterator[int] = itertools.count()

    def __call__(self) -> int:
        k = next(self._ids)
        if k >= self.size:
            raise RuntimeError(f"too many ROS graphs in one process (domains {self.first}..)")
        return self.first + (self._offset + k) % self.size


class RosGraph:
    """Records the messages of the subscribed topics (with arrival times); publishers on demand.

    ``messages[topic]`` keeps every message (``keep_all``) or none; ``last[topic]`` and
    ``counts[topic]`` are kept either way. Arrival times are ``time.monotonic()`` seconds.
    """

    def __init__(self, domain: int, name: str = "dlgp_observer") -> None:
        self.context = Context()
        rclpy.init(args=[], context=self.context, domain_id=domain)  # not sys.argv: the CLI's own
        self.node = Node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.messages: dict[str, list[Any]] = {}
        self.arrivals: dict[str, list[float]] = {}
        self.last: dict[str, Any] = {}
        self.counts: dict[str, int] = {}
        self._publishers: dict[str, Any] = {}

    def subscribe(
        self,
        topic: str,
        kind: Any,
        depth: int = 1000,
        callback: Callable[[Any], None] | None = None,
        keep_all: bool = True,
    ) -> None:
        """Record ``topic`` of message type ``kind``; ``callback`` also sees each message."""
        self.messages[topic] = []
        self.arrivals[topic] = []
        self.counts[topic] = 0

        def record(msg: Any) -> None:
            if keep_all:
                self.messages[topic].append(msg)
                self.arrivals[topic].append(time.monotonic())
            self.last[topic] = msg
            self.counts[topic] += 1
            if callback is not None:
                callback(msg)

        self.node.create_subscription(kind, topic, record, QoSProfile(depth=depth))

    def publisher(self, topic: str, kind: Any, depth: int = 10) -> Any:
        """The publisher of ``topic`` (made on first use)."""
        if topic not in self._publishers:
            self._publishers[topic] = self.node.create_publisher(kind, topic, depth)
        return self._publishers[topic]

    def publish(self, topic: str, msg: Any) -> None:
        self.publisher(topic, type(msg)).publish(msg)

    def spin_for(self, seconds: float) -> None:
        """Process callbacks for ``seconds`` of wall time."""
        self.spin_until(lambda: False, seconds)

    def spin_until(
        self,
        predicate: Callable[[], bool],
        timeout: float,
        every: Callable[[], None] | None = None,
        period: float = 0.1,
    ) -> bool:
        """Spin until ``predicate()`` or ``timeout`` s of wall time; ``every()`` is called each
        ``period`` s meanwhile. Returns ``predicate()``."""
        end = time.monotonic() + timeout
        next_call = 0.0
        while time.monotonic() < end:
            if every is not None and time.monotonic() >= next_call:
                every()
                next_call = time.monotonic() + period
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)

    def __enter__(self) -> RosGraph:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def stamp_s(msg: Any) -> float:
    """Header stamp (``Clock.clock``, the first marker's stamp of a MarkerArray) of a message in s."""
    if hasattr(msg, "clock"):
        stamp = msg.clock
    elif hasattr(msg, "markers"):
        stamp = msg.markers[0].header.stamp
    else:
        stamp = msg.header.stamp
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def sim_rate(messages: list[Any]) -> float:
    """Messages per second of sim time, from their own stamps."""
    stamps = sorted(stamp_s(m) for m in messages)
    if len(stamps) < 2 or stamps[-1] <= stamps[0]:
        return 0.0
    return (len(stamps) - 1) / (stamps[-1] - stamps[0])
