"""Seeded tabletop scenes and moves for the controller's tests and bench (ground truth, no planner).

Scenes: blocks of side 0.05 m on the table, centres 0.15 m apart or more at r = 0.38 .. 0.68 m within
+-0.9 rad of the x axis, heights 0.03 .. 0.08 m, yaws within +-0.7 rad. Moves: a clear block onto
another column (at most 3 high) or to a free table spot, keeping its yaw. Lengths in m, angles in rad.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from dlgp_interfaces.actions import Action, BlockTarget, TableTarget
from dlgp_interfaces.problem import Problem, parse_problem

from dlgp_bench.control.sim_runner import ClosedLoop

SIZE = 0.05


def problem_doc(
    blocks: list[dict[str, Any]], tool: bool = False, name: str = "control-test"
) -> dict[str, Any]:
    """A ``dlgp-problem/1`` document around ``blocks`` (and the hook in its holder with ``tool``)."""
    doc: dict[str, Any] = {
        "format": "dlgp-problem/1",
        "name": name,
        "family": "tower_tool" if tool else "tower",
        "workspace": {"x": [0.15, 1.0 if tool else 0.85], "y": [-0.6, 0.6]},
        "reach": {"r_min": 0.25, "r_max": 0.75},
        "clearance": 0.02,
        "ee_home": [0.4, 0.0],
        "blocks": blocks,
        "goal": {"tower": {"base": [0.5, 0.0], "order": [blocks[0]["name"]]}},
    }
    if tool:
        doc["tool"] = {"name": "hook", "hook_reach": 0.30, "holder": [0.30, -0.55, 0.0]}
    return doc


def polar(r: float, angle: float) -> tuple[float, float]:
    return r * math.cos(angle), r * math.sin(angle)


def _free_spot(rng: np.random.Generator, taken: list[tuple[float, float]]) -> tuple[float, float]:
    while True:
        xy = polar(rng.uniform(0.38, 0.68), rng.uniform(-0.9, 0.9))
        if all(math.dist(xy, c) >= 0.15 for c in taken):
            return xy


def random_scene(rng: np.random.Generator, count: int = 3) -> Problem:
    """``count`` blocks on the table (see the module docstring)."""
    centres: list[tuple[float, float]] = []
    while len(centres) < count:
        centres.append(_free_spot(rng, centres))
    blocks = [
        {
            "name": f"B{i}",
            "marker_id": i,
            "size": SIZE,
            "height": round(float(rng.uniform(0.03, 0.08)), 3),
            "pose": [xy[0], xy[1], round(float(rng.uniform(-0.7, 0.7)), 3)],
        }
        for i, xy in enumerate(centres)
    ]
    return parse_problem(problem_doc(blocks))


def random_move(rng: np.random.Generator, loop: ClosedLoop, support: dict[str, str]) -> Action:
    """A valid move of a clear block, given ``support`` (block -> "table" or the block below it)."""
    tops = [b for b in support if b not in support.values()]
    name = str(rng.choice(tops))

    def depth(b: str) -> int:
        return 1 if support[b] == "table" else 1 + depth(support[b])

    others = [t for t in tops if t != name and depth(t) < 3]
    if others and rng.uniform() < 0.5:
        return Action("move", name, BlockTarget(str(rng.choice(others))))
    x, y, _, yaw = loop.body_xyz_yaw(name)
    columns = [loop.body_xyz_yaw(b)[:2] for b in support if support[b] == "table" and b != name]
    while True:
        xy = _free_spot(rng, columns)
        if math.dist(xy, (x, y)) > 0.08:
            return Action("move", name, TableTarget((xy[0], xy[1], yaw)))


def placement_error(loop: ClosedLoop, action: Action) -> str | None:
    """None if the object rests where ``action`` says: centre within 1 cm (5 mm in z), yaw within
    0.05 rad (mod 90 degrees: a square block) of the target's (its own on the table, S's on S)."""
    x, y, z, yaw = loop.body_xyz_yaw(action.object)
    height = loop.problem.block(action.object).height
    if isinstance(action.to, TableTarget):
        gx, gy, gyaw = action.to.pose
        gz = height / 2.0
    elif isinstance(action.to, BlockTarget):
        gx, gy, gz_below, gyaw = loop.body_xyz_yaw(action.to.block)
        gz = gz_below + (loop.problem.block(action.to.block).height + height) / 2.0
    else:
        return f"{action}: not a block placement"
    miss = math.hypot(x - gx, y - gy)
    turn = abs((yaw - gyaw + math.pi / 4) % (math.pi / 2) - math.pi / 4)
    if miss > 0.01 or abs(z - gz) > 0.005 or turn > 0.05:
        return (
            f"{action}: at ({x:.3f}, {y:.3f}, {z:.3f}) yaw {yaw:.3f}, miss {miss:.4f} m, turn {turn:.3f} rad"
        )
    return None


def run_moves(seed: int, moves: int, control_every: int = 2) -> tuple[int, list[str], float]:
    """``moves`` consecutive random moves in the scene of ``seed``: successes, failure reasons and the
    sim time (s) they took. A failed move ends the scene (its state is unknown)."""
    rng = np.random.default_rng(seed)
    loop = ClosedLoop(random_scene(rng), control_every=control_every)
    support = {b.name: "table" for b in loop.problem.blocks}
    successes, failures = 0, []
    start = loop.time
    for _ in range(moves):
        action = random_move(rng, loop, support)
        status = loop.run_action(action, timeout=25.0)
        reason = None if status["state"] == "done" else f"{status['state']}: {status.get('reason')}"
        reason = reason or placement_error(loop, action)
        if reason is not None:
            failures.append(f"seed {seed} {action}: {reason}")
            break
        successes += 1
        assert action.to is not None
        support[action.object] = "table" if isinstance(action.to, TableTarget) else action.to.block  # type: ignore[union-attr]
    return successes, failures, loop.time - start
