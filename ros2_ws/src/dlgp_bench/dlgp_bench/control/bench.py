"""``dlgp-control-bench``: measured figures of the controller, written into docs/benchmarks.md.

Sections: OSC accuracy in MuJoCo (static error, a 0.3 m reach, tracking a moving target), actions with
ground-truth poses (seeded pick-and-place moves, pulls), the cost of one control cycle without ROS, and
the control loop of ``control_node`` against ``sim_node`` (rate and jitter in sim and wall time). The
section sits between ``<!-- control-bench:begin -->`` and ``<!-- control-bench:end -->``; nothing else
of the file is touched.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from dlgp_control.panda import PandaModel
from dlgp_interfaces.actions import Action, HolderTarget, TableTarget
from dlgp_interfaces.block_poses import from_marker_array
from dlgp_interfaces.problem import initial_block_pose, parse_problem, resolve_problem
from dlgp_interfaces.transforms import Pose, top_down_hand
from dlgp_sim.simulation import Simulation

from dlgp_bench.control.scenarios import SIZE, polar, problem_doc, run_moves
from dlgp_bench.control.sim_runner import ClosedLoop, track_pose
from dlgp_bench.report import replace_marked_section

BEGIN = "<!-- control-bench:begin -->"
END = "<!-- control-bench:end -->"


RADIUS = 0.1
"""Radius (m) of the tracked circle."""
REACH_DIRECTIONS = (
    (1.0, 0.0, 0.0),
    (0.0, 1.0, 0.0),
    (0.0, -1.0, 0.0),
    (0.7, 0.7, -0.3),
    (0.7, -0.7, 0.3),
    (-0.5, 0.7, 0.4),
    (-0.5, -0.7, -0.4),
    (0.6, 0.0, -0.8),
)
"""0.3 m reaches from the start pose (0.4, 0, 0.3) m that stay in the workspace (r >= 0.25 m, z > 0.05 m)."""


STATIC_CLEARANCE = 0.16
"""Static-error targets lie at least this far (m, in xy) from every column of the scene: the palm reaches
0.105 m from the TCP and a block's corner 0.035 m from its centre, so the hand cannot touch a block
(the first draw of seed 0, 7.6 cm from fig3's C-B column at 7 cm above the table, rested the fingers on
it: 41.6 mm of "static error")."""


def _fixed(pose: Pose) -> Callable[[float], Pose]:
    return lambda t: pose


def osc_accuracy(panda: PandaModel) -> list[str]:
    """Static error at 8 targets, 0.3 m reaches in 8 directions, a circle tracked at two speeds."""
    problem = resolve_problem("fig3")
    rng = np.random.default_rng(0)
    columns = [initial_block_pose(problem, b.name)[0][:2] for b in problem.blocks]
    static: list[tuple[float, float]] = []
    while len(static) < 8:
        xyz = (*polar(rng.uniform(0.35, 0.7), rng.uniform(-0.9, 0.9)), rng.uniform(0.06, 0.35))
        target = Pose(np.array(xyz), top_down_hand(rng.uniform(-0.8, 0.8)))
        if min(math.dist(xyz[:2], c) for c in columns) < STATIC_CLEARANCE:
            continue  # the hand would rest on a block there: an error of contact, not of the controller
        _, rows = track_pose(Simulation(problem), panda, _fixed(target), 3.0)
        static.append(
            (
                float(np.max(np.linalg.norm(rows[-200:, :3], axis=1))),
                float(np.degrees(np.max(rows[-200:, 3]))),
            )
        )
    reach = []
    for direction in REACH_DIRECTIONS:
        sim = Simulation(problem)
        start, _ = sim.tcp_pose()
        u = np.array(direction) / np.linalg.norm(direction)
        goal = Pose(start + 0.3 * u, top_down_hand(0.0))
        times, rows = track_pose(sim, panda, _fixed(goal), 2.5)
        error = np.linalg.norm(rows[:, :3], axis=1)
        outside = np.nonzero(error > 0.002)[0]
        settle = float(times[outside[-1]] - times[0]) if outside.size else 0.0
        reach.append(
            (
                settle,
                float(max(0.0, np.max(rows[:, :3] @ u))),
                float(np.max(rows[:, 4])),
                float(np.max(rows[:, 5])),
            )
        )
    circle = []
    modes = (
        ("no feed-forward", False, 0.0),
        ("feed-forward", True, 0.0),
        ("seen at 30 Hz, feed-forward", True, 1 / 30),
    )
    for speed in (0.05, 0.1, 0.2):
        for mode, feed, period in modes:
            sim = Simulation(problem)
            centre, _ = sim.tcp_pose()
            omega = speed / RADIUS

            def on_circle(t: float, c: Any = centre, w: float = omega) -> Pose:
                return Pose(
                    c + RADIUS * np.array([math.cos(w * t) - 1.0, math.sin(w * t), 0.0]), top_down_hand(0.0)
                )

            times, rows = track_pose(
                sim, panda, on_circle, 1.0 + 2 * math.pi / omega, feed_forward=feed, sample_period=period
            )
            late = np.linalg.norm(rows[times > 1.0, :3], axis=1)
            circle.append((speed, mode, 1e3 * float(np.sqrt(np.mean(late**2))), 1e3 * float(np.max(late))))
    s = np.array(static)
    r = np.array(reach)
    lines = [
        "| figure | value |",
        "|---|---|",
        f"| static error, 8 random targets 0.16 m clear of the blocks (last 0.2 s of 3 s) | position max {1e3 * s[:, 0].max():.3f} mm, "
        f"orientation max {s[:, 1].max():.3f} deg |",
        f"| 0.3 m reach, 8 directions in the workspace: settling into 2 mm | max {r[:, 0].max():.3f} s, mean {r[:, 0].mean():.3f} s |",
        f"| 0.3 m reach: overshoot along the reach | max {1e3 * r[:, 1].max():.2f} mm |",
        f"| 0.3 m reach: largest torque / limit, torque rate | {r[:, 2].max():.2f}, {r[:, 3].max():.0f} N·m/s |",
    ]
    for speed, mode, rms, worst in circle:
        lines.append(
            f"| circle r = 0.1 m at {speed:.2f} m/s (pose target moving, {mode}) | "
            f"RMS {rms:.2f} mm, max {worst:.2f} mm |"
        )
    return lines


def actions(seeds: int) -> list[str]:
    """Seeded pick-and-place moves (4 per scene, 500 Hz) and pulls from r = 0.85 m."""
    total = successes = 0
    failures: list[str] = []
    sim_time = 0.0
    wall = time.perf_counter()
    for seed in range(seeds):
        done, failed, spent = run_moves(seed, 4, control_every=2)
        total += done + len(failed)
        successes += done
        failures += failed
        sim_time += spent
    wall = time.perf_counter() - wall
    pulls, pull_lines = 0, []
    angles = (-0.6, -0.3, 0.0, 0.3, 0.6)
    for angle in angles:
        x, y = polar(0.85, angle)
        blocks = [{"name": "P", "marker_id": 0, "size": SIZE, "height": 0.05, "pose": [x, y, angle + 0.1]}]
        loop = ClosedLoop(parse_problem(problem_doc(blocks, tool=True, name="pull")), control_every=2)
        gx, gy = polar(0.70, angle)
        ok = True
        for action in (
            Action("pick", "hook"),
            Action("pull", "P", TableTarget((gx, gy, angle + 0.1))),
            Action("place", "hook", HolderTarget()),
        ):
            ok = ok and loop.run_action(action, timeout=25.0)["state"] == "done"
        px, py, _, pyaw = loop.body_xyz_yaw("P")
        r = math.hypot(px, py)
        pulls += ok and r <= 0.75
        turn = math.degrees(abs((pyaw - angle - 0.1 + math.pi / 4) % (math.pi / 2) - math.pi / 4))
        pull_lines.append(
            f"{angle:+.1f} rad: r {r:.3f} m, {1e3 * math.hypot(px - gx, py - gy):.1f} mm off, "
            f"turned {turn:.0f} deg"
        )
    lines = [
        "| figure | value |",
        "|---|---|",
        f"| seeded pick-and-place moves ({seeds} scenes x 4, table or stacking, 500 Hz) | "
        f"{successes}/{total} succeed |",
        f"| sim time per move | {sim_time / max(successes, 1):.2f} s (wall {wall / max(successes, 1):.2f} s) |",
        f"| pulls from r = 0.85 m to r = 0.70 m (then the hook back to its holder) | {pulls}/{len(angles)} end "
        f"within r_max = 0.75 m |",
        f"| pulls, per azimuth | {'; '.join(pull_lines)} |",
    ]
    if failures:
        lines.append(f"| failures | {'; '.join(failures)} |")
    return lines


def cycle_cost() -> list[str]:
    """Wall time of one ArmController.step (Pinocchio + executor + OSC + limits), no ROS."""
    loop = ClosedLoop(resolve_problem("fig3"))
    loop.command(Action("move", "A", TableTarget((0.55, 0.1, 0.0))))
    samples = []
    while loop.time < 4.0:
        start = time.perf_counter()
        loop.step()
        samples.append(time.perf_counter() - start)
    controller = loop.controller
    q, v = (x[:7] for x in loop.sim.joint_state()[1:3])
    only = []
    for _ in range(2000):
        start = time.perf_counter()
        controller.step(loop.time, q, v, 0.05)
        only.append(time.perf_counter() - start)
    a, b = 1e3 * np.array(only), 1e3 * np.array(samples)
    return [
        "| figure | value |",
        "|---|---|",
        f"| one control cycle without ROS (ArmController.step) | mean {a.mean():.3f} ms, p99 {np.percentile(a, 99):.3f} ms |",
        f"| one cycle + one MuJoCo step (ClosedLoop.step, during a move) | mean {b.mean():.3f} ms, "
        f"p99 {np.percentile(b, 99):.3f} ms |",
    ]


def _start_sim(rtf: float, lockstep: float = 0.0) -> tuple[Path, int, Any]:
    """A sim_node (fig3, no camera) at ``rtf`` x real time in a fresh domain: its folder, domain, process.

    ``lockstep`` > 0: the sim waits up to that long (s) for the answer to each joint state."""
    from dlgp_bench.control.ros_harness import NodeProcess, next_domain, params

    folder = Path(tempfile.mkdtemp(prefix="dlgp-control-bench-"))
    domain = next_domain()
    args = params(
        problem="fig3",
        camera_enabled="false",
        real_time_factor=rtf,
        stats_period=0.0,
        lockstep_timeout=lockstep,
    )
    return folder, domain, NodeProcess("dlgp_sim.sim_node", domain, folder / "sim.log", args)


def ros_loop(seconds: float, rtf: float, lockstep: float = 0.0) -> dict[str, Any]:
    """sim_node + control_node (ground truth as block poses) running moves of fig3 for ``seconds`` of
    wall time at ``rtf`` x real time (``lockstep`` > 0: sim_node in lock-step with the controller);
    returns the control node's loop statistics."""
    from dlgp_bench.control.ros_harness import Listener, MoveShuttle, control_on_ground_truth

    folder, domain, sim = _start_sim(rtf, lockstep)
    control = control_on_ground_truth(domain, folder, stats_path=folder / "stats.json")
    listener = Listener(domain)
    shuttle = MoveShuttle(listener, plan_id="bench")
    try:
        listener.wait_idle(90.0)
        start = time.monotonic()
        listener.spin_until(lambda: time.monotonic() - start > seconds, seconds + 5.0, every=shuttle)
    finally:
        listener.close()
        control.stop()
        sim.stop()
    stats = json.loads((folder / "stats.json").read_text())
    summary: dict[str, Any] = stats["summary"]
    summary["moves_done"] = shuttle.done
    return summary


def executor_cost(seconds: float = 5.0) -> list[str]:
    """CPU time per ``/joint_states`` message of a trivial callback under rclpy's executors, against a
    running sim_node (1 kHz): the default SingleThreadedExecutor and the C++ EventsExecutor, without
    and with ``use_sim_time`` (whose ``/clock`` also arrives at 1 kHz)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState

    _, domain, sim = _start_sim(1.0)
    context = Context()
    rclpy.init(args=[], context=context, domain_id=domain)
    lines = ["| executor | use_sim_time | messages/s | CPU per message |", "|---|---|---|---|"]
    try:
        for name in ("SingleThreadedExecutor", "EventsExecutor"):
            for sim_time in (False, True):
                node = Node(f"bench_{name.lower()}_{int(sim_time)}", context=context)
                node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, sim_time)])
                count = [0]

                def on_joints(msg: JointState, c: list[int] = count) -> None:
                    c[0] += 1

                node.create_subscription(JointState, "/joint_states", on_joints, QoSProfile(depth=1))
                executor: Any = (
                    EventsExecutor(context=context)
                    if name == "EventsExecutor"
                    else (SingleThreadedExecutor(context=context))
                )
                executor.add_node(node)
                end = time.monotonic() + 3.0  # discovery and warm-up
                while time.monotonic() < end:
                    executor.spin_once(timeout_sec=0.1)
                count[0] = 0
                cpu, end = time.process_time(), time.monotonic() + seconds
                while time.monotonic() < end:
                    executor.spin_once(timeout_sec=0.1)
                cpu = time.process_time() - cpu
                lines.append(
                    f"| {name} | {sim_time} | {count[0] / seconds:.0f} | "
                    f"{1e3 * cpu / max(count[0], 1):.3f} ms |"
                )
                executor.remove_node(node)
                node.destroy_node()
                executor.shutdown()
    finally:
        rclpy.shutdown(context=context)
        sim.stop()
    return lines


def perception_move(rtf: float = 0.5) -> list[str]:
    """fig3's move of A to the table through the whole graph: sim_node (camera on), perception_node
    and control_node, with perception's poses (no ground truth in the loop)."""
    from dlgp_interfaces.action_command import make_action_command
    from std_msgs.msg import String
    from visualization_msgs.msg import MarkerArray

    from dlgp_bench.control.ros_harness import Listener, NodeProcess, next_domain, params

    folder = Path(tempfile.mkdtemp(prefix="dlgp-control-bench-"))
    domain = next_domain()
    sim = NodeProcess(
        "dlgp_sim.sim_node",
        domain,
        folder / "sim.log",
        params(problem="fig3", real_time_factor=rtf, stats_period=0.0),
    )
    perception = NodeProcess(
        "dlgp_perception.perception_node",
        domain,
        folder / "perception.log",
        params(problem="fig3", use_sim_time="true"),
    )
    control = NodeProcess(
        "dlgp_control.control_node",
        domain,
        folder / "control.log",
        params(problem="fig3", use_sim_time="true", stats_period=0.0),
    )
    listener = Listener(domain)
    listener.subscribe("/sim/ground_truth", MarkerArray, depth=10, keep_all=False)
    goal = (0.55, 0.1, 0.0)
    command = make_action_command(
        "bench", 0, 0.0, Action("move", "A", TableTarget(goal)), resolve_problem("fig3")
    )
    text = json.dumps(command.to_dict())
    try:
        listener.spin_until(
            lambda: bool(listener.statuses) and listener.statuses[-1]["state"] == "idle", 120.0
        )
        start = float(listener.statuses[-1]["stamp"]) if listener.statuses else 0.0
        listener.spin_until(
            lambda: bool(listener.statuses) and listener.statuses[-1]["state"] in ("done", "failed"),
            240.0,
            every=lambda: listener.action.publish(String(data=text)),
        )
        status: dict[str, Any] = (
            listener.statuses[-1] if listener.statuses else {"state": "none", "stamp": start}
        )
        listener.spin_until(lambda: False, 0.5)
        truth, _ = from_marker_array(listener.last["/sim/ground_truth"])
    finally:
        listener.close()
        control.stop()
        perception.stop()
        sim.stop()
    a = next(p for p in truth if p.name == "A")
    miss = 1e3 * math.hypot(a.position[0] - goal[0], a.position[1] - goal[1])
    return [
        "| figure | value |",
        "|---|---|",
        f"| fig3 move A -> table (0.55, 0.1), sim_node (camera) + perception_node + control_node at "
        f"{rtf:g} x real time, perception's poses | {status['state']} {status.get('reason') or ''} after "
        f"{float(status['stamp']) - start:.2f} s of sim time; A ends {miss:.1f} mm from the goal |",
    ]


def ros_lines(results: list[tuple[str, dict[str, Any]]], seconds: float) -> list[str]:
    lines = [
        "| sim real-time factor | cycles | rate, sim time | interval sim: mean / std / p99 / max (ms) | "
        "rate, wall | interval wall: mean / std / p99 / max (ms) | cycle compute mean / p99 (ms) | moves done |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for rtf, s in results:
        sim, wall, compute = s["sim"], s["wall"], s.get("compute_ms", {})
        lines.append(
            f"| {rtf} | {s['cycles']} | {sim['rate_hz']:.0f} Hz | {sim['interval_mean_ms']:.2f} / "
            f"{sim['interval_std_ms']:.2f} / {sim['interval_p99_ms']:.2f} / {sim['interval_max_ms']:.2f} | "
            f"{wall['rate_hz']:.0f} Hz | {wall['interval_mean_ms']:.2f} / {wall['interval_std_ms']:.2f} / "
            f"{wall['interval_p99_ms']:.2f} / {wall['interval_max_ms']:.2f} | {compute.get('mean', 0):.3f} / "
            f"{compute.get('p99', 0):.3f} | {s['moves_done']} |"
        )
    lines.append("")
    lines.append(
        f"Each row: {seconds:.0f} s of wall time of fig3 moves (A back and forth), sim_node physics at "
        "1 kHz publishing /joint_states at 1 kHz, one control cycle per joint state (depth-1 queue: a "
        "cycle that falls behind skips samples rather than queueing them)."
    )
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="pick-and-place scenes (4 moves each)")
    parser.add_argument("--ros-seconds", type=float, default=30.0, help="wall time of each ROS run")
    parser.add_argument("--rtf", type=float, nargs="*", default=[1.0, 0.5], help="sim real-time factors")
    parser.add_argument("--out", type=Path, default=Path("docs/benchmarks.md"))
    args = parser.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    started = time.perf_counter()
    panda = PandaModel()
    load_before = os.getloadavg()
    sections = [
        "## Control (dlgp_control)",
        "",
        f"Measured by `dlgp-control-bench --seeds {args.seeds} --ros-seconds {args.ros_seconds:g} --rtf "
        f"{' '.join(f'{r:g}' for r in args.rtf)}` on this machine ({os.cpu_count()} cores, "
        f"{platform.python_implementation()} {platform.python_version()}; load average "
        f"{load_before[0]:.1f} at the start: the cores are shared with other work, which the wall-time "
        "figures include). Sim time is MuJoCo's (1 ms steps); ground-truth poses at 30 Hz stand in for "
        "perception.",
        "",
        "### OSC in MuJoCo (bare controller, 1 kHz, Franka torque and torque-rate limits)",
        "",
        *osc_accuracy(panda),
        "",
        "### Actions with ground-truth poses",
        "",
        *actions(args.seeds),
        "",
        "### Cost of a control cycle",
        "",
        *cycle_cost(),
        "",
        "### The whole graph with perception instead of ground truth",
        "",
        *perception_move(),
        "",
        "### rclpy executors: CPU per /joint_states message (trivial callback, sim_node at 1 kHz)",
        "",
        *executor_cost(),
        "",
        "### control_node against sim_node (ROS 2, Fast DDS, localhost)",
        "",
        *ros_lines(
            [(f"{rtf:g}", ros_loop(args.ros_seconds, rtf)) for rtf in args.rtf]
            + [
                (f"{rtf:g}, lock-step (timeout 20 ms)", ros_loop(args.ros_seconds, rtf, 0.02))
                for rtf in args.rtf[:1]
            ],
            args.ros_seconds,
        ),
        "",
        f"Bench wall time: {time.perf_counter() - started:.0f} s; load average at the end "
        f"{os.getloadavg()[0]:.1f}.",
    ]
    body = "\n".join(sections)
    replace_marked_section(args.out, BEGIN, END, body)
    print(body)


if __name__ == "__main__":
    main()
