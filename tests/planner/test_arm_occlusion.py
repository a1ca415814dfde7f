"""What the arm hides from the camera (``dlgp_planner.arm_occlusion``), against MuJoCo's own rays: at the
arm postures the controller settles in, every block top one of whose points a ray from the camera
meets the robot's geometry on its way is called hidden, and the tops called hidden are not many more
than those; the segment distance against sampling."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from dlgp_bench.arm_clearance_map import solve_posture_ik
from dlgp_control.panda import PandaModel
from dlgp_description.panda import HOME_Q
from dlgp_planner.arm_occlusion import _segment_distance, arm_hides
from dlgp_sim.panda_model import panda_spec

CAMERA = (0.5, 0.0, 1.177)
"""The default camera of the generated problems (above the workspace's centre)."""
SIZE = 0.05
"""The tops' side (m)."""
TCPS = [(0.307, 0.0, 0.487), (0.53, 0.02, 0.45), (0.45, 0.2, 0.08), (0.6, -0.3, 0.15), (0.35, 0.45, 0.2)]
FALSE_ALARMS = 0.6
"""Of the tops called hidden, at most this share may be seen whole by every ray (measured: 0.36)."""


def test_segment_distance_matches_sampling() -> None:
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, 401)
    for _ in range(200):
        p0, p1, q0, q1 = (tuple(rng.uniform(-1, 1, 3)) for _ in range(4))
        distance, s = _segment_distance(p0, p1, q0, q1)
        ps = np.array(p0) + t[:, None] * (np.array(p1) - np.array(p0))
        qs = np.array(q0) + t[:, None] * (np.array(q1) - np.array(q0))
        sampled = np.min(np.linalg.norm(ps[:, None, :] - qs[None, :, :], axis=2))
        assert distance <= sampled + 1e-9 and distance >= sampled - 0.01, (distance, sampled)
        on_p = np.array(p0) + s * (np.array(p1) - np.array(p0))
        assert np.min(np.linalg.norm(qs - on_p, axis=1)) <= distance + 0.01


@pytest.fixture(scope="module")
def robot() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = panda_spec().compile()
    return model, mujoco.MjData(model)


def _ray_hits(model: mujoco.MjModel, data: mujoco.MjData, target: np.ndarray) -> bool:
    start = np.array(CAMERA)
    vec = target - start
    length = float(np.linalg.norm(vec))
    geom = np.zeros(1, dtype=np.int32)
    hit = mujoco.mj_ray(model, data, start, vec / length, None, 1, -1, geom)
    return 0.0 <= hit < length - 1e-6


def test_every_top_a_ray_finds_covered_is_called_hidden(robot: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, data = robot
    pin_model = PandaModel()
    hidden_truth = called = false_alarms = 0
    half = SIZE / 2.0
    offsets = [(dx, dy) for dx in (-half, 0.0, half) for dy in (-half, 0.0, half)]
    for tcp in TCPS:
        q = solve_posture_ik(pin_model, np.array(tcp), math.atan2(tcp[1], tcp[0]), np.array(HOME_Q))
        assert q is not None, tcp
        data.qpos[:7] = q
        data.qpos[7:9] = 0.04
        mujoco.mj_forward(model, data)
        for x in np.arange(0.15, 0.86, 0.05):
            for y in np.arange(-0.6, 0.61, 0.05):
                for z_top in (0.04, 0.12):
                    covered = any(
                        _ray_hits(model, data, np.array([x + dx, y + dy, z_top])) for dx, dy in offsets
                    )
                    flagged = arm_hides(CAMERA, tcp, (float(x), float(y), z_top), half * math.sqrt(2.0))
                    hidden_truth += covered
                    called += flagged
                    false_alarms += flagged and not covered
                    assert flagged or not covered, f"top at ({x:.2f}, {y:.2f}, {z_top}) covered, TCP {tcp}"
    share = false_alarms / max(called, 1)
    print(f"{hidden_truth} tops covered, {called} called hidden, {share:.2f} of those seen whole")
    assert hidden_truth > 50
    assert share <= FALSE_ALARMS


def test_the_hook_hides_what_lies_beyond_the_tcp() -> None:
    tcp = (0.45, 0.0, 0.05)
    beyond = (0.68, 0.0, 0.04)  # 0.23 m out along the radial line, under the hook's foot
    assert not arm_hides(CAMERA, tcp, beyond, 0.035)
    assert arm_hides(CAMERA, tcp, beyond, 0.035, hook_reach=0.3)
