"""The hand's rules around a block that a pull has left where it is (``dlgp_planner.grasps``): its
position and yaw are known only to the drag's precision, so the planner keeps more room around it
(:data:`~dlgp_interfaces.hand.PULL_END_SLACK`) and keeps its grasps off the wrist window's edge
(:data:`~dlgp_interfaces.hand.PULL_YAW_MARGIN`); the controller checks the same rules at the block's
real pose with no slack. The scene: D pulled in from r = 0.93 m to (0.55, 0) on the x axis, flush with
the pull's heading (radial)."""

from __future__ import annotations

import math

import numpy as np
from dlgp_interfaces.actions import Action, BlockTarget, HolderTarget, TableTarget
from dlgp_interfaces.hand import PLAN_SLACK, PULL_END_SLACK, GraspSite, Neighbour, grasp_depth, grasp_opening
from dlgp_interfaces.problem import parse_problem
from dlgp_planner.grasps import column_neighbours, hand_yaw, pick_options, pick_site
from dlgp_planner.hand_regions import placement_options
from dlgp_planner.placement import table_placement_problem
from dlgp_planner.planar_solver import solve_planar
from dlgp_planner.state import WorldState
from support.problems import problem_document

PULLED_TO = (0.55, 0.0)
MEASURED_SIDEWAYS = 0.0188
"""The largest sideways end error of the pulls measured (adversarial Tower-Tool-4 seed 3's D)."""


def _initial() -> WorldState:
    blocks = [
        {"name": "D", "height": 0.09, "pose": [0.93, 0.0, 0.0]},
        {"name": "E", "height": 0.05, "pose": [0.30, 0.35, 0.0]},
        {"name": "F", "height": 0.04, "pose": [0.30, -0.35, 0.0]},
    ]
    goal = {"tower": {"base": [0.5, 0.3], "order": ["E", "D", "F"]}}
    return WorldState.initial(parse_problem(problem_document("pulled", "tower_tool", blocks, goal)))


def _pulled() -> WorldState:
    pull = Action("pull", "D", TableTarget((*PULLED_TO, 0.0)))
    return _initial().apply(Action("pick", "hook")).apply(pull).apply(Action("place", "hook", HolderTarget()))


def _placed_there() -> WorldState:
    """D put down by the hand at the same place and yaw (flush with radial): precise."""
    return _initial().apply(Action("move", "D", TableTarget((*PULLED_TO, 0.0))))


def test_a_pulled_block_is_grown_as_a_neighbour_and_grasped_with_more_room_until_taken() -> None:
    pulled = _pulled()
    assert pulled.left_by_pull("D") and not pulled.left_by_pull("E")
    sizes = {b: n.size for b, n in column_neighbours(pulled)}
    assert math.isclose(sizes["D"], 0.05 + 2.0 * PULL_END_SLACK) and math.isclose(sizes["E"], 0.05)
    assert math.isclose(pick_site(pulled, "D", 0).slack, PLAN_SLACK + PULL_END_SLACK)
    assert math.isclose(pick_site(pulled, "E", 0).slack, PLAN_SLACK)
    moved = pulled.apply(Action("move", "D", TableTarget((0.5, -0.2, 0.3))))
    assert not moved.left_by_pull("D")
    assert math.isclose({b: n.size for b, n in column_neighbours(moved)}["D"], 0.05)
    on_e = pulled.apply(Action("move", "D", BlockTarget("E")))
    assert not on_e.left_by_pull("D")
    assert math.isclose(pick_site(on_e, "D", 0).slack, PLAN_SLACK)


def test_a_pulled_block_flush_with_radial_is_not_grasped_on_the_wrist_windows_edge() -> None:
    # flush with radial, two of its hand yaws are at exactly +-90 degrees from radial
    assert sorted(pick_options(_placed_there(), "D")) == [0, 1, 3]
    assert pick_options(_pulled(), "D") == [0]


def _placements_next_to_d(state: WorldState) -> dict[int, np.ndarray]:
    """Where the planner puts E, with each grasp option, when it wants it right beside D (anchor 6 cm
    from D across the radial line)."""
    anchor = np.array([PULLED_TO[0], PULLED_TO[1] + 0.06])
    base = table_placement_problem(state, "E", [anchor])
    out = {}
    for k, prob in placement_options(state, "E", base, pick_options(state, "E")):
        result = solve_planar(prob)
        if result.ok and result.u is not None and k is not None:
            out[k] = result.u
    return out


def _hit_by_an_imprecise_d(state: WorldState, u: np.ndarray, k: int) -> list[float]:
    """Directions (deg) in which D, ended :data:`MEASURED_SIDEWAYS` off ``PULLED_TO``, is touched by the
    hand releasing E at ``u`` (the controller's check: no slack)."""
    spec = state.problem.block("E")
    tcp_z = spec.height - grasp_depth(spec.height)
    site = GraspSite(float(u[0]), float(u[1]), hand_yaw(state.yaw("E"), k), tcp_z, grasp_opening(spec.size))
    top = state.problem.block("D").height
    hit = []
    for deg in range(0, 360, 15):
        a = math.radians(deg)
        x, y = PULLED_TO[0] + MEASURED_SIDEWAYS * math.cos(a), PULLED_TO[1] + MEASURED_SIDEWAYS * math.sin(a)
        if site.blocked_by(Neighbour(x, y, 0.0, 0.05, top)):
            hit.append(float(deg))
    return hit


def test_a_place_beside_a_pulled_block_keeps_clear_of_it_wherever_the_drag_left_it() -> None:
    pulled = _pulled().apply(Action("pick", "E"))
    placed = _placed_there().apply(Action("pick", "E"))  # D put down there by the hand: precise
    near_pulled, near_placed = _placements_next_to_d(pulled), _placements_next_to_d(placed)
    assert near_pulled and set(near_pulled) == set(near_placed)
    for k, u in near_pulled.items():
        assert _hit_by_an_imprecise_d(pulled, u, k) == [], k
    # beside the block the hand put down, the palm comes closer: with D a measured pull's error off
    # there, the hand would touch it (the extra room is the pull's, not the rules')
    closer = [k for k, u in near_placed.items() if _hit_by_an_imprecise_d(placed, u, k)]
    assert closer
    assert all(np.linalg.norm(near_placed[k] - near_pulled[k]) > 0.005 for k in closer)
