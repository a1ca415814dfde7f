"""dlgp-perception-bench: perception against the simulator's ground truth, written to docs/benchmarks.md.

Three cases, each on MuJoCo renders of the simulator's own scenes (:class:`dlgp_sim.simulation.Simulation`)
scored by :class:`dlgp_bench.perception.evaluation.SimEvaluator` at 30 Hz of sim time:

- static: generated problems of every family (seeded), arm at its home pose, blocks at rest;
- manipulation: the control helper's closed loop (:mod:`dlgp_bench.control.sim_runner`, driven by ground truth,
  not by perception) doing seeded pick-and-place moves (:mod:`dlgp_bench.control.scenarios`) while the camera
  watches;
- disturbances: blocks of a static scene teleported (``/sim/teleport``'s effect) or pushed by a wrench
  (``/sim/wrench``'s) every half second.

Figures: position error (m) and yaw error of every visible flat object's published pose, detection rate
(visible top markers measured in that frame), processing time per frame (s, wall time of
:meth:`BlockPoseEstimator.process` on this shared machine). Only the text between
``<!-- perception-bench:begin -->`` and ``<!-- perception-bench:end -->`` of the output file is replaced.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from dlgp_interfaces.action_status import State
from dlgp_interfaces.actions import Action, TableTarget
from dlgp_interfaces.camera import camera_from_problem
from dlgp_interfaces.problem import Problem
from dlgp_planner.generators.families import generate
from dlgp_sim.scene_builder import SceneConfig
from dlgp_sim.simulation import SimConfig, Simulation

from dlgp_bench.perception.evaluation import SimEvaluator, Tally
from dlgp_bench.report import replace_marked_section

if TYPE_CHECKING:
    from dlgp_bench.control.sim_runner import ClosedLoop

BEGIN, END = "<!-- perception-bench:begin -->", "<!-- perception-bench:end -->"
FRAME_STEPS = 33  # 1 kHz physics, 30 Hz camera
STATIC_PROBLEMS = ("op-6", "op-12", "tower-8", "tower-12", "tower_tool-4", "tower_tool-8")


def _problem(name: str, seed: int) -> Problem:
    family, x = name.rsplit("-", 1)
    return generate(family, int(x), seed)


def static_case(seeds: int, frames: int, sim_config: SimConfig) -> Tally:
    tally = Tally()
    heights = set()
    for name in STATIC_PROBLEMS:
        for seed in range(seeds):
            sim = Simulation(_problem(name, seed), config=sim_config)
            heights.add(round(sim.camera.position[2], 2))
            sim.step(100)
            ev = SimEvaluator(sim)
            for _ in range(frames):
                tally.add(ev.frame())
                sim.step(FRAME_STEPS)
            ev.close()
            sim.close()
    tally.notes.append("camera heights " + ", ".join(f"{h:.2f}" for h in sorted(heights)) + " m")
    return tally


def manipulation_case(seeds: int, moves: int, sim_config: SimConfig) -> Tally:
    from dlgp_bench.control.scenarios import random_move, random_scene
    from dlgp_bench.control.sim_runner import ClosedLoop

    tally = Tally()
    done = failed = 0
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        loop = ClosedLoop(random_scene(rng, count=4), sim_config=sim_config, control_every=2)
        ev = SimEvaluator(loop.sim)
        support = {b.name: "table" for b in loop.problem.blocks}
        for _ in range(moves):
            action = random_move(rng, loop, support)
            if not _watched_action(loop, ev, tally, action):
                failed += 1
                break
            done += 1
            support[action.object] = "table" if isinstance(action.to, TableTarget) else action.to.block  # type: ignore[union-attr]
        ev.close()
        loop.sim.close()
    tally.notes.append(f"{done} moves done, {failed} failed (a failed move ends its scene)")
    return tally


def _watched_action(loop: ClosedLoop, ev: SimEvaluator, tally: Tally, action: Action) -> bool:
    """Run ``action`` in the closed loop with a camera frame scored every 1/30 s; True if done."""
    executor = loop.controller.executor
    next_frame = loop.time

    def until() -> bool:
        nonlocal next_frame
        if loop.time >= next_frame - 1e-9:
            tally.add(ev.frame())
            next_frame += FRAME_STEPS / 1000.0
        return executor.finished

    loop.command(action)
    loop.step()
    loop.run(25.0, until)
    return executor.state == State.DONE


def _free_spot(sim: Simulation, rng: np.random.Generator, name: str) -> tuple[float, float]:
    others = [t.position[:2] for t in sim.ground_truth() if t.name != name]
    while True:
        xy = (rng.uniform(0.3, 0.75), rng.uniform(-0.45, 0.45))
        if all(math.dist(xy, o) > 0.12 for o in others) and math.dist(xy, (0.4, 0.0)) > 0.12:
            return xy


def disturbance_case(seeds: int, events: int, sim_config: SimConfig) -> Tally:
    tally = Tally()
    delays: list[int] = []
    hidden = 0
    for seed in range(seeds):
        rng = np.random.default_rng(1000 + seed)
        sim = Simulation(_problem("op-6", seed), config=sim_config)
        sim.step(100)
        ev = SimEvaluator(sim)
        blocks = [b.name for b in sim.problem.blocks]
        for k in range(events):
            for _ in range(10):
                tally.add(ev.frame())
                sim.step(FRAME_STEPS)
            name = str(rng.choice(blocks))
            if k % 2 == 0:
                height = sim.problem.block(name).height
                x, y = _free_spot(sim, rng, name)
                yaw = rng.uniform(-math.pi, math.pi)
                sim.teleport(name, [x, y, height / 2.0], [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
                if name in ev.visible():
                    delays.append(_frames_to_follow(ev, tally, name, (x, y)))
                else:
                    hidden += 1  # put under the arm: nothing to see
            else:
                angle = rng.uniform(-math.pi, math.pi)
                sim.apply_wrench(name, [3.0 * math.cos(angle), 3.0 * math.sin(angle), 0.0], [0.0, 0.0, 0.0])
        ev.close()
        sim.close()
    counts = {d: delays.count(d) for d in sorted(set(delays))}
    tally.notes.append(
        f"{len(delays)} teleports to a visible place: published there (within 3 mm) on frame "
        + ", ".join(f"{d}: {n}x" for d, n in counts.items())
        + f" after the jump ({hidden} more put out of sight, under the arm, not counted); wrench pushes: "
        "3 N for 0.2 s (they topple some of the tall blocks: the tilted objects below)"
    )
    return tally


def _frames_to_follow(ev: SimEvaluator, tally: Tally, name: str, xy: tuple[float, float]) -> int:
    """Frames after a teleport until the published pose of ``name`` is within 3 mm of ``xy``."""
    for k in range(1, 11):
        ev.sim.step(FRAME_STEPS)
        tally.add(ev.frame())
        pose = ev.estimator.tracker.block(name).pose
        if math.dist((pose.x, pose.y), xy) < 0.003:
            return k
    return 0  # not followed within 10 frames


def ros_case(seconds: float, rtf: float, domain: int, workdir: Path) -> str:
    """sim_node and perception_node as processes for ``seconds`` of wall time: one table row."""
    from dlgp_bringup.node_process import NodeProcess, params
    from dlgp_bringup.ros_graph import RosGraph
    from dlgp_interfaces.block_poses import from_marker_array, stamp_to_seconds
    from dlgp_interfaces.problem import save_problem
    from sensor_msgs.msg import CameraInfo
    from visualization_msgs.msg import MarkerArray

    problem = workdir / "tower_tool-8-s1.json"
    save_problem(generate("tower_tool", 8, 1), problem)
    common = {"problem": str(problem), "use_sim_time": "true"}
    sim_params = params(**common, real_time_factor=rtf, stats_period=0.0)
    sim = NodeProcess("dlgp_sim.sim_node", domain, workdir / f"sim_{rtf}.log", sim_params)
    node_params = params(**common)
    node = NodeProcess(
        "dlgp_perception.perception_node", domain, workdir / f"perception_{rtf}.log", node_params
    )
    listener = RosGraph(domain, "perception_bench")
    try:
        for topic, kind in (("/dlgp/block_poses", MarkerArray), ("/sim/ground_truth", MarkerArray)):
            listener.subscribe(topic, kind)
        listener.subscribe("/camera/camera_info", CameraInfo)
        poses = listener.messages["/dlgp/block_poses"]
        if not listener.spin_until(lambda: len(poses) >= 5, timeout=120.0):
            return f"| {rtf:g} | perception_node published nothing: {node.output()[-300:]} |"
        start = len(poses)
        listener.spin_until(lambda: False, timeout=seconds)
        window = poses[start:]
        frame_times = [max(stamp_to_seconds(m.header.stamp) for m in msg.markers) for msg in window]
        t0, t1 = frame_times[0], frame_times[-1]
        images = {stamp_to_seconds(m.header.stamp) for m in listener.messages["/camera/camera_info"]}
        images = {t for t in images if t0 <= t <= t1}
        answered = len(images & set(frame_times))
        truth = listener.messages["/sim/ground_truth"]
        truth_at = {stamp_to_seconds(m.markers[0].header.stamp): m for m in truth if m.markers}
        errors = []
        for msg, t in zip(window, frame_times, strict=True):
            ref = truth_at.get(t)
            if ref is None:
                continue
            true = {p.name: p for p in from_marker_array(ref)[0]}
            for rec in from_marker_array(msg)[0]:
                if rec.stamp == t:
                    errors.append(math.dist(rec.position, true[rec.name].position))
        e = np.array(errors) * 1e3
        rate = (len(frame_times) - 1) / max(t1 - t0, 1e-9)
        return (
            f"| {rtf:g} | {t1 - t0:.1f} | {len(images)} | {100.0 * answered / max(len(images), 1):.1f} % | "
            f"{rate:.1f} | {len(e)} | {np.median(e):.2f} / {np.percentile(e, 95):.2f} |"
        )
    finally:
        listener.close()
        node.stop()
        sim.stop()


def bag_case(seconds: float, domain: int, workdir: Path) -> Tally:
    """A recorded run, scored offline: sim_node (fig3, camera, 0.5 x real time) and control_node (on
    ground truth) moving block A back and forth, recorded into an MCAP bag by :func:`dlgp_bringup.bag.record`
    for ``seconds`` of wall time, then replayed through the estimator (:func:`replay_bag`)."""
    from dlgp_bringup.bag import record
    from dlgp_bringup.node_process import NodeProcess, params
    from dlgp_interfaces.problem import resolve_problem
    from sensor_msgs.msg import CameraInfo, Image, JointState
    from visualization_msgs.msg import MarkerArray

    from dlgp_bench.control.ros_harness import Listener, MoveShuttle, control_on_ground_truth
    from dlgp_bench.perception.replay import replay_bag

    problem = resolve_problem("fig3")
    sim = NodeProcess(
        "dlgp_sim.sim_node",
        domain,
        workdir / "bag_sim.log",
        params(problem="fig3", use_sim_time="true", real_time_factor=0.5, stats_period=0.0),
    )
    control = control_on_ground_truth(domain, workdir)
    listener = Listener(domain)
    shuttle = MoveShuttle(listener, plan_id="bag")
    bag = workdir / "fig3-moves"
    try:
        if not listener.wait_idle(90.0):
            raise RuntimeError("control_node never reported idle")
        topics = {
            "/camera/image_raw": Image,
            "/camera/camera_info": CameraInfo,
            "/sim/ground_truth": MarkerArray,
            "/joint_states": JointState,
        }
        counts = record(listener, bag, topics, seconds, every=shuttle)
    finally:
        listener.close()
        control.stop()
        sim.stop()
    tally = replay_bag(bag, problem)
    size = sum(f.stat().st_size for f in bag.iterdir()) / 1e6
    tally.notes.insert(
        0,
        f"{counts['/camera/image_raw']} images, {counts['/joint_states']} joint states in {size:.0f} MB; "
        f"{shuttle.done} moves done",
    )
    return tally


def corner_rows(seeds: int, cells: tuple[int, ...] = (128, 160)) -> list[str]:
    """Corner errors (px) of top markers on renders of op-12, per corner refinement and marker texture."""
    import cv2
    from dlgp_perception.detector import MarkerDetector
    from dlgp_perception.scene import camera_of_config, scene_from_problem

    rows = []
    for cell in cells:
        renders = []
        for seed in range(seeds):
            sim = Simulation(_problem("op-12", seed), config=SimConfig(scene=SceneConfig(marker_cell=cell)))
            sim.step(100)
            renders.append((sim, cv2.cvtColor(sim.render(), cv2.COLOR_RGB2GRAY)))
        for refinement in ("none", "subpix", "edges"):
            radial, tangential = [], []
            for sim, grey in renders:
                scene = scene_from_problem(sim.problem)
                camera = camera_of_config(sim.camera)
                truth = {t.marker_id: t for t in sim.ground_truth()}
                by_id = {o.marker_id: o for o in scene.objects}
                for det in MarkerDetector(sim.problem.marker_dict, refinement=refinement).detect(grey):
                    t, obj = truth[det.marker_id], by_id[det.marker_id]
                    top = scene.layout.faces(obj.size, obj.height)[0]
                    c, s = math.cos(t.yaw), math.sin(t.yaw)
                    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
                    gt = camera.project(top.corners_block() @ R.T + np.array(t.position))
                    if np.linalg.norm(gt.mean(axis=0) - det.corners.mean(axis=0)) > 3.0:
                        continue  # a side marker
                    out = (gt - gt.mean(axis=0)) / np.linalg.norm(gt - gt.mean(axis=0), axis=1, keepdims=True)
                    err = det.corners - gt
                    radial += list((err * out).sum(axis=1))
                    tangential += list(err[:, 0] * out[:, 1] - err[:, 1] * out[:, 0])
            r, tg = np.array(radial), np.array(tangential)
            rows.append(
                f"| {cell} | {refinement} | {len(r) // 4} | {r.mean():+.3f} | {r.std():.3f} | {tg.std():.3f} | "
                f"{np.median(np.hypot(r, tg)):.3f} |"
            )
        for sim, _ in renders:
            sim.close()
    return rows


def _timed(label: str, run: Callable[[], Tally]) -> Tally:
    t0 = time.perf_counter()
    tally = run()
    print(f"{label}: {tally.frames} frames in {time.perf_counter() - t0:.0f} s", flush=True)
    return tally


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3, help="seeds per static problem and per other case")
    parser.add_argument("--frames", type=int, default=20, help="frames per static scene")
    parser.add_argument("--moves", type=int, default=3, help="pick-and-place moves per manipulation scene")
    parser.add_argument("--events", type=int, default=6, help="disturbances per scene")
    parser.add_argument("--marker-cell", type=int, default=0, help="texture pixels per block face (0: sim's)")
    parser.add_argument("--ros-seconds", type=float, default=20.0, help="wall time of each ROS run")
    parser.add_argument("--rtf", type=float, nargs="*", default=[1.0, 0.5], help="sim_node real-time factors")
    parser.add_argument("--out", type=Path, default=Path("docs/benchmarks.md"))
    args = parser.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    scene = SceneConfig() if args.marker_cell <= 0 else SceneConfig(marker_cell=args.marker_cell)
    sim_config = SimConfig(scene=scene)
    load = os.getloadavg()[0]
    started = time.perf_counter()
    static = _timed("static", lambda: static_case(args.seeds, args.frames, sim_config))
    manipulation = _timed("manipulation", lambda: manipulation_case(args.seeds, args.moves, sim_config))
    disturbed = _timed("disturbances", lambda: disturbance_case(args.seeds, args.events, sim_config))
    corners = corner_rows(args.seeds)
    with tempfile.TemporaryDirectory() as workdir:
        ros_rows = [ros_case(args.ros_seconds, rtf, 128, Path(workdir)) for rtf in args.rtf]
        bagged = _timed("recorded run", lambda: bag_case(args.ros_seconds, 129, Path(workdir)))
    command = "dlgp-perception-bench " + " ".join(
        f"--{k.replace('_', '-')} {' '.join(map(str, v)) if isinstance(v, list) else v}"
        for k, v in vars(args).items()
        if k != "out"
    )
    cam = camera_from_problem(_problem("op-6", 0))
    lines = [
        "## Perception (dlgp_perception)",
        "",
        f"Measured with `{command}` on {time.strftime('%Y-%m-%d')}; {platform.processor() or 'cpu'}, "
        f"{os.cpu_count()} cores shared with other work (1-min load average {load:.1f} at the start), Python "
        f"{platform.python_version()}, OpenCV ArUco, MuJoCo renders (MUJOCO_GL={os.environ['MUJOCO_GL']}). "
        f"Camera: the simulator's default of each problem, {cam.width}x{cam.height}, fovy {cam.fovy_deg:g} "
        f"deg, looking straight down ({'; '.join(static.notes)}); marker texture {scene.marker_cell} px per "
        "face, markers 0.8 of the face.",
        "",
        "Errors are those of the *published* pose (the tracker's) of every object whose top marker is fully "
        "visible in the frame (MuJoCo segmentation) and that rests flat; detection rate = such markers "
        "measured in that frame; times = one 640x480 frame through detection, pose and tracking, wall and CPU "
        "(all threads of the process; less sensitive than wall time to the other work on the cores).",
        "",
        "| case | frames | visible markers | detected | pos. median (mm) | pos. p95 (mm) | pos. max (mm) | "
        "yaw median (deg) | yaw p95 (deg) | wall ms median / p95 | CPU ms median / p95 |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
        static.row(f"static: {', '.join(STATIC_PROBLEMS)} x {args.seeds} seeds"),
        manipulation.row(f"manipulation: {args.seeds} scenes x {args.moves} pick-and-place moves"),
        disturbed.row(f"disturbances: op-6 x {args.seeds} seeds, {args.events} events each"),
        "",
        f"- manipulation: {'; '.join(manipulation.notes)}; the controller is closed on ground truth "
        "(dlgp_bench.control.sim_runner), perception only watches.",
        f"- disturbances: {'; '.join(disturbed.notes)}. A jump of a block seen in the frame before is held "
        "back one frame (jump rejection), so the frame right after a teleport counts with the old pose.",
        f"- tilted visible objects (not scored, the flat-block model does not hold): "
        f"{static.tilted + manipulation.tilted + disturbed.tilted} object-frames.",
        "",
        "### Marker corners on the renders",
        "",
        "Corner error = detected minus true corner (the true block pose projected), split along the "
        "marker's diagonal (radial: + outward) and across it; top markers of op-12, seeds as above, at the "
        "simulator's texture resolution and at 160 px per face (marker edges on texel boundaries that "
        "survive MuJoCo's mipmaps). `edges` is this package's border-edge refinement on ArUco's `subpix`.",
        "",
        "| texture px per face | refinement | markers | radial mean (px) | radial std (px) | across std (px) "
        "| median |error| (px) |",
        "|---|---|---|---|---|---|---|",
        *corners,
        "",
        "### perception_node against sim_node (ROS 2, Fast DDS, localhost)",
        "",
        f"Both nodes as processes (tower_tool-8 seed 1, `use_sim_time`), {args.ros_seconds:g} s of wall time "
        "each, measured from a third process: images = camera_info stamps in the window; answered = images "
        "whose stamp a /dlgp/block_poses message carries (the node's image queue holds 3 images: when it "
        "falls behind for good it skips images rather than lagging); errors of the objects seen in each frame against "
        "/sim/ground_truth of the same stamp. At real-time factor 1, sim_node (physics at 1 kHz and the "
        "renders) and perception_node share the two cores with each other and with the other work.",
        "",
        "| sim real-time factor | sim s | images | answered | block_poses rate (Hz, sim time) | object-frames "
        "| pos. median / p95 (mm) |",
        "|---|---|---|---|---|---|---|",
        *ros_rows,
        "",
        "### A recorded run, replayed",
        "",
        f"sim_node (fig3, camera, 0.5 x real time) and control_node (on ground truth) moving A back and forth, "
        f"recorded for {args.ros_seconds:g} s of wall time into a rosbag2 (MCAP; `dlgp_bringup.bag.record`, as "
        "`dlgp-record` does) with the camera, camera_info, ground truth and joint states; then replayed "
        "offline through the estimator (`dlgp-perception-replay`), each frame scored as above after the "
        "simulation was put back into the recorded state of its stamp (arm and objects).",
        "",
        "| case | frames | visible markers | detected | pos. median (mm) | pos. p95 (mm) | pos. max (mm) | "
        "yaw median (deg) | yaw p95 (deg) | wall ms median / p95 | CPU ms median / p95 |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
        bagged.row("recorded run: fig3, A moved by control_node"),
        "",
        *[f"- {note}" for note in bagged.notes],
        "",
        f"Bench wall time: {time.perf_counter() - started:.0f} s.",
    ]
    body = "\n".join(lines)
    replace_marked_section(args.out, BEGIN, END, body)
    print(body)


if __name__ == "__main__":
    main()
