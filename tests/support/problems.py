"""The tests' example problems: one small file per family in ``data/``, the packaged ``fig3``, and
:func:`problem_document` for a test's own layout."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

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


TOOL = {"name": "hook", "hook_reach": 0.3, "holder": [0.3, -0.55, 0.0]}
"""The family generator's hook: 0.30 m of reach, its holder at (0.30, -0.55) m, yaw 0."""


def problem_document(
    name: str,
    family: str,
    blocks: Sequence[Mapping[str, Any]],
    goal: Mapping[str, Any],
    *,
    tool: bool | None = None,
) -> dict[str, Any]:
    """A ``dlgp-problem/1`` document on the family generator's table: reach 0.25-0.75 m, clearance
    2 cm, home (0.4, 0) m, workspace x 0.15-0.85 m (to 1.0 m with the hook, which ``tool`` adds; by
    default for the ``tower_tool`` family), y ±0.6 m. ``blocks`` are entries of the format (``name``,
    ``height`` and ``pose`` or ``on``); ``marker_id`` (their index) and ``size`` (5 cm) are filled in
    where absent."""
    with_tool = family == "tower_tool" if tool is None else tool
    doc: dict[str, Any] = {
        "format": "dlgp-problem/1",
        "name": name,
        "family": family,
        "workspace": {"x": [0.15, 1.0 if with_tool else 0.85], "y": [-0.6, 0.6]},
        "reach": {"r_min": 0.25, "r_max": 0.75},
        "clearance": 0.02,
        "ee_home": [0.4, 0.0],
        "blocks": [{"marker_id": k, "size": 0.05, **b} for k, b in enumerate(blocks)],
        "goal": dict(goal),
    }
    if with_tool:
        doc["tool"] = dict(TOOL)
    return doc
