"""The poses the controller acts on: the latest seen, or where it put an object down since."""

from __future__ import annotations

import numpy as np
from dlgp_control.control_loop import ArmController
from dlgp_interfaces.block_poses import BlockPose
from dlgp_interfaces.transforms import Pose
from support.problems import problem_of


def _record(name: str, xyz: tuple[float, float, float], stamp: float) -> BlockPose:
    return BlockPose(name, 0, xyz, (0.0, 0.0, 0.0, 1.0), (0.05, 0.05, 0.05), stamp)


def test_a_pose_older_than_the_placement_gives_way_to_the_placed_pose() -> None:
    controller = ArmController(problem_of("fig3"))
    controller.update_poses([_record("A", (0.45, 0.25, 0.025), 1.0)], 1.0)
    placed = Pose(np.array([0.6, 0.0, 0.075]), np.eye(3))
    controller.executor.scene.placed["A"] = (placed, 5.0)
    assert np.allclose(controller._current_poses()["A"].position, placed.position)  # seen at 1 s < 5 s
    controller.update_poses([_record("A", (0.61, 0.01, 0.075), 6.0)], 6.0)
    assert np.allclose(controller._current_poses()["A"].position, (0.61, 0.01, 0.075))  # seen since
