"""The OSC's maths on Pinocchio alone: Jacobian, task inertia, null space, gravity, orientation error."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from dlgp_control.limits import TorqueLimiter
from dlgp_control.osc import OperationalSpaceController, OscGains, orientation_error, robust_inverse
from dlgp_control.panda import PandaModel
from dlgp_description.panda import HOME_Q, TAU_MAX
from dlgp_interfaces.transforms import Pose

Q_HOME = np.array(HOME_Q)


@pytest.fixture(scope="module")
def panda() -> PandaModel:
    return PandaModel()


def random_configurations(panda: PandaModel, count: int, seed: int = 0) -> list[np.ndarray]:
    """Random joint positions 0.2 rad inside the limits, away from singularities (σ_min(J M⁻¹ Jᵀ) > 0.005)."""
    rng = np.random.default_rng(seed)
    lo, hi = panda.q_lower + 0.2, panda.q_upper - 0.2
    out: list[np.ndarray] = []
    while len(out) < count:
        q = rng.uniform(lo, hi)
        kin = panda.compute(q, np.zeros(7))
        if np.linalg.eigvalsh(kin.J @ np.linalg.inv(kin.M) @ kin.J.T)[0] > 0.005:
            out.append(q)
    return out


def test_jacobian_matches_finite_differences_of_the_tcp_pose(panda: PandaModel) -> None:
    rng = np.random.default_rng(1)
    eps = 1e-6
    for q in random_configurations(panda, 10):
        J = panda.compute(q, np.zeros(7)).J
        dq = rng.normal(size=7)
        p0, R0 = panda.tcp_pose(q)
        p1, R1 = panda.tcp_pose(q + eps * dq)
        linear = (p1 - p0) / eps
        angular = pin.log3(R1 @ R0.T) / eps
        np.testing.assert_allclose(J[:3] @ dq, linear, atol=1e-5)
        np.testing.assert_allclose(J[3:] @ dq, angular, atol=1e-5)


def test_bias_acceleration_is_the_time_derivative_of_the_jacobian_times_velocity(panda: PandaModel) -> None:
    rng = np.random.default_rng(2)
    eps = 1e-7
    for q in random_configurations(panda, 5, seed=3):
        v = rng.normal(size=7)
        k0 = panda.compute(q, v)
        k1 = panda.compute(q + eps * v, v)
        np.testing.assert_allclose(k0.bias, (k1.J - k0.J) @ v / eps, atol=1e-4)


def test_tcp_of_the_home_posture_points_down_in_front_of_the_base(panda: PandaModel) -> None:
    p, R = panda.tcp_pose(Q_HOME)
    np.testing.assert_allclose(p, [0.3069, 0.0, 0.4869], atol=1e-3)
    np.testing.assert_allclose(R @ np.array([0.0, 0.0, 1.0]), [0.0, 0.0, -1.0], atol=1e-3)


def test_task_inertia_and_dynamically_consistent_null_space(panda: PandaModel) -> None:
    osc = OperationalSpaceController()
    for q in random_configurations(panda, 10, seed=4):
        kin = panda.compute(q, np.zeros(7))
        p, R = panda.tcp_pose(q)
        terms = osc.terms(kin, q, np.zeros(7), Pose(p, R))
        J, M = kin.J, kin.M
        Minv = np.linalg.inv(M)
        np.testing.assert_allclose(kin.Minv, Minv, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(M, M.T, atol=1e-12)
        N = terms.NT.T
        np.testing.assert_allclose(terms.Lambda @ (J @ Minv @ J.T), np.eye(6), atol=1e-6)
        np.testing.assert_allclose(terms.Lambda, terms.Lambda.T, atol=1e-9)
        np.testing.assert_allclose(J @ N, 0.0, atol=1e-7)  # null-space motions do not move the TCP
        np.testing.assert_allclose(terms.NT @ J.T, 0.0, atol=1e-7)  # task forces do not leak into it
        np.testing.assert_allclose(J @ Minv @ terms.NT, 0.0, atol=1e-7)  # null torques: no TCP accel
        np.testing.assert_allclose(N @ N, N, atol=1e-7)
        np.testing.assert_allclose(J @ terms.Jbar, np.eye(6), atol=1e-6)


def test_closed_loop_task_acceleration_is_the_commanded_one(panda: PandaModel) -> None:
    """Forward dynamics (ABA) under the OSC torque give J q̈ + J̇ q̇ = Kp e - Kd ẋ (decoupled task)."""
    rng = np.random.default_rng(5)
    gains = OscGains(max_linear_speed=1e3, max_angular_speed=1e3, integral_rate=0.0)
    osc = OperationalSpaceController(gains)
    for q in random_configurations(panda, 5, seed=6):
        v = 0.3 * rng.normal(size=7)
        kin = panda.compute(q, v)
        p, R = panda.tcp_pose(q)
        target = Pose(p + np.array([0.01, -0.02, 0.005]), pin.exp3(np.array([0.02, 0.0, -0.03])) @ R)
        terms = osc.terms(kin, q, v, target)
        ddq = pin.aba(panda.model, panda.data, q, v, terms.tau)
        task_accel = kin.J @ ddq + kin.bias
        expected = gains.kp * terms.error - gains.kd * kin.twist
        np.testing.assert_allclose(task_accel, expected, rtol=1e-6, atol=1e-6)


def test_feed_forward_makes_the_target_twist_the_velocity_goal(panda: PandaModel) -> None:
    """With the target's twist fed forward, forward dynamics give J q̈ + J̇ q̇ = Kp e + Kd (ẋ_target - ẋ),
    exactly wherever every eigenvalue of J M⁻¹ Jᵀ is above the singular threshold."""
    rng = np.random.default_rng(8)
    gains = OscGains(max_linear_speed=1e3, max_angular_speed=1e3, integral_rate=0.0)
    osc = OperationalSpaceController(gains)
    checked = 0
    for q in random_configurations(panda, 12, seed=9):
        v = 0.3 * rng.normal(size=7)
        kin = panda.compute(q, v)
        if np.linalg.eigvalsh(kin.J @ kin.Minv @ kin.J.T).min() < gains.singular_threshold:
            continue  # inside the singularity-robust region: not exact there, by design
        checked += 1
        p, R = panda.tcp_pose(q)
        target = Pose(p + np.array([0.004, 0.01, -0.003]), R)
        twist = np.concatenate([rng.normal(scale=0.1, size=3), rng.normal(scale=0.2, size=3)])
        terms = osc.terms(kin, q, v, target, target_twist=twist)
        ddq = pin.aba(panda.model, panda.data, q, v, terms.tau)
        expected = gains.kp * terms.error + gains.kd * (twist - kin.twist)
        np.testing.assert_allclose(kin.J @ ddq + kin.bias, expected, rtol=1e-6, atol=1e-6)
        # Zero feed-forward is no feed-forward.
        np.testing.assert_allclose(
            osc.terms(kin, q, v, target, target_twist=np.zeros(6)).tau, osc.terms(kin, q, v, target).tau
        )
    assert checked >= 4, checked


def test_gravity_compensation_holds_still_in_forward_dynamics(panda: PandaModel) -> None:
    osc = OperationalSpaceController(OscGains(integral_rate=0.0))
    q, v = Q_HOME.copy() + 0.1, np.zeros(7)
    p0, R0 = panda.tcp_pose(q)
    dt = 1e-3
    for _ in range(500):
        kin = panda.compute(q, v)
        tau = osc.terms(kin, q, v, Pose(p0, R0)).tau
        ddq = pin.aba(panda.model, panda.data, q, v, tau)
        v = v + dt * ddq
        q = q + dt * v
    p, R = panda.tcp_pose(q)
    assert np.linalg.norm(p - p0) < 1e-6
    assert np.linalg.norm(orientation_error(R0, R)) < 1e-6
    np.testing.assert_allclose(panda.compute(q, np.zeros(7)).h, panda.gravity(q), atol=1e-9)


def test_uncompensated_arm_falls(panda: PandaModel) -> None:
    """The previous test can fail: without the gravity torques the TCP drops within 0.2 s."""
    q, v = Q_HOME.copy(), np.zeros(7)
    p0, _ = panda.tcp_pose(q)
    for _ in range(200):
        ddq = pin.aba(panda.model, panda.data, q, v, np.zeros(7))
        v = v + 1e-3 * ddq
        q = q + 1e-3 * v
    assert panda.tcp_pose(q)[0][2] < p0[2] - 0.01


@pytest.mark.parametrize(
    ("axis", "angle"),
    [((1.0, 0.0, 0.0), 0.3), ((0.0, 1.0, 0.0), -1.0), ((0.0, 0.0, 1.0), 2.5), ((1.0, 1.0, 1.0), 3.0)],
)
def test_orientation_error_recovers_known_rotations(axis: tuple[float, float, float], angle: float) -> None:
    u = np.array(axis) / np.linalg.norm(axis)
    R = pin.exp3(np.array([0.4, -0.2, 1.1]))
    R_desired = pin.exp3(angle * u) @ R  # rotate by `angle` about world axis u
    np.testing.assert_allclose(orientation_error(R_desired, R), angle * u, atol=1e-9)
    np.testing.assert_allclose(orientation_error(R, R), 0.0, atol=1e-12)


def test_robust_inverse_is_exact_when_regular_and_bounded_at_a_singularity(panda: PandaModel) -> None:
    A = np.diag([2.0, 0.5, 4.0])
    np.testing.assert_allclose(robust_inverse(A, 1e-4), np.linalg.inv(A), rtol=1e-6)
    # Stretched arm (joints 2 and 4 straight): the TCP cannot move along the arm.
    q = np.array([0.0, 0.0, 0.0, -0.0698, 0.0, 3.3, 0.785])
    kin = panda.compute(q, np.zeros(7))
    Lambda_inv = kin.J @ np.linalg.inv(kin.M) @ kin.J.T
    assert np.linalg.cond(Lambda_inv) > 1e3
    Lambda = robust_inverse(Lambda_inv, 2e-3)
    assert np.all(np.isfinite(Lambda))
    assert np.linalg.norm(Lambda, 2) <= 1.0 / 2e-3 + 1e-6
    sigma, U = np.linalg.eigh(Lambda_inv)
    assert U[:, 0] @ Lambda @ U[:, 0] == pytest.approx(sigma[0] / 2e-3**2, rel=1e-3)


def test_velocity_saturation_bounds_the_attractor_speed(panda: PandaModel) -> None:
    """A 0.5 m step: the commanded acceleration at rest is that of a 0.4 m/s attractor, not of Kp·0.5 m."""
    gains = OscGains(integral_rate=0.0)
    osc = OperationalSpaceController(gains)
    q, v = Q_HOME.copy(), np.zeros(7)
    kin = panda.compute(q, v)
    p, R = panda.tcp_pose(q)
    terms = osc.terms(kin, q, v, Pose(p + np.array([0.0, 0.5, 0.0]), R))
    ddq = pin.aba(panda.model, panda.data, q, v, terms.tau)
    accel = kin.J[:3] @ ddq + kin.bias[:3]
    np.testing.assert_allclose(accel, [0.0, gains.kd[0] * gains.max_linear_speed, 0.0], atol=1e-6)


def test_torque_limiter_clips_rate_then_magnitude() -> None:
    limiter = TorqueLimiter()
    first = limiter(np.zeros(7), 1e-3)
    np.testing.assert_allclose(first, 0.0)
    step = limiter(np.full(7, 100.0), 1e-3)  # 1000 N·m/s for 1 ms: 1 N·m
    np.testing.assert_allclose(step, 1.0)
    for _ in range(200):
        out = limiter(np.array([100.0, -100.0, 50.0, 0.0, 100.0, -100.0, 5.0]), 1e-3)
    np.testing.assert_allclose(out, [87.0, -87.0, 50.0, 0.0, 12.0, -12.0, 5.0])
    assert np.all(np.abs(out) <= np.array(TAU_MAX))
    with pytest.raises(ValueError):
        limiter(np.full(7, np.nan), 1e-3)
