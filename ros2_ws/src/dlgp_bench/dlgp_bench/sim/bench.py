"""``dlgp-sim-bench``: measure the simulator and rewrite its section of docs/benchmarks.md.

Measured: physics step time (arm holding; during a grasp), camera render time per 640x480 frame,
slip of grasped blocks carried 0.5 m, and the real-time factor of ``sim_node`` run alone as a process
with the camera at 30 Hz (paced to wall time, and unpaced). Only the text between
``<!-- sim-bench:begin -->`` and ``<!-- sim-bench:end -->`` is replaced (appended if missing).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import mujoco
from dlgp_interfaces.problem import Problem, resolve_problem, save_problem
from dlgp_sim.scene_builder import SceneConfig
from dlgp_sim.simulation import SimConfig, Simulation

from dlgp_bench.report import replace_marked_section
from dlgp_bench.sim.example_problems import grid_problem, single_block
from dlgp_bench.sim.scripted_pick import CarryResult, run_pick_and_carry

BEGIN, END = "<!-- sim-bench:begin -->", "<!-- sim-bench:end -->"
COMMAND = ".venv/bin/dlgp-sim-bench --out docs/benchmarks.md"


def carry(problem: Problem, scene: SceneConfig | None = None) -> CarryResult:
    """Grasp block T, lift it 0.15 m and carry it 0.5 m along -y (see :func:`run_pick_and_carry`)."""
    sim = Simulation(problem, config=SimConfig(scene=scene if scene is not None else SceneConfig()))
    return run_pick_and_carry(sim, "T", (0.0, -0.5))


def grasp_variants() -> dict[str, CarryResult]:
    """The 5 cm block carried with the chosen gripper settings and with one setting changed at a time."""
    base = SceneConfig()
    grip = base.gripper
    variants = {
        "chosen: 25 N per finger, pad friction 1.5, impratio 10, stiff finger equality (0.005 s), noslip_iterations 5": base,
        "impratio 1": replace(base, impratio=1.0),
        "finger equality as soft as the URDF mimic's default (0.02 s)": replace(
            base, gripper=replace(grip, equality_solref=(0.02, 1.0))
        ),
        "noslip_iterations 0": replace(base, noslip_iterations=0),
        "50 N per finger": replace(base, gripper=replace(grip, finger_force=50.0)),
        "pad friction 1.0": replace(base, gripper=replace(grip, pad_friction=(1.0, 0.01, 0.0001))),
    }
    return {name: carry(single_block(0.05, 0.05), scene) for name, scene in variants.items()}


def hold_step_us(problem: Problem, steps: int = 5000) -> float:
    """Mean wall time (us) of one physics step with the arm holding still."""
    sim = Simulation(problem)
    sim.step(100)
    t0 = time.perf_counter()
    sim.step(steps)
    return 1e6 * (time.perf_counter() - t0) / steps


def render_ms(problem: Problem, frames: int = 300) -> float:
    """Mean wall time (ms) of rendering one camera frame (640x480, RGB read back)."""
    sim = Simulation(problem)
    sim.render()
    total = 0.0
    for _ in range(frames):
        sim.step(33)
        t0 = time.perf_counter()
        sim.render()
        total += time.perf_counter() - t0
    sim.close()
    return 1e3 * total / frames


_STATS = re.compile(r"stats: rtf ([\d.]+) step_us ([\d.]+) render_ms ([\d.]+)")


def node_run(problem: str, rtf: float, seconds: float, domain: int) -> dict[str, float]:
    """Run sim_node alone for ``seconds`` of wall time; mean of its stats windows after the first."""
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(domain),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        RMW_IMPLEMENTATION="rmw_fastrtps_cpp",
        MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"),
        PYTHONUNBUFFERED="1",
    )
    args = [sys.executable, "-m", "dlgp_sim.sim_node", "--ros-args", "-p", f"problem:={problem}"]
    args += ["-p", "use_sim_time:=true", "-p", f"real_time_factor:={rtf}", "-p", "stats_period:=4.0"]
    with tempfile.TemporaryFile("w+") as log:
        process = subprocess.Popen(args, env=env, stdout=log, stderr=subprocess.STDOUT)
        time.sleep(seconds)
        process.send_signal(signal.SIGINT)
        process.wait(timeout=30)
        log.seek(0)
        text = log.read()
    windows = [tuple(float(v) for v in m.groups()) for m in _STATS.finditer(text)]
    windows = windows[1:] if len(windows) > 1 else windows  # the first one includes the start-up
    if not windows:
        raise RuntimeError(f"sim_node printed no stats:\n{text}")
    return {
        "rtf": statistics.mean(w[0] for w in windows),
        "rtf_min": min(w[0] for w in windows),
        "rtf_max": max(w[0] for w in windows),
        "load": os.getloadavg()[0],
        "step_us": statistics.mean(w[1] for w in windows),
        "render_ms": statistics.mean(w[2] for w in windows),
        "windows": float(len(windows)),
    }


def _rtf(run: dict[str, float]) -> str:
    return (
        f"{run['rtf']:.3f} (windows {run['rtf_min']:.3f} .. {run['rtf_max']:.3f}; "
        f"1-min load average after the run {run['load']:.2f})"
    )


def machine() -> str:
    cpu = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
    return (
        f"{cpu}, {os.cpu_count()} cores (shared), {platform.system()} {platform.release()}, "
        f"Python {platform.python_version()}, MuJoCo {mujoco.__version__}, "
        f"MUJOCO_GL={os.environ.get('MUJOCO_GL', 'unset')}, 1-min load average at start {load:.2f}"
    )


def measure(node_seconds: float) -> str:
    """All measurements as the Markdown text of the section."""
    where = machine()
    fig3 = resolve_problem("fig3")
    grid = grid_problem(12)
    hold = {p.name: hold_step_us(p) for p in (fig3, grid)}
    render = {p.name: render_ms(p) for p in (fig3, grid)}
    sizes = [(0.03, 0.03), (0.05, 0.05), (0.05, 0.12), (0.08, 0.06)]
    carries = {size: carry(single_block(*size)) for size in sizes}
    paced = node_run("fig3", 1.0, node_seconds, 61)
    unpaced = node_run("fig3", 0.0, node_seconds, 62)
    with tempfile.TemporaryDirectory() as folder:
        grid_file = Path(folder) / "grid-12.json"
        save_problem(grid, grid_file)
        unpaced_grid = node_run(str(grid_file), 0.0, node_seconds, 63)
    variants = grasp_variants()
    lines = [
        "## Simulator (dlgp_sim)",
        "",
        f"Measured with `{COMMAND}` on {time.strftime('%Y-%m-%d')}; machine: {where}.",
        "",
        "| figure | value |",
        "|---|---|",
        f"| physics step, arm holding, fig3 (3 blocks) | {hold['fig3']:.1f} us |",
        f"| physics step, arm holding, 12 blocks | {hold[grid.name]:.1f} us |",
        f"| physics step during a grasp-lift-carry (5 cm block) | {carries[(0.05, 0.05)].step_us:.1f} us |",
        f"| camera frame 640x480 rendered and read back, fig3 | {render['fig3']:.2f} ms |",
        f"| camera frame 640x480 rendered and read back, 12 blocks | {render[grid.name]:.2f} ms |",
        "| sim_node alone, paced (real_time_factor 1), camera 30 Hz: real-time factor | "
        + _rtf(paced)
        + " |",
        "| sim_node alone, unpaced (real_time_factor 0), camera 30 Hz: real-time factor | "
        + _rtf(unpaced)
        + " |",
        "| sim_node alone, unpaced, 12 blocks: real-time factor | " + _rtf(unpaced_grid) + " |",
        f"| sim_node unpaced, fig3: step (physics + control) / render inside the node | "
        f"{unpaced['step_us']:.1f} us / {unpaced['render_ms']:.2f} ms |",
        "",
        f"sim_node runs: {node_seconds:.0f} s of wall time each, 1 kHz physics, `/clock` and `/joint_states` "
        "every step, camera, camera_info and ground truth at 30 Hz of sim time, nothing subscribed; the "
        "real-time factor is sim time over wall time per 4 s window of the node's own `stats:` log, the "
        "first window dropped. The machine is shared with other agents: a load average above 2 means the "
        "node did not have a core to itself, and the unpaced figures drop with it.",
        "",
        "Grasp: block T picked top-down (25 N per finger), lifted 0.15 m and carried 0.5 m in 2 s "
        "(`dlgp_bench.sim.scripted_pick`); slip = displacement of the block in the TCP frame from the end of the "
        "lift to the end of the carry.",
        "",
        "| block size x height (m) | carried (m) | slip (mm) |",
        "|---|---|---|",
    ]
    for (size, height), result in carries.items():
        lines.append(f"| {size:.2f} x {height:.2f} | {result.travel_m:.3f} | {result.slip_mm:.2f} |")
    lines += [
        "",
        "Gripper settings, 5 cm block (0.1 kg), one change at a time; finger mismatch = largest |finger1 - "
        "finger2| while closed:",
        "",
        "| gripper setting | slip (mm) | finger mismatch (mm) | step (us) |",
        "|---|---|---|---|",
    ]
    for name, result in variants.items():
        lines.append(
            f"| {name} | {result.slip_mm:.2f} | {result.finger_mismatch_mm:.3f} | {result.step_us:.1f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--out", type=Path, default=Path("docs/benchmarks.md"), help="file to update")
    parser.add_argument("--node-seconds", type=float, default=25.0, help="wall time of each sim_node run")
    args = parser.parse_args(argv)
    body = measure(args.node_seconds)
    replace_marked_section(args.out, BEGIN, END, body)
    print(body)


if __name__ == "__main__":
    main()
