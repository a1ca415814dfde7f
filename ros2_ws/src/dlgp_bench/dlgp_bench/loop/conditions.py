"""Names of the closed-loop bench's rows and conditions (no ROS)."""

from __future__ import annotations

#: Disturbance conditions, in table order (their schedules: :mod:`dlgp_bench.loop.schedules`).
CONDITIONS = ("none", "knock", "out_of_reach", "on_base")

#: Table rows: name -> (``dlgp-gen`` family, number of blocks).
ROWS: dict[str, tuple[str, int]] = {
    "OP-6": ("op", 6),
    "OP-12": ("op", 12),
    "Tower-4": ("tower", 4),
    "Tower-8": ("tower", 8),
    "Tower-Tool-4": ("tower_tool", 4),
}

#: Rows of the adversarial generator (``dlgp-gen FAMILY X --adversarial --seed S``: layouts the
#: family generator does not draw, e.g. the tower's base taken, blocks stacked in reverse, blocks by
#: the holder), name -> (family, number of blocks).
ADVERSARIAL_ROWS: dict[str, tuple[str, int]] = {
    "adv:OP-6": ("op", 6),
    "adv:Tower-8": ("tower", 8),
    "adv:Tower-Tool-4": ("tower_tool", 4),
}

#: Every row the bench knows, in table order.
ALL_ROWS: dict[str, tuple[str, int]] = ROWS | ADVERSARIAL_ROWS
