"""A listening/publishing rclpy node in the test process, on its own context and domain."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile


class RosGraph:
    """Records every message of the subscribed topics; publishers made on demand."""

    def __init__(self, domain: int, name: str = "sim_test") -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = Node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.messages: dict[str, list[Any]] = {}
        self.arrivals: dict[str, list[float]] = {}
        self._publishers: dict[str, Any] = {}

    def subscribe(
        self, topic: str, kind: Any, depth: int = 1000, callback: Callable[[Any], None] | None = None
    ) -> None:
        self.messages[topic] = []
        self.arrivals[topic] = []

        def record(msg: Any) -> None:
            self.messages[topic].append(msg)
            self.arrivals[topic].append(time.monotonic())
            if callback is not None:
                callback(msg)

        self.node.create_subscription(kind, topic, record, QoSProfile(depth=depth))

    def publisher(self, topic: str, kind: Any) -> Any:
        if topic not in self._publishers:
            self._publishers[topic] = self.node.create_publisher(kind, topic, 10)
        return self._publishers[topic]

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def spin_until(self, predicate: Callable[[], bool], timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def stamp_s(msg: Any) -> float:
    """Header stamp (Clock.clock, first marker's stamp of a MarkerArray) of a message in seconds."""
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
