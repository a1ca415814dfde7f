"""Layouts of the outside generator (``dlgp-outside-gen``, committed as problem files) on which DTS under
the Panda's rules ended ``exhausted`` or ran out of time although a plan exists, or had no proof where
none exists, each with the rule that now answers it: a re-grasp on the way to a target no grasp taken
where the block stands reaches; the tower that must not take a goal block's last grasp axis (put on
the base, or grown); the columns where a pull's sweep ends before every stop, moved first; and the
removal relaxation's proofs for pulls with no stop on fixed ground, blocks beyond r_max, and a pad
that would come down on a column."""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest
from dlgp_interfaces.actions import BlockTarget, TableTarget
from dlgp_interfaces.problem import Problem, load_problem
from dlgp_planner import tower_shadow
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.grasps import hand_violations
from dlgp_planner.state import WorldState
from dlgp_planner.task_graph import TaskGraph
from dlgp_planner.validate import validate_plan

DATA = Path(__file__).resolve().parents[1] / "support" / "data" / "outside"


def _problem(name: str) -> Problem:
    return load_problem(DATA / f"{name}.json")


def _planned(problem: Problem, search: str = "tree") -> list:
    result = dynamic_tree_search(problem, rules="panda", search=search, timeout=30.0)
    assert result.solved, result.reason
    assert validate_plan(problem, result.actions).ok
    assert hand_violations(WorldState.initial(problem), result.actions) == []
    return result.actions


@pytest.mark.parametrize("search", ["tree", "greedy"])
def test_a_block_no_grasp_of_which_reaches_the_tower_is_put_down_and_taken_again(search: str) -> None:
    """Tower-4 seed 41: the base at azimuth -67 deg, the blocks at +34 to +47 deg. No grasp option the
    arm takes where C and D stand reaches the tower; each goes down on the way and is taken again."""
    actions = _planned(_problem("outside-tower-4-s41"), search)
    regrasps = [
        a.object
        for a, b in itertools.pairwise(actions)
        if a.object == b.object and isinstance(a.to, TableTarget) and isinstance(b.to, BlockTarget)
    ]
    assert {"C", "D"} <= set(regrasps)


def test_without_the_regrasp_the_search_finds_no_plan(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(TaskGraph, "_regrasp_helps", staticmethod(lambda state, step: False))
    result = dynamic_tree_search(_problem("outside-tower-4-s41"), rules="panda", timeout=30.0)
    assert result.status == "exhausted" and "grasp_unreachable" in result.reason


def test_the_bottom_block_is_not_put_where_it_takes_a_goal_blocks_last_grasp() -> None:
    """Tower-4 seed 117: D on the base would block B's one free grasp axis, while C (obstructed by B)
    blocks the other; B moves before D goes to the base."""
    problem = _problem("outside-tower-4-s117")
    actions = _planned(problem)
    objects = [a.object for a in actions]
    base_move = next(
        i
        for i, a in enumerate(actions)
        if a.object == "D"
        and isinstance(a.to, TableTarget)
        and abs(a.to.pose[0] - problem.goal.base[0]) < 1e-3
    )  # type: ignore[union-attr]
    assert "B" in objects[:base_move]


def test_without_the_last_grasp_rule_the_search_does_not_plan_them(monkeypatch: pytest.MonkeyPatch) -> None:
    """Switched off (the tower's shadow alone, the rule of before), these searches come back without a
    plan: the rule is what plans them."""
    original = tower_shadow._tower_takes

    def shadow_only(before: WorldState, after: WorldState, block: str, tower: str) -> bool:
        now = tower_shadow._in_the_way(after, block)
        was = tower_shadow._in_the_way(before, block)
        shadowed = bool(now) and all(tower in b for b in now.values())
        return shadowed and not (bool(was) and all(tower in b for b in was.values()))

    monkeypatch.setattr(tower_shadow, "_tower_takes", shadow_only)
    for name in ("outside-tower-4-s117", "outside-tower-8-s1"):
        result = dynamic_tree_search(_problem(name), rules="panda", timeout=30.0)
        assert not result.solved, name
    monkeypatch.setattr(tower_shadow, "_tower_takes", original)
    assert dynamic_tree_search(_problem("outside-tower-8-s1"), rules="panda", timeout=30.0).solved


def test_a_grown_tower_does_not_take_the_last_axis_of_a_block_still_to_come() -> None:
    """Tower-8 seed 1: E at the base would block H's option 0 while G holds option 1; H is moved out
    before E goes to the base, and the plan is valid under the hand's rules."""
    actions = _planned(_problem("outside-tower-8-s1"))
    objects = [a.object for a in actions]
    first_h = objects.index("H")
    e_to_base = next(i for i, a in enumerate(actions) if a.object == "E" and i > objects.index("E"))
    assert first_h < e_to_base


def test_columns_where_a_pulls_sweep_ends_before_every_stop_are_moved_first() -> None:
    """Tower-Tool-8 seed 58: A (r = 0.84 m) is the tower's bottom block, and the base lies beside its
    pull's line, so every stop between r = 0.58 and 0.73 m is in the base's keep-out; the stops nearer
    the base are cut off by the hand's sweep meeting E, then H. DTS moves them and pulls A further."""
    actions = _planned(_problem("outside-tower-tool-8-s58"))
    pull = next(i for i, a in enumerate(actions) if a.kind == "pull" and a.object == "A")
    assert {"E", "H"} <= {a.object for a in actions[:pull]}


def test_without_the_sweeps_end_the_pull_is_a_dead_end(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(TaskGraph, "_sweep_end_blocker", lambda self, state, obj, problems, exp: [])
    result = dynamic_tree_search(_problem("outside-tower-tool-8-s58"), rules="panda", timeout=30.0)
    assert result.status == "exhausted" and "no stop once the hook is in the hand" in result.reason


@pytest.mark.parametrize(
    ("name", "why"),
    [
        # every stop of C's ray lies on the resting hook (its holder mirrored to y = +0.43 m)
        ("outside-tower-tool-4-s40", "no stop on its ray clear of the holder, the resting hook"),
        # D (r = 0.77 m) is beyond r_max, and its pull's pad would come down on E behind it
        ("outside-tower-tool-8-s1", "too_far object=D"),
        # G's pad would come down on F, 11 cm behind it (in MuJoCo the drag stalled at once)
        ("outside-tower-tool-8-s12", "the hand or the hook would meet F"),
    ],
)
def test_layouts_that_no_plan_carries_out_are_proved_so_at_once(name: str, why: str) -> None:
    """Each of these ran to the time limit (or was planned with a pull that stalled in MuJoCo)."""
    result = dynamic_tree_search(_problem(name), rules="panda", timeout=30.0)
    assert result.status == "infeasible" and why in result.reason, result.reason
    assert result.time_s < 1.0
