"""How much a second camera fills in what the main one misses while the arm works (bench only).

    python -m dlgp_bench.perception.side_view [--problems tower:8:3 op:6:1 ...] [--rate 5]

Each problem (``FAMILY:X:SEED`` of ``dlgp-gen``) is planned by DTS under the Panda's rules and its plan
carried out by the controller in MuJoCo (:class:`dlgp_bench.control.sim_runner.ClosedLoop`, ground
truth standing in for perception). ``rate`` times a second of sim time, every camera renders the
scene and its own estimator (the perception node's: the main camera with the default
:class:`~dlgp_perception.estimator.EstimatorConfig`, every other with
:func:`~dlgp_perception.camera_merge.side_config`) measures what it can. Counted are the free block
tops (nothing stacked on the block) farther than :data:`NEAR_HAND` from the TCP in xy (the block the
hand works on is hidden from every camera): the share of them a camera did not measure in that frame,
and for each second camera the share that neither it nor the main camera measured; and the position
errors against the ground truth of every block a camera measured (held blocks included). The candidates:
:func:`dlgp_interfaces.camera.side_camera` (``side``, the one the stack uses) and four other poses,
all 640 x 480, looking at the workspace centre. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable, Sequence

import mujoco
import numpy as np
from dlgp_interfaces.camera import CameraConfig, side_camera
from dlgp_interfaces.problem import Problem
from dlgp_perception.camera_merge import side_config
from dlgp_perception.estimator import BlockPoseEstimator, EstimatorConfig
from dlgp_perception.image_input import decode_image
from dlgp_perception.scene import camera_of_config, scene_from_problem
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.generators import generate

from dlgp_bench.control.sim_runner import ClosedLoop

#: Blocks this close (m, xy) to the TCP are not counted: the hand hides them from every camera.
NEAR_HAND = 0.08
PROBLEMS = (
    "tower:8:3",
    "tower:8:7",
    "tower:8:9",
    "tower:4:5",
    "tower_tool:4:5",
    "tower_tool:4:8",
    "op:6:1",
)


def candidates(problem: Problem) -> dict[str, CameraConfig]:
    """The second cameras compared (world, m; all looking at the workspace centre)."""
    x0, x1 = problem.workspace_x
    y0, y1 = problem.workspace_y
    cx, cy = (x0 + x1) / 2.0, (y0 + y1) / 2.0
    centre = (cx, cy, 0.0)
    return {
        "side": side_camera(problem),
        "+y side": CameraConfig((cx, y1 + 0.25, 1.0), centre, 45.0),
        "behind, -y": CameraConfig((x0, y0 - 0.2, 1.1), centre, 45.0),
        "far end": CameraConfig((x1 + 0.35, cy, 1.0), centre, 45.0),
        "-y, steeper": CameraConfig((cx, y0, 1.15), centre, 45.0),
    }


class _View:
    """One camera: a free MuJoCo camera at its pose, a renderer and an estimator."""

    def __init__(self, loop: ClosedLoop, cfg: CameraConfig, config: EstimatorConfig) -> None:
        self.cfg = cfg
        self.model = loop.sim.model
        self.renderer = mujoco.Renderer(loop.sim.model, cfg.height, cfg.width)
        self.camera = mujoco.MjvCamera()
        forward = np.subtract(cfg.lookat, cfg.position)
        distance = float(np.linalg.norm(forward))
        forward /= distance
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.lookat[:] = cfg.lookat
        self.camera.distance = distance
        self.camera.azimuth = math.degrees(math.atan2(forward[1], forward[0]))
        self.camera.elevation = math.degrees(math.asin(forward[2]))
        self.estimator = BlockPoseEstimator(scene_from_problem(loop.problem), camera_of_config(cfg), config)

    def measured(self, data: mujoco.MjData, stamp: float) -> dict[str, tuple[float, float, float]]:
        """The blocks this frame measured and their centres (world, m)."""
        self.model.vis.global_.fovy = self.cfg.fovy_deg  # a free camera's field of view
        self.renderer.update_scene(data, camera=self.camera)
        rgb = self.renderer.render()
        w, h = self.cfg.width, self.cfg.height
        grey = decode_image(w, h, "rgb8", 3 * w, rgb.tobytes(), (w, h))
        fits = self.estimator.process(grey, stamp).fits
        return {n: (f.pose.x, f.pose.y, f.pose.z) for n, f in fits.items()}

    def close(self) -> None:
        self.renderer.close()


def measure(
    spec: str,
    rate: float,
    counts: dict[str, int],
    errors: dict[str, list[float]],
    log: Callable[[str], None],
) -> None:
    """Add the frames of problem ``spec`` (``FAMILY:X:SEED``) to ``counts`` and the position errors (m)
    of every block each camera measured (counted or not) to ``errors``."""
    family, x, seed = spec.split(":")
    problem = generate(family, int(x), int(seed))
    plan = dynamic_tree_search(problem, timeout=60.0, clock=time.process_time)
    if plan.status != "solved":
        log(f"{spec}: no plan ({plan.status}), not counted")
        return
    loop = ClosedLoop(problem)
    sim = loop.sim
    main_cfg = sim.camera
    views = {"main": _View(loop, main_cfg, EstimatorConfig())}
    for name, cfg in candidates(problem).items():
        views[name] = _View(loop, cfg, side_config(EstimatorConfig()))
    names = [b.name for b in problem.blocks]
    next_frame = 0.0

    def on_step() -> bool:
        nonlocal next_frame
        if loop.time >= next_frame:
            next_frame += 1.0 / rate
            seen = {k: v.measured(sim.data, loop.time) for k, v in views.items()}
            truth = {t.name: t.position for t in sim.ground_truth()}
            for k, fits in seen.items():
                errors.setdefault(k, []).extend(
                    math.dist(p, truth[n]) for n, p in fits.items() if n in truth and n in names
                )
            tcp = loop.tcp_position()
            for n in names:
                px, py, pz = truth[n]
                covered = any(
                    o != n and math.hypot(truth[o][0] - px, truth[o][1] - py) < 0.02 and truth[o][2] > pz
                    for o in names
                )
                if covered or math.hypot(tcp[0] - px, tcp[1] - py) < NEAR_HAND:
                    continue
                counts["tops"] = counts.get("tops", 0) + 1
                for k in views:
                    counts[k] = counts.get(k, 0) + (n not in seen[k])
                    if k != "main":
                        both = n not in seen[k] and n not in seen["main"]
                        counts[f"main+{k}"] = counts.get(f"main+{k}", 0) + both
        return loop.controller.executor.finished

    try:
        for action in plan.actions:
            loop.command(action)
            loop.step()
            loop.run(40.0, on_step)
            if (loop.controller.status() or {}).get("state") != "done":
                log(f"{spec}: action {action} not done; counted up to there")
                break
    finally:
        for view in views.values():
            view.close()
        sim.close()
    log(f"{spec}: {counts.get('tops', 0)} block tops counted so far")


def table(problems: Sequence[str], rate: float, log: Callable[[str], None]) -> list[str]:
    counts: dict[str, int] = {}
    errors: dict[str, list[float]] = {}
    for spec in problems:
        measure(spec, rate, counts, errors, log)

    def error(k: str) -> str:
        e = np.array(errors.get(k, [])) * 1e3
        return "-" if e.size == 0 else f"{np.median(e):.2f} / {np.percentile(e, 99):.1f} / {e.max():.1f}"

    n = max(counts.get("tops", 0), 1)
    names = list(candidates(generate("op", 6, 0)))
    lines = [
        f"{counts.get('tops', 0)} free block tops over {len(problems)} problems ({', '.join(problems)}), "
        f"{rate:g} frames per s of sim time.",
        "",
        "| camera | not measured by it | by neither it nor the main camera | position error of its "
        "measurements, median / 99th percentile / max (mm) |",
        "|---|---|---|---|",
        f"| main (above) | {100 * counts.get('main', 0) / n:.1f} % | - | {error('main')} |",
    ]
    for k in names:
        lines.append(
            f"| {k} | {100 * counts.get(k, 0) / n:.1f} % | {100 * counts.get(f'main+{k}', 0) / n:.1f} % | "
            f"{error(k)} |"
        )
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    parser.add_argument("--problems", nargs="+", default=list(PROBLEMS), help="FAMILY:X:SEED ...")
    parser.add_argument("--rate", type=float, default=5.0, help="frames per s of sim time (default 5)")
    args = parser.parse_args(argv)
    print("\n".join(table(args.problems, args.rate, lambda line: print(line, flush=True))))


if __name__ == "__main__":
    main()
