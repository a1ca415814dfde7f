"""The TaskGraph's sub-goals for the hand: a column moved out of a grasp's way stays out of it; pulls
ordered before the tower takes their way, and no hook fetched for a pull without a stop."""

from __future__ import annotations

import math
import time
from typing import Any

from dlgp_interfaces.actions import Action, BlockTarget, TableTarget
from dlgp_interfaces.problem import parse_problem
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.generators import generate
from dlgp_planner.grasps import (
    blockers,
    grasp_conflicts,
    hand_violations,
    option_checks,
    pick_options,
    pick_site,
)
from dlgp_planner.planar_solver import solve_planar
from dlgp_planner.state import WorldState
from dlgp_planner.task_graph import Expansion, Step, TaskGraph
from support.problems import problem_document


def _boxed_in(offset: float) -> dict[str, Any]:
    """A 4 cm target with 10 cm neighbours ``offset`` away on both grasp axes."""
    blocks = [
        {"name": "T", "height": 0.04, "pose": [0.5, 0.0, 0.0]},
        {"name": "N", "height": 0.10, "pose": [0.5, offset, 0.0]},
        {"name": "E", "height": 0.10, "pose": [0.5 + offset, 0.0, 0.0]},
    ]
    return problem_document("boxed-in", "op", blocks, {"holding": "T"})


def _one_usable_axis() -> dict[str, Any]:
    """T (4 cm) goes onto D, 120 deg of azimuth away: of its two grasp axes only one also reaches the
    place (PLACE_REL_MAX), and the 10 cm N stands in that axis's way, 9.5 cm along the pads' axis; the
    other axis is clear at the pick."""
    yaw = math.radians(15.0)  # hand yaw of option 0; the pads close along yaw + 90 deg
    tx, ty = 0.5 * math.cos(math.radians(60.0)), 0.5 * math.sin(math.radians(60.0))
    along = yaw + math.pi / 2.0
    blocks = [
        {"name": "D", "height": 0.05, "pose": [tx, -ty, 0.0]},
        {"name": "T", "height": 0.04, "pose": [tx, ty, yaw]},
        {
            "name": "N",
            "height": 0.10,
            "pose": [tx + 0.095 * math.cos(along), ty + 0.095 * math.sin(along), yaw],
        },
    ]
    return problem_document("one-axis", "tower", blocks, {"tower": {"base": [tx, -ty], "order": ["D", "T"]}})


def test_a_neighbour_moved_out_of_the_only_usable_grasp_does_not_go_back_into_it() -> None:
    """The pick alone would let N block T's other axis or this one: the move T serves needs this one."""
    problem = parse_problem(_one_usable_axis())
    state = WorldState.initial(problem)
    move = Action("move", "T", BlockTarget("D"))
    checks = option_checks(state, "T", move.to, pick_options(state, "T"))
    usable_without_n = [c for c in checks if c.reachable]
    assert [c.at_pick for c in usable_without_n] == [("N",)]  # one reachable option, N in its way
    plan = dynamic_tree_search(problem)
    assert plan.solved, plan.reason
    assert [(a.kind, a.object) for a in plan.actions] == [("move", "N"), ("move", "T")]
    # N's first placement is the right one: no second move of N to merge, no backtrack
    assert plan.extra["merged"] == 0 and plan.extra["backtracks"] == 0, plan.extra
    after = state.apply(plan.actions[0])
    assert not grasp_conflicts(after, move)


def test_a_neighbour_moved_out_of_a_grasps_way_is_put_down_clear_of_that_grasp() -> None:
    for offset in (0.095, 0.11, 0.13):
        state = WorldState.initial(parse_problem(_boxed_in(offset)))
        graph = TaskGraph(solve_planar)
        exp = graph.expand(state)
        assert exp.feasible, exp.reason
        step = exp.steps[-1]
        assert step.kind == "move" and step.object in ("N", "E")
        assert step.keep_grasps, "the clearing step names the grasp it clears"
        assert isinstance(step.to, TableTarget)
        after = state.apply(step.action())
        cleared = [
            k
            for k in pick_options(state, "T")
            if step.object in blockers(state, pick_site(state, "T", k), ("T",))
        ]
        assert cleared
        for k in cleared:
            assert step.object not in blockers(after, pick_site(after, "T", k), ("T",)), (offset, k)


def _shadowed_tower() -> dict[str, Any]:
    """A tower of four 10 cm blocks at 0.45 m, its last block H standing on the table 0.11 m beyond
    the tower base, on the same radial line: once the tower is 0.2 m tall, the wrist and the forearm
    over H's pick come down on it (the arm's footprint), so H must move before B goes onto A."""
    blocks = [
        {"name": "A", "marker_id": 0, "height": 0.10, "pose": [0.45, 0.0, 0.0]},
        {"name": "B", "marker_id": 1, "height": 0.10, "pose": [0.40, 0.30, 0.0]},
        {"name": "C", "marker_id": 2, "height": 0.10, "pose": [0.40, -0.30, 0.0]},
        {"name": "H", "marker_id": 3, "height": 0.10, "pose": [0.56, 0.0, 0.0]},
    ]
    for b in blocks:
        b["size"] = 0.05
    doc = _boxed_in(0.1)
    doc.update(
        name="shadowed-tower",
        family="tower",
        blocks=blocks,
        goal={"tower": {"base": [0.45, 0.0], "order": ["A", "B", "C", "H"]}},
    )
    return doc


def test_a_goal_block_in_the_growing_towers_shadow_is_moved_out_of_it_first() -> None:
    """DTS must not build the tower up to H and then find H under the arm (it would have to take the
    tower apart): the place that would shadow H is a conflict, H moves first, out of the shadow of the
    tower as it stands at H's turn, and the plan keeps every hand rule (the arm's too)."""
    problem = parse_problem(_shadowed_tower())
    state = WorldState.initial(problem)
    # the rule's premise: with the tower at A-B, the arm over H's pick comes down on it
    tall = state.apply(Action("move", "B", BlockTarget("A")))
    reachable = [pick_site(tall, "H", k) for k in pick_options(tall, "H")]
    assert reachable and all("A" in blockers(tall, s, ("H",)) for s in reachable)
    plan = dynamic_tree_search(problem)
    assert plan.solved, plan.reason
    assert not hand_violations(state, plan.actions), hand_violations(state, plan.actions)
    moves = [(a.kind, a.object, a.to) for a in plan.actions]
    first_h = next(i for i, (_, o, _) in enumerate(moves) if o == "H")
    onto_tower = [i for i, (_, _, to) in enumerate(moves) if isinstance(to, BlockTarget)]
    assert isinstance(moves[first_h][2], TableTarget), moves  # H goes to the table first
    assert first_h < onto_tower[0], moves  # before the tower is two blocks tall
    # no block of the tower is ever taken back off it
    assert len(onto_tower) == 3, moves


def test_the_place_that_would_shadow_a_pending_goal_block_is_a_conflict() -> None:
    """B onto A makes the tower 0.2 m tall: H's pick (TCP 8 cm above the table) then has the wrist over
    the tower. Under the spec's rules (no hand) it is no conflict."""
    problem = parse_problem(_shadowed_tower())
    state = WorldState.initial(problem)
    graph = TaskGraph(solve_planar)
    conflicts = graph.conflicts(state, Action("move", "B", BlockTarget("A")))
    assert [(c.kind, c.object) for c in conflicts] == [("tower_shadow", "H")]
    assert not TaskGraph(solve_planar, rules="spec").conflicts(state, Action("move", "B", BlockTarget("A")))


# ----------------------------------------------------------------------------------- pulls (the hook)
def _tower_tool_8(seed: int) -> WorldState:
    return WorldState.initial(generate("tower_tool", 8, seed=seed))


def test_a_pull_whose_way_the_growing_tower_would_take_goes_before_the_block_stacked_there() -> None:
    """Tower-Tool-8 seed 84: A already stands on the base; C (7.6 cm) on A would make the column taller
    than the palm's floor in H's pull sweep, though A alone is not: the pull of H comes first."""
    state = _tower_tool_8(84)
    graph = TaskGraph(solve_planar, rules="panda")
    step = graph.succ_dagger(state)
    assert step is not None and step.object == "C" and step.to == BlockTarget("A")
    assert graph._target_in_pull_way(state, step, "H")
    assert not graph._target_in_pull_way(state, step, "G")
    chain = next(graph.chains(state, Expansion()))
    assert (chain[0].kind, chain[0].object) == ("pull", "H")
    # under the spec's rules (no palm) only the base block's step counts
    assert not TaskGraph(solve_planar, rules="spec")._target_in_pull_way(state, step, "H")


def test_the_hook_is_not_fetched_for_a_pull_that_will_have_no_stop_and_the_column_to_blame_goes() -> None:
    """Tower-Tool-8 seed 84 after D, A and C are moved out of H's way: at every stop of H's pull the arm
    taking H later would pass over the tall column of E and F, so the pull has no stop. With the hook
    in its holder the pull says so, naming E's column (not "hold the tool": the search would fetch the
    hook, find no stop and put it back), as it does with the hook in the hand; the sub-goal takes F,
    the column's top, away. Before, the search took 209 CPU s for this problem; 0.1 s now."""
    state = _tower_tool_8(84)
    for name, xy in (
        ("D", (0.6351982719844935, 0.23379262505269938)),
        ("A", (0.7155927548611162, 0.19062347232272606)),
        ("C", (0.5815692690371137, 0.4710739290460893)),
    ):
        state = state.apply(Action("move", name, TableTarget((*xy, state.yaw(name)))))
    graph = TaskGraph(solve_planar, rules="panda")
    pull = Step("pull", "H", None, "H into reach")
    for scene in (state, state.apply(Action("pick", "hook"))):
        candidates = list(graph.candidates(scene, pull, Expansion(), 3))
        assert [[(c.kind, c.blocker) for c in conflicts] for _, conflicts in candidates] == [
            [("pull_stop_hand_blocked", "E")]
        ]
        subs = graph.sub_goals(scene, pull, candidates[0][1])
        assert not isinstance(subs, str) and [(s.kind, s.object) for s in subs] == [("move", "F")]
    # under the spec's rules there are no hand regions to blame
    assert TaskGraph(solve_planar, rules="spec")._stop_blockers(state, "H", [], Expansion()) == []
    result = dynamic_tree_search(generate("tower_tool", 8, seed=84), timeout=60.0, clock=time.process_time)
    assert result.solved and result.extra["states"] < 500
    # a pull that has a stop still asks for the hook: the state before the first "pick hook" of
    # seed 75's plan
    problem = generate("tower_tool", 8, seed=75)
    plan = dynamic_tree_search(problem, timeout=60.0, clock=time.process_time).actions
    k = next(i for i, a in enumerate(plan) if (a.kind, a.object) == ("pick", "hook"))
    before = WorldState.initial(problem)
    for action in plan[:k]:
        before = before.apply(action)
    asked = list(
        graph.candidates(before, Step("pull", plan[k + 1].object, None, "into reach"), Expansion(), 3)
    )
    assert [[c.kind for c in conflicts] for _, conflicts in asked] == [["not_holding_tool"]]


def test_tower_tool_8_seed_75_is_planned_in_a_fraction_of_a_second() -> None:
    """It took 13 CPU s and 36 actions when placements could set a block down on the edge of a pull's
    sweep region with its body inside (the search parked C there three times)."""
    result = dynamic_tree_search(generate("tower_tool", 8, seed=75), timeout=60.0, clock=time.process_time)
    assert result.solved and result.makespan <= 30
    assert result.extra["states"] < 500
