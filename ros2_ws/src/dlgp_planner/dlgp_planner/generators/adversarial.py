"""Adversarial layouts of the three families: the states a disturbed scene produces and the family
generators seldom do.

Each draw follows its family's rules (blocks, heights, reach, the goal's kind) but arranges them on
purpose against a greedy planner. The pattern is chosen by the seed (``seed % len(patterns)``) and
named in the problem's name (``tower-6-adv-reversed-s3``):

- ``base_taken`` (tower families): the block that goes last in the tower stands on the tower's base,
  with others stacked on it;
- ``reversed`` (tower families): the blocks stacked in columns in the reverse of the goal's order, the
  tower's bottom block on top;
- ``chain`` (every family): an obstruction chain, each block next to a taller one, the goal's blocks
  (or T) at the short end;
- ``by_holder`` (tower_tool): blocks parked just outside the spec's 0.10 m around the hook's holder,
  where the hand picking the hook reaches over them;
- ``in_corridor`` (tower_tool): a block in the path of the pull of a block beyond reach;
- ``far_pair`` (tower_tool): two blocks beyond reach side by side, one behind the other along the pull;
- ``ring`` (op): T with a taller block on each of its four sides.

A draw that breaks the family's rules (two footprints overlap, a block outside the workspace or the
reach) is drawn again from the same seeded stream, so ``(family, X, seed)`` always gives the same
problem; no planner is asked.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from dlgp_interfaces.documents import DocumentError
from dlgp_interfaces.problem import Problem, parse_problem

from dlgp_planner import geometry as geo
from dlgp_planner.generators.families import (
    FAMILIES,
    HOLDER,
    HOOK_REACH,
    MIN_SIZE,
    TOOL_WORKSPACE_X,
    GenerationError,
    _document,
    _r,
)
from dlgp_planner.generators.scene import R_MAX, R_MIN, SIZE, WORKSPACE_X, block_names
from dlgp_planner.state import WorldState

PATTERNS: dict[str, tuple[str, ...]] = {
    "op": ("chain", "ring"),
    "tower": ("base_taken", "reversed", "chain"),
    "tower_tool": ("base_taken", "reversed", "chain", "by_holder", "in_corridor", "far_pair"),
}

Placed = list[tuple[float, float, float, list[float]]]
"""Columns: (x, y, yaw, heights bottom to top)."""


def _valid(problem: Problem) -> bool:
    """The family's rules: footprints apart, every table-level centre in the shrunk workspace, blocks
    within reach (beyond it only within the hook's reach, in tower_tool), a tower_tool block beyond."""
    s = WorldState.initial(problem)
    cols = s.columns()
    bx, by = geo.shrunk_workspace(problem.workspace_x, problem.workspace_y, problem.size)
    far = 0
    for i, a in enumerate(cols):
        xy = s.xy(a)
        if not geo.in_box(xy, bx, by):
            return False
        r = geo.radius(xy)
        if r < problem.r_min:
            return False
        if r > problem.r_max:
            if problem.tool is None or r > problem.r_max + problem.tool.hook_reach - 0.02:
                return False
            far += 1
        for b in cols[i + 1 :]:
            if geo.footprint_gap(xy, s.yaw(a), s.xy(b), s.yaw(b), problem.size) < 0.003:
                return False
        if (
            problem.tool is not None
            and float(np.linalg.norm(xy - np.asarray(problem.tool.holder[:2]))) < 0.105
        ):
            return False
    return problem.family != "tower_tool" or far > 0


def _spot(
    rng: np.random.Generator, r_range: tuple[float, float], ang_range: float = 1.2
) -> tuple[float, float]:
    r = rng.uniform(*r_range)
    ang = rng.uniform(-ang_range, ang_range)
    return r * math.cos(ang), r * math.sin(ang)


def _heights(rng: np.random.Generator, k: int) -> list[float]:
    return [float(rng.uniform(0.03, 0.08)) for _ in range(k)]


def _beside(x: float, y: float, yaw: float, gap: float, direction: float) -> tuple[float, float]:
    """A centre ``size + gap`` from (x, y) along the block frame's axis turned by ``direction``."""
    d = SIZE + gap
    return x + d * math.cos(yaw + direction), y + d * math.sin(yaw + direction)


def _columns_into_blocks(cols: Placed) -> tuple[list[dict[str, Any]], list[str]]:
    names = block_names(sum(len(c[3]) for c in cols))
    blocks: list[dict[str, Any]] = []
    k = 0
    for x, y, yaw, heights in cols:
        below = None
        for h in heights:
            entry: dict[str, Any] = {"name": names[k], "marker_id": k, "size": SIZE, "height": _r(h)}
            if below is None:
                entry["pose"] = [_r(x), _r(y), _r(yaw)]
            else:
                entry["on"] = below
            blocks.append(entry)
            below = names[k]
            k += 1
    return blocks, names


def _tower_doc(
    name: str, family: str, cols: Placed, order: list[str], base: tuple[float, float]
) -> dict[str, Any]:
    blocks, _ = _columns_into_blocks(cols)
    tool = (
        {"name": "hook", "hook_reach": HOOK_REACH, "holder": list(HOLDER)} if family == "tower_tool" else None
    )
    goal = {"tower": {"base": [_r(base[0]), _r(base[1])], "order": order}}
    workspace = TOOL_WORKSPACE_X if family == "tower_tool" else WORKSPACE_X
    return _document(name, family, blocks, goal, workspace, tool)


def _scatter(rng: np.random.Generator, cols: Placed, count: int, r_range: tuple[float, float]) -> None:
    """``count`` more single blocks at random free spots (tried until they fit; the caller re-validates)."""
    for _ in range(count):
        for _ in range(200):
            x, y = _spot(rng, r_range)
            if all(math.hypot(x - c[0], y - c[1]) > 0.09 for c in cols):
                cols.append((x, y, float(rng.uniform(-0.6, 0.6)), _heights(rng, 1)))
                break


def _tower_pattern(pattern: str, family: str, x: int, rng: np.random.Generator, name: str) -> dict[str, Any]:
    base = _spot(rng, (0.45, 0.6), 0.5)
    cols: Placed = []
    n_far = max(1, round(x / 4)) if family == "tower_tool" else 0
    near = x - n_far
    names = block_names(x)
    order = [names[i] for i in rng.permutation(x)]
    inner = (R_MIN + 0.06, R_MAX - 0.04)
    if pattern == "base_taken":
        k = min(3, near)
        cols.append((base[0], base[1], float(rng.uniform(-0.6, 0.6)), _heights(rng, k)))
        _scatter(rng, cols, near - k, inner)
        _far(rng, cols, n_far)
        _, made = _columns_into_blocks(cols)
        # the block on the base (bottom of the first column) goes last, the others in any order
        last = made[0]
        order = [b for b in made if b != last]
        order = [order[i] for i in rng.permutation(len(order))] + [last]
        return _tower_doc(name, family, cols, order, base)
    if pattern == "reversed":
        left = near
        chunks: list[int] = []
        while left > 0:
            chunks.append(min(left, 3))
            left -= 3
        for k in chunks:
            for _ in range(200):
                px, py = _spot(rng, inner)
                if math.hypot(px - base[0], py - base[1]) > 0.13 and all(
                    math.hypot(px - c[0], py - c[1]) > 0.1 for c in cols
                ):
                    cols.append((px, py, float(rng.uniform(-0.6, 0.6)), _heights(rng, k)))
                    break
        _far(rng, cols, n_far)
        _, made = _columns_into_blocks(cols)
        # bottom-to-top in the scene = top-to-bottom in the goal: the tower's bottom block is on top
        stacked = [b for b in made[:near]]
        order = list(reversed(stacked)) + made[near:]
        return _tower_doc(name, family, cols, order, base)
    if pattern == "chain":
        _chain(rng, cols, near, inner, base)
        _far(rng, cols, n_far)
        _, made = _columns_into_blocks(cols)
        order = made[:near] + made[near:]  # the shortest first: the chain's short end goes first
        return _tower_doc(name, family, cols, order, base)
    # tower_tool patterns
    hx, hy, _ = HOLDER
    if pattern == "by_holder":
        for ang in rng.uniform(0.0, 2 * math.pi, size=2):
            d = 0.11 + float(rng.uniform(0.0, 0.03))
            cols.append(
                (
                    hx + d * math.cos(ang),
                    hy + d * math.sin(ang),
                    float(rng.uniform(-0.6, 0.6)),
                    [float(rng.uniform(0.06, 0.08))],
                )
            )
        _scatter(rng, cols, near - 2, inner)
        _far(rng, cols, n_far)
    elif pattern == "in_corridor":
        _far(rng, cols, n_far)
        fx, fy = cols[-1][0], cols[-1][1]
        r = math.hypot(fx, fy)
        t = float(rng.uniform(0.12, 0.25))
        side = float(rng.uniform(-0.06, 0.06))
        u = np.array([fx, fy]) / r
        v = np.array([-u[1], u[0]])
        p = np.array([fx, fy]) - t * u + side * v
        cols.append(
            (float(p[0]), float(p[1]), float(rng.uniform(-0.6, 0.6)), [float(rng.uniform(0.05, 0.08))])
        )
        _scatter(rng, cols, near - 1, inner)
    else:  # far_pair
        _far(rng, cols, 1)
        fx, fy, fyaw, _ = cols[-1]
        r = math.hypot(fx, fy)
        behind = np.array([fx, fy]) * (r + SIZE + 0.012) / r
        cols.append((float(behind[0]), float(behind[1]), fyaw, _heights(rng, 1)))
        _scatter(rng, cols, x - 2, inner)
    _, made = _columns_into_blocks(cols)
    return _tower_doc(name, family, cols, [made[i] for i in rng.permutation(len(made))], base)


def _far(rng: np.random.Generator, cols: Placed, count: int) -> None:
    for _ in range(count):
        for _ in range(300):
            x, y = _spot(rng, (R_MAX + 0.04, R_MAX + HOOK_REACH - 0.06), 0.9)
            if all(math.hypot(x - c[0], y - c[1]) > 0.09 for c in cols) and x < TOOL_WORKSPACE_X[1] - 0.04:
                cols.append((x, y, float(rng.uniform(-0.6, 0.6)), _heights(rng, 1)))
                break


def _chain(
    rng: np.random.Generator,
    cols: Placed,
    count: int,
    r_range: tuple[float, float],
    avoid: tuple[float, float],
) -> None:
    """``count`` single blocks in a line, each 4-16 mm from the last and taller than it."""
    for _ in range(200):
        x, y = _spot(rng, r_range)
        if math.hypot(x - avoid[0], y - avoid[1]) > 0.15:
            break
    yaw = float(rng.uniform(-0.6, 0.6))
    direction = float(rng.choice([0.0, math.pi / 2, math.pi, -math.pi / 2]))
    h = 0.03
    for _ in range(count):
        cols.append((x, y, yaw, [h]))
        x, y = _beside(x, y, yaw, float(rng.uniform(0.004, 0.016)), direction)
        h = min(0.12, h + float(rng.uniform(0.008, 0.02)))
        direction += float(rng.uniform(-0.5, 0.5))


def _op_pattern(pattern: str, x: int, rng: np.random.Generator, name: str) -> dict[str, Any]:
    cols: Placed = []
    tx, ty = _spot(rng, (0.42, 0.62))
    tyaw = float(rng.uniform(-0.6, 0.6))
    cols.append((tx, ty, tyaw, [0.04]))
    if pattern == "ring":
        for k in range(min(4, x - 1)):
            bx, by = _beside(tx, ty, tyaw, float(rng.uniform(0.004, 0.016)), k * math.pi / 2)
            cols.append((bx, by, tyaw + float(rng.uniform(-0.2, 0.2)), [float(rng.uniform(0.07, 0.12))]))
    else:  # chain outward from T, each taller than the last
        px, py, h, direction = tx, ty, 0.07, float(rng.uniform(0.0, 2 * math.pi))
        for _ in range(min(x - 1, 5)):
            px, py = _beside(px, py, tyaw, float(rng.uniform(0.004, 0.016)), direction)
            cols.append((px, py, tyaw + float(rng.uniform(-0.2, 0.2)), [h]))
            h = min(0.12, h + 0.01)
            direction += float(rng.uniform(-0.6, 0.6))
    _scatter(rng, cols, x - len(cols), (R_MIN + 0.06, R_MAX - 0.04))
    blocks, made = _columns_into_blocks(cols)
    rename = {made[0]: "T", **{b: f"O{i}" for i, b in enumerate(made[1:], 1)}}
    for entry in blocks:
        entry["name"] = rename[entry["name"]]
        if "on" in entry:
            entry["on"] = rename[entry["on"]]
    return _document(name, "op", blocks, {"holding": "T"})


def generate_adversarial(family: str, x: int, seed: int, max_draws: int = 200) -> Problem:
    """An adversarial problem of ``family`` with ``x`` blocks, deterministic in ``seed`` (module docstring)."""
    if family not in FAMILIES:
        raise ValueError(f"unknown family {family!r} (choose from {', '.join(FAMILIES)})")
    if x < MIN_SIZE[family]:
        raise ValueError(f"{family} needs X >= {MIN_SIZE[family]}")
    patterns = PATTERNS[family]
    pattern = patterns[seed % len(patterns)]
    rng = np.random.default_rng([seed, x, FAMILIES.index(family), 7])
    name = f"{family.replace('_', '-')}-{x}-adv-{pattern.replace('_', '-')}-s{seed}"
    draw: Callable[[], dict[str, Any]] = (
        (lambda: _op_pattern(pattern, x, rng, name))
        if family == "op"
        else (lambda: _tower_pattern(pattern, family, x, rng, name))
    )
    for _ in range(max_draws):
        doc = draw()
        if len(doc["blocks"]) != x:
            continue
        try:
            problem = parse_problem(doc)
        except DocumentError:
            continue
        if _valid(problem):
            return problem
    raise GenerationError(
        f"no adversarial {family}-{x} ({pattern}) problem in {max_draws} draws (seed {seed})"
    )


__all__ = ["PATTERNS", "generate_adversarial"]
