"""The arm parked after placing a block on the tower hides no block from the default camera: the
closed-loop failure Tower-8 s1 under ``on_base`` (a block set down at (0.347, 0.489) m was not measured
again after the arm parked, docs/closed-loop-bench.md) is not the park pose's doing. The scene is
that episode's after its action 7 (the tower E C F G on the base, B where the plan parked it); the
controller places A on G, then parks, and every frame's estimator measures B."""

from __future__ import annotations

from typing import Any

import numpy as np
from dlgp_bench.control.sim_runner import ClosedLoop
from dlgp_interfaces.actions import Action, BlockTarget
from dlgp_interfaces.problem import parse_problem
from dlgp_perception.estimator import BlockPoseEstimator
from dlgp_perception.scene import problem_camera, scene_from_problem
from dlgp_planner.generators import generate

B_PARKED = (0.347165917, 0.488980354, 0.00324)
"""Where the episode's plan set B down (x, y in m, yaw in rad)."""


def _after_action_7() -> dict[str, Any]:
    doc = generate("tower", 8, seed=1).to_dict()
    blocks = {b["name"]: b for b in doc["blocks"]}
    base = doc["goal"]["tower"]["base"]

    def table(name: str, pose: tuple[float, float, float]) -> None:
        blocks[name].pop("on", None)
        blocks[name]["pose"] = list(pose)

    def on(name: str, support: str) -> None:
        blocks[name].pop("pose", None)
        blocks[name]["on"] = support

    table("E", (base[0], base[1], 0.51902))
    on("C", "E")
    on("F", "C")
    on("G", "F")
    table("B", B_PARKED)
    table("D", (0.524136887, -0.24097627, -0.316197878))
    table("A", (0.26681, 0.48872, 0.00324))
    doc["blocks"] = [blocks[name] for name in sorted(blocks)]
    return doc


def _measured(loop: ClosedLoop, problem: Any) -> set[str]:
    image = loop.sim.render()
    grey = (0.299 * image[..., 0] + 0.587 * image[..., 1] + 0.114 * image[..., 2]).astype(np.uint8)
    estimator = BlockPoseEstimator(scene_from_problem(problem), problem_camera(problem))
    return set(estimator.process(grey, loop.time).fits)


def test_the_parked_arm_hides_no_block_set_down_beside_the_workspace() -> None:
    problem = parse_problem(_after_action_7())
    loop = ClosedLoop(problem)
    assert "B" in _measured(loop, problem)
    status = loop.run_action(Action("move", "A", BlockTarget("G")), timeout=30.0)
    assert status["state"] == "done", status
    loop.controller.executor.set_stale_action(2.0)  # no action comes: the arm parks
    loop.run(3.0)
    parked = loop.controller.ready_tcp().position
    assert float(np.linalg.norm(loop.tcp_position() - parked)) < 0.02  # at the park pose
    seen = _measured(loop, problem)
    assert {"A", "B", "D", "H"} <= seen, seen
