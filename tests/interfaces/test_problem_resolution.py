"""The nodes' ``problem`` parameter: a file path or a packaged problem name."""

from __future__ import annotations

import pytest
from dlgp_interfaces.problem import packaged_problem_names, resolve_problem
from support.problems import FAMILY_FILES


def test_path_and_packaged_name() -> None:
    assert "fig3" in packaged_problem_names()
    assert resolve_problem("fig3").name == "fig3" == resolve_problem("fig3.json").name
    assert resolve_problem(str(FAMILY_FILES["op"])).family == "op"


def test_unknown_problem_lists_the_packaged_ones() -> None:
    with pytest.raises(FileNotFoundError, match="fig3"):
        resolve_problem("no-such-problem")
    with pytest.raises(FileNotFoundError):
        resolve_problem("")
