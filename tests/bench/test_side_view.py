"""dlgp_bench.perception.side_view: the side camera fills in what the main camera misses (a short run)."""

from __future__ import annotations

import os

from dlgp_bench.perception.side_view import candidates, measure
from dlgp_interfaces.camera import side_camera
from dlgp_planner.generators import generate

os.environ.setdefault("MUJOCO_GL", "egl")


def test_the_candidates_start_with_the_stacks_side_camera() -> None:
    problem = generate("op", 6, 1)
    cams = candidates(problem)
    assert next(iter(cams)) == "side" and cams["side"] == side_camera(problem)
    for cam in cams.values():
        assert cam.lookat[2] == 0.0 and cam.position[2] >= 1.0  # above the table, looking at its centre


def test_over_one_plan_the_two_cameras_together_miss_less_and_measure_to_a_millimetre() -> None:
    counts: dict[str, int] = {}
    errors: dict[str, list[float]] = {}
    lines: list[str] = []
    measure("op:6:1", 2.0, counts, errors, lines.append)
    assert counts["tops"] >= 50, (counts, lines)
    assert counts["main+side"] < counts["main"], counts  # the side camera saw some the main one did not
    assert counts["main+side"] <= counts["side"]
    assert max(errors["side"]) < 0.003, max(errors["side"])
