"""How much a second camera fills in what the main one misses while the arm works (bench only).

    python -m dlgp_bench.perception.side_view [--problems tower:8:3 op:6:1 ...] [--rate 5]

Each problem (``FAMILY:X:SEED`` of ``dlgp-gen``) is planned by DTS under the Panda's rules and its plan
carried out by the controller in MuJoCo (:class:`dlgp_bench.control.sim_runner.ClosedLoop`, ground
truth standing in for perception). ``rate`` times a second of sim time, every camera renders the
scene; the main camera's image goes to an estimator of its own (the main camera alone), and each
second camera is paired with the main camera as perception_node pairs them (a main estimator with
the default :class:`~dlgp_perception.estimator.EstimatorConfig` and one with
:func:`~dlgp_perception.camera_merge.side_config`, both reading the merged belief). Counted are the free block
tops (nothing stacked on the block) farther than :data:`NEAR_HAND` from the TCP in xy (the block the
hand works on is hidden from every camera): the share of them a camera did not measure in that frame,
and for each second camera the share that neither it nor the main camera measured; the position
errors against the ground truth of every block a camera measured, and of every pose the pair would
publish that was measured in that frame, apart for the blocks near the hand (held, being set down). The candidates:
:func:`dlgp_interfaces.camera.side_camera` (``side``, the one the stack uses) and four other poses,
all 640 x 480, looking at the workspace centre. Prints a Markdown table.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import mujoco
import numpy as np
from dlgp_interfaces.camera import CameraConfig, side_camera
from dlgp_interfaces.problem import Problem
from dlgp_perception.camera_merge import freshest, side_config, stacked_beliefs
from dlgp_perception.estimator import BlockPoseEstimator, EstimatorConfig
from dlgp_perception.image_input import decode_image
from dlgp_perception.scene import camera_of_config, scene_from_problem
from dlgp_perception.tracker import TrackedBlock
from dlgp_planner.generators import generate

from dlgp_bench.control.sim_runner import ClosedLoop
from dlgp_bench.perception.planned_runs import bench_main, carry_out, covered, planned

Point = tuple[float, float, float]
#: Blocks this close (m, xy) to the TCP are not counted: the hand hides them from every camera.
NEAR_HAND = 0.08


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


class _Render:
    """One camera's images: a free MuJoCo camera at its pose and a renderer."""

    def __init__(self, loop: ClosedLoop, cfg: CameraConfig) -> None:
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

    def grey(self, data: mujoco.MjData) -> np.ndarray:
        self.model.vis.global_.fovy = self.cfg.fovy_deg  # a free camera's field of view
        self.renderer.update_scene(data, camera=self.camera)
        rgb = self.renderer.render()
        w, h = self.cfg.width, self.cfg.height
        return decode_image(w, h, "rgb8", 3 * w, rgb.tobytes(), (w, h))

    def close(self) -> None:
        self.renderer.close()


class _Pair:
    """The main camera's estimator and a second camera's, run as perception_node runs them: each frame
    with the merged belief (:func:`freshest`) for the supports; :meth:`frame` returns what each measured
    and what the node would publish."""

    def __init__(self, problem: Problem, main: CameraConfig, side: CameraConfig) -> None:
        scene = scene_from_problem(problem)
        self.main = BlockPoseEstimator(scene, camera_of_config(main), EstimatorConfig())
        self.side = BlockPoseEstimator(scene, camera_of_config(side), side_config(EstimatorConfig()))

    def merged(self) -> list[TrackedBlock]:
        return freshest(self.main.tracker.blocks, self.side.tracker.blocks)

    def frame(
        self, main_grey: np.ndarray, side_grey: np.ndarray, stamp: float
    ) -> tuple[set[str], dict[str, Point], list[TrackedBlock]]:
        main = self.main.process(main_grey, stamp, stacked_beliefs(self.merged()))
        side = self.side.process(side_grey, stamp, stacked_beliefs(self.merged()))
        fits = {n: (f.pose.x, f.pose.y, f.pose.z) for n, f in side.fits.items()}
        return set(main.fits), fits, self.merged()


def measure(
    spec: str,
    rate: float,
    counts: dict[str, int],
    errors: dict[str, list[float]],
    log: Callable[[str], None],
) -> None:
    """Add the frames of problem ``spec`` (``FAMILY:X:SEED``) to ``counts`` and, per camera, the
    position errors (m) of every block it measured and (key ``published KEY``) of every block whose
    merged pose was measured in that frame to ``errors``."""
    found = planned(spec, log)
    if found is None:
        return
    problem, actions, loop = found
    sim = loop.sim
    cams = candidates(problem)
    renders = {"main": _Render(loop, sim.camera), **{k: _Render(loop, c) for k, c in cams.items()}}
    alone = BlockPoseEstimator(scene_from_problem(problem), camera_of_config(sim.camera), EstimatorConfig())
    pairs = {k: _Pair(problem, sim.camera, c) for k, c in cams.items()}
    names = [b.name for b in problem.blocks]

    def add(key: str, n: int = 1) -> None:
        counts[key] = counts.get(key, 0) + n

    def on_frame() -> None:
        t = loop.time
        greys = {k: r.grey(sim.data) for k, r in renders.items()}
        truth = {r.name: r.position for r in sim.ground_truth()}
        tcp = loop.tcp_position()
        near = {n for n in names if math.hypot(tcp[0] - truth[n][0], tcp[1] - truth[n][1]) < NEAR_HAND}

        def record(key: str, poses: dict[str, Point]) -> None:
            for n, p in poses.items():
                if n in names:
                    where = " near hand" if n in near else ""
                    errors.setdefault(key + where, []).append(math.dist(p, truth[n]))

        main_alone = alone.process(greys["main"], t)
        seen = {"main": set(main_alone.fits)}
        record("main", {n: (f.pose.x, f.pose.y, f.pose.z) for n, f in main_alone.fits.items()})
        either: dict[str, set[str]] = {}
        for k, pair in pairs.items():
            main_seen, side_fits, merged = pair.frame(greys["main"], greys[k], t)
            seen[k] = set(side_fits)
            either[k] = main_seen | seen[k]
            record(k, side_fits)
            fresh = {m.name: (m.pose.x, m.pose.y, m.pose.z) for m in merged if m.last_seen == t}
            record(f"published {k}", fresh)
        for n in names:
            if covered(truth, names, n) or n in near:
                continue
            add("tops")
            add("main", n not in seen["main"])
            for k in pairs:
                add(k, n not in seen[k])
                add(f"main+{k}", n not in either[k])

    try:
        carry_out(loop, actions, rate, on_frame, spec, log)
    finally:
        for render in renders.values():
            render.close()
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
        "measurements away from the hand, median / 99th percentile / max (mm) | of the poses published "
        "with it (measured in that frame), away from the hand | the same, near the hand |",
        "|---|---|---|---|---|---|",
        f"| main (above), alone | {100 * counts.get('main', 0) / n:.1f} % | - | {error('main')} | "
        f"{error('main')} | {error('main near hand')} |",
    ]
    for k in names:
        lines.append(
            f"| {k} | {100 * counts.get(k, 0) / n:.1f} % | {100 * counts.get(f'main+{k}', 0) / n:.1f} % | "
            f"{error(k)} | {error(f'published {k}')} | {error(f'published {k} near hand')} |"
        )
    return lines


def main(argv: list[str] | None = None) -> None:
    bench_main(__doc__, table, argv)


if __name__ == "__main__":
    main()
