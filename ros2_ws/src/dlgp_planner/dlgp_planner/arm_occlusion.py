"""Which block tops the arm hides from the camera: the camera's lines of sight against the arm's links.

Plain Python, no ROS. A camera at ``camera`` (world, m) sees the top face of a block, centred at
``point`` with half-diagonal ``half_diagonal``, through the cone from the camera to that face; the arm,
for a top-down TCP at ``tcp``, is the chain of capsules of :func:`dlgp_description.arm_skeleton.arm_capsules`
(base, upper arm, forearm, wrist, hand), and the hook in the hand adds one from the TCP out along the
radial direction by its reach (during a pull its foot lies beyond the block it drags). The top is
*hidden* when some capsule comes within the cone's radius at that depth of the line of sight to the
face's centre: a marker needs its whole face seen to be detected, so a partial cover hides it too.

Seen from a camera above the workspace's centre (1.18 m up for the default camera), the arm's high
parts cast long shadows: the wrist, 0.2 m above the TCP, hides table points up to twice as far from
the camera's nadir as the TCP, so the blocks the arm hides are not only those under it
(:func:`dlgp_planner.perceived_state.arm_shadow_distance`, the arm seen from straight above).
Lengths in m, world frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from dlgp_description.arm_skeleton import Capsule, arm_capsules

Point = tuple[float, float, float]

HOOK_RADIUS = 0.03
"""Encloses the hook's shaft and foot about the line from the TCP out along the radial direction (m)."""


def _segment_distance(p0: Point, p1: Point, q0: Point, q1: Point) -> tuple[float, float]:
    """The least distance (m) between segments p0-p1 and q0-q1, and where along p0-p1 (0..1) it is."""
    d1 = [p1[i] - p0[i] for i in range(3)]
    d2 = [q1[i] - q0[i] for i in range(3)]
    r = [p0[i] - q0[i] for i in range(3)]
    a = sum(v * v for v in d1)
    e = sum(v * v for v in d2)
    f = sum(d2[i] * r[i] for i in range(3))
    if a <= 1e-18 and e <= 1e-18:
        return math.dist(p0, q0), 0.0
    if a <= 1e-18:
        s, t = 0.0, min(1.0, max(0.0, f / e))
    else:
        c = sum(d1[i] * r[i] for i in range(3))
        if e <= 1e-18:
            s, t = min(1.0, max(0.0, -c / a)), 0.0
        else:
            b = sum(d1[i] * d2[i] for i in range(3))
            denom = a * e - b * b
            s = min(1.0, max(0.0, (b * f - c * e) / denom)) if denom > 1e-18 else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = min(1.0, max(0.0, -c / a)), 0.0
            elif t > 1.0:
                s, t = min(1.0, max(0.0, (b - c) / a)), 1.0
    closest_p = [p0[i] + s * d1[i] for i in range(3)]
    closest_q = [q0[i] + t * d2[i] for i in range(3)]
    return math.dist(closest_p, closest_q), s


def hook_capsule(tcp: Point, reach: float) -> Capsule:
    """The hook held top-down at ``tcp``: from the TCP out along the radial direction by ``reach`` (m)."""
    x, y, z = tcp
    r = math.hypot(x, y)
    cx, cy = (x / r, y / r) if r > 1e-9 else (1.0, 0.0)
    return Capsule((x, y, z), (x + reach * cx, y + reach * cy, z), HOOK_RADIUS)


def arm_hides(
    camera: Point,
    tcp: Point,
    point: Point,
    half_diagonal: float,
    hook_reach: float | None = None,
    capsules: Sequence[Capsule] | None = None,
) -> bool:
    """Whether the arm (TCP at ``tcp``, holding the hook of ``hook_reach`` when given) hides from the
    camera at ``camera`` any part of a top face centred at ``point`` with half-diagonal
    ``half_diagonal`` (world, m). ``capsules``: the arm's, when already computed for ``tcp``."""
    parts = list(capsules) if capsules is not None else arm_capsules(tcp)
    if hook_reach is not None:
        parts.append(hook_capsule(tcp, hook_reach))
    for c in parts:
        distance, s = _segment_distance(camera, point, c.a, c.b)
        if distance <= c.radius + s * half_diagonal:
            return True
    return False


__all__ = ["HOOK_RADIUS", "arm_hides", "hook_capsule"]
