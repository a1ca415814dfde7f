"""Small problems built in code for tests and benchmarks (standard table: x 0.15..0.85, y -0.6..0.6).

Problem files proper live in ``dlgp_interfaces/problems`` and the tests' data folder; these are the
parametric scenes that measurements sweep (block size, height, count).
"""

from __future__ import annotations

from typing import Any

from dlgp_interfaces.problem import Problem, parse_problem


def table_problem(
    name: str, blocks: list[dict[str, Any]], goal: dict[str, Any], family: str = "tower"
) -> Problem:
    """A ``dlgp-problem/1`` on the standard table with the given block entries and goal."""
    return parse_problem(
        {
            "format": "dlgp-problem/1",
            "name": name,
            "family": family,
            "workspace": {"x": [0.15, 0.85], "y": [-0.6, 0.6]},
            "reach": {"r_min": 0.25, "r_max": 0.75},
            "clearance": 0.02,
            "ee_home": [0.4, 0.0],
            "blocks": blocks,
            "goal": goal,
        }
    )


def single_block(
    size: float, height: float, pose: tuple[float, float, float] = (0.5, 0.25, 0.3), marker_id: int = 0
) -> Problem:
    """One block ``T`` (size x size x height, m) at ``pose`` (x, y, yaw); goal: hold it."""
    block = {"name": "T", "marker_id": marker_id, "size": size, "height": height, "pose": list(pose)}
    return table_problem(f"single-{size:g}x{height:g}", [block], {"holding": "T"}, family="op")


def grid_problem(count: int) -> Problem:
    """``count`` 5 cm blocks (heights 3-8 cm) on a 4-wide grid in front of the robot."""
    blocks = []
    for i in range(count):
        row, col = divmod(i, 4)
        height = 0.03 + 0.01 * (i % 6)
        blocks.append(
            {
                "name": f"B{i}",
                "marker_id": i,
                "size": 0.05,
                "height": height,
                "pose": [0.35 + 0.12 * row, -0.3 + 0.2 * col, 0.1 * i],
            }
        )
    goal = {"tower": {"base": [0.55, 0.0], "order": [b["name"] for b in blocks]}}
    return table_problem(f"grid-{count}", blocks, goal)
