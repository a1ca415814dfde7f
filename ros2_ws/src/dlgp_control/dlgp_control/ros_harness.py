"""ROS graphs for the control tests and bench: nodes as subprocesses, a listener in this process.

Each graph has its own ``ROS_DOMAIN_ID`` (70-99), discovery on localhost only, Fast DDS. Not used by
the nodes themselves.
"""

from __future__ import annotations

import itertools
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import String

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
os.environ.setdefault("MUJOCO_GL", "egl")
_DOMAINS = itertools.count(70 + (os.getpid() % 3) * 10)


def next_domain() -> int:
    """A ROS domain id in 70-99 not used before by this process."""
    domain = next(_DOMAINS)
    assert 70 <= domain <= 99, "too many ROS graphs in one test run"
    return domain


class NodeProcess:
    """``python -m MODULE --ros-args ...`` in ``domain``; :meth:`stop` sends SIGINT."""

    def __init__(self, module: str, domain: int, log: Path, args: list[str]) -> None:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
        self.log = log
        self._file = log.open("w")
        command = [sys.executable, "-m", module, "--ros-args", *args]
        self.process = subprocess.Popen(command, env=env, stdout=self._file, stderr=subprocess.STDOUT)

    def alive(self) -> bool:
        return self.process.poll() is None

    def output(self) -> str:
        self._file.flush()
        return self.log.read_text()

    def stop(self, timeout: float = 20.0) -> int:
        if self.alive():
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._file.close()
        return int(self.process.returncode)


def params(**values: object) -> list[str]:
    """``-p key:=value`` arguments."""
    out: list[str] = []
    for key, value in values.items():
        out += ["-p", f"{key}:={value}"]
    return out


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
