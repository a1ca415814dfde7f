"""The video of a recorded run: the action written on it, both views side by side, one frame per
1/fps s of sim time, from a bag of joint states and ground truth."""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np
from dlgp_bench.run_video import BAND, action_text, compose, render_run
from dlgp_bringup.bag import BagWriter
from dlgp_interfaces.block_poses import seconds_to_stamp, to_marker_array
from dlgp_interfaces.problem import resolve_problem
from dlgp_sim.simulation import Simulation
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray


def test_the_action_is_written_as_the_status_says() -> None:
    status = {
        "state": "executing",
        "phase": "transit",
        "action": {"plan_id": "p3", "seq": 1, "kind": "move", "object": "B", "to": {"on": "A"}},
    }
    assert action_text(status) == "p3#1 move B onto A (executing, transit)"
    status["action"]["to"] = {"on": "table", "pose": [0.5, -0.25, 0.0]}
    status["phase"] = None
    assert action_text(status) == "p3#1 move B to the table at (0.50, -0.25) (executing)"
    assert action_text(None) == "no action yet"


def test_compose_puts_the_views_side_by_side_under_a_band() -> None:
    left = np.full((40, 60, 3), 100, np.uint8)
    right = np.full((40, 60, 3), 200, np.uint8)
    frame = compose(left, right, "t = 1 s")
    assert frame.shape == (40 + BAND, 120, 3)
    assert (frame[BAND:, :60] == 100).all() and (frame[BAND:, 60:] == 200).all()
    assert frame[:BAND].max() > 200  # the text, white on black


def test_a_bag_of_joint_states_and_ground_truth_becomes_a_video(tmp_path: Path) -> None:
    problem = resolve_problem("fig3")
    sim = Simulation(problem)
    bag = tmp_path / "bag"
    with BagWriter(bag, {"/joint_states": JointState, "/sim/ground_truth": MarkerArray}) as writer:
        for _ in range(30):  # 0.6 s of sim time at 50 Hz
            sim.step(20)
            names, q, _, _ = sim.joint_state()
            msg = JointState(name=list(names), position=q.tolist())
            msg.header.stamp = seconds_to_stamp(sim.time)
            writer.write("/joint_states", msg)
            writer.write("/sim/ground_truth", to_marker_array(sim.ground_truth()))
    sim.close()
    video = tmp_path / "run.mp4"
    frames = render_run(bag, problem, video, fps=10.0)
    assert frames == 6  # 0.02 .. 0.6 s at 10 fps (the first frame at the first state)
    first = iio.imread(video, index=0)
    assert first.shape[1] == 2 * 640 and first.shape[0] == 480 + BAND
