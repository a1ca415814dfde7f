"""Perception measured on a recording: a rosbag2 of the simulator's topics replayed through the estimator.

The bag holds ``/camera/camera_info``, ``/camera/image_raw``, ``/sim/ground_truth`` and
``/joint_states`` as ``sim_node`` published them (``dlgp-record``, :mod:`dlgp_bringup.bag`). Each image goes
through the estimator exactly as ``perception_node`` takes it (rgb8 bytes -> grey, the camera_info's
intrinsics, the problem's camera pose), and is scored like a live frame
(:class:`dlgp_bench.perception.evaluation.SimEvaluator`): the simulation is put back into the recorded
state of the image's stamp (arm joints, object poses) so that MuJoCo's segmentation says which top
markers the camera saw. Positions in m, times in s (sim time).

    dlgp-perception-replay runs/fig3 --problem fig3
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from dlgp_bringup.bag import read_bag
from dlgp_interfaces.block_poses import from_marker_array, stamp_to_seconds
from dlgp_interfaces.problem import Problem, resolve_problem
from dlgp_perception.camera_model import CameraIntrinsics, CameraModel
from dlgp_perception.estimator import EstimatorConfig
from dlgp_perception.image_input import ImageError, decode_image
from dlgp_sim.simulation import Simulation

from dlgp_bench.perception.evaluation import SimEvaluator, Tally

TOPICS = ("/camera/camera_info", "/camera/image_raw", "/sim/ground_truth", "/joint_states")
#: Largest gap (s) between an image and the recorded state it is scored against.
STATE_TOLERANCE = 0.002


def replay_bag(path: str | Path, problem: Problem, config: EstimatorConfig | None = None) -> Tally:
    """Score every image of the bag at ``path`` (recorded on ``problem``'s scene); frames without a
    recorded state within :data:`STATE_TOLERANCE` or with a bad image are counted in ``notes``."""
    sim = Simulation(problem)
    evaluator = SimEvaluator(sim, config)
    tally = Tally()
    truth: Any = None
    joints: Any = None
    pending: list[Any] = []
    skipped: dict[str, int] = {}

    def stamp_of(msg: Any) -> float:
        return stamp_to_seconds(msg.header.stamp)

    def score(image: Any) -> None:
        t = stamp_of(image)
        if (
            truth is None
            or joints is None
            or abs(truth[0] - t) > STATE_TOLERANCE
            or abs(joints[0] - t) > STATE_TOLERANCE
        ):
            skipped["no recorded state at the image's stamp"] = (
                skipped.get("no recorded state at the image's stamp", 0) + 1
            )
            return
        intr = evaluator.camera.intrinsics
        try:
            grey = decode_image(
                image.width, image.height, image.encoding, image.step, image.data, (intr.width, intr.height)
            )
        except ImageError as exc:
            skipped[f"bad image ({exc})"] = skipped.get(f"bad image ({exc})", 0) + 1
            return
        sim.restore(joints[1], truth[1])
        tally.add(evaluator.score_image(grey, t))

    try:
        for item in read_bag(path, TOPICS):
            msg = item.msg
            if item.topic == "/camera/camera_info":
                intrinsics = CameraIntrinsics.from_camera_info(
                    list(msg.k), list(msg.d), msg.width, msg.height
                )
                evaluator.camera = CameraModel(intrinsics, evaluator.camera.pose)
                evaluator.estimator.set_camera(evaluator.camera)
            elif item.topic == "/sim/ground_truth":
                records, _ = from_marker_array(msg)
                truth = (records[0].stamp if records else item.t_ns * 1e-9, records)
            elif item.topic == "/joint_states":
                joints = (stamp_of(msg), list(msg.position))
            else:
                pending.append(msg)
            # An image is scored once the state of its stamp (published in the same step) has arrived.
            while (
                pending
                and truth is not None
                and joints is not None
                and min(truth[0], joints[0]) >= stamp_of(pending[0]) - 1e-9
            ):
                score(pending.pop(0))
        for image in pending:
            score(image)
    finally:
        evaluator.close()
    tally.notes = [f"{n} frames skipped: {why}" for why, n in skipped.items()]
    return tally


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="dlgp-perception-replay", description=__doc__.split("\n")[0])
    parser.add_argument("bag", help="rosbag2 directory with the four topics")
    parser.add_argument(
        "--problem", required=True, help="problem file or packaged name the bag was recorded on"
    )
    args = parser.parse_args(argv)
    try:
        problem = resolve_problem(args.problem)
        tally = replay_bag(args.bag, problem)
    except (OSError, ValueError) as exc:
        print(f"dlgp-perception-replay: {exc}", file=sys.stderr)
        return 2
    if tally.frames == 0:
        print("dlgp-perception-replay: no image could be scored: " + "; ".join(tally.notes), file=sys.stderr)
        return 1
    print(
        "| case | frames | visible markers | detected | pos. median (mm) | pos. p95 (mm) | pos. max (mm) | "
        "yaw median (deg) | yaw p95 (deg) | wall ms median / p95 | CPU ms median / p95 |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    print(tally.row(f"replay of {args.bag}"))
    for note in tally.notes:
        print(f"- {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
