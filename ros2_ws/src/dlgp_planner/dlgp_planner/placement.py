"""The placement problem of D-LGP (the paper's Eq. MIQP): where to put the block of an action.

Decision variable: the placed block's centre ``u`` = (x, y) in the world frame (m). Yaw is kept.

    minimise    sum_k w_k |u - a_k|^2                  (end-effector motion around the placement)
    subject to  u in P                                  (shrunk workspace and r <= r_max: convex)
                u not in the interior of each O_n       (non-convex: one disjunction per O_n)
                [u on a segment, for pulls]

Every forbidden region ``O_n`` is a convex polygon; "u outside O_n" is the disjunction over its edges
of the half-planes n_j . u >= o_j, which the MIQP encodes with one binary per edge and a big-M per
edge computed from P (never a magic constant). The forbidden regions are:

- the keep-out squares K(c, b) of every other column c (the paper's four half-spaces);
- the keep-out square of the tower base (a column of yaw 0), unless the block goes to the base;
- ``r >= r_min``: outside the regular polygon circumscribed about the disk r < r_min (its edges are
  tangent half-planes; it forbids at most r_min (1/cos(pi/N_RMIN) - 1) of reachable annulus);
- ``>= 0.10 m from the tool holder``: outside the polygon circumscribed about that disk;
- regions the goal reserves: the corridors that future hook pulls of out-of-reach goal blocks sweep.

``r <= r_max`` is convex and enters P through the inscribed regular polygon (loses at most
r_max (1 - cos(pi/N_RMAX)) of reach). Every constraint carries a margin of PLANNER_MARGIN so that the
result passes the spec's exact checks. The solvers live in ``planar_solver`` (exact enumeration in the
plane) and ``miqp_solver`` (big-M MIQP through cvxpy, SCIP or Gurobi).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from dlgp_interfaces.hook import resting_footprint
from dlgp_interfaces.problem import TowerGoal
from dlgp_interfaces.transforms import rotation_2d

from dlgp_planner import geometry as geo
from dlgp_planner import polygons as pg
from dlgp_planner.state import WorldState

#: Edges of the polygon inscribed in the r_max circle (reach loss 0.75 m * (1 - cos(pi/64)) = 0.9 mm).
N_RMAX = 64
#: Edges of the polygon circumscribed about the r_min circle (0.25 m * (1/cos(pi/32) - 1) = 1.2 mm).
N_RMIN = 32
#: Edges of the polygon circumscribed about the holder's 0.10 m disk (0.10 * (1/cos(pi/16) - 1) = 2.0 mm).
N_HOLDER = 16
#: A reserved pull corridor reaches this far (m) inside the nearest valid pull end (r_max - 0.02).
PULL_CORRIDOR_EXTRA = 0.05


@dataclass(frozen=True)
class ForbiddenRegion:
    """An open convex polygon (ccw vertices, m) that the placement must stay out of."""

    name: str
    polygon: np.ndarray
    normals: np.ndarray = field(repr=False)
    offsets: np.ndarray = field(repr=False)

    @classmethod
    def from_polygon(cls, name: str, polygon: np.ndarray) -> ForbiddenRegion:
        normals, offsets = pg.outward_halfplanes(polygon)
        return cls(name, polygon, normals, offsets)

    @classmethod
    def square(
        cls, name: str, center: Sequence[float] | np.ndarray, yaw: float, half_side: float
    ) -> ForbiddenRegion:
        """The open square of half-side ``half_side`` centred at ``center``, rotated by ``yaw``."""
        c = np.asarray(center[:2], dtype=float)
        R = rotation_2d(yaw)
        normals = np.array([R[:, 0], R[:, 1], -R[:, 0], -R[:, 1]])
        offsets = normals @ c + half_side
        return cls(name, keepout_square(c, yaw, half_side), normals, offsets)

    def depth(self, points: np.ndarray) -> np.ndarray:
        """max_j (n_j . u - o_j) for each point (k, 2): >= 0 means outside (feasible)."""
        return np.max(points @ self.normals.T - self.offsets, axis=1)


def region_depths(regions: Sequence[ForbiddenRegion], points: np.ndarray) -> np.ndarray:
    """Depths (k points x n regions) of ``points`` against every region in one matrix product:
    entry (i, j) >= 0 iff point i is outside region j."""
    normals = np.concatenate([r.normals for r in regions])
    offsets = np.concatenate([r.offsets for r in regions])
    starts = np.cumsum([0] + [len(r.offsets) for r in regions[:-1]])
    return np.asarray(np.maximum.reduceat(points @ normals.T - offsets, starts, axis=1))


@dataclass
class PlacementProblem:
    """A placement MIQP instance (see module docstring). ``line`` = (p, d, s_lo, s_hi): u = p + s d."""

    anchors: np.ndarray
    weights: np.ndarray
    region: np.ndarray
    forbidden: list[ForbiddenRegion]
    line: tuple[np.ndarray, np.ndarray, float, float] | None = None
    label: str = ""
    _halfplanes: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False)

    @property
    def center(self) -> np.ndarray:
        """u0: the minimiser of the objective without constraints (weighted mean of the anchors)."""
        return np.asarray((self.weights[:, None] * self.anchors).sum(axis=0) / self.weights.sum())

    def objective(self, u: np.ndarray) -> float:
        """sum_k w_k |u - a_k|^2 (m^2)."""
        d = self.anchors - u
        return float(self.weights @ np.einsum("ij,ij->i", d, d))

    def region_halfplanes(self) -> tuple[np.ndarray, np.ndarray]:
        """P as {A u <= b}."""
        if self._halfplanes is None:
            self._halfplanes = pg.outward_halfplanes(self.region)
        return self._halfplanes

    def is_feasible(self, u: np.ndarray, tol: float = 1e-9) -> bool:
        """Exact check of u against this instance's constraints."""
        A, b = self.region_halfplanes()
        if np.any(A @ u > b + tol):
            return False
        if self.line is not None:
            p, d, s_lo, s_hi = self.line
            s = float((u - p) @ d / (d @ d))
            if s < s_lo - tol or s > s_hi + tol or np.linalg.norm(p + s * d - u) > tol:
                return False
        return all(r.depth(u[None, :])[0] >= -tol for r in self.forbidden)


@dataclass(frozen=True)
class PlacementResult:
    """Outcome of a placement solve: ``status`` is ``optimal`` or ``infeasible`` (proved)."""

    status: str
    u: np.ndarray | None
    cost: float
    solver: str
    time_s: float
    n_disjunctions: int
    n_binaries: int

    @property
    def ok(self) -> bool:
        return self.status == "optimal"


def feasible_region(state: WorldState, margin: float = geo.PLANNER_MARGIN) -> np.ndarray:
    """P: the shrunk workspace intersected with the polygon inscribed in the r_max circle."""
    p = state.problem
    return _region(p.workspace_x, p.workspace_y, p.size, p.r_max, margin).copy()


@functools.lru_cache(maxsize=64)
def _region(
    workspace_x: tuple[float, float],
    workspace_y: tuple[float, float],
    size: float,
    r_max: float,
    margin: float,
) -> np.ndarray:
    bx, by = geo.shrunk_workspace(workspace_x, workspace_y, size)
    poly = pg.box_polygon((bx[0] + margin, bx[1] - margin), (by[0] + margin, by[1] - margin))
    normals, offsets = pg.inscribed_disk_halfplanes(r_max, N_RMAX)
    for n, o in zip(normals, offsets, strict=True):
        poly = pg.clip(poly, n, o - margin)
    return poly


def keepout_square(center: Sequence[float] | np.ndarray, yaw: float, half_side: float) -> np.ndarray:
    """The keep-out square as a ccw polygon."""
    return geo.square_corners(center, yaw, 2.0 * half_side)


def static_regions(
    state: WorldState,
    obj: str,
    margin: float = geo.PLANNER_MARGIN,
    to_base: bool = False,
    resting_hook: bool = True,
) -> list[ForbiddenRegion]:
    """Forbidden regions that do not depend on where the columns are: r_min, holder, tower base, and
    with ``resting_hook`` the resting hook's footprint (a project rule for the robot's table, beyond the
    spec: planning under the spec's rules alone leaves it out)."""
    p = state.problem
    out = []
    if isinstance(p.goal, TowerGoal) and not to_base:
        a = geo.keepout_half_side(p.size, p.clearance) + margin
        out.append(ForbiddenRegion.square("K(base)", p.goal.base, 0.0, a))
    if p.r_min > 0.0:
        disk = pg.circumscribed_polygon(np.zeros(2), p.r_min + margin, N_RMIN)
        out.append(ForbiddenRegion.from_polygon("r_min", disk))
    if p.tool is not None:
        holder = np.asarray(p.tool.holder[:2], dtype=float)
        disk = pg.circumscribed_polygon(holder, geo.HOLDER_CLEARANCE + margin, N_HOLDER)
        out.append(ForbiddenRegion.from_polygon("holder", disk))
    if p.tool is not None and resting_hook:
        # project rule beyond the spec: keep blocks off the resting hook (see dlgp_interfaces.hook)
        grow = p.size / geo.SQRT2 + p.clearance + margin
        out.append(ForbiddenRegion.from_polygon("hook", resting_footprint(p.tool, margin=grow)))
    return out


def forbidden_regions(
    state: WorldState,
    obj: str,
    reserved: Sequence[ForbiddenRegion] = (),
    margin: float = geo.PLANNER_MARGIN,
    to_base: bool = False,
    resting_hook: bool = True,
) -> list[ForbiddenRegion]:
    """All forbidden regions of a table placement of ``obj`` in ``state`` (see module docstring;
    ``resting_hook``: :func:`static_regions`)."""
    p = state.problem
    a = geo.keepout_half_side(p.size, p.clearance) + margin
    out = [
        ForbiddenRegion.square(f"K({c})", state.pose[c][:2], state.pose[c][2], a)
        for c in state.columns()
        if c != obj
    ]
    return out + static_regions(state, obj, margin, to_base, resting_hook) + list(reserved)


def pull_corridor(state: WorldState, block: str, margin: float = geo.PLANNER_MARGIN) -> ForbiddenRegion:
    """The region a future pull of ``block`` toward the origin sweeps (other columns keep out of it).

    Its half-width is the sweep clearance plus twice ``margin`` (m): the pull's own placement keeps the
    clearance plus one ``margin`` from every column, so a block parked on the corridor's edge must not
    sit on the pull's (with equal margins rounding decided: adversarial Tower-Tool-4 seed 10 parked B
    where the pull of A then had no stop)."""
    p = state.problem
    start = state.xy(block)
    r = geo.radius(start)
    end = start * max(0.0, (p.r_max - geo.PULL_MARGIN - PULL_CORRIDOR_EXTRA) / r) if r > 0 else start
    d = geo.pull_sweep_clearance(p.size, p.clearance) + 2.0 * margin
    return ForbiddenRegion.from_polygon(f"pull({block})", pg.rectangle_around_segment(start, end, d))


def table_placement_problem(
    state: WorldState,
    obj: str,
    anchors: Sequence[Sequence[float] | np.ndarray],
    weights: Sequence[float] | None = None,
    reserved: Sequence[ForbiddenRegion] = (),
    resting_hook: bool = True,
) -> PlacementProblem:
    """Placement of ``obj`` on the table, minimising the weighted squared distances to ``anchors``
    (``resting_hook``: :func:`static_regions`)."""
    anc = np.asarray(anchors, dtype=float).reshape(-1, 2)
    w = np.ones(len(anc)) if weights is None else np.asarray(weights, dtype=float)
    return PlacementProblem(
        anchors=anc,
        weights=w,
        region=feasible_region(state),
        forbidden=forbidden_regions(state, obj, reserved, resting_hook=resting_hook),
        label=f"place {obj}",
    )


def pull_placement_problem(
    state: WorldState,
    obj: str,
    anchors: Sequence[Sequence[float] | np.ndarray],
    weights: Sequence[float] | None = None,
    reserved: Sequence[ForbiddenRegion] = (),
    resting_hook: bool = True,
) -> PlacementProblem:
    """Pull target of ``obj``: on the segment toward the origin, r <= r_max - 0.02, a valid table target
    (``resting_hook``: :func:`static_regions`)."""
    p = state.problem
    start = state.xy(obj)
    r0 = geo.radius(start)
    direction = -start / r0  # unit vector toward the origin
    # u = start + s * direction; r(u) = r0 - s. Pull ends with r(u) <= r_max - PULL_MARGIN.
    s_lo = r0 - (p.r_max - geo.PULL_MARGIN) + geo.PLANNER_MARGIN
    s_hi = r0 - p.r_min - geo.PLANNER_MARGIN
    prob = table_placement_problem(state, obj, anchors, weights, reserved, resting_hook)
    prob.line = (start, direction, max(0.0, s_lo), s_hi)
    prob.label = f"pull {obj}"
    # Other columns' centres keep pull_sweep_clearance from the swept segment [start, u]: for a column
    # at (t_c along the ray, e_c across it) with e_c < d, the pull must stop before t_c - sqrt(d^2 - e_c^2).
    d = geo.pull_sweep_clearance(p.size, p.clearance) + geo.PLANNER_MARGIN
    s_max = prob.line[3]
    for base in state.columns():
        if base == obj:
            continue
        rel = state.xy(base) - start
        t_c = float(rel @ direction)
        e_c = abs(float(rel[0] * direction[1] - rel[1] * direction[0]))
        if math.hypot(t_c, e_c) < d:
            s_max = -1.0  # the column is already too close to the start of the sweep
        elif e_c < d and t_c > 0:
            s_max = min(s_max, t_c - math.sqrt(d * d - e_c * e_c))
    prob.line = (start, direction, prob.line[2], s_max)
    return prob
