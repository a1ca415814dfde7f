"""The null-space posture turned to face the target (``dlgp_control.posture``)."""

from __future__ import annotations

import math

import numpy as np
from dlgp_bench.control.scenarios import SIZE, problem_doc
from dlgp_bench.control.sim_runner import ClosedLoop, Trace
from dlgp_control.posture import MIN_RADIUS, facing_posture
from dlgp_description.panda import ARM_UPPER, HOME_Q
from dlgp_interfaces.actions import Action, TableTarget
from dlgp_interfaces.problem import parse_problem


def test_joint_1_faces_the_target_and_the_other_joints_keep_home() -> None:
    for azimuth in np.linspace(-2.5, 2.5, 11):
        r = 0.45
        posture = facing_posture(np.array([r * math.cos(azimuth), r * math.sin(azimuth), 0.1]))
        assert math.isclose(posture[0], azimuth, abs_tol=1e-12)
        np.testing.assert_array_equal(posture[1:], np.array(HOME_Q[1:]))


def test_the_posture_stays_within_joint_1_and_keeps_the_last_one_on_the_axis() -> None:
    behind = facing_posture(np.array([-0.4, 1e-9, 0.2]))
    assert behind[0] <= ARM_UPPER[0]
    previous = facing_posture(np.array([0.3, 0.3, 0.2]))
    on_axis = facing_posture(np.array([0.5 * MIN_RADIUS, 0.0, 0.6]), previous)
    np.testing.assert_array_equal(on_axis, previous)
    np.testing.assert_array_equal(facing_posture(np.zeros(3)), np.array(HOME_Q))


def test_a_descent_near_the_base_and_to_the_side_stays_over_the_block() -> None:
    """Tower-Tool-4 s4 of the closed-loop bench: B moved off A, C beside it, the arm parked at the ready
    pose, then A (4.1 cm, r = 0.354 m, 53 deg to the side) moved to the far side. On the fixed home
    posture the descent drifted 15 mm sideways 8 cm above the table and went back to the approach
    until the time ran out (in the closed loop, a finger tipped A over)."""
    doc = problem_doc(
        [
            {
                "name": "A",
                "marker_id": 0,
                "size": SIZE,
                "height": 0.04093,
                "pose": [0.2112, 0.28329, -0.58205],
            },
            {"name": "B", "marker_id": 1, "size": SIZE, "height": 0.04903, "on": "A"},
            {
                "name": "C",
                "marker_id": 2,
                "size": SIZE,
                "height": 0.06636,
                "pose": [0.2608, 0.25904, -0.58909],
            },
            {
                "name": "D",
                "marker_id": 3,
                "size": SIZE,
                "height": 0.06422,
                "pose": [0.74921, 0.26104, 0.43926],
            },
        ],
        tool=True,
    )
    loop = ClosedLoop(parse_problem(doc))
    executor = loop.controller.executor
    for name, pose in (("B", (0.21444, 0.37735, -0.58205)), ("C", (0.28025, 0.24204, -0.58909))):
        status = loop.run_action(Action("move", name, TableTarget(pose)), timeout=10.0)
        assert status["state"] == "done", status.get("reason")
    executor.set_stale_action(2.0)
    loop.run(8.0, lambda: executor.park_outcome is not None)
    assert executor.park_outcome == "parked"
    loop.trace = Trace()
    status = loop.run_action(Action("move", "A", TableTarget((0.51498, -0.01526, -0.58205))), timeout=10.0)
    assert status["state"] == "done", status.get("reason")
    assert abs(loop.body_xyz_yaw("A")[0] - 0.515) < 0.01
    phases = np.array([p or "" for p in loop.trace.phase])
    down = phases == "descend"
    sideways = np.linalg.norm(
        np.array(loop.trace.tcp)[down, :2] - np.array(loop.trace.target)[down, :2], axis=1
    )
    assert sideways.max() < 0.003, f"{1000 * sideways.max():.1f} mm sideways during the descent"
