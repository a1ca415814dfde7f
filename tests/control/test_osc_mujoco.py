"""The OSC on the MuJoCo Panda of dlgp_sim: static accuracy and a 0.3 m reach (issue 6 targets)."""

from __future__ import annotations

import math
from pathlib import Path

import dlgp_interfaces
import numpy as np
import pytest
from dlgp_bench.control.sim_runner import track_pose
from dlgp_control.panda import PandaModel
from dlgp_description.panda import TAU_RATE_MAX
from dlgp_interfaces.problem import Problem, load_problem
from dlgp_interfaces.transforms import Pose, top_down_hand
from dlgp_sim.simulation import Simulation

FIG3 = Path(dlgp_interfaces.__file__).parent / "problems" / "fig3.json"


@pytest.fixture(scope="module")
def problem() -> Problem:
    return load_problem(FIG3)


@pytest.fixture(scope="module")
def panda() -> PandaModel:
    return PandaModel()


@pytest.mark.parametrize(
    ("xyz", "yaw"),
    [
        ((0.45, 0.0, 0.25), 0.0),
        ((0.55, 0.25, 0.12), 0.6),
        ((0.35, -0.35, 0.30), -0.9),
        ((0.65, -0.1, 0.08), 0.3),
    ],
)
def test_static_target_error_within_2_mm_and_1_degree(
    problem: Problem, panda: PandaModel, xyz: tuple[float, float, float], yaw: float
) -> None:
    sim = Simulation(problem)
    target = Pose(np.array(xyz), top_down_hand(yaw))
    _, rows = track_pose(sim, panda, lambda t: target, 3.0)
    final = rows[-200:]  # the last 0.2 s
    assert np.max(np.linalg.norm(final[:, :3], axis=1)) <= 0.002
    assert np.max(np.degrees(final[:, 3])) <= 1.0
    assert np.max(rows[:, 4]) <= 1.0 + 1e-9  # never beyond the Franka's torque limits
    assert np.max(rows[:, 5]) <= TAU_RATE_MAX + 1e-6


@pytest.mark.parametrize("direction", [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, -0.6, -0.8), (-0.6, 0.6, 0.5)])
def test_a_03_m_reach_settles_within_1_5_s_without_overshoot(
    problem: Problem, panda: PandaModel, direction: tuple[float, float, float]
) -> None:
    sim = Simulation(problem)
    start, _ = sim.tcp_pose()
    u = np.array(direction) / np.linalg.norm(direction)
    target = Pose(start + 0.3 * u, top_down_hand(0.0))
    times, rows = track_pose(sim, panda, lambda t: target, 2.5)
    error = np.linalg.norm(rows[:, :3], axis=1)
    outside = np.nonzero(error > 0.002)[0]
    settle = times[outside[-1]] if outside.size else 0.0
    overshoot = float(np.max(rows[:, :3] @ u))  # displacement beyond the target along the reach
    assert settle <= 1.5, f"settles after {settle:.3f} s"
    assert overshoot <= 0.01, f"overshoot {overshoot:.4f} m"
    assert math.degrees(float(rows[-1, 3])) <= 1.0


def test_feed_forward_tracks_a_circle_seen_at_30_hz(problem: Problem, panda: PandaModel) -> None:
    """A target circling at 0.1 m/s, shown to the controller at the camera's 30 Hz: the estimated
    velocity fed forward cuts the tracking error from the pure attractor's lag (~8 mm) to under 2 mm."""
    speed, radius = 0.1, 0.1
    omega = speed / radius
    rms = {}
    for feed in (False, True):
        sim = Simulation(problem)
        centre, _ = sim.tcp_pose()

        def on_circle(t: float, c: np.ndarray = centre) -> Pose:
            return Pose(
                c + radius * np.array([math.cos(omega * t) - 1.0, math.sin(omega * t), 0.0]),
                top_down_hand(0.0),
            )

        times, rows = track_pose(
            sim, panda, on_circle, 1.0 + math.pi / omega, feed_forward=feed, sample_period=1 / 30
        )
        late = np.linalg.norm(rows[times > 1.0, :3], axis=1)
        rms[feed] = float(np.sqrt(np.mean(late**2)))
    assert rms[False] > 5e-3, rms  # the lag without feed-forward: kd/kp x speed and more
    assert rms[True] < 2e-3, rms
