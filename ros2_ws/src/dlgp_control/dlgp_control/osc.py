"""Khatib's operational-space controller (OSC) for the TCP of a torque-controlled arm.

With ``Kinematics`` from :mod:`dlgp_control.panda` (world frame, Jacobian rows = linear then angular):

    Λ = (J M⁻¹ Jᵀ)⁻¹                   task-space inertia (singularity-robust inverse, below)
    J̄ = M⁻¹ Jᵀ Λ                       dynamically consistent generalised inverse of J
    Nᵀ = I - Jᵀ J̄ᵀ                     null-space projector for torques (J M⁻¹ Nᵀ = 0)
    a* = Kp ∘ e - Kd ∘ ẋ               desired task acceleration (m/s², rad/s²), velocity-saturated
    τ = Jᵀ Λ (a* - J̇ q̇) + h + Nᵀ M (kq (q_posture - q) - dq q̇)

``e`` stacks the position error (m) and the orientation error log(R_d Rᵀ) (rad, world axes); ``h`` are
Pinocchio's Coriolis, centrifugal and gravity torques. Because the task force is scaled by Λ, the closed
loop along every task direction is ë = -Kd ė - Kp e: the gains are a natural frequency ω (rad/s) and a
damping ratio ζ, Kp = ω² (1/s²), Kd = 2ζω (1/s). The posture task is shaped the same way through M and
acts only in the null space. Velocity saturation (Khatib 1987): the attractor's velocity (Kp/Kd) e is
scaled down to at most ``max_linear_speed`` / ``max_angular_speed``, so large steps are run at a
bounded speed and arrive without overshoot.

Singularity handling: Λ⁻¹ = U diag(σ) Uᵀ is inverted as U diag(1/σ) Uᵀ where σ >= σ_min and as
σ/σ_min² below (continuous at σ_min): exact away from singularities, bounded by 1/σ_min near them, and
fading the task force to zero along directions that the arm cannot move in. σ are eigenvalues of
J M⁻¹ Jᵀ (1/kg along translations, 1/(kg·m²) along rotations); on the Panda they range from about
0.007 to 150 in the workspace and fall to 4e-5 with the arm stretched out. σ_min is 0.01 (it was
0.002): near the inner edge of the reach, low over the table about 0.3 m from the base, lifting a block
with 0.002 drove the wrist into its 12 N·m limits and the TCP 3 cm down instead of up (Tower-8 seeds
3 and 4 of the execute bench dropped a block there); 0.01 carries both out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from dlgp_description.panda import HOME_Q
from dlgp_interfaces.transforms import Pose

from dlgp_control.panda import Kinematics, Mat, Vec


@dataclass(frozen=True)
class OscGains:
    """Gains of the OSC. Frequencies in rad/s, ratios dimensionless, speeds in m/s and rad/s.

    ``integral_rate`` (1/s³) adds ∫ e dt on the position error (clamped to ``integral_limit``, m·s), for
    what the model does not know: a held block's weight, joint friction of the real arm. It integrates
    only while the position error is below ``integral_zone`` (m), so that it does not wind up in transit.
    """

    position_frequency: float = 20.0
    position_damping: float = 1.0
    orientation_frequency: float = 20.0
    orientation_damping: float = 1.0
    posture_frequency: float = 4.0
    posture_damping: float = 1.0
    max_linear_speed: float = 0.4
    max_angular_speed: float = 1.2
    integral_rate: float = 400.0
    integral_limit: float = 0.01
    integral_zone: float = 0.01
    singular_threshold: float = 1e-2

    @property
    def kp(self) -> Vec:
        """Task stiffness per unit inertia (1/s²), six entries: x, y, z, rx, ry, rz."""
        wp, wr = self.position_frequency, self.orientation_frequency
        return np.array([wp * wp] * 3 + [wr * wr] * 3)

    @property
    def kd(self) -> Vec:
        """Task damping per unit inertia (1/s), six entries."""
        dp = 2.0 * self.position_damping * self.position_frequency
        dr = 2.0 * self.orientation_damping * self.orientation_frequency
        return np.array([dp] * 3 + [dr] * 3)


def orientation_error(rotation_desired: Mat, rotation: Mat) -> Vec:
    """Rotation vector (rad, world axes) that turns ``rotation`` into ``rotation_desired``: log(R_d Rᵀ)."""
    return np.array(pin.log3(rotation_desired @ rotation.T), dtype=float)


def robust_inverse(matrix: Mat, threshold: float) -> Mat:
    """Singularity-robust inverse of a symmetric positive semi-definite matrix (see the module doc)."""
    sigma, U = np.linalg.eigh(matrix)
    sigma = np.clip(sigma, 0.0, None)
    safe = np.maximum(sigma, threshold)
    inverse = np.where(sigma >= threshold, 1.0 / safe, sigma / (threshold * threshold))
    return np.asarray((U * inverse) @ U.T)


@dataclass(frozen=True)
class OscTerms:
    """The pieces of one OSC evaluation: the joint torques to send and the terms behind them.

    ``Lambda`` (6x6, kg and kg·m²) task inertia, ``Jbar`` (7x6) dynamically consistent inverse,
    ``NT`` (7x7) torque null-space projector, ``error`` (6: m, rad), ``tau`` (7, N·m) before limits.
    """

    Lambda: Mat
    Jbar: Mat
    NT: Mat
    error: Vec
    tau: Vec


class OperationalSpaceController:
    """Computes joint torques that drive the TCP to a target pose, with a posture in the null space."""

    def __init__(self, gains: OscGains | None = None, posture: Vec | None = None) -> None:
        self.gains = gains or OscGains()
        self.posture: Vec = np.array(HOME_Q if posture is None else posture, dtype=float)
        """Joint positions (rad) the null space pulls toward; ``ArmController`` turns it to face each
        target (:func:`dlgp_control.posture.facing_posture`)."""
        self._integral: Vec = np.zeros(3)

    def reset_integral(self) -> None:
        """Forget the accumulated position error (after a jump of the target)."""
        self._integral = np.zeros(3)

    def terms(
        self,
        kin: Kinematics,
        q: Vec,
        v: Vec,
        target: Pose,
        dt: float = 0.0,
        max_speed: float | None = None,
        target_twist: Vec | None = None,
    ) -> OscTerms:
        """One OSC step at joint state ``q`` (rad), ``v`` (rad/s); ``dt`` (s) advances the integral;
        ``max_speed`` (m/s) lowers the linear speed cap for this step; ``target_twist`` (6,: linear m/s,
        angular rad/s, world frame) is the target's own velocity, fed forward into the velocity goal so
        that a moving target is tracked without the lag a pure attractor has (kd/kp x speed)."""
        gains = self.gains
        linear_cap = gains.max_linear_speed if max_speed is None else min(max_speed, gains.max_linear_speed)
        M, J, Minv = kin.M, kin.J, kin.Minv
        Lambda = robust_inverse(J @ Minv @ J.T, gains.singular_threshold)
        Jbar = Minv @ J.T @ Lambda
        NT = np.eye(M.shape[0]) - J.T @ Jbar.T

        error = np.concatenate(
            [target.position - kin.position, orientation_error(target.rotation, kin.rotation)]
        )
        kp, kd = gains.kp, gains.kd
        if dt > 0.0 and float(np.linalg.norm(error[:3])) < gains.integral_zone:
            limit = gains.integral_limit
            self._integral = np.clip(self._integral + error[:3] * dt, -limit, limit)
        # Khatib's velocity saturation: the attractor velocity (kp/kd) e, capped per part.
        velocity_goal = kp / kd * error
        if target_twist is not None:
            velocity_goal = velocity_goal + np.asarray(target_twist, dtype=float)
        for part, vmax in ((slice(0, 3), linear_cap), (slice(3, 6), gains.max_angular_speed)):
            speed = float(np.linalg.norm(velocity_goal[part]))
            if speed > vmax:
                velocity_goal[part] *= vmax / speed
        accel = kd * (velocity_goal - kin.twist)
        accel[:3] += gains.integral_rate * self._integral
        force = Lambda @ (accel - kin.bias)

        wn, zeta = gains.posture_frequency, gains.posture_damping
        posture_accel = wn * wn * (self.posture - q) - 2.0 * zeta * wn * v
        tau = J.T @ force + kin.h + NT @ (M @ posture_accel)
        return OscTerms(Lambda=Lambda, Jbar=Jbar, NT=NT, error=error, tau=tau)
