"""Seeded sampling of tabletop scenes shared by the benchmark generators.

A :class:`SceneSampler` places square columns (world frame, m, rad) inside the shrunk workspace and the
reach annulus, either *free* (gap >= clearance to every other column: nobody obstructs anybody) or
*adjacent* to a given column (gap in a band below the clearance, so that the shorter one's pick is
obstructed when the other is taller), never overlapping.
"""

from __future__ import annotations

import math
import string
from dataclasses import dataclass, field

import numpy as np

from dlgp_planner import geometry as geo
from dlgp_planner import polygons as pg

#: Defaults of the domain (docs/spec/geometry.md, benchmark families).
WORKSPACE_X = (0.15, 0.85)
WORKSPACE_Y = (-0.6, 0.6)
R_MIN, R_MAX = 0.25, 0.75
CLEARANCE = 0.02
SIZE = 0.05
EE_HOME = (0.4, 0.0)
#: Smallest gap (m) between two sampled footprints: they never touch.
MIN_GAP = 0.004


def block_names(count: int) -> list[str]:
    """A, B, ..., Z, AA, AB, ...: readable names for any number of blocks."""
    letters = string.ascii_uppercase
    out = []
    for i in range(count):
        name = ""
        k = i
        while True:
            name = letters[k % 26] + name
            k = k // 26 - 1
            if k < 0:
                break
        out.append(name)
    return out


@dataclass
class Column:
    x: float
    y: float
    yaw: float
    heights: list[float] = field(default_factory=list)


class SceneSampler:
    """Rejection sampler of column positions."""

    def __init__(
        self,
        rng: np.random.Generator,
        workspace_x: tuple[float, float] = WORKSPACE_X,
        workspace_y: tuple[float, float] = WORKSPACE_Y,
        r_range: tuple[float, float] = (R_MIN + 0.03, R_MAX - 0.02),
        size: float = SIZE,
        clearance: float = CLEARANCE,
        keep_out: list[tuple[np.ndarray, float]] | None = None,
    ) -> None:
        self.rng = rng
        self.box = geo.shrunk_workspace(workspace_x, workspace_y, size)
        self.r_range = r_range
        self.size = size
        self.clearance = clearance
        self.columns: list[Column] = []
        self.keep_out = keep_out or []
        #: convex polygons (ccw) that no centre may fall in
        self.forbidden: list[np.ndarray] = []

    def yaw(self) -> float:
        return float(self.rng.uniform(-0.6, 0.6))

    def _all_gaps_at_least(self, x: float, y: float, yaw: float, threshold: float) -> bool:
        """gap >= threshold to every column (exact test only where the circumscribed circles are close)."""
        for c in self.columns:
            d = math.hypot(x - c.x, y - c.y)
            if d - self.size * geo.SQRT2 >= threshold:
                continue  # lower bound of the gap already clears the threshold
            if geo.footprint_gap((x, y), yaw, (c.x, c.y), c.yaw, self.size) < threshold:
                return False
        return True

    def _inside(self, x: float, y: float, r_range: tuple[float, float]) -> bool:
        r = math.hypot(x, y)
        if not (r_range[0] <= r <= r_range[1] and geo.in_box((x, y), *self.box, tol=0.0)):
            return False
        if any(pg.point_polygon_distance(np.array([x, y]), poly) == 0.0 for poly in self.forbidden):
            return False
        return all(np.linalg.norm(np.array([x, y]) - c) >= d for c, d in self.keep_out)

    def free(self, tries: int = 2000, r_range: tuple[float, float] | None = None) -> Column | None:
        """A column with gap >= clearance to all others (so it obstructs nobody)."""
        rr = r_range or self.r_range
        for _ in range(tries):
            r = self.rng.uniform(*rr)
            ang = self.rng.uniform(-math.pi / 2, math.pi / 2)
            x, y, yaw = r * math.cos(ang), r * math.sin(ang), self.yaw()
            if not self._inside(x, y, rr):
                continue
            if self._all_gaps_at_least(x, y, yaw, self.clearance + 0.005):
                col = Column(x, y, yaw)
                self.columns.append(col)
                return col
        return None

    def adjacent(
        self, anchor: Column, gap_band: tuple[float, float] = (MIN_GAP, 0.016), tries: int = 60
    ) -> Column | None:
        """A column whose gap to ``anchor`` lies in ``gap_band`` (< clearance) and >= MIN_GAP to all others."""
        for _ in range(tries):
            ang = self.rng.uniform(0.0, 2 * math.pi)
            yaw = self.yaw()
            gap = self.rng.uniform(*gap_band)
            u = np.array([math.cos(ang), math.sin(ang)])
            lo, hi = 0.0, 3.0 * self.size
            for _ in range(24):  # the gap grows monotonically along the ray: bisect the centre distance
                mid = 0.5 * (lo + hi)
                p = np.array([anchor.x, anchor.y]) + mid * u
                if geo.footprint_gap((anchor.x, anchor.y), anchor.yaw, p, yaw, self.size) < gap:
                    lo = mid
                else:
                    hi = mid
            x, y = float(anchor.x + hi * u[0]), float(anchor.y + hi * u[1])
            if not self._inside(x, y, self.r_range):
                continue
            if self._all_gaps_at_least(x, y, yaw, MIN_GAP):
                col = Column(x, y, yaw)
                self.columns.append(col)
                return col
        return None
