"""The reach table (``dlgp_description.reach``): what inverse kinematics says, and what the controller does."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_bench.control.sim_runner import track_pose
from dlgp_bench.reach_map import reach_cell, solve_ik
from dlgp_bench.sim.example_problems import single_block
from dlgp_control.panda import PandaModel
from dlgp_description.panda import HOME_Q
from dlgp_description.reach import reach_table
from dlgp_interfaces.transforms import Pose, top_down_hand
from dlgp_sim.simulation import Simulation


def test_table_shape_and_conservative_interpolation() -> None:
    table = reach_table()
    assert table.r_lo.shape == table.r_hi.shape == (len(table.heights), len(table.rel_yaws))
    reached = np.isfinite(table.r_lo)
    assert np.all(table.r_lo[reached] < table.r_hi[reached])
    # the heights the arm does not reach at all (the walk's start is out of reach) are empty rows
    assert np.all(~reached[np.asarray(table.heights) >= 0.8])
    assert np.all(reached[np.asarray(table.heights) <= 0.6])
    lo, hi = table.interval(0.02, 0.0)
    assert (lo, hi) == (table.r_lo[1, 0], table.r_hi[1, 0])
    # between grid heights the interval is linear in z; between grid yaws, the intersection
    mid_lo, mid_hi = table.interval(0.03, 0.1)
    assert mid_lo == pytest.approx(0.5 * max(table.r_lo[1, 0:2]) + 0.5 * max(table.r_lo[2, 0:2]))
    assert mid_hi == pytest.approx(0.5 * min(table.r_hi[1, 0:2]) + 0.5 * min(table.r_hi[2, 0:2]))
    assert table.interval(-0.01, 0.0)[0] == math.inf and not table.reaches(0.5, 0.9, 0.0)
    assert table.reaches(lo + 0.01, 0.02, 0.0, margin=0.005) and not table.reaches(lo - 0.001, 0.02, 0.0)
    # a relative yaw of 2 pi is a relative yaw of 0
    assert table.interval(0.02, 2.0 * math.pi) == (lo, hi)


@pytest.mark.parametrize(("z", "k"), [(0.02, 0), (0.10, 2), (0.30, 12)])
def test_table_is_what_inverse_kinematics_finds(z: float, k: int) -> None:
    """Recomputed from the home posture by continuation, a cell agrees with the committed table to 1 cm."""
    table = reach_table()
    model = PandaModel()
    yaw = table.rel_yaws[k]
    q0 = solve_ik(model, np.array([0.45, 0.0, z]), 0.0, np.array(HOME_Q), table.joint_margin)
    assert q0 is not None
    for step in (
        range(1, k + 1) if k <= len(table.rel_yaws) // 2 else range(len(table.rel_yaws) - 1, k - 1, -1)
    ):
        q0 = solve_ik(model, np.array([0.45, 0.0, z]), table.rel_yaws[step], q0, table.joint_margin)
        assert q0 is not None
    lo, hi = reach_cell(model, z, yaw, q0, 0.45, 0.01, table.joint_margin)
    row = table.heights.index(z)
    assert lo == pytest.approx(table.r_lo[row, k], abs=0.01)
    assert hi == pytest.approx(table.r_hi[row, k], abs=0.01)
    # at other azimuths the same radii are (not) reached: the reach turns with joint 1
    for azimuth in (-0.8, 0.8):
        c, s = math.cos(azimuth), math.sin(azimuth)
        inside = (lo + 0.01) * np.array([c, s, 0.0]) + np.array([0.0, 0.0, z])
        assert (
            solve_ik(model, inside, azimuth + yaw, q0_at(model, azimuth, z, yaw), table.joint_margin)
            is not None
        )


def q0_at(model: PandaModel, azimuth: float, z: float, yaw: float) -> np.ndarray:
    """A solution at r = 0.45 and ``azimuth`` on the home branch (seeded by turning joint 1)."""
    seed = np.array(HOME_Q)
    seed[0] += azimuth
    q = solve_ik(model, np.array([0.45 * math.cos(azimuth), 0.45 * math.sin(azimuth), z]), azimuth, seed, 0.0)
    assert q is not None
    q = solve_ik(
        model, np.array([0.45 * math.cos(azimuth), 0.45 * math.sin(azimuth), z]), azimuth + yaw, q, 0.0
    )
    assert q is not None
    return q


def test_the_controller_reaches_the_inner_edge_and_not_beyond() -> None:
    """The operational-space controller (posture: home) gets the TCP, pointing down with its x axis
    radial, to 1 cm inside the table's inner edge at table height, and not 3 cm outside it."""
    table = reach_table()
    z = 0.02
    lo, _ = table.interval(z, 0.0)
    panda = PandaModel()
    errors = {}
    for r in (lo + 0.01, lo - 0.03):
        sim = Simulation(single_block(0.05, 0.05, (0.6, 0.5, 0.0)))
        above = Pose(np.array([r, 0.0, 0.25]), top_down_hand(0.0))
        goal = Pose(np.array([r, 0.0, z]), top_down_hand(0.0))
        track_pose(sim, panda, lambda t, p=above: p, 2.5)
        _, rows = track_pose(sim, panda, lambda t, p=goal: p, 2.5)
        errors[r] = float(np.linalg.norm(rows[-1][:3]))
        sim.close()
    assert errors[lo + 0.01] < 0.002
    assert errors[lo - 0.03] > 0.005


def test_the_annulus_is_the_intersection_of_the_windows_intervals_to_the_bit() -> None:
    """``annulus`` (all the window's yaws at once, in numpy) is exactly the intersection of
    ``interval`` over the table's yaw steps in the window: the planner's plans do not depend on which."""
    table = reach_table()
    step = 2.0 * math.pi / len(table.rel_yaws)
    rng = np.random.default_rng(3)
    heights = [*table.heights, *rng.uniform(-0.05, 0.8, 400)]
    for z in heights:
        for max_rel in (0.0, 0.4, math.pi / 2.0 - 0.1, math.pi / 2.0, 3.0 * math.pi / 4.0):
            for centre in (0.0, math.pi, float(rng.uniform(-3.0, 3.0))):
                count = math.ceil(max_rel / step - 1e-9)
                intervals = [table.interval(z, centre + k * step) for k in range(-count, count + 1)]
                expected = (max(lo for lo, _ in intervals), min(hi for _, hi in intervals))
                assert table.annulus(z, max_rel, centre) == expected, (z, max_rel, centre)


def test_the_memoised_annulus_is_the_computed_one() -> None:
    """The memo returns what the table computes, for inputs met before and new ones alike."""
    from dlgp_description.reach import reach_table

    table = reach_table()
    rng = np.random.default_rng(4)
    for _ in range(200):
        z = float(rng.choice(table.heights)) if rng.random() < 0.5 else float(rng.uniform(0.0, 0.5))
        max_rel, centre = float(rng.uniform(0.0, 1.5)), float(rng.uniform(-1.0, 1.0))
        direct = table._annulus(z, max_rel, centre)
        assert table.annulus(z, max_rel, centre) == direct
        assert table.annulus(z, max_rel, centre) == direct  # the memo's answer
