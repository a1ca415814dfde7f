"""The tests' example problems: one small file per family in ``data/``, and the packaged ``fig3``."""

from __future__ import annotations

from pathlib import Path

from dlgp_interfaces.problem import Problem, load_problem, resolve_problem

DATA = Path(__file__).parent / "data"
FAMILY_FILES = {
    "op": DATA / "op3.json",
    "tower": DATA / "tower4.json",
    "tower_tool": DATA / "tower_tool3.json",
}


def problem_of(family: str) -> Problem:
    """The test problem of a family (``fig3`` is the packaged tower example)."""
    return resolve_problem("fig3") if family == "fig3" else load_problem(FAMILY_FILES[family])
