"""Node processes for the parameter tests: the packages' YAML files, runs that should stop at start-up,
and waiting for a start-up log line."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import yaml
from dlgp_bringup.node_process import NodeProcess
from dlgp_bringup.ros_graph import DomainPool

SRC = Path(__file__).resolve().parents[2] / "ros2_ws" / "src"
#: ROS domains (130-159) of the nodes these tests start with a parameter file, one each.
startup_domain = DomainPool(130, 30)
#: The one domain of every node that must stop at start-up (none of them gets to talk).
FAIL_FAST_DOMAIN = startup_domain()


def config_file(package: str, node: str) -> Path:
    """The package's ``config/NODE.yaml`` in the source tree."""
    return SRC / package / "config" / f"{node}.yaml"


def yaml_parameters(path: Path, node: str) -> dict[str, Any]:
    """``NODE: ros__parameters:`` of a parameter file."""
    doc = yaml.safe_load(path.read_text())
    assert set(doc) == {node}, f"{path}: one node, {node}, not {sorted(doc)}"
    params: dict[str, Any] = doc[node]["ros__parameters"]
    return params


def write_parameters(path: Path, node: str, values: dict[str, Any]) -> Path:
    """A parameter file of ``node`` with ``values``."""
    path.write_text(yaml.safe_dump({node: {"ros__parameters": values}}))
    return path


def run_to_exit(module: str, args: list[str], timeout: float = 60.0) -> subprocess.CompletedProcess[str]:
    """``python -m MODULE --ros-args ARGS`` until it exits (a node that should not start), in
    :data:`FAIL_FAST_DOMAIN`."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(FAIL_FAST_DOMAIN), PYTHONUNBUFFERED="1")
    command = [sys.executable, "-m", module, "--ros-args", *args]
    return subprocess.run(command, env=env, capture_output=True, text=True, timeout=timeout)


def wait_for_output(node: NodeProcess, text: str, timeout: float = 60.0, count: int = 1) -> bool:
    """Whether ``text`` appears ``count`` times in the node's output within ``timeout`` s (wall time;
    False as soon as the node exits without it)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if node.output().count(text) >= count:
            return True
        if not node.alive():
            return node.output().count(text) >= count
        time.sleep(0.1)
    return False
