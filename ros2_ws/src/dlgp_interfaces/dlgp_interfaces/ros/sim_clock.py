"""``/clock`` messages that are no time, refused before rclpy's time source sees them.

With ``use_sim_time:=true`` rclpy subscribes each node to ``/clock`` itself (``rclpy.time_source``)
and turns every message into a ``rclpy.time.Time``. A message with a negative second count raises
``ValueError`` there, inside the executor, and one such message ends the node (found by the fault
bench: ``perception_node``, ``control_node`` and ``planner_node`` all died of ``sec = -5``).
:func:`guard_clock` wraps the callback of that subscription: a message that is no time
(:func:`clock_problem`: a negative second count, or ``nanosec`` of a second or more, which
``builtin_interfaces/Time`` does not allow and rclpy would add as whole seconds) is handed to
``reject`` with its reason and goes no further; every other message reaches rclpy unchanged, so a
valid time, however far from the last one, still sets the node's clock (a simulator that restarts
goes back to 0: the nodes cannot tell such a jump from a hostile one, and follow the clock).

Only nodes import this module (it reads the node's subscriptions); :func:`clock_problem` is plain.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rclpy.node import Node

#: The topic rclpy's time source reads with ``use_sim_time``.
CLOCK_TOPIC = "/clock"
#: Nanoseconds in a second: ``builtin_interfaces/Time.nanosec`` must be below it.
NS_PER_S = 1_000_000_000


def clock_problem(sec: int, nanosec: int) -> str | None:
    """Why ``sec`` s + ``nanosec`` ns is no time (None: it is one)."""
    if sec < 0:
        return f"time {sec} s is negative"
    if not 0 <= nanosec < NS_PER_S:
        return f"nanosec {nanosec} is not in [0, 1e9)"
    return None


def guard_clock(node: Node, reject: Callable[[str, str], None]) -> bool:
    """Put :func:`clock_problem` in front of the callback of ``node``'s ``/clock`` subscription (the one
    rclpy made for ``use_sim_time``); a refused message calls ``reject(CLOCK_TOPIC, reason)``. Returns
    whether there was such a subscription (False without ``use_sim_time``: nothing to guard).

    Call it at the end of the node's ``__init__``. The executors (rclpy's and the C++ events executor)
    read the subscription's ``callback`` (a public property) at every message, so the wrapper sees each
    one first. With it, a SIGINT more often lands inside Python code the events executor called:
    :func:`dlgp_interfaces.ros.shutdown.shutting_down` tells that error of the shutdown from a real one."""
    clocks = [sub for sub in node.subscriptions if sub.topic_name == CLOCK_TOPIC]
    for sub in clocks:
        inner = sub.callback

        def checked(msg: Any, inner: Callable[[Any], None] = inner) -> None:
            problem = clock_problem(int(msg.clock.sec), int(msg.clock.nanosec))
            if problem is not None:
                reject(CLOCK_TOPIC, problem)
                return
            inner(msg)

        sub.callback = checked
    return bool(clocks)
