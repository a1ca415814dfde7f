"""The arm-clearance table (``dlgp_description.arm_clearance``) against the robot model: at TCP heights,
radii, azimuths and hand yaws off the table's grid, every collision-mesh vertex of links 3-7 (MuJoCo's
model of the URDF, at the configuration the controller's posture task settles in) lies inside the
footprint the table gives for its height, and the footprint is not much larger than those vertices."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from dlgp_bench.arm_clearance_map import (
    ABOVE,
    AZIMUTH_STEP,
    LINKS,
    footprints,
    link_hulls,
    radial_points,
    solve_posture_ik,
)
from dlgp_control.panda import PandaModel
from dlgp_description.arm_clearance import arm_clearance_table
from dlgp_description.panda import HOME_Q
from dlgp_interfaces.hand import PLACE_REL_MAX, REL_MIN, reach_annulus
from dlgp_sim.panda_model import panda_spec

SAMPLES = 14
"""Random (z, r, azimuth) samples; each is checked at four hand yaws and every height above the TCP."""
SLACK_LIMIT = (0.04, 0.06, 0.085)
"""The table may be this much (m) larger than the links' exact cross-section toward the base, away from
it and across, at the median sample and height (measured: 0.031, 0.049 and 0.071 m): the union over the
hand yaws and the azimuths (the wrist's housing turns with them), the grid and the 15 mm pad."""


@pytest.fixture(scope="module")
def robot() -> tuple[PandaModel, mujoco.MjModel, mujoco.MjData]:
    model = panda_spec().compile()
    return PandaModel(), model, mujoco.MjData(model)


def _walk(pin: PandaModel, z: float, r: float, azimuth: float, rel: float) -> np.ndarray | None:
    """The controller's configuration at the TCP (r, azimuth, z) pointing down at ``rel`` from radial,
    by continuation from the home posture (down to z at 0.45 m, out to r, around, then the yaw)."""
    q: np.ndarray | None = np.array(HOME_Q)
    path = [(0.45, 0.0, zz, 0.0) for zz in np.linspace(0.5, z, 6)]
    path += [(rr, 0.0, z, 0.0) for rr in np.linspace(0.45, r, 8)]
    n = max(1, math.ceil(abs(azimuth) / AZIMUTH_STEP))
    path += [(r, a, z, 0.0) for a in np.linspace(0.0, azimuth, n + 1)]
    path += [(r, azimuth, z, y) for y in np.linspace(0.0, rel, 6)]
    for rr, a, zz, y in path:
        assert q is not None
        q = solve_posture_ik(pin, np.array([rr * math.cos(a), rr * math.sin(a), zz]), a + y, q)
        if q is None:
            return None
    return q


def test_link_vertices_lie_inside_the_tables_footprint(
    robot: tuple[PandaModel, mujoco.MjModel, mujoco.MjData],
) -> None:
    pin, model, data = robot
    hulls = link_hulls(model, LINKS)
    table = arm_clearance_table()
    rng = np.random.default_rng(7)
    checked, slack = 0, []
    while checked < SAMPLES:
        z = float(rng.uniform(0.01, 0.35))
        lo, hi = reach_annulus(z, PLACE_REL_MAX, 0.0)
        r = float(rng.uniform(lo, hi))
        azimuth = float(rng.uniform(-1.3, 1.3))
        for rel in (
            0.0,
            float(rng.uniform(REL_MIN, 0.0)),
            float(rng.uniform(0.0, PLACE_REL_MAX)),
            PLACE_REL_MAX,
        ):
            q = _walk(pin, z, r, azimuth, rel)
            if q is None:
                continue  # the controller's posture does not reach this yaw here: no grasp to check
            parts = radial_points(model, data, hulls, q, azimuth)
            points = np.vstack([v for v, _ in parts])
            exact = footprints(parts, ABOVE)
            for k, h in enumerate(ABOVE):
                below = points[points[:, 2] <= h]
                f = table.footprint(z, r, h)
                if len(below) == 0:
                    continue
                assert f is not None, (z, r, azimuth, rel, h)
                assert below[:, 0].min() >= f.rho_lo - 1e-9, (z, r, azimuth, rel, h, below[:, 0].min(), f)
                assert below[:, 0].max() <= f.rho_hi + 1e-9, (z, r, azimuth, rel, h, below[:, 0].max(), f)
                assert np.abs(below[:, 1]).max() <= f.half_width + 1e-9, (z, r, azimuth, rel, h, f)
                # how much larger than the links' exact cross-section below h, side by side
                slack.append([exact[k, 0] - f.rho_lo, f.rho_hi - exact[k, 1], f.half_width - exact[k, 2]])
        checked += 1
    assert slack, "no sample reached"
    median = np.median(np.array(slack), axis=0)
    assert np.all(median < np.array(SLACK_LIMIT)), median


def test_the_wrist_and_forearm_come_down_toward_the_base() -> None:
    """A top-down TCP 0.14 m above the table at 0.67 m (Tower-8 seed 18's pick of H): nothing of the
    links is below 0.1 m above the TCP; the wrist (joint 6-7 offset 0.088 m) is toward the base by
    about 9 cm at 0.12-0.2 m above it, and the forearm reaches more than 0.3 m toward the base below
    0.4 m above it."""
    table = arm_clearance_table()
    assert table.footprint(0.14, 0.67, 0.10) is None
    wrist = table.footprint(0.14, 0.67, 0.13)
    assert wrist is not None and -0.13 < wrist.rho_lo < -0.08
    forearm = table.footprint(0.14, 0.67, 0.40)
    assert forearm is not None and forearm.rho_lo < -0.3
    # only grows with the height
    last = None
    for h in table.above:
        f = table.footprint(0.14, 0.67, h)
        if f is not None and last is not None:
            assert f.rho_lo <= last.rho_lo and f.rho_hi >= last.rho_hi and f.half_width >= last.half_width
        last = f or last


def test_the_memoised_footprint_is_the_computed_one() -> None:
    """The memo returns what the table computes, for inputs met before and new ones alike."""
    table = arm_clearance_table()
    rng = np.random.default_rng(3)
    for _ in range(200):
        z = float(rng.uniform(min(table.tcp_heights), max(table.tcp_heights)))
        r = float(rng.uniform(min(table.radii), max(table.radii)))
        above = float(rng.uniform(0.0, max(table.above)))
        direct = table._footprint(z, r, above)
        assert table.footprint(z, r, above) == direct
        assert table.footprint(z, r, above) == direct  # the memo's answer
