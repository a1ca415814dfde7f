"""The hand's relaxation (the proofs that a block can never be taken) in states a closed loop meets:
the hook in the hand in the middle of a tool episode."""

from __future__ import annotations

from dlgp_interfaces.actions import Action
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.generators import generate
from dlgp_planner.hand_relaxation import relax, relaxation_proof
from dlgp_planner.state import WorldState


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
