"""The hook's holder as a fixture of the pull's sweep (``dlgp_planner.pull_reach``): the rails stay on
the table when the hook is taken, and a pull whose handle, fingers or foot would sweep into them is
refused or stopped short, since the rails cannot be moved. Adversarial Tower-Tool-4 seed 4 was planned
with such a pull: in MuJoCo the handle and pad rode onto the left rail and the drag stalled 117 mm short.
The rails' rectangles are checked against the MuJoCo model (one source: ``dlgp_interfaces.hook``).
And the regions placements keep out of for a future pull agree with the rule that judges a column in
that pull's way."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from dlgp_interfaces.actions import Action, TableTarget
from dlgp_interfaces.hook import HOOK_GAP, HookGeometry, holder_rails
from dlgp_interfaces.problem import parse_problem
from dlgp_planner.generators import generate, generate_adversarial
from dlgp_planner.placement import ForbiddenRegion
from dlgp_planner.pull_reach import pull_hand_conflicts, pull_reach, pull_sweep, sweep_regions
from dlgp_planner.state import WorldState
from dlgp_sim.hook import HOLDER_BODY
from dlgp_sim.scene_builder import build_scene
from support.problems import problem_document


def _seed4_before_the_pull() -> WorldState:
    """Adversarial Tower-Tool-4 seed 4 with the hook in the hand, C moved as its old plan did: B at
    r = 0.78 m, beside the holder's rails on the pull's line."""
    problem = generate_adversarial("tower_tool", 4, 4)
    state = WorldState.initial(problem)
    state = state.apply(Action("move", "C", TableTarget((0.52023, 0.23542, -0.41657))))
    return state.apply(Action("pick", "hook"))


def test_a_pull_whose_handle_crosses_the_rails_is_refused_naming_them() -> None:
    state = _seed4_before_the_pull()
    assert pull_sweep(state, "B").fixture_stop(state) <= 0.0
    conflicts = pull_hand_conflicts(state, "B")
    assert any("holder's rails" in c.detail and c.blocker is None for c in conflicts), conflicts
    # the old plan's pull, 0.16 m inward, is refused too
    old = TableTarget((0.496234836, -0.374643661, -0.41364))
    assert any("holder's rails" in c.detail for c in pull_hand_conflicts(state, "B", old))


def test_the_same_pull_mirrored_away_from_the_holder_is_not_touched_by_the_rule() -> None:
    state = _seed4_before_the_pull()
    x, y, yaw = state.pose["B"]
    state.pose["B"] = (x, -y, yaw)  # the other side of the x axis, 1 m from the holder
    assert math.isinf(pull_sweep(state, "B").fixture_stop(state))
    assert not any("holder's rails" in c.detail for c in pull_hand_conflicts(state, "B"))


def test_a_pull_toward_the_rails_stops_before_them() -> None:
    """B at (0.95, -0.60): its sweep meets the rails only after 7.7 cm of the pull, and that is where
    the pull must stop (``stop_limit``, which cuts the pull's placement line in ``restrict_pull``, read
    by DTS and the full optimisation)."""
    state = _seed4_before_the_pull()
    state.pose["B"] = (0.95, -0.60, state.pose["B"][2])
    stop = pull_sweep(state, "B").fixture_stop(state)
    assert 0.05 < stop < 0.1
    del state.support["A"], state.pose["A"]  # A (at (0.81, -0.56)) would be in the way too
    _, s_max = pull_sweep(state, "B").stop_limit(state, "B")
    assert s_max == pytest.approx(stop)


@pytest.mark.parametrize("seed", [0, 3])
def test_the_rails_are_the_simulators(seed: int) -> None:
    problem = generate("tower_tool", 4, seed)
    assert problem.tool is not None
    model = build_scene(problem)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, HOLDER_BODY)
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == body]
    expected = sorted(holder_rails(problem.tool), key=lambda r: float(r[:, 1].mean()))
    assert len(geoms) == len(expected) == 2
    corners = []
    for g in geoms:
        centre, rot, half = data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3), model.geom_size[g]
        local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half[:2]
        corners.append(local @ rot[:2, :2].T + centre[:2])
        assert 2.0 * half[2] == pytest.approx(HookGeometry().rail_height)
    corners.sort(key=lambda r: float(r[:, 1].mean()))
    for got, want in zip(corners, expected, strict=True):
        assert sorted(map(tuple, np.round(got, 6))) == sorted(map(tuple, np.round(want, 6)))


def _far_blocks(state: WorldState) -> list[str]:
    p = state.problem
    return [
        b
        for b in p.block_names
        if state.support[b] == "table" and math.hypot(*state.xy(b)) > p.r_max + 1e-9 and state.is_clear(b)
    ]


@pytest.mark.parametrize("seed", range(6))
def test_a_block_set_down_outside_the_sweep_regions_is_never_in_that_pulls_way(seed: int) -> None:
    """``sweep_regions`` (what placements keep out of) against ``PullSweep.reached_at`` (what judges a
    column in the way): a single block put down with its centre anywhere outside the regions of a
    pending pull, for its own height, never stands in the way of that pull as far as ``r_to_min``;
    one inside a region is in the way somewhere. Until 2026-12-24 the regions were not grown by the
    block's radius, and a block parked on a region's edge still blocked the pull (Tower-Tool-8
    seed 75)."""
    problem = generate("tower_tool", 8, seed=seed)
    state = WorldState.initial(problem)
    far = _far_blocks(state)
    movable = [b for b in problem.block_names if b not in far and state.is_clear(b)]
    assert far and movable
    rng = np.random.default_rng(seed)
    checked = inside = 0
    for b in far:
        s_far = math.hypot(*state.xy(b)) - pull_reach(problem).r_to_min
        for c in movable:
            regions = [
                ForbiddenRegion.from_polygon("s", poly)
                for poly in sweep_regions(state, b, problem.block(c).height)
            ]
            for _ in range(40):
                xy = np.asarray(state.xy(b)) * rng.uniform(0.3, 1.0) + rng.normal(0.0, 0.08, 2)
                moved = state.apply(
                    Action("move", c, TableTarget((float(xy[0]), float(xy[1]), state.yaw(c))))
                )
                if moved.column_height(c) != problem.block(c).height:
                    continue
                blocked = pull_sweep(moved, b).reached_at(moved, b).get(c, math.inf) <= s_far
                outside = all(float(r.depth(xy.reshape(1, 2))[0]) >= 0.0 for r in regions)
                checked += 1
                inside += not outside
                assert not (outside and blocked), (b, c, xy)
    assert checked > 100 and inside > 10


def _block_behind(distance: float, side: float = 0.0) -> WorldState:
    """G at r = 0.80 m on the x axis, F ``distance`` further out (and ``side`` to its left), both
    beyond reach; the hook in the hand."""
    blocks = [
        {"name": "A", "height": 0.05, "pose": [0.45, 0.3, 0.0]},
        {"name": "G", "height": 0.06, "pose": [0.80, 0.0, 0.0]},
        {"name": "F", "height": 0.08, "pose": [0.80 + distance, side, 0.0]},
    ]
    doc = problem_document(
        "behind", "tower_tool", blocks, {"tower": {"base": [0.5, 0.0], "order": ["A", "G"]}}
    )
    state = WorldState.initial(parse_problem(doc))
    return state.apply(Action("pick", "hook"))


def test_a_column_where_the_pad_comes_down_behind_the_block_stops_the_pull() -> None:
    """Outside Tower-Tool-8 seed 12: F 11 cm behind G on its line; in MuJoCo the pad came down on F and
    the drag stalled at once. The landing rectangle (pad and foot, 2.5 cm beyond G's far face) meets
    F's footprint, so the pull is refused naming F; 20 cm behind, or 25 cm to the side, F is clear."""
    state = _block_behind(0.11)
    t0, t1, e0, e1 = pull_sweep(state, "G").landing()
    assert t0 < 0.80 + 0.025 + HOOK_GAP < t1 and e0 < 0.0 < e1
    assert [c.blocker for c in pull_hand_conflicts(state, "G")] == ["F"]
    assert pull_hand_conflicts(_block_behind(0.20), "G") == []
    assert pull_hand_conflicts(_block_behind(0.11, 0.25), "G") == []


def test_the_placements_of_a_future_pull_keep_out_of_where_its_pad_comes_down() -> None:
    """``sweep_regions`` holds the landing too, grown by the circumscribed radius: a block put down 11
    cm behind G is inside it, 20 cm behind outside."""
    state = _block_behind(0.20)
    regions = [ForbiddenRegion.from_polygon("sweep", poly) for poly in sweep_regions(state, "G", 0.05)]
    inside = np.array([[0.91, 0.0]])
    outside = np.array([[1.0, 0.0]])
    assert any(float(r.depth(inside)[0]) < 0.0 for r in regions)
    assert not any(float(r.depth(outside)[0]) < 0.0 for r in regions)
