"""What the camera sees of the scene with the arm at its start pose: blocks detected, tower base seen.

    python -m dlgp_bench.perception.viewpoint --seeds 5

For generated problems (Tower-8, OP-12, Tower-Tool-4, seeds 0..N-1) and each arm start pose of
:data:`dlgp_sim.simulation.ARM_STARTS`, the scene is built, settled (0.1 s), and ``frames`` camera
frames are given to the perception core (:class:`dlgp_bench.perception.evaluation.SimEvaluator`). Per
scene: blocks whose top is free (nothing stacked on them: the ones a top-down camera can see at all),
blocks measured by perception in the last frame, free tops whose marker is fully in view (the
simulator's visibility oracle, :mod:`dlgp_bench.perception.sim_visibility`), free tops the arm hides (the ray from the camera to
the top face's centre first hits a link of the robot), and whether the arm hides the goal's tower base
(the same test for the point 1 mm above the table at ``goal.tower.base``; a block standing there does
not count as hiding it). Prints a Markdown table.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, replace

import mujoco
import numpy as np
from dlgp_interfaces.problem import Problem, TowerGoal
from dlgp_planner.generators import generate
from dlgp_sim.simulation import ARM_STARTS, ArmStart, SimConfig, Simulation

from dlgp_bench.perception.evaluation import SimEvaluator

PROBLEMS = ("tower-8", "op-12", "tower_tool-4")


@dataclass
class Seen:
    """Counts over scenes: blocks, blocks with a free top, measured of those, tower bases seen."""

    blocks: int = 0
    free_tops: int = 0
    measured: int = 0
    measured_all: int = 0
    hidden_by_arm: int = 0
    fully_visible: int = 0
    bases: int = 0
    bases_hidden: int = 0
    scenes: int = 0


def _free_tops(problem: Problem) -> set[str]:
    under = {b.on for b in problem.blocks if b.on is not None}
    return {b.name for b in problem.blocks if b.name not in under}


def arm_hides(sim: Simulation, point: tuple[float, float, float]) -> bool:
    """Whether the first geom on the ray from the camera toward ``point`` (world, m), before it, belongs
    to the robot."""
    start = np.array(sim.camera.position, dtype=float)
    direction = np.array(point, dtype=float) - start
    length = float(np.linalg.norm(direction))
    geom = np.zeros(1, dtype=np.int32)
    distance = mujoco.mj_ray(sim.model, sim.data, start, direction / length, None, 1, -1, geom)
    if distance < 0.0 or distance >= length - 1e-3:
        return False
    robot = sim.model.body_rootid[sim.model.body("panda_link0").id]
    return bool(sim.model.body_rootid[sim.model.geom_bodyid[geom[0]]] == robot)


def measure(problem: Problem, arm_start: ArmStart, frames: int, seen: Seen) -> None:
    """Add one scene of ``problem`` with the arm at ``arm_start`` to ``seen``."""
    sim = Simulation(problem, config=replace(SimConfig(), arm_start=arm_start))
    sim.step(100)
    ev = SimEvaluator(sim)
    fits: set[str] = set()
    for _ in range(frames):
        score = ev.frame()
        fits = set(score.result.fits)
        sim.step(33)
    names = {b.name for b in problem.blocks}
    free = _free_tops(problem)
    seen.scenes += 1
    seen.blocks += len(names)
    seen.free_tops += len(free)
    seen.measured += len(fits & free)
    seen.measured_all += len(fits & names)
    seen.fully_visible += len(ev.visible() & free)
    tops = {t.name: t for t in sim.ground_truth()}
    for name in free:
        x, y, z = tops[name].position
        seen.hidden_by_arm += arm_hides(sim, (x, y, z + tops[name].scale[2] / 2.0 + 0.001))
    if isinstance(problem.goal, TowerGoal):
        seen.bases += 1
        seen.bases_hidden += arm_hides(sim, (*problem.goal.base, 0.001))
    ev.close()
    sim.close()


def table(seeds: int, frames: int) -> list[str]:
    lines = [
        "| problems | arm start | scenes | blocks measured / all | measured / free tops | top markers fully in view / free tops | free tops hidden by the arm | tower bases hidden by the arm |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name in PROBLEMS:
        family, x = name.rsplit("-", 1)
        for arm_start in ARM_STARTS:
            seen = Seen()
            for seed in range(seeds):
                measure(generate(family, int(x), seed), arm_start, frames, seen)
            bases = f"{seen.bases_hidden} / {seen.bases}" if seen.bases else "-"
            lines.append(
                f"| {name} s0-{seeds - 1} | {arm_start} | {seen.scenes} | "
                f"{seen.measured_all} / {seen.blocks} ({100 * seen.measured_all / max(seen.blocks, 1):.0f} %) | "
                f"{seen.measured} / {seen.free_tops} ({100 * seen.measured / max(seen.free_tops, 1):.0f} %) | "
                f"{seen.fully_visible} / {seen.free_tops} | {seen.hidden_by_arm} / {seen.free_tops} | {bases} |"
            )
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--frames", type=int, default=3, help="frames per scene (the tracker settles)")
    args = parser.parse_args(argv)
    print("\n".join(table(args.seeds, args.frames)))


if __name__ == "__main__":
    main()
