"""The outside generator (``dlgp-outside-gen``) against the project's own reading of the rules: its
draws load, meet their family's condition by the planner's rules too, stand apart, on the table and
off the hook; its gap is the spec's gap; the benches' rows name it."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from dlgp_bench.outside_generator import MIN_GAP, NoLayoutError, outside_problem, polygon_gap, square
from dlgp_bench.problem_rows import Row
from dlgp_interfaces.hook import resting_footprint
from dlgp_interfaces.problem import TowerGoal, parse_problem
from dlgp_planner import geometry as geo
from dlgp_planner.feasibility import obstructing_neighbours
from dlgp_planner.state import WorldState

BIN = Path(sys.executable).parent
"""The environment's scripts (the console scripts of the packages live beside its python)."""

ROWS = [("op", 2), ("op", 6), ("op", 12), ("tower", 2), ("tower", 8), ("tower_tool", 3), ("tower_tool", 8)]


def _inside(point: np.ndarray, polygon: np.ndarray) -> bool:
    edges = np.roll(polygon, -1, axis=0) - polygon
    rel = point - polygon
    return bool(np.all(edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0] >= 0.0))


@pytest.mark.parametrize(("family", "blocks"), ROWS)
def test_draws_load_and_meet_their_familys_condition_by_the_planners_rules(family: str, blocks: int) -> None:
    for seed in range(6):
        doc = outside_problem(family, blocks, seed)
        assert doc == outside_problem(family, blocks, seed), "deterministic in (family, X, seed)"
        problem = parse_problem(json.loads(json.dumps(doc)))
        state = WorldState.initial(problem)
        assert len(problem.blocks) == blocks and problem.family == family
        columns = state.columns()
        m = problem.size / math.sqrt(2.0)
        for i, a in enumerate(columns):
            (x, y), yaw = state.xy(a), state.yaw(a)
            assert problem.workspace_x[0] + m <= x <= problem.workspace_x[1] - m
            assert problem.workspace_y[0] + m <= y <= problem.workspace_y[1] - m
            r = math.hypot(x, y)
            assert problem.r_min <= r <= problem.r_max + (0.3 if family == "tower_tool" else 0.0)
            for b in columns[i + 1 :]:
                gap = geo.footprint_gap(state.xy(a), yaw, state.xy(b), state.yaw(b), problem.size)
                assert gap >= MIN_GAP - 1e-6, f"{problem.name}: {a} and {b} {gap:.4f} m apart"
            if problem.tool is not None:
                hook = resting_footprint(problem.tool)
                assert not any(_inside(c, hook) for c in square(x, y, yaw, problem.size)), f"{a} on the hook"
                assert (
                    math.hypot(x - problem.tool.holder[0], y - problem.tool.holder[1]) >= geo.HOLDER_CLEARANCE
                )
        if family == "op":
            assert obstructing_neighbours(state, "T"), f"{problem.name}: T is not obstructed"
        else:
            assert isinstance(problem.goal, TowerGoal)
            assert any(obstructing_neighbours(state, state.top_of(c)) for c in columns)
        if family == "tower_tool":
            assert any(math.hypot(*state.xy(c)) > problem.r_max for c in columns)


def test_polygon_gap_is_the_specs_gap() -> None:
    rng = np.random.default_rng(7)
    for _ in range(300):
        a, b = rng.uniform(-0.1, 0.1, 2), rng.uniform(-0.1, 0.1, 2)
        ya, yb = rng.uniform(-math.pi, math.pi, 2)
        mine = polygon_gap(square(*a, ya, 0.05), square(*b, yb, 0.05))
        assert mine == pytest.approx(geo.footprint_gap(a, ya, b, yb, 0.05), abs=1e-9)


def test_bad_arguments_are_refused() -> None:
    with pytest.raises(ValueError, match="unknown family"):
        outside_problem("stack", 4, 0)
    with pytest.raises(ValueError, match=r"3\.\.40 blocks"):
        outside_problem("tower_tool", 2, 0)
    assert issubclass(NoLayoutError, RuntimeError)


def test_the_command_writes_a_problem_that_dlgp_plan_reads(tmp_path: Path) -> None:
    out = tmp_path / "p.json"
    done = subprocess.run(
        [str(BIN / "dlgp-outside-gen"), "tower", "4", "--seed", "3", "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    plan = subprocess.run(
        [str(BIN / "dlgp-plan"), str(out), "--rules", "spec", "-o", str(tmp_path / "plan.json")],
        capture_output=True,
        text=True,
    )
    assert plan.returncode in (0, 1, 3), plan.stderr  # solved, infeasible (proved) or exhausted: a verdict
    bad = subprocess.run([str(BIN / "dlgp-outside-gen"), "op", "1"], capture_output=True, text=True)
    assert bad.returncode == 2 and "2..40 blocks" in bad.stderr


def test_rows_name_their_generator() -> None:
    assert Row.parse("out:tower_tool-4") == Row("out", "tower_tool", 4)
    assert Row.parse("adv:op-6").title == "adv OP-6" and Row.parse("op-6").title == "OP-6"
    assert Row.parse("out:tower-8").title == "out Tower-8" and Row.parse("out:tower-8").key == "out:tower-8"
    assert Row.parse("out:op-6").problem(0).name == "outside-op-6-s0"
    for bad in ("op", "op-x", "new:op-6", "stack-3"):
        with pytest.raises(ValueError, match="expected family-X"):
            Row.parse(bad)
