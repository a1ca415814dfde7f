"""``dlgp-arm-clearance-map``: the arm's footprint above a top-down grasp
(:mod:`dlgp_description.arm_clearance`) from the collision geometry of the simulated Panda.

For each TCP height z and radius r of a grid (azimuth 0), the configuration is the one the controller
settles in: the TCP pointing down there and the arm's redundancy where the operational-space
controller's null-space posture task leaves it (:func:`solve_posture_ik`), walked to by continuation
from the home posture as :mod:`dlgp_bench.reach_map` walks, first down in z at r = ``START``, then out
and in along r, and at each (z, r) across the hand yaws from radial (0) out to the wrist's window
(:data:`~dlgp_interfaces.hand.REL_MIN` .. :data:`~dlgp_interfaces.hand.PLACE_REL_MAX`). The links'
collision geoms of the MuJoCo model of the URDF (:func:`dlgp_sim.panda_model.panda_spec`; MuJoCo
collides a mesh's convex hull) are put at that configuration; each hull's part below ``TCP + h`` is
bounded exactly (its vertices below, and its edges cut at that height), in the TCP's radial frame. The
table holds the union over the yaws and over the azimuths :data:`AZIMUTHS` (the controller's posture
task pulls joint 1 toward 0, so the radial frame's picture changes a little with the azimuth). Then, at the centre of every grid cell, the same is done and
compared with the union of the cell's corners: the largest excess is the table's ``pad``.

    dlgp-arm-clearance-map -o ros2_ws/src/dlgp_description/dlgp_description/data/arm_clearance.json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
from dlgp_control.osc import orientation_error
from dlgp_control.panda import PandaModel
from dlgp_description.arm_clearance import ArmClearanceTable
from dlgp_description.panda import HOME_Q
from dlgp_interfaces.hand import PLACE_REL_MAX, REL_MIN
from dlgp_interfaces.transforms import top_down_hand
from dlgp_sim.panda_model import panda_spec
from scipy.spatial import ConvexHull

LINKS: tuple[str, ...] = ("panda_link3", "panda_link4", "panda_link5", "panda_link6", "panda_link7")
"""The links above the hand whose footprint the table gives (links 1-2 stay at the base's height)."""
TCP_HEIGHTS = (0.0, 0.02, 0.04, 0.06, 0.08, 0.10, 0.15, 0.20, 0.25, 0.30, 0.40, 0.50)
"""TCP heights above the table (m) of the grid."""
RADII = tuple(round(0.15 + 0.025 * i, 3) for i in range(31))
"""TCP radii (m) of the grid: 0.15 .. 0.90, beyond the reachable annulus on both sides."""
ABOVE = tuple(round(0.01 * i, 2) for i in range(81))
"""Heights above the TCP (m) at which the footprint is given: 0 .. 0.80."""
START = 0.45
"""Radius (m) at which each height's walk starts (the reach map's)."""
YAW_STEP = math.pi / 4.0
"""Step (rad) of the walk across the hand yaws."""
AZIMUTHS = (-1.4, -0.7, 0.0, 0.7, 1.4)
"""TCP azimuths (rad) whose union the table holds, on the home posture (joint 1 at 0), where away
from azimuth 0 the arm's redundancy settles a little differently (the workspace spans about ±1.33 rad).
The controller's posture faces the target (``dlgp_control.posture``): its arm at any azimuth is the arm
here at azimuth 0, turned, so the union covers it."""
PAD_AZIMUTHS = (-1.05, 0.35)
"""Azimuths (rad) between those of :data:`AZIMUTHS` at which the table's pad is measured."""
AZIMUTH_STEP = 0.35
"""Largest step (rad) of the continuation in azimuth."""
JOINT_MARGIN = 0.05
"""Kept from each joint limit (rad), as the reach map keeps."""


POSTURE_GAIN = 0.5
"""Fraction of the posture error (home minus q, projected on the task's null space) taken per step."""


def solve_posture_ik(
    model: PandaModel, position: np.ndarray, yaw: float, seed: np.ndarray, iterations: int = 2000
) -> np.ndarray | None:
    """Joint values (7,) with the TCP at ``position`` (m) pointing down, its x axis at ``yaw`` (rad),
    and the arm's one redundant degree of freedom where the controller's null-space posture task
    leaves it: the task's null-space component of ``HOME_Q - q`` is zero (damped least squares for the
    task plus a null-space step toward the home posture, from ``seed``, inside the joint limits less
    :data:`JOINT_MARGIN`). None when the TCP's residual stays above 0.5 mm / 5 mrad."""
    lower, upper = model.q_lower + JOINT_MARGIN, model.q_upper - JOINT_MARGIN
    home = np.array(HOME_Q)
    q = np.clip(np.array(seed, dtype=float), lower, upper)
    target = top_down_hand(yaw)
    frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    err = np.full(6, np.inf)
    for _ in range(iterations):
        pin.computeJointJacobians(model.model, model.data, q)
        pin.updateFramePlacements(model.model, model.data)
        tcp = model.data.oMf[model.tcp_id]
        err = np.concatenate([position - tcp.translation, orientation_error(target, tcp.rotation)])
        J = pin.getFrameJacobian(model.model, model.data, model.tcp_id, frame)
        pinv = J.T @ np.linalg.inv(J @ J.T + 1e-4 * np.eye(6))
        posture = (np.eye(7) - np.linalg.pinv(J) @ J) @ (POSTURE_GAIN * (home - q))  # exact null space
        q_next = np.clip(q + pinv @ err + posture, lower, upper)
        if (
            np.linalg.norm(err[:3]) < 1e-4
            and np.linalg.norm(err[3:]) < 1e-3
            and np.linalg.norm(q_next - q) < 2e-5
        ):
            return q  # settled (also where a joint limit holds the posture step back)
        q = q_next
    if np.linalg.norm(err[:3]) < 5e-4 and np.linalg.norm(err[3:]) < 5e-3:
        return q
    return None


@dataclass(frozen=True)
class LinkHulls:
    """The convex hulls of the links' collision geoms: per geom its body, its vertices in the geom's
    frame (n x 3, m) and the hull's edges (m x 2 indices)."""

    geom_ids: tuple[int, ...]
    vertices: tuple[np.ndarray, ...]
    edges: tuple[np.ndarray, ...]


def link_hulls(model: mujoco.MjModel, links: tuple[str, ...] = LINKS) -> LinkHulls:
    """The collision meshes' hulls of ``links`` in ``model``."""
    ids, verts, edges = [], [], []
    for g in range(model.ngeom):
        body = model.body(model.geom_bodyid[g]).name
        if body not in links or model.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
            continue
        if model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0:
            continue  # visual only
        m = model.geom_dataid[g]
        v = model.mesh_vert[model.mesh_vertadr[m] : model.mesh_vertadr[m] + model.mesh_vertnum[m]]
        hull = ConvexHull(v)
        pts = np.asarray(v[hull.vertices], dtype=float)
        index = {int(old): new for new, old in enumerate(hull.vertices)}
        pairs = {
            tuple(sorted((index[int(s[a])], index[int(s[b])])))
            for s in hull.simplices
            for a, b in ((0, 1), (1, 2), (2, 0))
        }
        ids.append(g)
        verts.append(pts)
        edges.append(np.array(sorted(pairs), dtype=int))
    return LinkHulls(tuple(ids), tuple(verts), tuple(edges))


def radial_points(
    model: mujoco.MjModel, data: mujoco.MjData, hulls: LinkHulls, q: np.ndarray, azimuth: float = 0.0
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per geom, its hull's vertices in the TCP's radial frame (n x 3: radial, lateral, height above the
    TCP; the TCP at ``azimuth``, rad) at joint values ``q``, and its edges."""
    data.qpos[:7] = q
    mujoco.mj_kinematics(model, data)
    tcp = data.body("panda_hand_tcp").xpos.copy()
    c, s = math.cos(azimuth), math.sin(azimuth)
    to_radial = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    out = []
    for g, v, e in zip(hulls.geom_ids, hulls.vertices, hulls.edges, strict=True):
        world = v @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        out.append(((world - tcp) @ to_radial.T, e))
    return out


def footprints(parts: list[tuple[np.ndarray, np.ndarray]], above: tuple[float, ...]) -> np.ndarray:
    """(len(above) x 3) rho_lo, rho_hi, half-width (m) of the hulls' parts below each height above the
    TCP (NaN where none): the extremes over their vertices below and their edges cut at that height."""
    out = np.full((len(above), 3), np.nan)
    for k, h in enumerate(above):
        pts = []
        for v, e in parts:
            pts.append(v[v[:, 2] <= h])
            a, b = v[e[:, 0]], v[e[:, 1]]
            cross = (a[:, 2] - h) * (b[:, 2] - h) < 0.0
            if np.any(cross):
                a, b = a[cross], b[cross]
                t = ((h - a[:, 2]) / (b[:, 2] - a[:, 2]))[:, None]
                pts.append(a + t * (b - a))
        below = np.vstack(pts)
        if len(below):
            out[k] = (below[:, 0].min(), below[:, 0].max(), np.abs(below[:, 1]).max())
    return out


def _yaws() -> list[float]:
    """Hand yaws from radial (rad) walked at each cell: 0, then out to each side of the wrist's window."""
    up = [k * YAW_STEP for k in range(1, int(PLACE_REL_MAX / YAW_STEP + 1e-9) + 1)]
    if up[-1] < PLACE_REL_MAX - 1e-9:
        up.append(PLACE_REL_MAX)
    down = [-k * YAW_STEP for k in range(1, int(-REL_MIN / YAW_STEP) + 1)] + [REL_MIN]
    return [0.0, *up, *down]


class Mapper:
    """IK and geometry for one cell (z, r)."""

    def __init__(self) -> None:
        self.pin = PandaModel()
        self.model = panda_spec().compile()
        self.data = mujoco.MjData(self.model)
        self.hulls = link_hulls(self.model)
        self.yaws = _yaws()
        self.worst_q_spread = 0.0
        """Largest spread (rad) of joints 1-6 over the yaws of a cell (0: they do not depend on the yaw)."""

    def solve(self, z: float, r: float, seed: np.ndarray) -> np.ndarray | None:
        return solve_posture_ik(self.pin, np.array([r, 0.0, z]), 0.0, seed)

    def configurations(self, z: float, r: float, q0: np.ndarray, azimuth: float) -> list[np.ndarray]:
        """The configurations at TCP height ``z``, radius ``r`` and ``azimuth`` (rad) for every yaw of
        the walk that IK reaches, from ``q0`` (azimuth 0, yaw 0) by continuation: first around in
        azimuth (steps of at most :data:`AZIMUTH_STEP`, the hand radial), then across the yaws."""
        q: np.ndarray | None = q0
        steps = max(1, math.ceil(abs(azimuth) / AZIMUTH_STEP - 1e-9))
        for a in np.linspace(0.0, azimuth, steps + 1)[1:]:
            assert q is not None
            q = solve_posture_ik(self.pin, np.array([r * math.cos(a), r * math.sin(a), z]), float(a), q)
            if q is None:
                return []
        assert q is not None
        at = np.array([r * math.cos(azimuth), r * math.sin(azimuth), z])
        solutions = [q]
        for sign in (1.0, -1.0):
            walk = q
            for yaw in (y for y in self.yaws if y * sign > 0.0):
                nxt = solve_posture_ik(self.pin, at, azimuth + yaw, walk)
                if nxt is None:
                    break
                solutions.append(nxt)
                walk = nxt
        qs = np.array(solutions)
        self.worst_q_spread = max(self.worst_q_spread, float(np.ptp(qs[:, :6], axis=0).max()))
        return solutions

    def cell(self, z: float, r: float, q0: np.ndarray, azimuths: tuple[float, ...] = ()) -> np.ndarray:
        """(len(ABOVE) x 3) footprints at (z, r), the union over ``azimuths`` (default
        :data:`AZIMUTHS`) and the yaws reached from ``q0`` (azimuth 0, yaw 0)."""
        cells = [
            footprints(radial_points(self.model, self.data, self.hulls, q, az), ABOVE)
            for az in (azimuths or AZIMUTHS)
            for q in self.configurations(z, r, q0, az)
        ]
        stack = np.stack(cells)
        out = np.full((len(ABOVE), 3), np.nan)
        valid = ~np.all(np.isnan(stack[..., 0]), axis=0)
        out[valid, 0] = np.nanmin(stack[:, valid, 0], axis=0)
        out[valid, 1] = np.nanmax(stack[:, valid, 1], axis=0)
        out[valid, 2] = np.nanmax(stack[:, valid, 2], axis=0)
        return out


def arm_clearance_map(verbose: bool = True) -> tuple[ArmClearanceTable, float]:
    """The table (pad 0) and the largest spread of joints 1-6 over the yaws (rad)."""
    mapper = Mapper()
    nz, nr, nh = len(TCP_HEIGHTS), len(RADII), len(ABOVE)
    table = np.full((nz, nr, nh, 3), np.nan)
    seeds: dict[tuple[int, int], np.ndarray] = {}
    seed_z = np.array(HOME_Q)
    start = int(np.argmin(np.abs(np.asarray(RADII) - START)))
    for i in sorted(range(nz), key=lambda i: -TCP_HEIGHTS[i]):
        z = TCP_HEIGHTS[i]
        q_base = mapper.solve(z, RADII[start], seed_z)
        if q_base is None:
            continue
        seed_z = q_base
        for direction in (1, -1):
            q: np.ndarray | None = q_base
            j = start
            while 0 <= j < nr and q is not None:
                if j != start:
                    q = mapper.solve(z, RADII[j], q)
                    if q is None:
                        break
                seeds[i, j] = q
                table[i, j] = mapper.cell(z, RADII[j], q)
                j += direction
        if verbose:
            reached = [RADII[j] for j in range(nr) if (i, j) in seeds]
            print(f"z = {z:.2f} m: r {min(reached):.3f} .. {max(reached):.3f}", file=sys.stderr, flush=True)
    result = ArmClearanceTable(
        TCP_HEIGHTS,
        RADII,
        ABOVE,
        table[..., 0],
        table[..., 1],
        table[..., 2],
        LINKS,
        0.0,
    )
    pad = _interpolation_pad(mapper, result, seeds)
    return (
        ArmClearanceTable(TCP_HEIGHTS, RADII, ABOVE, table[..., 0], table[..., 1], table[..., 2], LINKS, pad),
        mapper.worst_q_spread,
    )


def _interpolation_pad(
    mapper: Mapper, table: ArmClearanceTable, seeds: dict[tuple[int, int], np.ndarray]
) -> float:
    """The largest excess (m) of the true footprint at the centre of a grid cell whose four corners
    the arm reaches (at the azimuths of :data:`PAD_AZIMUTHS`, between the table's) over the union of
    the corners' footprints (what :meth:`ArmClearanceTable.footprint`
    gives there with pad 0), over every height above the TCP."""
    worst = 0.0
    for (i, j), q in seeds.items():
        if (i + 1, j) not in seeds or (i, j + 1) not in seeds or (i + 1, j + 1) not in seeds:
            continue
        z = (TCP_HEIGHTS[i] + TCP_HEIGHTS[i + 1]) / 2.0
        r = (RADII[j] + RADII[j + 1]) / 2.0
        q_mid = mapper.solve(z, r, q)
        if q_mid is None:
            continue
        true = mapper.cell(z, r, q_mid, PAD_AZIMUTHS)
        for k, h in enumerate(ABOVE):
            if np.isnan(true[k, 0]):
                continue
            f = table.footprint(z, r, h)
            if f is None:
                worst = max(worst, 1.0)  # a part below where the table says there is none
                continue
            worst = max(worst, f.rho_lo - true[k, 0], true[k, 1] - f.rho_hi, true[k, 2] - f.half_width)
    return round(worst + 5e-4, 4)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="dlgp-arm-clearance-map", description=__doc__.split("\n\n")[0])
    parser.add_argument("-o", "--out", required=True, help="JSON file to write")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    table, spread = arm_clearance_map()
    doc = table.to_dict()
    doc["made_by"] = "dlgp-arm-clearance-map " + " ".join(sys.argv[1:] if argv is None else argv)
    doc["joints_1_6_spread_over_yaws"] = round(spread, 5)
    Path(args.out).write_text(json.dumps(doc, separators=(",", ":")) + "\n")
    print(
        f"wrote {args.out} in {time.perf_counter() - t0:.0f} s: pad {table.pad:.4f} m, joints 1-6 spread "
        f"over the hand yaws {spread:.4f} rad",
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
