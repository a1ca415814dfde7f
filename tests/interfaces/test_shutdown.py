"""An exception out of a node's spin: SIGINT's shutdown racing it, or a real error."""

from __future__ import annotations

import threading
import time

import rclpy
from dlgp_interfaces.ros.shutdown import shutting_down
from rclpy.context import Context


def test_a_context_that_stays_up_means_a_real_error(ros_domain: int) -> None:
    context = Context()
    rclpy.init(context=context, domain_id=ros_domain)
    start = time.monotonic()
    assert not shutting_down(context, wait_s=0.2)
    assert time.monotonic() - start >= 0.2  # it did wait
    rclpy.shutdown(context=context)
    assert shutting_down(context, wait_s=0.0)


def test_a_context_shut_down_a_moment_later_is_the_shutdown(ros_domain: int) -> None:
    context = Context()
    rclpy.init(context=context, domain_id=ros_domain)
    threading.Timer(0.05, lambda: rclpy.shutdown(context=context)).start()
    assert shutting_down(context, wait_s=2.0)
