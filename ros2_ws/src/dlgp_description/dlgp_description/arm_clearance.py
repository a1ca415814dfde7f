"""Where the Panda's arm (its links above the hand) comes down near a top-down grasp.

With the TCP pointing straight down at height ``z`` above the table and horizontal distance ``r``
from the base, on the controller's posture branch (the configuration :mod:`dlgp_description.reach`
walks to by continuation from the home posture), the wrist (``panda_link6``, offset 0.088 m from the
flange axis) sits toward the base and 0.1-0.25 m above the TCP, and the forearm (``panda_link5``)
rises from there to the elbow. A column between the base and the grasp that is taller than the links
at its place is hit by the arm while the hand goes down.

The table (``data/arm_clearance.json``, made by ``dlgp-arm-clearance-map`` from the collision geometry
of the MuJoCo model of the URDF, see :mod:`dlgp_bench.arm_clearance_map`) gives, per (z, r) of a grid
over the reachable annulus and per height ``h`` above the TCP, the footprint of every part of the
links :data:`ArmClearanceTable.links` that lies below ``TCP + h``: in the *radial frame* of the TCP
(origin at the TCP, x along the direction from the base to the TCP, y to its left), the interval
``[rho_lo, rho_hi]`` along x (toward the base negative) and the half-width ``half_width`` along y. It
is the union over the hand yaws the wrist allows: links 1-6 do not depend on the hand's yaw (with a
vertical flange, a turn of the hand is a turn of joint 7 alone), and link 7 turns about the flange
axis with the hand.

The footprint does not depend on the azimuth (joint 1 turns the whole arm). Lengths in m.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, field
from functools import cache
from importlib import resources

import numpy as np

from dlgp_description.memo import memoised


@dataclass(frozen=True)
class ArmFootprint:
    """The arm's parts below some height, as a rectangle in the TCP's radial frame (m): from
    ``rho_lo`` to ``rho_hi`` along the radial direction (negative toward the base), ``±half_width``
    across it."""

    rho_lo: float
    rho_hi: float
    half_width: float


@dataclass(frozen=True)
class ArmClearanceTable:
    """``rho_lo[i, j, k]``, ``rho_hi[i, j, k]``, ``half_width[i, j, k]`` (m, NaN: no part of the links
    lies below that height, or the arm does not reach the cell) at TCP height ``tcp_heights[i]``,
    radius ``radii[j]`` and height ``above[k]`` above the TCP."""

    tcp_heights: tuple[float, ...]
    radii: tuple[float, ...]
    above: tuple[float, ...]
    rho_lo: np.ndarray
    rho_hi: np.ndarray
    half_width: np.ndarray
    links: tuple[str, ...]
    pad: float
    """Added (m) to every footprint read between grid points: the largest amount by which the links,
    at the centres of the grid's cells, came out of the union of their corners' footprints (measured
    by the tool that made the table)."""
    _footprints: dict[tuple[float, float, float], ArmFootprint | None] = field(
        default_factory=dict, compare=False, repr=False
    )
    """:meth:`footprint` per (tcp_z, radius, above): a planner asks again for the blocks that did not
    move (44 % of the calls on Tower-8, Tower-Tool-4 and OP-6 draws); bounded by
    :data:`~dlgp_description.memo.MEMO_SIZE`."""

    def footprint(self, tcp_z: float, radius: float, above: float) -> ArmFootprint | None:
        """:meth:`_footprint`, memoised (the same floats in, the same footprint out)."""
        return memoised(
            self._footprints, (tcp_z, radius, above), lambda: self._footprint(tcp_z, radius, above)
        )

    def _footprint(self, tcp_z: float, radius: float, above: float) -> ArmFootprint | None:
        """The footprint (m) of the links' parts below ``tcp_z + above`` for a TCP at height ``tcp_z``
        and radius ``radius``: the union of the footprints at the grid's corners around (tcp_z, radius)
        (clamped to the grid), each at the first table height at or above ``above`` (the parts below a
        height only grow with it), grown by :attr:`pad`. None when no part lies that low (or the arm
        reaches none of the corners)."""
        rows = _around(self.tcp_heights, tcp_z)
        cols = _around(self.radii, radius)
        heights = np.asarray(self.above)
        k = int(np.searchsorted(heights, above - 1e-9))
        if k >= len(heights):
            k = len(heights) - 1  # above the table's last height: every part of the links is below it
        lo = self.rho_lo[np.ix_(rows, cols)][..., k]
        if np.all(np.isnan(lo)):
            return None
        hi = self.rho_hi[np.ix_(rows, cols)][..., k]
        half = self.half_width[np.ix_(rows, cols)][..., k]
        return ArmFootprint(
            float(np.nanmin(lo)) - self.pad,
            float(np.nanmax(hi)) + self.pad,
            float(np.nanmax(half)) + self.pad,
        )

    def envelope(self, tcp_z: float, r_from: float, r_to: float, above: float) -> ArmFootprint | None:
        """The union (m) of :meth:`footprint` over every TCP radius from ``r_from`` to ``r_to`` at height
        ``tcp_z``: the union over the grid's radii in that range and around its ends (each footprint
        between grid points is the union of the two around it), None if every one is."""
        radii = [r_from, r_to, *(r for r in self.radii if r_from < r < r_to)]
        found = [f for f in (self.footprint(tcp_z, r, above) for r in radii) if f is not None]
        if not found:
            return None
        return ArmFootprint(
            min(f.rho_lo for f in found), max(f.rho_hi for f in found), max(f.half_width for f in found)
        )

    def lowest_near(self, tcp_z: float) -> float:
        """A height above the TCP (m) at or below which :meth:`footprint` is None at every radius for a
        TCP at height ``tcp_z`` (m): the lowest part over the grid's rows around it."""
        return min(self._row_lowest[i] for i in _around(self.tcp_heights, tcp_z))

    @functools.cached_property
    def _row_lowest(self) -> tuple[float, ...]:
        """Per row of the grid, the height above the TCP at or below which it has no footprint."""
        out = []
        for row in self.rho_lo:
            has = ~np.all(np.isnan(row), axis=0)
            k = int(np.argmax(has))
            out.append(math.inf if not np.any(has) else (self.above[k - 1] if k > 0 else -math.inf))
        return tuple(out)

    @functools.cached_property
    def lowest(self) -> float:
        """A height above the TCP (m) at or below which :meth:`footprint` is None at every (z, r)."""
        has = ~np.all(np.isnan(self.rho_lo), axis=(0, 1))
        if not np.any(has):
            return math.inf
        k = int(np.argmax(has))
        return self.above[k - 1] if k > 0 else -math.inf

    def floor(self, tcp_z: float, radius: float) -> float:
        """The lowest table height above the TCP (m) at which some part of the links is below
        (:meth:`footprint` is None below it); inf if none is."""
        for k, h in enumerate(self.above):
            if self.footprint(tcp_z, radius, h) is not None:
                return h if k == 0 else self.above[k - 1]
        return math.inf

    def to_dict(self) -> dict[str, object]:
        def rounded(a: np.ndarray) -> list[object]:
            return [
                [[None if math.isnan(v) else round(float(v), 4) for v in cell] for cell in row] for row in a
            ]

        return {
            "format": "dlgp-arm-clearance/1",
            "tcp_heights": list(self.tcp_heights),
            "radii": list(self.radii),
            "above": list(self.above),
            "links": list(self.links),
            "pad": self.pad,
            "rho_lo": rounded(self.rho_lo),
            "rho_hi": rounded(self.rho_hi),
            "half_width": rounded(self.half_width),
        }

    @staticmethod
    def from_dict(doc: dict[str, object]) -> ArmClearanceTable:
        def array(key: str) -> np.ndarray:
            return np.array(doc[key], dtype=float)  # None -> nan

        return ArmClearanceTable(
            tcp_heights=tuple(float(v) for v in doc["tcp_heights"]),  # type: ignore[attr-defined]
            radii=tuple(float(v) for v in doc["radii"]),  # type: ignore[attr-defined]
            above=tuple(float(v) for v in doc["above"]),  # type: ignore[attr-defined]
            rho_lo=array("rho_lo"),
            rho_hi=array("rho_hi"),
            half_width=array("half_width"),
            links=tuple(str(v) for v in doc["links"]),  # type: ignore[attr-defined]
            pad=float(doc["pad"]),  # type: ignore[arg-type]
        )


def _around(grid: tuple[float, ...], value: float) -> list[int]:
    """Indices of the grid points around ``value`` (one if it is on a point or beyond the grid)."""
    points = np.asarray(grid)
    if value <= points[0] + 1e-9:
        return [0]
    if value >= points[-1] - 1e-9:
        return [len(points) - 1]
    i = int(np.searchsorted(points, value))
    if abs(points[i] - value) < 1e-9:
        return [i]
    return [i - 1, i]


@cache
def arm_clearance_table() -> ArmClearanceTable:
    """The Panda's arm-clearance table shipped with this package (``data/arm_clearance.json``)."""
    text = resources.files("dlgp_description").joinpath("data", "arm_clearance.json").read_text()
    return ArmClearanceTable.from_dict(json.loads(text))
