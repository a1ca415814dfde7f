"""Where the Panda's TCP can go pointing straight down: the arm's reach on the controller's posture branch.

The table (``data/reach.json``, made by ``dlgp-reach-map`` from the URDF, see
:mod:`dlgp_bench.reach_map`) gives, for a TCP pointing straight down at height ``z`` above the table
with its x axis at ``rel_yaw`` from the radial direction (the direction from the robot's base to the
TCP), the interval ``[r_lo, r_hi]`` of horizontal distances from the base at which inverse kinematics
finds joint values inside the joint limits (less a margin) *by continuation from the home posture*: the
branch that the operational-space controller stays on, since its null-space posture is the home
posture. Points of other branches (the elbow folded back over the base) exist but the controller does
not get there, so they are not in the table. The reach does not depend on the azimuth (joint 1 turns
the whole arm) within the azimuths of the workspace.

Lengths in m, angles in rad, world frame = robot base frame.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import cache
from importlib import resources

import numpy as np

from dlgp_description.memo import memoised


@dataclass(frozen=True)
class ReachTable:
    """``r_lo[i, j]``, ``r_hi[i, j]`` (m) at height ``heights[i]`` and relative yaw ``rel_yaws[j]``."""

    heights: tuple[float, ...]
    rel_yaws: tuple[float, ...]
    r_lo: np.ndarray
    r_hi: np.ndarray
    joint_margin: float
    """Distance (rad, m) kept from every joint limit by the solutions behind the table."""
    _windows: dict[tuple[float, float], np.ndarray] = field(default_factory=dict, compare=False, repr=False)
    """:meth:`_window_columns` per (max_rel, centre)."""
    _annuli: dict[tuple[float, float, float], tuple[float, float]] = field(
        default_factory=dict, compare=False, repr=False
    )
    """:meth:`annulus` per (z, max_rel, centre): a planner asks again for the blocks that did not move
    (80 % of the calls on Tower-8, Tower-Tool-4 and OP-6 draws); bounded by
    :data:`~dlgp_description.memo.MEMO_SIZE`."""

    def interval(self, z: float, rel_yaw: float) -> tuple[float, float]:
        """The reachable radii (m) at height ``z`` (m) and relative yaw ``rel_yaw`` (rad): linear in z
        between the table's two rows around it, and between the yaws around ``rel_yaw`` the intersection
        of their intervals (conservative in yaw; in z a chord, which lies inside the reach where the
        inner radius is convex and the outer concave in z, as the arm's spherical reach is). Empty
        (lo > hi) outside the table's heights or where a row around z is empty."""
        rows_weights = self._rows(z)
        if rows_weights is None:
            return math.inf, -math.inf
        rows, weights = rows_weights
        cols = set(self._columns(rel_yaw))
        lo = sum(w * max(float(self.r_lo[i, j]) for j in cols) for i, w in zip(rows, weights, strict=True))
        hi = sum(w * min(float(self.r_hi[i, j]) for j in cols) for i, w in zip(rows, weights, strict=True))
        if not (math.isfinite(lo) and math.isfinite(hi)):
            return math.inf, -math.inf
        return lo, hi

    def _rows(self, z: float) -> tuple[list[int], list[float]] | None:
        """The table's rows around height ``z`` (m) and their linear weights; None outside the table."""
        heights = np.asarray(self.heights)
        if not heights[0] - 1e-9 <= z <= heights[-1] + 1e-9:
            return None
        idx = int(np.clip(np.searchsorted(heights, z - 1e-9), 0, len(heights) - 1))
        if abs(heights[idx] - z) < 1e-9:
            return [idx], [1.0]
        w = (z - heights[idx - 1]) / (heights[idx] - heights[idx - 1])
        return [idx - 1, idx], [1.0 - w, w]

    def _columns(self, rel_yaw: float) -> tuple[int, int]:
        """The table's two yaw columns around ``rel_yaw`` (rad; the same one twice on the grid)."""
        n = len(self.rel_yaws)
        k = ((rel_yaw - self.rel_yaws[0]) % (2.0 * math.pi)) / (2.0 * math.pi / n)
        return math.floor(k + 1e-9) % n, math.ceil(k - 1e-9) % n

    def annulus(self, z: float, max_rel: float, centre: float = 0.0) -> tuple[float, float]:
        """The radii (m) reachable at height ``z`` (m) for every relative yaw within ``centre ± max_rel``
        (rad): the intersection of the intervals of the table's yaws within that range (and of their
        neighbours), conservative as :meth:`interval`. Memoised: the same floats in, the same out."""
        return memoised(self._annuli, (z, max_rel, centre), lambda: self._annulus(z, max_rel, centre))

    def _annulus(self, z: float, max_rel: float, centre: float) -> tuple[float, float]:
        rows_weights = self._rows(z)
        if rows_weights is None:
            return math.inf, -math.inf
        rows, weights = rows_weights
        # the same arithmetic as interval() for every yaw of the window at once (same floats)
        cols = self._window_columns(max_rel, centre)
        lo = np.zeros(len(cols))
        hi = np.zeros(len(cols))
        for i, w in zip(rows, weights, strict=True):
            lo = lo + w * self.r_lo[i][cols].max(axis=1)
            hi = hi + w * self.r_hi[i][cols].min(axis=1)
        if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
            return math.inf, -math.inf
        return float(lo.max()), float(hi.min())

    def _window_columns(self, max_rel: float, centre: float) -> np.ndarray:
        """For each table yaw step k within ``centre ± max_rel``, the two columns around
        ``centre + k·step`` that :meth:`interval` uses (K x 2 indices; a column twice when on the grid)."""
        cached = self._windows.get((max_rel, centre))
        if cached is not None:
            return cached
        step = 2.0 * math.pi / len(self.rel_yaws)
        count = math.ceil(max_rel / step - 1e-9)
        cols = np.array([self._columns(centre + k * step) for k in range(-count, count + 1)], dtype=int)
        self._windows[(max_rel, centre)] = cols
        return cols

    def reaches(self, r: float, z: float, rel_yaw: float, margin: float = 0.0) -> bool:
        """Whether a TCP pointing down at radius ``r``, height ``z``, relative yaw ``rel_yaw`` lies at least
        ``margin`` (m) inside the reachable interval."""
        lo, hi = self.interval(z, rel_yaw)
        return lo + margin <= r <= hi - margin

    def to_dict(self) -> dict[str, object]:
        return {
            "format": "dlgp-reach/1",
            "heights": list(self.heights),
            "rel_yaws": list(self.rel_yaws),
            "r_lo": np.round(self.r_lo, 4).tolist(),
            "r_hi": np.round(self.r_hi, 4).tolist(),
            "joint_margin": self.joint_margin,
        }

    @staticmethod
    def from_dict(doc: dict[str, object]) -> ReachTable:
        return ReachTable(
            heights=tuple(float(v) for v in doc["heights"]),  # type: ignore[attr-defined]
            rel_yaws=tuple(float(v) for v in doc["rel_yaws"]),  # type: ignore[attr-defined]
            r_lo=np.array(doc["r_lo"], dtype=float),
            r_hi=np.array(doc["r_hi"], dtype=float),
            joint_margin=float(doc["joint_margin"]),  # type: ignore[arg-type]
        )


@cache
def reach_table() -> ReachTable:
    """The Panda's reach table shipped with this package (``data/reach.json``)."""
    text = resources.files("dlgp_description").joinpath("data", "reach.json").read_text()
    return ReachTable.from_dict(json.loads(text))
