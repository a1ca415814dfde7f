"""Node subprocesses and a listening rclpy node, for the node test and the bench (own domain, localhost)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile


def ros_env(domain: int) -> dict[str, str]:
    """The environment of a node of this test graph."""
    return dict(
        os.environ,
        ROS_DOMAIN_ID=str(domain),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        RMW_IMPLEMENTATION="rmw_fastrtps_cpp",
        MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"),
        PYTHONUNBUFFERED="1",
    )


class NodeProcess:
    """``python -m MODULE --ros-args -p k:=v ...`` in the background, its output in ``log``."""

    def __init__(self, module: str, domain: int, log: Path, params: Mapping[str, object]) -> None:
        args = [sys.executable, "-m", module, "--ros-args"]
        for key, value in params.items():
            args += ["-p", f"{key}:={value}"]
        self.log = log
        self._file = log.open("w")
        self.process = subprocess.Popen(
            args, env=ros_env(domain), stdout=self._file, stderr=subprocess.STDOUT
        )

    def alive(self) -> bool:
        return self.process.poll() is None

    def output(self) -> str:
        self._file.flush()
        return self.log.read_text()

    def stop(self, timeout: float = 20.0) -> int:
        """SIGINT, then its exit code (killed if it does not stop within ``timeout`` s)."""
        if self.alive():
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._file.close()
        return int(self.process.returncode)


class Listener:
    """An rclpy node on its own context that records messages with their arrival times."""

    def __init__(self, domain: int) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = Node("perception_test", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.messages: dict[str, list[Any]] = {}
        self._publishers: dict[str, Any] = {}

    def subscribe(self, topic: str, kind: Any) -> None:
        self.messages[topic] = []
        self.node.create_subscription(kind, topic, self.messages[topic].append, QoSProfile(depth=1000))

    def publish(self, topic: str, msg: Any) -> None:
        if topic not in self._publishers:
            self._publishers[topic] = self.node.create_publisher(type(msg), topic, 10)
        self._publishers[topic].publish(msg)

    def spin_until(self, predicate: Callable[[], bool], timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.02)
        return predicate()

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)
