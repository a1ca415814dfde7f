"""Shared fixtures of the simulator tests: example problems, headless rendering, ROS graphs.

ROS graphs: every test that starts ``sim_node`` gets its own ``ROS_DOMAIN_ID`` (40-69), discovery stays
on localhost, and the node runs as a subprocess of ``.venv/bin/python -m dlgp_sim.sim_node``.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest
from dlgp_planner.node_process import NodeProcess, params
from dlgp_planner.problem import Problem, load_problem, resolve_problem
from dlgp_sim.ros_graph import DomainPool

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"

DATA = Path(__file__).parent / "data"
FAMILY_FILES = {
    "op": DATA / "op3.json",
    "tower": DATA / "tower4.json",
    "tower_tool": DATA / "tower_tool3.json",
}
_DOMAINS = DomainPool(40, 30)


def problem_of(family: str) -> Problem:
    """The test problem of a family (``fig3`` is the packaged tower example)."""
    return resolve_problem("fig3") if family == "fig3" else load_problem(FAMILY_FILES[family])


@pytest.fixture(params=["op", "tower", "tower_tool", "fig3"])
def any_problem(request: pytest.FixtureRequest) -> Problem:
    return problem_of(str(request.param))


@pytest.fixture
def ros_domain() -> int:
    """A fresh ROS domain id in 40-69 for one test graph."""
    return _DOMAINS()


class SimProcess(NodeProcess):
    """A ``sim_node`` subprocess in ``domain`` on ``problem`` with extra ``-p`` parameters."""

    def __init__(self, problem: str, domain: int, log: Path, **values: object) -> None:
        args = params(problem=problem, use_sim_time="true", **values)
        super().__init__("dlgp_sim.sim_node", domain, log, args)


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
