"""Hostile disturbances and numerical blow-ups on the ROS-free simulation core."""

from __future__ import annotations

import logging
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from dlgp_bench.sim.example_problems import single_block
from dlgp_sim.disturbance_limits import (
    MAX_SPEED,
    MAX_WRENCH_DURATION,
    MAX_WRENCH_FORCE,
    MAX_WRENCH_TORQUE,
)
from dlgp_sim.mujoco_log import LOGGER_NAME
from dlgp_sim.simulation import SimInputError, Simulation
from support.problems import problem_of

IDENTITY = [1.0, 0.0, 0.0, 0.0]


@pytest.fixture
def sim() -> Simulation:
    return Simulation(problem_of("tower_tool"))


def _poses(sim: Simulation) -> dict[str, np.ndarray]:
    return {name: sim.body_pose(name)[0] for name in sim.index.free_bodies()}


@pytest.mark.parametrize(
    ("force", "torque", "duration", "reason"),
    [
        ([1e9, 0.0, 0.0], [0.0, 0.0, 0.0], None, "force 1e\\+09 N is above the limit"),
        ([0.0, 0.0, 0.0], [0.0, 0.0, 1e12], None, "torque 1e\\+12 N·m is above the limit"),
        ([8.0, 8.0, 0.0], [0.0, 0.0, 0.0], None, "force 11.3 N is above"),  # each axis within, norm not
        ([1.0, 0.0, 0.0], [0.0, 0.0, 0.0], 5.0, "duration 5 s is above"),
        ([1.0, 0.0, 0.0], [0.0, 0.0, 0.0], -1.0, "must be positive"),
        ([1.0, 0.0, 0.0], [math.nan, 0.0, 0.0], None, "not finite"),
    ],
)
def test_absurd_wrenches_are_rejected_and_change_nothing(
    sim: Simulation, force: list[float], torque: list[float], duration: float | None, reason: str
) -> None:
    before = _poses(sim)
    with pytest.raises(SimInputError, match=reason):
        sim.apply_wrench("A", force, torque, duration)
    assert np.all(sim.data.xfrc_applied == 0.0)
    sim.step(200)
    for name, pos in _poses(sim).items():
        assert np.linalg.norm(pos - before[name]) < 1e-3, name


@pytest.mark.parametrize("direction", [(1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.6, 0.0, 0.8)])
def test_the_largest_allowed_push_never_trips_the_guard(direction: tuple[float, float, float]) -> None:
    """At the limits, on the lightest block (3 cm cube), for the longest push: no blow-up."""
    sim = Simulation(single_block(0.03, 0.03))
    d = np.array(direction)
    sim.apply_wrench("T", MAX_WRENCH_FORCE * d, MAX_WRENCH_TORQUE * d, MAX_WRENCH_DURATION)
    sim.step(1500)
    assert sim.blowup_count == 0
    assert np.linalg.norm(sim.body_pose("T")[0] - [0.5, 0.25, 0.015]) > 0.1, "the push moved it"
    assert np.abs(sim.data.qvel).max() < MAX_SPEED / 50.0


@pytest.mark.parametrize(
    ("name", "position", "reason"),
    [
        ("A", [0.0, 0.0, 0.1], "inside the robot"),  # in the robot's base
        ("A", [0.6, 0.0, -0.5], "z = -0.5 m is outside the teleport box"),  # under the table
        ("A", [1e6, 0.0, 0.1], "x = 1e\\+06 m is outside the teleport box"),  # 1000 km away
        ("A", [0.6, 0.0, 5.0], "z = 5 m is outside"),
        ("A", [0.6, 0.0, 0.0], "mm inside the table"),  # half sunk into the table top
        ("A", [0.45, 0.3, 0.03], "mm inside 'B'"),  # into the stack B-C
        ("hook", [0.45, 0.32, 0.07], "inside 'C'"),
        ("A", [0.3, -0.55, 0.02], "inside"),  # into the hook in its holder
    ],
)
def test_teleports_into_things_or_out_of_the_workspace_are_rejected(
    sim: Simulation, name: str, position: list[float], reason: str
) -> None:
    before = _poses(sim)
    with pytest.raises(SimInputError, match=reason):
        sim.teleport(name, position, IDENTITY)
    for body, pos in _poses(sim).items():
        assert np.allclose(pos, before[body]), f"{body} moved on a rejected teleport"


def test_a_teleport_into_the_hand_is_rejected(sim: Simulation) -> None:
    tcp, _ = sim.tcp_pose()
    with pytest.raises(SimInputError, match=r"inside the robot \(panda_"):
        sim.teleport("A", tcp + np.array([0.0, 0.0, 0.03]), IDENTITY)


def test_a_teleport_onto_a_free_spot_resting_on_the_table_is_taken(sim: Simulation) -> None:
    sim.teleport("A", [0.6, -0.2, 0.025], [3.0, 0.0, 0.0, 0.0])  # touching the table, quaternion x 3
    pos, quat = sim.body_pose("A")
    assert np.allclose(pos, [0.6, -0.2, 0.025]) and np.allclose(quat, IDENTITY)
    sim.teleport("A", [0.45, 0.3, 0.125], IDENTITY)  # on top of C (its top at 0.10)
    sim.step(300)
    assert sim.body_pose("A")[0][2] == pytest.approx(0.125, abs=2e-3)
    assert sim.blowup_count == 0


def _blow_up_with_an_unchecked_push(sim: Simulation) -> None:
    """What an absurd /sim/wrench did before the limits: 1e9 N and 1e12 N·m on A."""
    sim._push(sim.index.blocks["A"].body_id, np.array([1e9, 0.0, 0.0]), np.array([0.0, 0.0, 1e12]), 10.0)


def test_a_blow_up_is_detected_undone_and_stepping_goes_on(
    sim: Simulation, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    monkeypatch.chdir(tmp_path)
    sim.step(550)
    before = _poses(sim)
    arm = sim.joint_state()[1].copy()
    t0 = sim.time
    with caplog.at_level(logging.WARNING, logger=LOGGER_NAME):
        _blow_up_with_an_unchecked_push(sim)
        sim.step()
    assert sim.blowup_count == 1
    blowup = sim.blowups[-1]
    assert "QACC" in blowup.reason and "unstable" in blowup.reason
    assert blowup.cancelled == ("A",) and any("wrench on A" in i for i in blowup.recent_inputs)
    assert blowup.restored_from == pytest.approx(0.5, abs=1e-9)  # the snapshot of step 500
    assert sim.time == pytest.approx(t0 + sim.timestep), "sim time runs on, it is not reset"
    assert np.all(sim.data.xfrc_applied == 0.0), "the push is cancelled"
    for name, pos in _poses(sim).items():
        assert np.linalg.norm(pos - before[name]) < 1e-3, name
    assert np.abs(sim.joint_state()[1] - arm).max() < 1e-3, "the arm is back where it was"
    # MuJoCo's own warning went to our logger, not to MUJOCO_LOG.TXT in the working directory
    assert any("Nan, Inf or huge value in QACC" in r.getMessage() for r in caplog.records)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    sim.step(500)
    assert sim.blowup_count == 1 and sim.time == pytest.approx(t0 + 501 * sim.timestep)
    assert np.all(np.isfinite(sim.data.qpos))
    image = sim.render()
    assert image.shape == (480, 640, 3) and image.std() > 5
    sim.close()


def test_non_finite_and_huge_velocities_are_detected(sim: Simulation) -> None:
    sim.step(250)
    a = sim.index.blocks["A"]
    sim.data.qvel[a.dof_adr] = math.nan
    sim.step()
    assert sim.blowup_count == 1 and "QVEL" in sim.blowups[-1].reason  # MuJoCo's own check saw it
    assert sim.blowups[-1].restored_from == pytest.approx(0.2)
    assert np.all(np.isfinite(sim.data.qvel))
    sim.data.qvel[a.dof_adr + 3] = 2.0 * MAX_SPEED
    sim.step()
    assert sim.blowup_count == 2 and f"of dof {a.dof_adr + 3} above 1e+06" in sim.blowups[-1].reason


def test_a_state_that_blows_up_again_is_restored_from_further_back(sim: Simulation) -> None:
    sim.step(300)  # snapshots at 0.1, 0.2, 0.3 s
    restored = []
    for _ in range(4):
        sim.data.qpos[sim.index.blocks["A"].qpos_adr] = math.inf
        sim.step()
        restored.append(sim.blowups[-1].restored_from)
    assert restored == pytest.approx([0.3, 0.2, 0.1, 0.0])  # the last: the initial state
    sim.step(200)
    assert sim.blowup_count == 4
    assert np.linalg.norm(sim.body_pose("A")[0] - [0.9, 0.1, 0.025]) < 1e-3


def test_a_failed_render_recovers_on_the_next_call(sim: Simulation) -> None:
    sim.render()
    renderer = next(iter(sim._renderers.values()))

    def broken(*_: object, **__: object) -> None:
        raise mujoco.FatalError("simulated GL failure")

    renderer.update_scene = broken  # type: ignore[method-assign]
    with pytest.raises(mujoco.FatalError):
        sim.render()
    assert sim.render().std() > 5, "a new renderer draws the next frame"
    sim.close()
