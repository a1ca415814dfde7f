"""The three benchmark families of the paper (docs/spec/geometry.md), as seeded generators.

- ``op`` (Obstructed Pick X): target T (height 0.04) and X-1 taller blocks (0.07-0.12 m); about 60 %
  of them form a cluster grown outward from T by adjacency, so that T and some obstacles are
  obstructed, possibly in chains; the rest stand free. Goal: holding T.
- ``tower`` (Tower X): X blocks (0.03-0.08 m) on the table or in stacks up to 3 high, with adjacent
  pairs so that at least one pick is obstructed, sometimes a column on the tower base. Goal: a tower at
  ``base`` in a random order.
- ``tower_tool`` (Tower-Tool X): as ``tower`` on a table reaching x = 1.0 m, with about X/4 (at least
  one) single blocks beyond r_max but within r_max + hook_reach, and the hook in its holder.

Each sample is checked against the family's rules (:func:`_conditions_hold`: an obstructed pick in
every problem, a block beyond reach in tower_tool); a sample that breaks them is drawn again from the
same seeded stream, so ``(family, X, seed)`` always gives the same problem. No planner is asked
whether a draw can be solved: that is for the planners to say (some cannot be, under the hand's rules).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from dlgp_interfaces.hook import resting_footprint
from dlgp_interfaces.problem import Problem, ToolSpec, parse_problem

from dlgp_planner.feasibility import obstructing_neighbours
from dlgp_planner.generators.scene import (
    CLEARANCE,
    EE_HOME,
    R_MAX,
    R_MIN,
    SIZE,
    WORKSPACE_X,
    WORKSPACE_Y,
    Column,
    SceneSampler,
    block_names,
)
from dlgp_planner.state import WorldState

FAMILIES = ("op", "tower", "tower_tool")
#: Smallest X of each family: at least one obstructed pick needs two blocks within reach.
MIN_SIZE = {"op": 2, "tower": 2, "tower_tool": 3}
HOOK_REACH = 0.30
HOLDER = (0.30, -0.55, 0.0)
TOOL_WORKSPACE_X = (0.15, 1.0)


class GenerationError(RuntimeError):
    """No valid problem could be drawn (the requested size does not fit the table)."""


def _document(
    name: str,
    family: str,
    blocks: list[dict[str, Any]],
    goal: dict[str, Any],
    workspace_x: tuple[float, float] = WORKSPACE_X,
    tool: dict[str, Any] | None = None,
) -> dict[str, Any]:
    doc: dict[str, Any] = {
        "format": "dlgp-problem/1",
        "name": name,
        "family": family,
        "workspace": {"x": list(workspace_x), "y": list(WORKSPACE_Y)},
        "reach": {"r_min": R_MIN, "r_max": R_MAX},
        "clearance": CLEARANCE,
        "ee_home": list(EE_HOME),
        "blocks": blocks,
        "goal": goal,
    }
    if tool is not None:
        doc["tool"] = tool
    return doc


def _r(v: float) -> float:
    return round(float(v), 5)


def _stack_entries(names: list[str], cols: list[Column], rng: np.random.Generator) -> list[dict[str, Any]]:
    entries = []
    k = 0
    for col in cols:
        below = None
        for h in col.heights:
            entry: dict[str, Any] = {"name": names[k], "marker_id": k, "size": SIZE, "height": _r(h)}
            if below is None:
                entry["pose"] = [_r(col.x), _r(col.y), _r(col.yaw)]
            else:
                entry["on"] = below
            entries.append(entry)
            below = names[k]
            k += 1
    del rng
    return entries


def _sample_op(x: int, rng: np.random.Generator, name: str) -> dict[str, Any]:
    s = SceneSampler(rng)
    target = s.free(r_range=(0.42, 0.62))
    if target is None:
        raise GenerationError("no room for the target")
    target.heights = [0.04]
    n_obst = x - 1
    n_cluster = round(0.6 * n_obst)
    cluster = [target]
    cols = [target]
    for i in range(n_obst):
        col = None
        if i < n_cluster:
            weights = np.array([3.0 if c is target else 1.0 for c in cluster])
            for _ in range(6):
                anchor = cluster[int(rng.choice(len(cluster), p=weights / weights.sum()))]
                col = s.adjacent(anchor)
                if col is not None:
                    break
            if col is not None:
                cluster.append(col)
        if col is None:
            col = s.free()
        if col is None:
            raise GenerationError("table too small for the obstacles")
        col.heights = [float(rng.uniform(0.07, 0.12))]
        cols.append(col)
    names = ["T"] + [f"O{i + 1}" for i in range(n_obst)]
    blocks = _stack_entries(names, cols, rng)
    return _document(name, "op", blocks, {"holding": "T"})


def _tower_columns(
    x: int, rng: np.random.Generator, s: SceneSampler, base: np.ndarray, far: int, on_base_prob: float
) -> list[Column]:
    # stack sizes: mostly single blocks, some stacks of 2-3
    sizes: list[int] = []
    left = x - far
    while left > 0:
        k = int(rng.choice([1, 2, 3], p=[0.85, 0.15, 0.0] if x <= 4 else [0.6, 0.28, 0.12]))
        k = min(k, left)
        sizes.append(k)
        left -= k
    cols: list[Column] = []
    if rng.uniform() < on_base_prob and sizes:
        col: Column | None = Column(float(base[0]), float(base[1]), s.yaw())
        assert col is not None
        s.columns.append(col)
        col.heights = [float(rng.uniform(0.03, 0.08)) for _ in range(sizes.pop())]
        cols.append(col)
    # keep the base region free for the rest
    s.keep_out.append((base, 0.13))
    n_pairs = max(1, round(len(sizes) * 0.3))
    for i, k in enumerate(sizes):
        col = None
        if i % 2 == 1 and i // 2 < n_pairs:
            col = s.adjacent(cols[-1]) if cols else None
        if col is None:
            col = s.free()
        if col is None:
            raise GenerationError("table too small for the blocks")
        col.heights = [float(rng.uniform(0.03, 0.08)) for _ in range(k)]
        cols.append(col)
    return cols


def _sample_tower(x: int, rng: np.random.Generator, name: str, with_tool: bool) -> dict[str, Any]:
    ang = rng.uniform(-0.5, 0.5)
    r = rng.uniform(0.45, 0.6)
    base = np.array([r * math.cos(ang), r * math.sin(ang)])
    workspace_x = TOOL_WORKSPACE_X if with_tool else WORKSPACE_X
    s = SceneSampler(rng, workspace_x=workspace_x)
    if with_tool:
        hook = ToolSpec("hook", HOOK_REACH, HOLDER)
        s.forbidden.append(resting_footprint(hook, margin=SIZE / math.sqrt(2) + CLEARANCE + 0.01))
        s.keep_out.append((np.array(HOLDER[:2]), 0.16))
    far = max(1, round(x / 4)) if with_tool else 0
    far_cols: list[Column] = []
    for _ in range(far):
        col = s.free(r_range=(R_MAX + 0.04, R_MAX + HOOK_REACH - 0.06))
        if col is None:
            raise GenerationError("no room for the far blocks")
        col.heights = [float(rng.uniform(0.03, 0.08))]
        far_cols.append(col)
        # keep the pull corridor clear
        direction = -np.array([col.x, col.y]) / math.hypot(col.x, col.y)
        for t in np.arange(0.0, 0.3, 0.04):
            s.keep_out.append((np.array([col.x, col.y]) + t * direction, 0.11))
    cols = _tower_columns(x, rng, s, base, far, on_base_prob=0.1 if x <= 4 else 0.25) + far_cols
    names = block_names(x)
    blocks = _stack_entries(names, cols, rng)
    order = [names[i] for i in rng.permutation(x)]
    goal = {"tower": {"base": [_r(base[0]), _r(base[1])], "order": order}}
    tool = {"name": "hook", "hook_reach": HOOK_REACH, "holder": list(HOLDER)} if with_tool else None
    family = "tower_tool" if with_tool else "tower"
    return _document(name, family, blocks, goal, workspace_x, tool)


def _conditions_hold(problem: Problem) -> bool:
    state = WorldState.initial(problem)
    tops = [state.top_of(b) for b in state.columns()]
    if problem.family in ("tower", "tower_tool") and not any(obstructing_neighbours(state, t) for t in tops):
        return False
    if problem.family == "op" and not obstructing_neighbours(state, "T"):
        return False
    if problem.family == "tower_tool":
        return any(math.hypot(*state.xy(b)) > problem.r_max for b in state.columns())
    return True


def generate(family: str, x: int, seed: int, max_draws: int = 200) -> Problem:
    """A problem of ``family`` with ``x`` blocks, deterministic in ``seed``: the first draw that meets
    the family's rules (:func:`_conditions_hold`). No planner is asked: whether it can be solved is
    for the planners to say."""
    if family not in FAMILIES:
        raise ValueError(f"unknown family {family!r} (choose from {', '.join(FAMILIES)})")
    if x < MIN_SIZE[family]:
        raise ValueError(
            f"{family} needs X >= {MIN_SIZE[family]} (an obstructed pick needs two blocks within reach"
            + (", and one block must be beyond reach" if family == "tower_tool" else "")
            + ")"
        )
    rng = np.random.default_rng([seed, x, FAMILIES.index(family)])
    name = f"{family.replace('_', '-')}-{x}-s{seed}"
    for _ in range(max_draws):
        try:
            if family == "op":
                doc = _sample_op(x, rng, name)
            else:
                doc = _sample_tower(x, rng, name, with_tool=family == "tower_tool")
        except GenerationError:
            continue
        problem = parse_problem(doc)
        if _conditions_hold(problem):
            return problem
    raise GenerationError(
        f"no {family}-{x} problem met the family's rules in {max_draws} draws (seed {seed})"
    )
