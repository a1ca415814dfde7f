"""Where the Panda's links are, from the TCP alone: a chain of capsules for seeing what the arm hides.

With the TCP pointing straight down at ``tcp`` = (x, y, z) (world = robot base frame, m) on the
controller's posture branch (joints 3 and 5 near zero, the elbow up: the configuration the null-space
posture keeps near ``HOME_Q``), the arm lies in the vertical plane through the base's axis and the
TCP: joint 1 turns it to the TCP's azimuth, and the other joints bend it in that plane. In that plane
(``rho`` along the direction from the base to the TCP, ``z`` up), from the URDF's link offsets:

- the flange (``panda_link8``) is :data:`FLANGE_ABOVE_TCP` above the TCP, and the wrist
  (``panda_link6``, the origin of joints 6 and 7) :data:`WRIST_ABOVE_FLANGE` above the flange and
  :data:`WRIST_TOWARD_BASE` toward the base;
- the shoulder (joint 2) is at :data:`SHOULDER_Z` on the base's axis;
- the elbow (``panda_link4``) is where the upper arm (:data:`UPPER_ARM`, from the shoulder) and the
  forearm (:data:`FOREARM`, to the wrist) meet, on the side of the shoulder-wrist line away from the
  table (the elbow up, as at ``HOME_Q``).

:func:`arm_capsules` gives segments with radii that enclose the links' collision geometry and the hand
(the hand's 0.2 m across the pads in any yaw); ``tests/description/test_arm_skeleton.py`` checks the
joint positions against the URDF's forward kinematics at the controller's IK solutions. Lengths in m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

SHOULDER_Z = 0.333
"""Height of joint 2 (the shoulder) above the base."""
UPPER_ARM = math.hypot(0.316, 0.0825)
"""Distance from the shoulder (joint 2) to the elbow (``panda_link4``'s origin)."""
FOREARM = math.hypot(0.384, 0.0825)
"""Distance from the elbow to the wrist (``panda_link6``'s origin)."""
FLANGE_ABOVE_TCP = 0.1034
"""The flange (``panda_link8``) above the TCP with the hand pointing down."""
WRIST_ABOVE_FLANGE = 0.107
"""The wrist (``panda_link6``/``panda_link7``'s height) above the flange."""
WRIST_TOWARD_BASE = 0.088
"""The wrist's offset from the flange's axis, toward the base (``panda_link7``'s x offset)."""
HAND_RADIUS = 0.105
"""Encloses the hand's body (0.2 m along the pads' axis, 6 cm across) about the flange axis in any yaw."""
LINK_RADIUS = 0.1
"""Encloses links 1-7 about their segments: their collision meshes reach 0.085 m from them (link 2's
and link 5's housings), and the wrist may lie 14 mm from where :func:`arm_joints` puts it (see
:data:`ELBOW_SLACK`); checked on the mesh vertices."""
ELBOW_SLACK = 0.055
"""How much thicker (m) the upper arm's and the forearm's capsules are: the posture task shares the
turn toward the TCP's azimuth between joints 1 and 3, which swings the elbow out of the plane through
the base and the TCP, where :func:`arm_joints` puts it (by 39 mm at an azimuth of 52 degrees, TCP at
(0.35, 0.45, 0.08) m, and link 4's housing then comes 4 mm out of a capsule 45 mm thicker; the wrist
stays within 14 mm)."""


@dataclass(frozen=True)
class Capsule:
    """A segment from ``a`` to ``b`` (world, m) grown by ``radius`` (m)."""

    a: tuple[float, float, float]
    b: tuple[float, float, float]
    radius: float


def _elbow(rho_w: float, z_w: float) -> tuple[float, float]:
    """The elbow (rho, z) in the arm's plane for the wrist at (``rho_w``, ``z_w``): the intersection of
    the upper arm's and the forearm's circles above the shoulder-wrist line (on it, stretched or
    folded, when the circles do not meet)."""
    dx, dz = rho_w, z_w - SHOULDER_Z
    d = math.hypot(dx, dz)
    if d < 1e-9:
        return 0.0, SHOULDER_Z + UPPER_ARM
    ux, uz = dx / d, dz / d
    along = (UPPER_ARM**2 - FOREARM**2 + d * d) / (2.0 * d)
    along = max(-UPPER_ARM, min(UPPER_ARM, along))
    up = math.sqrt(max(0.0, UPPER_ARM**2 - along * along))
    # the normal (-uz, ux) points away from the table when the wrist is in front of the shoulder
    return along * ux - up * uz, SHOULDER_Z + along * uz + up * ux


def arm_joints(tcp: tuple[float, float, float]) -> dict[str, tuple[float, float, float]]:
    """The world positions (m) of the shoulder, elbow, wrist, flange and TCP for a top-down TCP at
    ``tcp`` (world, m) on the controller's posture branch (see the module docstring)."""
    x, y, z = tcp
    r = math.hypot(x, y)
    cx, cy = (x / r, y / r) if r > 1e-9 else (1.0, 0.0)
    rho_w, z_w = r - WRIST_TOWARD_BASE, z + FLANGE_ABOVE_TCP + WRIST_ABOVE_FLANGE
    rho_e, z_e = _elbow(rho_w, z_w)

    def world(rho: float, height: float) -> tuple[float, float, float]:
        return (rho * cx, rho * cy, height)

    return {
        "shoulder": (0.0, 0.0, SHOULDER_Z),
        "elbow": world(rho_e, z_e),
        "wrist": world(rho_w, z_w),
        "link7": world(r, z_w),
        "flange": (x, y, z + FLANGE_ABOVE_TCP),
        "tcp": (x, y, z),
    }


def arm_capsules(tcp: tuple[float, float, float]) -> list[Capsule]:
    """Capsules (world, m) enclosing the base, the links and the hand for a top-down TCP at ``tcp``:
    base column, upper arm, forearm, wrist, link 7 down to the flange, and the hand (from the
    fingertips' height, 1 cm below the TCP, to the flange)."""
    j = arm_joints(tcp)
    x, y, z = tcp
    return [
        Capsule((0.0, 0.0, 0.0), j["shoulder"], LINK_RADIUS),
        Capsule(j["shoulder"], j["elbow"], LINK_RADIUS + ELBOW_SLACK),
        Capsule(j["elbow"], j["wrist"], LINK_RADIUS + ELBOW_SLACK),
        Capsule(j["wrist"], j["link7"], LINK_RADIUS),
        Capsule(j["link7"], j["flange"], LINK_RADIUS),
        Capsule((x, y, z - 0.01), j["flange"], HAND_RADIUS),
    ]


__all__ = [
    "ELBOW_SLACK",
    "FLANGE_ABOVE_TCP",
    "FOREARM",
    "HAND_RADIUS",
    "LINK_RADIUS",
    "SHOULDER_Z",
    "UPPER_ARM",
    "WRIST_ABOVE_FLANGE",
    "WRIST_TOWARD_BASE",
    "Capsule",
    "arm_capsules",
    "arm_joints",
]
