"""/clock messages that are no time: refused before rclpy's time source raises on them.

In-process nodes on their own rclpy context and ROS domain; the /clock messages go through the
middleware to the node's own subscription, spun by rclpy's executor and by the C++ events executor
(the one control_node uses).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator

import pytest
import rclpy
from builtin_interfaces.msg import Time
from dlgp_interfaces.ros.diagnostics import RejectionCounter, count_received
from dlgp_interfaces.ros.sim_clock import clock_problem, guard_clock
from rclpy.context import Context
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String


def test_a_negative_time_or_a_second_of_nanoseconds_is_no_time() -> None:
    assert clock_problem(0, 0) is None and clock_problem(2_000_000_000, 999_999_999) is None
    assert clock_problem(-5, 0) == "time -5 s is negative"
    assert clock_problem(3, 1_000_000_000) == "nanosec 1000000000 is not in [0, 1e9)"


@pytest.fixture
def context(ros_domain: int) -> Iterator[Context]:
    ctx = Context()
    rclpy.init(context=ctx, domain_id=ros_domain)
    yield ctx
    rclpy.shutdown(context=ctx)


def _sim_time_node(context: Context) -> Node:
    override = Parameter("use_sim_time", Parameter.Type.BOOL, True)
    return Node("clock_user", context=context, parameter_overrides=[override])


def test_without_the_guard_one_negative_time_raises_out_of_the_executor(context: Context) -> None:
    """What the guard is for: rclpy's own /clock callback raises, and the node's spin with it."""
    node = _sim_time_node(context)
    (sub,) = [s for s in node.subscriptions if s.topic_name == "/clock"]
    with pytest.raises(ValueError, match="must not be negative"):
        sub.callback(Clock(clock=Time(sec=-5)))


@pytest.mark.parametrize("make_executor", [SingleThreadedExecutor, EventsExecutor])
def test_the_guard_refuses_what_is_no_time_and_lets_every_time_through(
    context: Context, make_executor: Callable[..., Executor]
) -> None:
    node = _sim_time_node(context)
    refused: list[tuple[str, str]] = []
    assert guard_clock(node, lambda topic, reason: refused.append((topic, reason)))
    sender = Node("clock_sender", context=context)
    publisher = sender.create_publisher(Clock, "/clock", 10)
    executor = make_executor(context=context)
    executor.add_node(node)
    end = time.monotonic() + 10.0
    while publisher.get_subscription_count() == 0 and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    sent = [Time(sec=7), Time(sec=-5), Time(sec=8, nanosec=1_500_000_000), Time(sec=2_000_000_000, nanosec=5)]
    for stamp in sent:
        publisher.publish(Clock(clock=stamp))
        seen = len(refused), node.get_clock().now().nanoseconds
        limit = time.monotonic() + 5.0
        while (len(refused), node.get_clock().now().nanoseconds) == seen and time.monotonic() < limit:
            executor.spin_once(timeout_sec=0.05)  # raises if a message reaches rclpy's callback unchecked
    assert refused == [
        ("/clock", "time -5 s is negative"),
        ("/clock", "nanosec 1500000000 is not in [0, 1e9)"),
    ]
    # the last valid time, 63 years ahead, is the node's time all the same: the guard judges no jumps
    assert node.get_clock().now().nanoseconds == 2_000_000_000 * 10**9 + 5
    executor.shutdown()
    sender.destroy_node()
    node.destroy_node()


def test_a_node_without_sim_time_has_no_clock_to_guard(context: Context) -> None:
    node = Node("wall_clock_user", context=context)
    assert not guard_clock(node, lambda topic, reason: None)
    node.destroy_node()


@pytest.mark.parametrize("make_executor", [SingleThreadedExecutor, EventsExecutor])
def test_received_counts_every_message_the_callbacks_take_refused_clocks_included(
    context: Context, make_executor: Callable[..., Executor]
) -> None:
    """:func:`count_received` over a guarded /clock and a plain topic: received = taken, refused or not."""
    node = _sim_time_node(context)
    counter = RejectionCounter()
    taken: list[str] = []
    node.create_subscription(String, "/words", lambda msg: taken.append(msg.data), 10)
    assert guard_clock(node, counter.add)
    assert count_received(node, counter) == 2
    sender = Node("sender", context=context)
    clock = sender.create_publisher(Clock, "/clock", 10)
    words = sender.create_publisher(String, "/words", 10)
    executor = make_executor(context=context)
    executor.add_node(node)
    end = time.monotonic() + 10.0
    while (
        clock.get_subscription_count() == 0 or words.get_subscription_count() == 0
    ) and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    for i, stamp in enumerate([Time(sec=7), Time(sec=-5), Time(sec=9)]):
        clock.publish(Clock(clock=stamp))
        words.publish(String(data=f"w{i}"))
        limit = time.monotonic() + 5.0
        while sum(counter.received.values()) < 2 * (i + 1) and time.monotonic() < limit:
            executor.spin_once(timeout_sec=0.05)
    assert counter.received == {"/clock": 3, "/words": 3} and taken == ["w0", "w1", "w2"]
    values = counter.values()
    assert values["received /clock"] == "3" and values["rejected /clock"] == "1"
    assert values["received /words"] == "3" and values["rejected /words"] == "0"
    assert node.get_clock().now().nanoseconds == 9 * 10**9
    executor.shutdown()
    sender.destroy_node()
    node.destroy_node()
