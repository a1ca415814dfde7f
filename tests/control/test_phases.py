"""A reach that stalls fails at once with its cause (``dlgp_control.phases.Reach``), on scripted
observations: far from its target, short of it without closing in, or at its position but turned (a
wrist at its joint limit), after
:data:`~dlgp_control.phases.STALL_TIME` of standing still, and never while it still makes progress."""

from __future__ import annotations

import numpy as np
import pytest
from dlgp_control.phases import STALL_TIME, Observation, Reach, Tolerance, joints_at_limits
from dlgp_description.panda import ARM_LOWER, HOME_Q
from dlgp_interfaces.transforms import Pose

TARGET = Pose.from_xyz_yaw(0.4, -0.1, 0.18, 0.0)
TOL = Tolerance(0.005, 0.04, 0.01)
AT_LIMIT = (*HOME_Q[:6], ARM_LOWER[6] - 0.003)


def run(
    tcp_at: list[Pose], q: tuple[float, ...] = tuple(HOME_Q), dt: float = 0.1
) -> tuple[float, str] | None:
    """Step a reach to :data:`TARGET` through TCP poses ``tcp_at`` (one per ``dt`` s, the TCP still:
    speed 0); the sim time and reason of its first failure, or None."""
    reach = Reach("approach", lambda obs: TARGET, 0.06, TOL, 8.0)
    for i, tcp in enumerate(tcp_at):
        obs = Observation(i * dt, tcp, 0.0, 0.06, {}, {}, q)
        if i == 0:
            reach.start(obs)
        setpoint = reach.setpoint(obs)
        reason = reach.failure(obs)
        if reason is not None:
            return obs.t, reason
        if reach.finished(obs, setpoint):
            return None
    return None


@pytest.mark.parametrize(
    ("height", "offset"),
    [
        (0.23, "50 mm from its target (-50 mm in height"),
        # within the far distance, beyond the 5 mm tolerance: a finger on a block's edge (Tower-8
        # seed 3 in the closed loop, reported only at the 8 s limit before)
        (0.189, "9 mm from its target (-9 mm in height"),
    ],
)
def test_a_tcp_held_short_of_its_target_fails_after_the_stall_time(height: float, offset: str) -> None:
    failed = run([Pose.from_xyz_yaw(0.4, -0.1, height, 0.0)] * 40)
    assert failed is not None
    t, reason = failed
    assert STALL_TIME <= t < STALL_TIME + 0.2
    assert f"approach stalled {offset}, 0 mm sideways)" in reason
    assert "the hand is held" in reason


def test_a_tcp_still_closing_in_on_its_target_is_not_stalled() -> None:
    # 14 mm short, closing in by 0.25 mm every 0.1 s (still by its speed) for 3.5 s, longer than the
    # stall time, and not yet within the tolerance at the end: progress, never a stall
    closing = [Pose.from_xyz_yaw(0.4, -0.1, 0.194 - 0.00025 * i, 0.0) for i in range(35)]
    assert 0.194 - 0.00025 * 34 - TARGET.position[2] > 0.005
    assert run(closing) is None


def test_a_wrist_at_its_limit_fails_at_once_naming_the_joint() -> None:
    turned = Pose.from_xyz_yaw(0.4, -0.1, 0.18, 0.3)  # at the position, 17 degrees off
    failed = run([turned] * 40, q=AT_LIMIT)
    assert failed is not None
    t, reason = failed
    assert t < STALL_TIME + 0.2, "reported after the stall time, not the 8 s phase limit"
    assert "approach stalled 17 deg from its target's orientation (0 mm from its position)" in reason
    assert "joint 7 at its lower limit (-2.90 rad)" in reason


def test_a_wrist_still_turning_toward_its_target_is_not_stalled() -> None:
    # the TCP stands still while the hand turns by 0.02 rad every 0.1 s: progress, never a stall
    turning = [Pose.from_xyz_yaw(0.4, -0.1, 0.18, 0.6 - 0.02 * i) for i in range(29)]
    assert run(turning) is None


def test_a_reach_within_its_tolerance_finishes_without_failing() -> None:
    assert run([Pose.from_xyz_yaw(0.4, -0.1, 0.182, 0.02)] * 5) is None


def test_joints_at_limits_names_only_those_at_a_limit() -> None:
    assert joints_at_limits(tuple(HOME_Q)) == []
    assert joints_at_limits(AT_LIMIT) == ["joint 7 at its lower limit (-2.90 rad)"]
    assert joints_at_limits(()) == []
    assert np.isclose(ARM_LOWER[6], -2.8973)
