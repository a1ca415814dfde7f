"""``dlgp-reach-map``: the Panda's reach table (:mod:`dlgp_description.reach`) from the URDF.

For each height z and relative yaw (the TCP's x axis from the radial direction), damped least-squares
inverse kinematics on the Pinocchio model of the URDF puts the TCP pointing straight down at radius r
in front of the robot (azimuth 0), with joint limits shrunk by ``--joint-margin``. It starts from the
home posture at r = ``--start`` and walks inward and outward in ``--step`` increments, each solve
seeded with the previous solution (continuation: the branch the controller's home posture keeps it
on); the last radius solved on each side, refined by bisection, is r_lo / r_hi. Heights and yaws are
walked the same way, each seeded from its neighbour's solution.

    dlgp-reach-map -o ros2_ws/src/dlgp_description/dlgp_description/data/reach.json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from dlgp_control.osc import orientation_error
from dlgp_control.panda import PandaModel
from dlgp_description.panda import HOME_Q
from dlgp_description.reach import ReachTable
from dlgp_interfaces.transforms import top_down_hand

HEIGHTS = (0.0, 0.02, 0.04, 0.06, 0.08, 0.10, 0.15, 0.20, 0.25, 0.30, 0.40, 0.50, 0.60, 0.70, 0.80, 0.90)
"""TCP heights above the table (m) of the table's rows."""
N_YAWS = 16
"""Relative yaws k * 2 pi / N_YAWS of the table's columns."""


def solve_ik(
    model: PandaModel,
    position: np.ndarray,
    yaw: float,
    seed: np.ndarray,
    margin: float,
    iterations: int = 200,
) -> np.ndarray | None:
    """Joint values (7,) with the TCP at ``position`` (m) pointing down with its x axis at ``yaw`` (rad),
    inside the joint limits shrunk by ``margin``; None when the residual stays above 0.5 mm / 5 mrad."""
    lower, upper = model.q_lower + margin, model.q_upper - margin
    q = np.clip(np.array(seed, dtype=float), lower, upper)
    target = top_down_hand(yaw)
    zero = np.zeros(7)
    for _ in range(iterations):
        kin = model.compute(q, zero)
        err = np.concatenate([position - kin.position, orientation_error(target, kin.rotation)])
        if np.linalg.norm(err[:3]) < 5e-4 and np.linalg.norm(err[3:]) < 5e-3:
            return q
        J = kin.J
        step = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), err)
        q = np.clip(q + step, lower, upper)
    return None


def _edge(
    model: PandaModel,
    z: float,
    yaw: float,
    q0: np.ndarray,
    r0: float,
    direction: float,
    step: float,
    margin: float,
) -> float:
    """The last radius reached walking from r0 (solved by q0) in ``direction`` (+1 out, -1 in)."""
    r, q = r0, q0
    while 0.0 < r + direction * step < 1.2:
        q_next = solve_ik(model, np.array([r + direction * step, 0.0, z]), yaw, q, margin)
        if q_next is None:
            lo, hi = r, r + direction * step  # bisection between the last success and the failure
            for _ in range(6):
                mid = (lo + hi) / 2.0
                q_mid = solve_ik(model, np.array([mid, 0.0, z]), yaw, q, margin)
                if q_mid is None:
                    hi = mid
                else:
                    lo, q = mid, q_mid
            return lo
        r, q = r + direction * step, q_next
    return r


def reach_cell(
    model: PandaModel, z: float, yaw: float, q_start: np.ndarray, start: float, step: float, margin: float
) -> tuple[float, float]:
    """(r_lo, r_hi) (m) at height ``z`` and relative yaw ``yaw``, walking from ``start`` (solved by
    ``q_start``) inward and outward."""
    return (
        _edge(model, z, yaw, q_start, start, -1.0, step, margin),
        _edge(model, z, yaw, q_start, start, +1.0, step, margin),
    )


def reach_map(
    start: float = 0.45, step: float = 0.01, margin: float = 0.05, verbose: bool = True
) -> ReachTable:
    model = PandaModel()
    yaws = [2.0 * math.pi * k / N_YAWS for k in range(N_YAWS)]
    r_lo = np.full((len(HEIGHTS), N_YAWS), math.inf)
    r_hi = np.full((len(HEIGHTS), N_YAWS), -math.inf)
    seed_z = np.array(HOME_Q)
    # rel yaw 0 first, then out to +pi and -pi so that every yaw is reached by continuation
    order = [0, *range(1, N_YAWS // 2 + 1), *range(N_YAWS - 1, N_YAWS // 2, -1)]
    for z in sorted(HEIGHTS, reverse=True):
        row = HEIGHTS.index(z)
        q_base = solve_ik(model, np.array([start, 0.0, z]), 0.0, seed_z, margin)
        if q_base is None:
            continue
        seed_z = q_base
        seeds = {0: q_base}
        for k in order:
            q_start: np.ndarray | None
            if k == 0:
                q_start = q_base
            else:
                previous = k - 1 if 0 < k <= N_YAWS // 2 else (k + 1) % N_YAWS
                prev = seeds.get(previous)
                q_start = (
                    None
                    if prev is None
                    else solve_ik(model, np.array([start, 0.0, z]), yaws[k], prev, margin)
                )
            if q_start is None:
                continue
            seeds[k] = q_start
            r_lo[row, k], r_hi[row, k] = reach_cell(model, z, yaws[k], q_start, start, step, margin)
        if verbose:
            print(
                f"z = {z:.2f} m: r_lo {np.round(r_lo[row], 3).tolist()}\n           r_hi {np.round(r_hi[row], 3).tolist()}",
                file=sys.stderr,
                flush=True,
            )
    return ReachTable(HEIGHTS, tuple(yaws), r_lo, r_hi, margin)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="dlgp-reach-map", description=__doc__.split("\n\n")[0])
    parser.add_argument("-o", "--out", required=True, help="JSON file to write")
    parser.add_argument("--start", type=float, default=0.45, help="radius (m) the walks start from")
    parser.add_argument("--step", type=float, default=0.01, help="walking step (m)")
    parser.add_argument("--joint-margin", type=float, default=0.05, help="kept from each joint limit (rad)")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    table = reach_map(args.start, args.step, args.joint_margin)
    doc = table.to_dict()
    doc["made_by"] = "dlgp-reach-map " + " ".join(sys.argv[1:] if argv is None else argv)
    Path(args.out).write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {args.out} in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
