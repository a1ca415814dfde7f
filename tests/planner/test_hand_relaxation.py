"""The hand's relaxation (the proofs that a block can never be taken) in states a closed loop meets:
the hook in the hand in the middle of a tool episode; pulls that the standing columns block (a stop
left, the hand's sweep) prove a grasp/pull deadlock; and the pull conditions are monotone (a column
that goes never blocks a pull), which is what makes the proof sound."""

from __future__ import annotations

import pytest
from dlgp_interfaces.actions import Action
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.generators import generate, generate_adversarial
from dlgp_planner.hand_relaxation import relax, relaxation_proof
from dlgp_planner.pull_reach import pull_hand_conflicts
from dlgp_planner.pull_stops import stops_left
from dlgp_planner.state import TABLE, WorldState


def _tool_episode_start() -> tuple[WorldState, list[str]]:
    """Tower-Tool-4 seed 0 just after the hook is picked (its plan pulls D first)."""
    p = generate("tower_tool", 4, 0)
    plan = dynamic_tree_search(p)
    assert plan.solved and plan.actions[0] == Action("pick", "hook")
    return WorldState.initial(p).apply(plan.actions[0]), [str(a) for a in plan.actions]


def test_the_hook_in_the_hand_is_kept_for_every_pull_of_the_relaxation() -> None:
    state, _ = _tool_episode_start()
    assert state.held == "hook"
    relaxation = relax(state)
    assert set(relaxation.removed) == set(state.problem.goal.order)  # type: ignore[union-attr]
    assert relaxation_proof(state) is None


def test_planning_from_the_middle_of_a_tool_episode_continues_it() -> None:
    """The planner node re-plans there after a disturbance (it used to say infeasible: 'D can never be
    taken'); with A teleported out of reach too, the same episode pulls both."""
    state, plan = _tool_episode_start()
    r = dynamic_tree_search(state.problem, initial=state)
    assert r.solved and [str(a) for a in r.actions] == plan[1:]
    moved = state.copy()
    moved.pose["A"] = (0.85, 0.25, state.pose["A"][2])
    r = dynamic_tree_search(state.problem, initial=moved)
    assert r.solved, r.reason
    kinds = [(a.kind, a.object) for a in r.actions]
    assert ("pull", "A") in kinds and kinds.index(("pull", "A")) < kinds.index(("place", "hook"))
    assert sum(k == ("place", "hook") for k in kinds) == 1  # one tool episode


def test_a_grasp_and_pull_deadlock_is_proved() -> None:
    """Tower-Tool-4 seed 2 under the Panda's rules: A and B stand side by side, B taller; B's grasps are
    blocked by A, A is obstructed by B, A's pulls have no stop clear of B and B's pull sweeps A. The
    search used to end ``exhausted``; the relaxation now proves it."""
    p = generate("tower_tool", 4, 2)
    state = WorldState.initial(p)
    relaxation = relax(state)
    assert "A" not in relaxation.removed and "B" not in relaxation.removed
    proof = relaxation_proof(state)
    assert proof is not None and "B can never be taken" in proof and "blocked by A" in proof
    r = dynamic_tree_search(p, rules="panda")
    assert r.status == "infeasible" and r.reason == proof


def _table_blocks(state: WorldState) -> list[str]:
    return [b for b in state.problem.block_names if state.support.get(b) == TABLE and state.is_clear(b)]


@pytest.mark.parametrize(("family", "x", "adversarial"), [("tower_tool", 4, False), ("tower_tool", 8, False),
                                                          ("tower_tool", 4, True)])  # fmt: skip
def test_a_column_that_goes_never_blocks_a_pull(family: str, x: int, adversarial: bool) -> None:
    """For every table block X and every other clear column c of 10 draws: without c, X keeps at least
    the stops it had and the hand's sweep meets nothing it did not meet."""
    checked = 0
    for seed in range(10):
        p = (generate_adversarial if adversarial else generate)(family, x, seed)
        state = WorldState.initial(p)
        for block in _table_blocks(state):
            stops, hand = stops_left(state, block), {str(c) for c in pull_hand_conflicts(state, block)}
            for other in state.columns():
                top = state.top_of(other)
                if other == block or top == block:
                    continue
                fewer = state.apply(Action("pick", top))  # gone, as the relaxation removes it
                fewer.support.pop(top)
                fewer.held = None
                assert stops_left(fewer, block) >= stops - 1e-12, (p.name, block, top)
                assert {str(c) for c in pull_hand_conflicts(fewer, block)} <= hand, (p.name, block, top)
                checked += 1
    assert checked > 50
