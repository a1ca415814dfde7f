"""Which block tops the main camera misses while the arm works, and which of them the planner's rules
call hidden by the arm (bench only).

    python -m dlgp_bench.perception.arm_shadow [--problems tower:8:3 op:6:1 ...] [--rate 5]

Each problem (``FAMILY:X:SEED`` of ``dlgp-gen``) is planned by DTS under the Panda's rules and its plan
carried out by the controller in MuJoCo (:class:`dlgp_bench.control.sim_runner.ClosedLoop`, ground
truth standing in for perception). ``rate`` times a second of sim time, the main camera's image goes
to an estimator (:class:`~dlgp_perception.estimator.BlockPoseEstimator`, as perception_node runs it
with one camera). Counted are the free block tops (no block on them, not in the hand): measured in
that frame or not, and whether the planner's rule keeps a stale pose there (its true pose, which is
the last one seen for a block at rest), by the planner's own rule
(:func:`~dlgp_planner.perceived_state.in_arm_shadow`): the arm seen from straight above
(``occlusion_radius`` of the segment from the base to the TCP), and that or the camera's lines of sight
against the arm's links (planner_node's ``camera_occlusion``, :mod:`dlgp_planner.arm_occlusion`). A top not measured that no rule keeps leaves the planner without a
world state once its pose is older than ``pose_max_age``. Prints a Markdown table.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from dlgp_interfaces.camera import camera_from_problem
from dlgp_perception.estimator import BlockPoseEstimator, EstimatorConfig
from dlgp_perception.image_input import decode_image
from dlgp_perception.scene import camera_of_config, scene_from_problem
from dlgp_planner.perceived_state import ArmView, PerceptionTolerances, in_arm_shadow

from dlgp_bench.perception.planned_runs import bench_main, carry_out, covered, planned

RULES = ("above", "camera")
"""The rules compared: the arm seen from above alone (planner_node with ``camera_occlusion:=false``),
and that or the camera's lines of sight (the default); both through the planner's own
:func:`~dlgp_planner.perceived_state.in_arm_shadow`."""


def measure(spec: str, rate: float, counts: dict[str, int], log: Callable[[str], None]) -> None:
    """Add the frames of problem ``spec`` (``FAMILY:X:SEED``) to ``counts``."""
    found = planned(spec, log)
    if found is None:
        return
    problem, actions, loop = found
    sim = loop.sim
    estimator = BlockPoseEstimator(
        scene_from_problem(problem), camera_of_config(sim.camera), EstimatorConfig()
    )
    names = [b.name for b in problem.blocks]
    camera = camera_from_problem(problem).position
    tolerances = PerceptionTolerances()
    w, h = sim.camera.width, sim.camera.height

    def add(key: str, n: int = 1) -> None:
        counts[key] = counts.get(key, 0) + n

    def on_frame() -> None:
        # the image as perception_node decodes it (its grey values decide what ArUco reads)
        grey = decode_image(w, h, "rgb8", 3 * w, sim.render().tobytes(), (w, h))
        seen = set(estimator.process(grey, loop.time).fits)
        records = {r.name: r for r in sim.ground_truth()}
        truth = {n: r.position for n, r in records.items()}
        x, y, z = (float(v) for v in loop.tcp_position())
        views = {"above": None, "camera": ArmView(camera, (x, y, z))}
        holds = (loop.controller.status() or {}).get("hand", {}).get("holds")
        for n in names:
            if covered(truth, names, n) or n == holds:
                continue
            measured = "measured" if n in seen else "missed"
            add(measured)
            for rule in RULES:
                kept = in_arm_shadow(problem, records[n], holds, (x, y), tolerances, views[rule])
                add(f"{measured} {rule}", kept)

    try:
        carry_out(loop, actions, rate, on_frame, spec, log)
    finally:
        sim.close()
    log(f"{spec}: {counts.get('measured', 0) + counts.get('missed', 0)} block tops counted so far")


def table(problems: Sequence[str], rate: float, log: Callable[[str], None]) -> list[str]:
    counts: dict[str, int] = {}
    for spec in problems:
        measure(spec, rate, counts, log)
    missed, measured = counts.get("missed", 0), counts.get("measured", 0)

    def share(key: str, of: int) -> str:
        return f"{100 * counts.get(key, 0) / max(of, 1):.1f} %"

    return [
        f"{missed + measured} free block tops over {len(problems)} problems ({', '.join(problems)}), "
        f"{rate:g} frames per s of sim time; {missed} not measured by the main camera "
        f"({100 * missed / max(missed + measured, 1):.1f} %).",
        "",
        "| rule that keeps a stale pose | of the tops not measured, kept | of the tops measured, would be kept |",
        "|---|---|---|",
        f"| the arm seen from above (occlusion_radius 0.15 m) | {share('missed above', missed)} | "
        f"{share('measured above', measured)} |",
        f"| that, or the camera's lines of sight against the arm's links | {share('missed camera', missed)} | "
        f"{share('measured camera', measured)} |",
    ]


def main(argv: list[str] | None = None) -> None:
    bench_main(__doc__, table, argv)


if __name__ == "__main__":
    main()
