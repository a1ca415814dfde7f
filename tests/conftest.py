"""Fixtures of every test: the packaged example problem, headless rendering, ROS test graphs.

ROS graphs: every test that starts ``sim_node`` gets its own ``ROS_DOMAIN_ID`` (40-69), discovery stays
on localhost, and the node runs as a subprocess of ``.venv/bin/python -m dlgp_sim.sim_node``.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Iterator
from importlib import resources
from pathlib import Path
from typing import Any

import pytest
from dlgp_bringup.ros_graph import DomainPool
from dlgp_interfaces.documents import read_json
from support.sim_process import SimProcess

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"

_DOMAINS = DomainPool(40, 30)


@pytest.fixture
def fig3_path() -> Path:
    return Path(str(resources.files("dlgp_interfaces").joinpath("problems", "fig3.json")))


@pytest.fixture
def fig3_doc(fig3_path: Path) -> dict[str, Any]:
    doc: dict[str, Any] = read_json(fig3_path)
    return copy.deepcopy(doc)


@pytest.fixture
def ros_domain() -> int:
    """A fresh ROS domain id in 40-69 for one test graph."""
    return _DOMAINS()


@pytest.fixture
def sim_process(tmp_path: Path, ros_domain: int) -> Iterator[type[SimProcess]]:
    """Factory of ``sim_node`` subprocesses in this test's domain, all stopped at teardown."""
    started: list[SimProcess] = []

    class Factory(SimProcess):
        def __init__(self, problem: str, **params: object) -> None:
            super().__init__(problem, ros_domain, tmp_path / f"sim_node_{len(started)}.log", **params)
            started.append(self)

    yield Factory
    for process in started:
        process.stop()
