"""``dlgp-outside-gen``: problems of another making, written from the documented format and rules alone.

The tables' generators (``dlgp-gen``, :mod:`dlgp_planner.generators`) and the planner were written by
the same people, and a planner tends to do well on the layouts its authors thought of. This module is
an outside-in check: it knows only what ``docs/spec/`` says (the ``dlgp-problem/1`` document, the
families' goals and block heights, the obstruction rule, reach, the holder and the resting hook's shape
from ``docs/sim.md``), imports nothing of the planner, and draws from a distribution of its own:

- block sizes 4-5.5 cm (one per problem, as the format requires), yaws anywhere in [-π/4, π/4), the
  spec's ``clearance`` drawn from 0.015-0.025 m;
- ``op``: the target in a *ring* (1-4 taller neighbours closer than ``clearance``, the rest grown onto
  the ring in chains or scattered) or in a *row* (blocks in a line with gaps under ``clearance``);
- ``tower`` / ``tower_tool``: columns grown in clusters (a new column beside an existing one, at a gap
  under ``clearance``, half the time), stacks of up to 3, the tower's base taken by a column a third of
  the time, the base anywhere at r 0.40-0.65 m; ``tower_tool``: 1 to X/2 blocks beyond reach, side by
  side or behind each other (their pull corridors are *not* kept free), the holder at one of three
  places (the documented default, the mirrored side, turned by 0.3 rad).

A draw is redrawn (a new attempt of the same seed) only for reasons that do not involve any planner:
footprints that overlap or touch (every gap >= 3 mm), a block outside the workspace or (but for the
``tower_tool`` blocks meant to be far) out of reach, a block on the resting hook or within 0.10 m of the
holder, or the family's condition unmet (``op``: the target obstructed; ``tower``: some column top
obstructed; ``tower_tool``: besides, a block beyond ``r_max``). Lengths in m, angles in rad, world frame.

    dlgp-outside-gen FAMILY X --seed S [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from typing import Any

import numpy as np

FAMILIES = ("op", "tower", "tower_tool")
R_MIN, R_MAX, HOOK_REACH = 0.25, 0.75, 0.30
"""The documented reach (m) and the hook's reach (m) beyond r_max."""
MIN_GAP = 0.003
"""Smallest gap (m) between two footprints of a drawn layout: blocks stand apart, however closely."""
HOLDER_CLEARANCE = 0.10
"""Table targets keep this distance (m) from the holder's point (docs/spec/geometry.md); blocks too."""
HOLDERS = ((0.30, -0.55, 0.0), (0.30, 0.43, 0.0), (0.35, -0.50, 0.3))
"""Where the hook's holder is put: the documented default, the other side, turned."""
ATTEMPTS = 500
"""Attempts per seed before giving up (:class:`NoLayoutError`)."""


class NoLayoutError(RuntimeError):
    """No layout met the family's condition within :data:`ATTEMPTS` attempts of a seed."""


def square(x: float, y: float, yaw: float, size: float) -> np.ndarray:
    """Corners (4 x 2, ccw) of a footprint of side ``size`` centred at (x, y), turned by ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    h = size / 2.0
    local = np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
    return local @ np.array([[c, s], [-s, c]]) + np.array([x, y])


def _overlap(a: np.ndarray, b: np.ndarray) -> bool:
    for poly in (a, b):
        for i in range(len(poly)):
            edge = poly[(i + 1) % len(poly)] - poly[i]
            normal = np.array([-edge[1], edge[0]])
            pa, pb = a @ normal, b @ normal
            if pa.max() < pb.min() or pb.max() < pa.min():
                return False
    return True


def _point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = float(np.clip((p - a) @ ab / max(float(ab @ ab), 1e-300), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


def polygon_gap(a: np.ndarray, b: np.ndarray) -> float:
    """Euclidean distance (m) between two convex polygons, 0 when they overlap."""
    if _overlap(a, b):
        return 0.0
    best = math.inf
    for p, q in ((a, b), (b, a)):
        for v in p:
            for i in range(len(q)):
                best = min(best, _point_segment(v, q[i], q[(i + 1) % len(q)]))
    return best


@dataclass
class Column:
    """A column being drawn: its base's pose and its blocks' names and heights, bottom first."""

    x: float
    y: float
    yaw: float
    names: list[str]
    heights: list[float]

    @property
    def top(self) -> float:
        return sum(self.heights)


class _Layout:
    def __init__(self, rng: np.random.Generator, family: str, x_hi: float) -> None:
        self.rng = rng
        self.family = family
        self.size = float(rng.choice([0.04, 0.045, 0.05, 0.055]))
        self.clearance = float(rng.choice([0.015, 0.02, 0.025]))
        self.x_lo, self.x_hi, self.y_lo, self.y_hi = 0.15, x_hi, -0.6, 0.6
        self.columns: list[Column] = []
        self.holder: tuple[float, float, float] | None = None
        self.order: list[str] = []

    def footprint(self, c: Column) -> np.ndarray:
        return square(c.x, c.y, c.yaw, self.size)

    def yaw(self) -> float:
        return float(self.rng.uniform(-math.pi / 4.0, math.pi / 4.0))

    def on_table(self, x: float, y: float, far: bool = False) -> bool:
        """Inside the workspace shrunk by the half-diagonal, within reach (``far``: beyond r_max and
        within the hook's reach), clear of the holder and of the resting hook."""
        m = self.size / math.sqrt(2.0)
        if not (self.x_lo + m <= x <= self.x_hi - m and self.y_lo + m <= y <= self.y_hi - m):
            return False
        r = math.hypot(x, y)
        if far:
            if not R_MAX + 0.02 <= r <= R_MAX + HOOK_REACH - 0.02:
                return False
        elif not R_MIN + self.size <= r <= R_MAX - self.size:
            return False
        if self.holder is not None:
            hx, hy, hyaw = self.holder
            if math.hypot(x - hx, y - hy) < HOLDER_CLEARANCE + m:
                return False
            # the resting hook in the holder's frame (docs/sim.md): handle and rails from x = -0.05 to
            # the pad at hook_reach (5 cm), 3.5 cm either side of the axis, the foot along +y to 0.12 m
            c, s = math.cos(hyaw), math.sin(hyaw)
            lx, ly = c * (x - hx) + s * (y - hy), -s * (x - hx) + c * (y - hy)
            if (
                -0.05 - m - 0.01 <= lx <= HOOK_REACH + 0.025 + m + 0.01
                and -0.035 - m - 0.01 <= ly <= 0.12 + m + 0.01
            ):
                return False
        return True

    def free(self, x: float, y: float, yaw: float) -> bool:
        """Whether a footprint at (x, y, yaw) keeps :data:`MIN_GAP` from every column's."""
        mine = square(x, y, yaw, self.size)
        return all(polygon_gap(mine, self.footprint(c)) >= MIN_GAP for c in self.columns)

    def beside(self, other: Column, gap_hi: float, far: bool = False) -> tuple[float, float, float] | None:
        """A pose whose footprint is MIN_GAP..``gap_hi`` from ``other``'s, free of every other column."""
        for _ in range(40):
            yaw = self.yaw()
            angle = float(self.rng.uniform(-math.pi, math.pi))
            gap = float(self.rng.uniform(MIN_GAP, gap_hi))
            # the footprints' distance along the centre line lies between the inscribed and the
            # circumscribed radii of both squares: search the centre distance that gives this gap
            lo, hi = self.size, self.size * math.sqrt(2.0) + gap + 0.001
            u = np.array([math.cos(angle), math.sin(angle)])
            mine = other.x + hi * u[0], other.y + hi * u[1]
            for _ in range(30):
                mid = (lo + hi) / 2.0
                g = polygon_gap(
                    square(other.x + mid * u[0], other.y + mid * u[1], yaw, self.size), self.footprint(other)
                )
                if g < gap:
                    lo = mid
                else:
                    hi = mid
                    mine = other.x + mid * u[0], other.y + mid * u[1]
            if self.on_table(*mine, far=far) and self.free(*mine, yaw):
                return mine[0], mine[1], yaw
        return None

    def anywhere(self, far: bool = False) -> tuple[float, float, float] | None:
        for _ in range(200):
            x = float(self.rng.uniform(self.x_lo, self.x_hi))
            y = float(self.rng.uniform(self.y_lo, self.y_hi))
            yaw = self.yaw()
            if self.on_table(x, y, far) and self.free(x, y, yaw):
                return x, y, yaw
        return None

    def obstructed(self, c: Column) -> bool:
        """The spec's rule: a column closer than ``clearance`` whose top is strictly higher."""
        return any(
            o is not c
            and o.top > c.top
            and polygon_gap(self.footprint(c), self.footprint(o)) < self.clearance
            for o in self.columns
        )


def _names(x: int, family: str) -> list[str]:
    if family == "op":
        return ["T"] + [f"O{i}" for i in range(1, x)]
    letters = [chr(ord("A") + i) for i in range(min(x, 26))]
    return letters + [f"B{i}" for i in range(26, x)]


def _draw_op(layout: _Layout, x: int) -> bool:
    rng = layout.rng
    names = _names(x, "op")
    tall = [float(rng.uniform(0.07, 0.12)) for _ in names[1:]]
    for _ in range(100):
        t = layout.anywhere()
        if t is not None and math.hypot(t[0], t[1]) > 0.33:
            break
    else:
        return False
    target = Column(*t, ["T"], [0.04])
    layout.columns = [target]
    style = "ring" if rng.random() < 0.6 else "row"
    rest = list(zip(names[1:], tall, strict=True))
    if style == "ring":
        ring = int(rng.integers(1, min(4, x - 1) + 1))
        for name, height in rest[:ring]:
            pose = layout.beside(target, layout.clearance - 0.002)
            if pose is None:
                return False
            layout.columns.append(Column(*pose, [name], [height]))
        rest = rest[ring:]
    else:
        u = float(rng.uniform(-math.pi, math.pi))
        yaw = target.yaw
        step_dir = np.array([math.cos(u), math.sin(u)])
        ends = [target, target]
        row = rest[: min(len(rest), int(rng.integers(2, 6)))]
        for k, (name, height) in enumerate(row):
            side = 1.0 if k % 2 == 0 else -1.0
            last = ends[k % 2]
            gap = float(rng.uniform(MIN_GAP, layout.clearance - 0.002))
            # along the row's direction, squares of one yaw: centre step = size / cos of the angle to a side
            rel = (u - yaw) % (math.pi / 2.0)
            rel = min(rel, math.pi / 2.0 - rel)
            step = (layout.size + gap) / math.cos(rel)
            px, py = last.x + side * step * step_dir[0], last.y + side * step * step_dir[1]
            if not (layout.on_table(px, py) and layout.free(px, py, yaw)):
                return False
            col = Column(px, py, yaw, [name], [height])
            layout.columns.append(col)
            ends[k % 2] = col
        rest = rest[len(row) :]
    for name, height in rest:
        pose = None
        if rng.random() < 0.5:
            anchor = (
                layout.columns[int(rng.integers(1, len(layout.columns)))]
                if len(layout.columns) > 1
                else target
            )
            pose = layout.beside(anchor, 0.03)
        if pose is None:
            pose = layout.anywhere()
        if pose is None:
            return False
        layout.columns.append(Column(*pose, [name], [height]))
    return layout.obstructed(target)


def _draw_tower(layout: _Layout, x: int, tool: bool) -> tuple[bool, tuple[float, float]]:
    rng = layout.rng
    names = _names(x, "tower")
    heights = {n: float(rng.uniform(0.03, 0.08)) for n in names}
    order = [str(n) for n in rng.permutation(names)]
    base = (0.0, 0.0)
    for _ in range(100):
        r = float(rng.uniform(0.40, 0.65))
        phi = float(rng.uniform(-math.pi / 2.0, math.pi / 2.0))
        base = (r * math.cos(phi), r * math.sin(phi))
        if layout.on_table(*base):
            break
    else:
        return False, base
    far_count = int(rng.integers(1, max(1, x // 2) + 1)) if tool else 0
    pending = list(names)
    rng.shuffle(pending)
    far_names, pending = pending[:far_count], pending[far_count:]
    for name in far_names:
        pose = None
        far_cols = [c for c in layout.columns if math.hypot(c.x, c.y) > R_MAX]
        if far_cols and rng.random() < 0.5:
            pose = layout.beside(far_cols[int(rng.integers(len(far_cols)))], 0.06, far=True)
        if pose is None:
            pose = layout.anywhere(far=True)
        if pose is None:
            return False, base
        layout.columns.append(Column(*pose, [name], [heights[name]]))
    if pending and rng.random() < 1.0 / 3.0:
        name = pending.pop()
        if not layout.free(base[0], base[1], 0.0):
            return False, base
        layout.columns.append(Column(base[0], base[1], layout.yaw(), [name], [heights[name]]))
    near = [c for c in layout.columns if math.hypot(c.x, c.y) <= R_MAX]
    for name in pending:
        stacks = [c for c in near if len(c.names) < 3]
        if stacks and rng.random() < 0.3:
            col = stacks[int(rng.integers(len(stacks)))]
            col.names.append(name)
            col.heights.append(heights[name])
            continue
        pose = (
            layout.beside(near[int(rng.integers(len(near)))], layout.clearance - 0.002)
            if near and rng.random() < 0.5
            else None
        )
        if pose is None:
            pose = layout.anywhere()
        if pose is None:
            return False, base
        col = Column(*pose, [name], [heights[name]])
        layout.columns.append(col)
        near.append(col)
    ok = any(layout.obstructed(c) for c in layout.columns)
    if tool:
        ok = ok and any(math.hypot(c.x, c.y) > R_MAX for c in layout.columns)
    layout.order = order
    return ok, base


def outside_problem(family: str, x: int, seed: int) -> dict[str, Any]:
    """The ``dlgp-problem/1`` document of ``family`` with ``x`` blocks, drawn for ``seed``
    (deterministic in the three); raises :class:`NoLayoutError` after :data:`ATTEMPTS` failed attempts."""
    if family not in FAMILIES:
        raise ValueError(f"unknown family {family!r} (one of {', '.join(FAMILIES)})")
    smallest = {"op": 2, "tower": 2, "tower_tool": 3}[family]
    if not smallest <= x <= 40:
        raise ValueError(f"{family} needs {smallest}..40 blocks, got {x}")
    rng = np.random.default_rng([0x0D5, FAMILIES.index(family), x, seed])
    for _ in range(ATTEMPTS):
        tool = family == "tower_tool"
        layout = _Layout(rng, family, 1.0 if tool else 0.85)
        if tool:
            layout.holder = HOLDERS[int(rng.integers(len(HOLDERS)))]
        if family == "op":
            ok, base = _draw_op(layout, x), None
        else:
            ok, base = _draw_tower(layout, x, tool)
        if ok:
            return _document(layout, family, x, seed, base)
    raise NoLayoutError(f"outside {family}-{x} seed {seed}: no layout in {ATTEMPTS} attempts")


def _document(
    layout: _Layout, family: str, x: int, seed: int, base: tuple[float, float] | None
) -> dict[str, Any]:
    blocks = []
    marker = 0
    for c in layout.columns:
        for k, (name, height) in enumerate(zip(c.names, c.heights, strict=True)):
            block: dict[str, Any] = {
                "name": name,
                "marker_id": marker,
                "size": layout.size,
                "height": round(height, 5),
            }
            if k == 0:
                block["pose"] = [round(c.x, 5), round(c.y, 5), round(c.yaw, 5)]
            else:
                block["on"] = c.names[k - 1]
            blocks.append(block)
            marker += 1
    doc: dict[str, Any] = {
        "format": "dlgp-problem/1",
        "name": f"outside-{family.replace('_', '-')}-{x}-s{seed}",
        "family": family,
        "workspace": {"x": [layout.x_lo, layout.x_hi], "y": [layout.y_lo, layout.y_hi]},
        "reach": {"r_min": R_MIN, "r_max": R_MAX},
        "clearance": layout.clearance,
        "ee_home": [0.4, 0.0],
        "blocks": blocks,
    }
    if layout.holder is not None:
        doc["tool"] = {"name": "hook", "hook_reach": HOOK_REACH, "holder": list(layout.holder)}
    if family == "op":
        doc["goal"] = {"holding": "T"}
    else:
        assert base is not None
        doc["goal"] = {"tower": {"base": [round(base[0], 5), round(base[1], 5)], "order": layout.order}}
    return doc


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="dlgp-outside-gen", description=__doc__.split("\n\n")[0])
    parser.add_argument("family", choices=FAMILIES)
    parser.add_argument("blocks", type=int)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", help="problem file to write (default: stdout)")
    args = parser.parse_args(argv)
    try:
        doc = outside_problem(args.family, args.blocks, args.seed)
    except (ValueError, NoLayoutError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    text = json.dumps(doc, indent=1)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(text + "\n")
        print(f"wrote {args.out}: {doc['name']} ({len(doc['blocks'])} blocks)", file=sys.stderr)
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
