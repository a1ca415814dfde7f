"""The velocity estimate of a moving target (``dlgp_control.target_velocity``)."""

from __future__ import annotations

import numpy as np
import pytest
from dlgp_control.target_velocity import TargetVelocity

VELOCITY = np.array([0.08, -0.05, 0.0])  # m/s


def _run(
    estimator: TargetVelocity, start: float, seconds: float, origin: np.ndarray, hold: float
) -> np.ndarray:
    """Feed a target moving at VELOCITY, seen every ``hold`` s and held in between, at 1 kHz."""
    estimate = np.zeros(3)
    seen = origin.copy()
    seen_at = -np.inf
    for k in range(round(seconds * 1000)):
        t = start + k * 1e-3
        if t - seen_at >= hold - 1e-9:
            seen, seen_at = origin + VELOCITY * (t - start), t
        estimate = estimator.update(t, seen)
    return estimate


@pytest.mark.parametrize("hold", [1e-3, 1 / 30])
def test_velocity_of_a_target_seen_at_the_camera_rate(hold: float) -> None:
    estimate = _run(TargetVelocity(), 0.0, 0.5, np.array([0.5, 0.0, 0.2]), hold)
    np.testing.assert_allclose(estimate, VELOCITY, atol=0.1 * float(np.linalg.norm(VELOCITY)))


def test_zero_until_the_window_fills_and_for_a_target_at_rest() -> None:
    est = TargetVelocity(window=0.15, min_span=0.06)
    assert np.all(_run(est, 0.0, 0.05, np.zeros(3), 1e-3) == 0.0)  # 50 ms of history: too short
    rng = np.random.default_rng(0)
    est = TargetVelocity()
    out = [
        est.update(1e-3 * k, np.array([0.5, 0.0, 0.1]) + rng.normal(scale=1e-4, size=3)) for k in range(300)
    ]
    assert all(np.all(v == 0.0) for v in out)  # 0.1 mm of pose noise stays inside the deadband


def test_a_jump_or_time_going_back_forgets_the_history() -> None:
    est = TargetVelocity()
    assert np.linalg.norm(_run(est, 0.0, 0.3, np.zeros(3), 1e-3)) > 0.05
    assert np.all(est.update(0.301, np.array([0.5, 0.5, 0.5])) == 0.0)  # jumped 0.7 m: a new target
    est = TargetVelocity()
    _run(est, 0.0, 0.3, np.zeros(3), 1e-3)
    assert np.all(est.update(0.1, np.zeros(3)) == 0.0)  # the clock went back (a new sim run)


def test_speed_is_capped() -> None:
    est = TargetVelocity(max_speed=0.2, jump=1.0)
    out = np.zeros(3)
    for k in range(200):
        out = est.update(1e-3 * k, np.array([1.0 * 1e-3 * k, 0.0, 0.0]))  # 1 m/s
    assert np.linalg.norm(out) == pytest.approx(0.2)


def test_bad_window() -> None:
    with pytest.raises(ValueError):
        TargetVelocity(window=0.05, min_span=0.1)
