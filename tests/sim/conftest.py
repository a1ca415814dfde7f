"""Fixtures of the simulator tests: the example problem of every family."""

from __future__ import annotations

import pytest
from dlgp_interfaces.problem import Problem
from support.problems import problem_of


@pytest.fixture(params=["op", "tower", "tower_tool", "fig3"])
def any_problem(request: pytest.FixtureRequest) -> Problem:
    return problem_of(str(request.param))
