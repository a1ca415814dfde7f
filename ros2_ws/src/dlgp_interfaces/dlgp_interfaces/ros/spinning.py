"""Spinning a node on rclpy's C++ events executor.

Every node runs on sim time and so takes ``/clock`` at 1 kHz of sim time, whatever its own rate: on
rclpy's default single-threaded executor that costs about 1.8 ms of CPU per message with sim time, on
the events executor about 0.8 ms (measured, docs/benchmarks.md, "rclpy executors"). For the planner
and perception nodes, which need no more than the time from ``/clock``, those messages are most of
their load in the closed loop.
"""

from __future__ import annotations

import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

#: Longest wall time (s) one spin waits before it checks ``rclpy.ok()`` again.
SPIN_PERIOD_S = 0.1


def spin_events(node: Node) -> None:
    """Spin ``node`` on an :class:`~rclpy.experimental.EventsExecutor` until the context shuts down
    (wrap it in :func:`~dlgp_interfaces.ros.shutdown.stopping_on_shutdown`, as for ``rclpy.spin``)."""
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_PERIOD_S)
    finally:
        executor.remove_node(node)
