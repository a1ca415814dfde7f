"""The hand's rules as placement regions: the yaw wedge is exactly the wrist's window; a placement
behind a tall column keeps the arm clear of it."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from dlgp_interfaces.actions import Action, BlockTarget
from dlgp_interfaces.hand import PLACE_REL_MAX, REL_MIN, GraspSite, grasp_depth, wrist_allows
from dlgp_interfaces.problem import parse_problem
from dlgp_interfaces.transforms import wrap_angle
from dlgp_planner.grasps import column_neighbours, hand_yaw, pick_options
from dlgp_planner.hand_regions import placement_options, wedge_region
from dlgp_planner.miqp_solver import solve_miqp
from dlgp_planner.placement import table_placement_problem
from dlgp_planner.planar_solver import solve_planar
from dlgp_planner.state import WorldState
from support.problems import problem_document


@pytest.mark.parametrize("hand_yaw", [0.0, 1.2, -2.5, 3.0])
def test_the_wedge_forbids_exactly_the_azimuths_outside_the_wrists_window(hand_yaw: float) -> None:
    polygon = wedge_region(hand_yaw).polygon
    low = max(-PLACE_REL_MAX, REL_MIN)
    checked = 0
    for azimuth in np.linspace(-math.pi, math.pi, 721):
        point = 0.5 * np.array([math.cos(azimuth), math.sin(azimuth)])
        rel = wrap_angle(hand_yaw - azimuth)
        inside = _strictly_inside(polygon, point)
        if min(abs(rel - PLACE_REL_MAX), abs(rel - low)) > 1e-2:  # away from the window's edges
            assert inside == (not wrist_allows(rel, PLACE_REL_MAX)), (azimuth, rel)
            checked += 1
    assert checked > 700


def _strictly_inside(polygon: np.ndarray, point: np.ndarray) -> bool:
    """Whether ``point`` is inside the convex ccw ``polygon`` (strictly)."""
    n = len(polygon)
    for k in range(n):
        a, b = polygon[k], polygon[(k + 1) % n]
        if (b[0] - a[0]) * (point[1] - a[1]) - (b[1] - a[1]) * (point[0] - a[0]) <= 0.0:
            return False
    return True


def _tower_and_block() -> WorldState:
    """A 0.3 m column (three 10 cm blocks) at 0.45 m on the x axis and a 5 cm block X off to the side."""
    blocks = [
        {"name": "A", "height": 0.10, "pose": [0.45, 0.0, 0.0]},
        {"name": "B", "height": 0.10, "pose": [0.40, 0.30, 0.0]},
        {"name": "C", "height": 0.10, "pose": [0.40, -0.30, 0.0]},
        {"name": "X", "height": 0.05, "pose": [0.30, 0.35, 0.0]},
    ]
    doc = problem_document("tower-and-block", "op", blocks, {"holding": "X"})
    state = WorldState.initial(parse_problem(doc))
    return state.apply(Action("move", "B", BlockTarget("A"))).apply(Action("move", "C", BlockTarget("B")))


@pytest.mark.parametrize("solver", ["planar", "miqp"])
def test_a_placement_behind_a_tall_column_keeps_the_arm_clear_of_it(solver: str) -> None:
    """X is wanted 0.13 m beyond the column, on its radial line (the anchor): that is under the arm's
    wrist and forearm, whose footprint comes down on the column. The solvers' optimum with the arm's
    regions (release_regions: the column's arm shadow) lets X go where the arm clears the column;
    without them it would be right at the anchor, under the arm."""
    state = _tower_and_block()
    solve = solve_planar if solver == "planar" else solve_miqp
    anchor = np.array([0.58, 0.0])
    base = table_placement_problem(state, "X", [anchor])
    options = pick_options(state, "X")
    tower = column_neighbours(state, ("X",))
    ((_, column),) = [(b, n) for b, n in tower if b == "A"]
    spec = state.problem.block("X")
    tcp_z = spec.height - grasp_depth(spec.height)
    found = 0
    for k, prob in placement_options(state, "X", base, options):
        assert k is not None
        result = solve(prob)
        if not result.ok:
            continue
        found += 1
        assert result.u is not None
        site = GraspSite(float(result.u[0]), float(result.u[1]), hand_yaw(state.yaw("X"), k), tcp_z, 0.062)
        assert not site.blocked_by(column), (k, result.u)
        # without the arm's regions the same problem puts X under the arm
        bare = replace(
            prob, forbidden=[r for r in prob.forbidden if not r.name.startswith("arm(")], _halfplanes=None
        )
        loose = solve(bare)
        assert loose.ok and loose.u is not None
        at = GraspSite(float(loose.u[0]), float(loose.u[1]), site.hand_yaw, tcp_z, 0.062)
        assert at.part_touching(column) == "arm", (k, loose.u)
    assert found
