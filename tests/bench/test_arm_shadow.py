"""dlgp_bench.perception.arm_shadow: which missed block tops each rule keeps (a short run)."""

from __future__ import annotations

import os

from dlgp_bench.perception.arm_shadow import measure

os.environ.setdefault("MUJOCO_GL", "egl")


def test_over_one_plan_the_cameras_rule_keeps_every_top_the_rule_from_above_keeps_and_more() -> None:
    counts: dict[str, int] = {}
    lines: list[str] = []
    measure("op:6:1", 2.0, counts, lines.append)
    assert counts["missed"] >= 10 and counts["measured"] >= 50, (counts, lines)
    # the camera's rule is the rule from above or more: never fewer tops kept
    assert counts["missed above"] <= counts["missed camera"] <= counts["missed"], counts
    assert counts["measured above"] <= counts["measured camera"] <= counts["measured"], counts
    assert counts["missed camera"] > counts["missed above"], counts  # the arm's high links hide more
