"""Perception measured on a recording: sim_node recorded into an MCAP bag, replayed through the estimator."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from dlgp_bench.perception.replay import TOPICS, replay_bag
from dlgp_bringup.bag import BagWriter, read_bag, record
from dlgp_bringup.node_process import NodeProcess, params
from dlgp_bringup.ros_graph import DomainPool, RosGraph
from dlgp_interfaces.problem import save_problem
from dlgp_planner.generators.families import generate
from sensor_msgs.msg import CameraInfo, Image, JointState
from visualization_msgs.msg import MarkerArray

BIN = Path(sys.executable).parent
TYPES = {
    "/camera/camera_info": CameraInfo,
    "/camera/image_raw": Image,
    "/sim/ground_truth": MarkerArray,
    "/joint_states": JointState,
}


def test_a_recorded_run_replays_with_the_live_accuracy(tmp_path: Path) -> None:
    problem = generate("tower_tool", 4, seed=1)
    path = tmp_path / "tower_tool-4-s1.json"
    save_problem(problem, path)
    domain = DomainPool(160, 10)()
    sim = NodeProcess(
        "dlgp_sim.sim_node",
        domain,
        tmp_path / "sim.log",
        params(problem=str(path), use_sim_time="true", real_time_factor=0.5),
    )
    graph = RosGraph(domain, "replay_test")
    bag = tmp_path / "bag"
    try:
        assert graph.spin_until(
            lambda: any(n == "/camera/image_raw" for n, _ in graph.node.get_topic_names_and_types()), 60.0
        )
        counts = record(graph, bag, {t: TYPES[t] for t in TOPICS}, 4.0)
    finally:
        graph.close()
        sim.stop()
    assert counts["/camera/image_raw"] >= 20, counts
    tally = replay_bag(bag, problem)
    # Every recorded image is either scored or counted as skipped, with its reason: none is lost.
    skipped = sum(int(note.split()[0]) for note in tally.notes)
    assert tally.frames + skipped == counts["/camera/image_raw"], tally.notes
    # Skipped are the first image (recorded before its state) and any whose state the recorder missed:
    # the sim's reliable publishers keep 10 samples, so a recorder starved of CPU can lose a few.
    assert tally.frames >= 0.9 * counts["/camera/image_raw"], tally.notes
    assert tally.visible >= 3 * tally.frames  # the four blocks and the hook: most tops are in view
    assert tally.detection_rate >= 0.99
    assert sorted(tally.position)[len(tally.position) // 2] < 3e-3
    # The CLI prints the same row; a bag without the topics is a clear error.
    r = subprocess.run(
        [str(BIN / "dlgp-perception-replay"), str(bag), "--problem", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0 and "| replay of " in r.stdout, r.stderr
    empty = tmp_path / "empty"
    BagWriter(empty, {"/other": Image}).close()
    r = subprocess.run(
        [str(BIN / "dlgp-perception-replay"), str(empty), "--problem", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "no topic" in r.stderr
    assert next(read_bag(bag, ["/camera/camera_info"])).msg.width == 640
