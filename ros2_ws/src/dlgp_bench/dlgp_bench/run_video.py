"""A video of a recorded ``dlgp run``: the camera's view beside a 3D view, the current action written on it.

    python -m dlgp_bench.run_video out/run/bag out/tower_tool-4-s0.json -o out/run.mp4

Rendered after the run from its bag (``dlgp run --record``, or ``--video`` which records and then calls
this): the left half is the recorded ``/camera/image_raw`` (what perception saw), the right half a
perspective view of the same instant rendered by a :class:`dlgp_sim.simulation.Simulation` put into the
recorded state (:meth:`~dlgp_sim.simulation.Simulation.restore`: the latest ``/joint_states`` and
``/sim/ground_truth`` at or before the image), and a band at the top says the sim time and the
controller's current action, state and phase (``/dlgp/action_status``). One video frame per ``1/fps``
s of sim time (15 by default). Needs ``MUJOCO_GL=egl`` headless. Exit codes: 0 written, 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from dlgp_bringup.bag import bag_topics, read_bag
from dlgp_interfaces.block_poses import from_marker_array
from dlgp_interfaces.problem import Problem, resolve_problem
from dlgp_sim.simulation import Simulation
from dlgp_sim.video import VideoRecorder
from numpy.typing import NDArray
from PIL import Image, ImageDraw

#: Height (px) of the text band above the two views (480 + 32 = 512: a multiple of the encoder's 8 px blocks).
BAND = 32


def action_text(status: dict[str, Any] | None) -> str:
    """``scripted#1 move B onto A (executing, transit)`` of a ``dlgp-action-status/1`` document."""
    if not status:
        return "no action yet"
    action = status.get("action")
    state = status.get("state", "?")
    phase = status.get("phase")
    where = f"({state}{', ' + phase if phase else ''})"
    if action is None:
        return f"no action {where}"
    to = action.get("to") or {}
    target = ""
    if to.get("on") == "table" and "pose" in to:
        target = f" to the table at ({to['pose'][0]:.2f}, {to['pose'][1]:.2f})"
    elif to.get("on") == "holder":
        target = " to its holder"
    elif "on" in to:
        target = f" onto {to['on']}"
    return f"{action['plan_id']}#{action['seq']} {action['kind']} {action['object']}{target} {where}"


class SideView:
    """A perspective view of the simulation (front-left, 32 deg down), ``width x height`` px."""

    def __init__(self, sim: Simulation, problem: Problem, width: int, height: int) -> None:
        self.sim = sim
        self.renderer = mujoco.Renderer(sim.model, height, width)
        self.view = mujoco.MjvCamera()
        x0, x1 = problem.workspace_x
        self.view.lookat[:] = [(x0 + x1) / 2.0, 0.0, 0.1]
        self.view.distance = 1.9
        self.view.azimuth = 205.0
        self.view.elevation = -32.0

    def render(self) -> NDArray[np.uint8]:
        self.renderer.update_scene(self.sim.data, camera=self.view)
        image: NDArray[np.uint8] = self.renderer.render()
        return image

    def close(self) -> None:
        self.renderer.close()


def compose(left: NDArray[np.uint8], right: NDArray[np.uint8], text: str) -> NDArray[np.uint8]:
    """``left | right`` under a black band carrying ``text`` (both views of the same height)."""
    views = np.concatenate([left, right], axis=1)
    frame = np.zeros((views.shape[0] + BAND, views.shape[1], 3), dtype=np.uint8)
    frame[BAND:] = views
    image = Image.fromarray(frame)
    ImageDraw.Draw(image).text((8, 9), text, fill=(255, 255, 255))
    return np.asarray(image, dtype=np.uint8)


def render_run(bag: Path, problem: Problem, output: Path, fps: float = 15.0) -> int:
    """Write the video of ``bag`` to ``output``; returns the number of frames."""
    topics = bag_topics(bag)
    wanted = [
        t
        for t in ("/camera/image_raw", "/joint_states", "/sim/ground_truth", "/dlgp/action_status")
        if t in topics
    ]
    if "/joint_states" not in wanted or "/sim/ground_truth" not in wanted:
        raise ValueError(f"{bag}: needs /joint_states and /sim/ground_truth (it has {sorted(topics)})")
    sim = Simulation(problem)
    camera = sim.camera
    side = SideView(sim, problem, camera.width, camera.height)
    recorder: VideoRecorder | None = None
    joints: list[float] | None = None
    truth: Any = None
    status: dict[str, Any] | None = None
    next_frame: float | None = None
    frames = 0
    try:
        for item in read_bag(bag, wanted):
            t = item.t_ns * 1e-9
            if item.topic == "/joint_states":
                joints = list(item.msg.position)
                if "/camera/image_raw" in wanted:
                    continue
            elif item.topic == "/sim/ground_truth":
                truth = item.msg
                continue
            elif item.topic == "/dlgp/action_status":
                status = json.loads(item.msg.data)
                continue
            if joints is None or truth is None or (next_frame is not None and t < next_frame - 1e-9):
                continue
            poses, _ = from_marker_array(truth)
            sim.restore(joints, poses)
            if item.topic == "/camera/image_raw":
                msg = item.msg
                left = np.frombuffer(bytes(msg.data), dtype=np.uint8).reshape(msg.height, msg.width, 3)
            else:
                left = sim.render()
            right = side.render()
            frame = compose(left, right, f"t = {t:7.2f} s   {action_text(status)}")
            if recorder is None:
                recorder = VideoRecorder(output, frame.shape[1], frame.shape[0], fps)
            recorder.write(frame)
            frames += 1
            next_frame = t + 1.0 / fps if next_frame is None else next_frame + 1.0 / fps
    finally:
        if recorder is not None:
            recorder.close()
        side.close()
        sim.close()
    return frames


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m dlgp_bench.run_video", description=(__doc__ or "").split("\n")[0]
    )
    parser.add_argument("bag", help="rosbag2 folder of a dlgp run (dlgp run --record)")
    parser.add_argument("problem", help="the run's problem: file or packaged name")
    parser.add_argument("-o", "--output", required=True, help="mp4 to write")
    parser.add_argument("--fps", type=float, default=15.0, help="video frames per second of sim time")
    args = parser.parse_args(argv)
    try:
        problem = resolve_problem(args.problem)
        frames = render_run(Path(args.bag), problem, Path(args.output), args.fps)
    except (FileNotFoundError, ValueError) as exc:
        print(f"run_video: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.output}: {frames} frames")
    return 0


if __name__ == "__main__":
    sys.exit(main())
