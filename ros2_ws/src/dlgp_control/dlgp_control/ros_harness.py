"""ROS graphs for the control tests and bench: nodes as subprocesses, a listener in this process.

Each graph has its own ``ROS_DOMAIN_ID`` (70-99), discovery on localhost only, Fast DDS. Not used by
the nodes themselves.
"""

from __future__ import annotations

import itertools
import json
import os
import time
from collections.abc import Callable
from typing import Any

import rclpy
from dlgp_planner.node_process import NodeProcess, params
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import String

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
os.environ.setdefault("MUJOCO_GL", "egl")
__all__ = ["Listener", "NodeProcess", "next_domain", "params"]

_DOMAINS = itertools.count(70 + (os.getpid() % 3) * 10)


def next_domain() -> int:
    """A ROS domain id in 70-99 not used before by this process."""
    domain = next(_DOMAINS)
    assert 70 <= domain <= 99, "too many ROS graphs in one test run"
    return domain


class Listener:
    """An rclpy node in this process: keeps every status document and the last message per topic."""

    def __init__(self, domain: int) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = Node("control_test", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.statuses: list[dict[str, Any]] = []
        self.last: dict[str, Any] = {}
        self.counts: dict[str, int] = {}
        self.node.create_subscription(String, "/dlgp/action_status", self._on_status, 100)
        self.action = self.node.create_publisher(String, "/dlgp/action", 10)

    def _on_status(self, msg: String) -> None:
        self.statuses.append(json.loads(msg.data))

    def subscribe(self, topic: str, kind: Any) -> None:
        def keep(msg: Any) -> None:
            self.last[topic] = msg
            self.counts[topic] = self.counts.get(topic, 0) + 1

        self.node.create_subscription(kind, topic, keep, 10)

    def spin_until(
        self,
        predicate: Callable[[], bool],
        timeout: float,
        every: Callable[[], None] | None = None,
        period: float = 0.1,
    ) -> bool:
        """Spin until ``predicate()``; ``every()`` is called each ``period`` s of wall time."""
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
