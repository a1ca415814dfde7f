"""The ``problem`` parameter of the nodes: a path to a problem file or the name of a packaged problem.

Packaged problems are the files ``dlgp_planner/problems/<name>.json`` shipped with the planner
(e.g. ``fig3``). A value that names an existing file is always read as a path.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from dlgp_planner.problem import Problem, load_problem


def packaged_problem_names() -> list[str]:
    """Names of the problems shipped in ``dlgp_planner/problems``."""
    folder = resources.files("dlgp_planner").joinpath("problems")
    return sorted(
        entry.name.removesuffix(".json") for entry in folder.iterdir() if entry.name.endswith(".json")
    )


def resolve_problem(value: str) -> Problem:
    """Load the problem ``value`` names; FileNotFoundError lists the packaged names if nothing matches."""
    if not value:
        raise FileNotFoundError("no problem given (parameter 'problem' is empty)")
    path = Path(value)
    if path.is_file():
        return load_problem(path)
    name = value.removesuffix(".json")
    packaged = resources.files("dlgp_planner").joinpath("problems", f"{name}.json")
    if packaged.is_file():
        with resources.as_file(packaged) as file:
            return load_problem(file)
    raise FileNotFoundError(
        f"problem {value!r} is neither a file nor a packaged problem {packaged_problem_names()}"
    )
