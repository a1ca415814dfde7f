"""Telling an error of a node's last moments from a real one.

SIGINT reaches a node while its executor runs callbacks; rclpy's handler then shuts the context down.
What the node's spin raises meanwhile is no fault of the node: a publish into a context being shut
down, or, on the C++ events executor, pybind11's ``RuntimeError: Unable to convert call argument '0'
to Python object`` (most likely the interrupt pending while it converts a callback's argument),
raised before ``rclpy.ok()`` turns False (measured on control_node: 3 ms after the SIGINT, ok still
True; 4 of 66 SIGINTs with the /clock guard, whose callback is Python, 0 of 48 without it).
:func:`shutting_down` waits a little for the context before calling it a real error.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator

import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException

#: Longest wall time (s) :func:`shutting_down` waits for the context to go down.
SHUTDOWN_WAIT_S = 0.5


def shutting_down(context: Context | None = None, wait_s: float = SHUTDOWN_WAIT_S) -> bool:
    """Whether ``context`` (the default one) is shut down now or within ``wait_s`` s of wall time: call
    it on an exception out of the node's spin, and re-raise the exception when it says False."""
    end = time.monotonic() + wait_s
    while rclpy.ok(context=context):
        if time.monotonic() >= end:
            return False
        time.sleep(0.01)
    return True


@contextlib.contextmanager
def stopping_on_shutdown() -> Iterator[None]:
    """Around a node's spin: SIGINT's ``KeyboardInterrupt``, ``ExternalShutdownException`` and any error
    raised while the context goes down (:func:`shutting_down`) end it quietly; any other is re-raised."""
    try:
        yield
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if not shutting_down():
            raise
