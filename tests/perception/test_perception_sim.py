"""Perception on real MuJoCo renders of the simulator's scenes, scored against its ground truth."""

from __future__ import annotations

import math
import os

import mujoco
import numpy as np
import pytest
from dlgp_bench.control.scenarios import problem_doc
from dlgp_bench.perception.evaluation import SimEvaluator
from dlgp_interfaces.problem import Problem, parse_problem, resolve_problem
from dlgp_planner.generators.families import generate
from dlgp_sim.kinematics import solve_top_down_ik
from dlgp_sim.simulation import Simulation

os.environ.setdefault("MUJOCO_GL", "egl")
FRAME_STEPS = 33  # 1 kHz physics, 30 Hz camera


def _problem(name: str) -> Problem:
    if name == "fig3":
        return resolve_problem("fig3")
    family, x = name.rsplit("-", 1)
    return generate(family, int(x), seed=1)  # seed 0 of tower_tool-4 puts a block on the hook


def _stack_of_three() -> Problem:
    blocks = [
        {"name": "A", "marker_id": 0, "size": 0.05, "height": 0.05, "pose": [0.55, 0.25, 0.4]},
        {"name": "B", "marker_id": 1, "size": 0.05, "height": 0.04, "on": "A"},
        {"name": "C", "marker_id": 2, "size": 0.05, "height": 0.06, "on": "B"},
        {"name": "D", "marker_id": 3, "size": 0.05, "height": 0.03, "pose": [0.6, -0.2, -0.3]},
    ]
    return parse_problem(problem_doc(blocks, name="stack3"))


@pytest.fixture
def evaluator(request: pytest.FixtureRequest) -> SimEvaluator:
    sim = Simulation(request.param if isinstance(request.param, Problem) else _problem(request.param))
    sim.step(100)  # let the blocks settle on the table
    ev = SimEvaluator(sim)
    yield ev
    ev.close()
    sim.close()


@pytest.mark.parametrize("evaluator", ["op-6", "tower-6", "tower_tool-4", "fig3"], indirect=True)
def test_every_visible_top_marker_is_measured_to_a_millimetre(evaluator: SimEvaluator) -> None:
    scored = 0
    for _ in range(3):
        frame = evaluator.frame()
        assert frame.objects, "nothing visible"
        for obj in frame.objects:
            assert obj.measured, f"{obj.name} visible but not measured: {frame.result.rejected}"
            assert obj.position_error < 0.002, obj
            assert math.degrees(obj.yaw_error) < 1.0, obj
            scored += 1
        evaluator.sim.step(FRAME_STEPS)
    assert scored >= 6


def _put_hand_over(sim: Simulation, x: float, y: float, z: float) -> None:
    q = solve_top_down_ik(sim.model, sim.index, (x, y, z), 0.0, sim.data.qpos[sim.index.arm_qpos].copy())
    sim.data.qpos[sim.index.arm_qpos] = q
    sim.data.qvel[:] = 0.0
    mujoco.mj_forward(sim.model, sim.data)


@pytest.mark.parametrize("evaluator", ["op-6"], indirect=True)
def test_a_block_under_the_arm_keeps_its_last_pose(evaluator: SimEvaluator) -> None:
    sim = evaluator.sim
    first = evaluator.frame()
    target = max(first.objects, key=lambda o: math.hypot(*evaluator.truth()[o.name].as_array()[:2])).name
    truth = evaluator.truth()[target]
    _put_hand_over(sim, truth.x, truth.y, truth.z + 0.15)  # render only: the physics is not stepped
    before = evaluator.estimator.tracker.block(target)
    frame = evaluator.frame()
    assert target not in evaluator.visible() and target not in frame.result.fits
    after = evaluator.estimator.tracker.block(target)
    assert after.pose == before.pose and after.last_seen == first.stamp and not after.seen
    others = [o for o in frame.objects if o.name != target]
    assert others and all(o.measured and o.position_error < 0.002 for o in others)


@pytest.mark.parametrize("evaluator", [_stack_of_three()], indirect=True)
def test_a_stack_of_three_is_measured_from_its_top(evaluator: SimEvaluator) -> None:
    frame = evaluator.frame()
    assert {o.name for o in frame.objects} == {"C", "D"}
    top = frame.result.fits["C"]
    assert top.support == "B"
    truth = evaluator.truth()
    assert math.dist(top.pose.as_array()[:3], truth["C"].as_array()[:3]) < 0.002
    tracks = {t.name: t for t in frame.result.tracks}
    for hidden in ("A", "B"):  # known from the problem file, never seen
        assert tracks[hidden].last_seen is None
        assert math.dist(tracks[hidden].pose.as_array()[:3], truth[hidden].as_array()[:3]) < 0.002


@pytest.mark.parametrize("evaluator", ["op-6"], indirect=True)
def test_a_teleported_block_is_seen_at_its_new_place_within_two_frames(evaluator: SimEvaluator) -> None:
    sim = evaluator.sim
    for _ in range(3):
        evaluator.frame()
        sim.step(FRAME_STEPS)
    name = "O1"
    spec = sim.problem.block(name)
    there = np.array([0.3, 0.45, spec.height / 2.0])
    yaw = 0.7
    sim.teleport(name, there, [math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0)])
    errors = []
    for _ in range(2):
        sim.step(FRAME_STEPS)
        evaluator.frame()
        pose = evaluator.estimator.tracker.block(name).pose
        errors.append(math.dist((pose.x, pose.y, pose.z), there))
    assert errors[-1] < 0.002, errors
    assert abs(math.remainder(evaluator.estimator.tracker.block(name).pose.yaw - yaw, 2 * math.pi)) < 0.02


@pytest.mark.parametrize("name", ["op-12", "tower-8"])
def test_the_side_cameras_measurements_rest_on_the_right_support_to_a_millimetre(name: str) -> None:
    """The second camera (oblique, far: a height from a marker's size is centimetres off) with its
    settings (:func:`side_config`: supports found along the markers' rays, no free heights): what it
    measures is within 2 mm of the truth, stacked blocks included (tower-8 seed 0: H on G, which a
    support found from H's size alone put on the table 46 mm away); with the main camera's settings the
    same frames put op-12 seed 0's O11 27 mm off."""
    from dlgp_perception.camera_merge import side_config
    from dlgp_perception.estimator import EstimatorConfig

    family, x = name.rsplit("-", 1)
    problem = generate(family, int(x), seed=0)
    sim = Simulation(problem)
    sim.step(100)
    ev = SimEvaluator(sim, config=side_config(EstimatorConfig()), view="side")
    measured: set[str] = set()
    for _ in range(5):
        frame = ev.frame()
        for obj in frame.objects:
            if obj.measured:
                assert obj.position_error < 0.002, (obj, frame.result.fits[obj.name])
                measured.add(obj.name)
        sim.step(FRAME_STEPS)
    ev.close()
    sim.close()
    assert len(measured) >= (4 if name == "op-12" else 2), measured  # tower-8: F on E, H on G
