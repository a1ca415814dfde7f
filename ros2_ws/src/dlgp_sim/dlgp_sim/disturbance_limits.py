"""The largest disturbances the simulator accepts, and where a teleported body may go.

Plain Python, no ROS. Forces in N, torques in N·m, times in s of sim time, lengths in m, world frame
(z up, table top at z = 0).

Why these values (the scene's blocks are 800 kg/m³; a 5 cm cube weighs 0.1 kg, μ = 0.6 on the table):
a 5 cm cube pushed at its centre slides at μ m g = 0.59 N and tips at m g · size / height = 0.98 N;
a pure torque about a bottom edge tips it at m g · size / 2 = 0.025 N·m. The limits are an order of
magnitude above that for the force and twice it for the torque: every push that knocks a block over,
slides it across the table or throws it off is allowed, while the absurd (1e9 N, 1e12 N·m, which made
MuJoCo's accelerations overflow) is refused. A push lasts at most 1 s (5 x the default 0.2 s); at the
limits, the lightest block of the generators (a 3 cm cube, 0.022 kg) leaves the table at 460 m/s and
spins at up to 1.5e4 rad/s, 60 x below :data:`MAX_SPEED`: a push inside the limits never trips the
numerical guard (``tests/sim/test_sim_faults.py`` checks it).
"""

from __future__ import annotations

from dataclasses import dataclass

#: Largest force (N, Euclidean norm) of one /sim/wrench push: 10 x what tips a 5 cm block.
MAX_WRENCH_FORCE = 10.0
#: Largest torque (N·m, Euclidean norm) of one push: 2 x what tips a 5 cm block about an edge.
MAX_WRENCH_TORQUE = 0.05
#: Longest push (s of sim time): 5 x the default ``wrench_duration``.
MAX_WRENCH_DURATION = 1.0

#: Highest a teleported body's centre may be put above the table top (m): well above any stack the
#: generators make (8 blocks of 6 cm) and the arm's reach.
MAX_TELEPORT_HEIGHT = 1.0
#: Overlap (m) a teleported body may have with the table, the robot or another body: contact-solver
#: depth of a body resting on another, not a body put inside one.
TELEPORT_PENETRATION = 0.001

#: A joint speed (m/s or rad/s, any degree of freedom) above this is a numerical blow-up, not motion:
#: the fastest push inside the limits stays 60 x below it (MuJoCo itself steps such spins stably).
MAX_SPEED = 1e6


@dataclass(frozen=True)
class TeleportBox:
    """Where a teleported body's centre may go: over the table (its x-y footprint, m) and between the
    table top and :data:`MAX_TELEPORT_HEIGHT` (the body itself must also be clear of the table)."""

    x: tuple[float, float]
    y: tuple[float, float]
    z: tuple[float, float] = (0.0, MAX_TELEPORT_HEIGHT)

    def outside(self, position: tuple[float, float, float]) -> str | None:
        """Why ``position`` (m, world) is outside the box, or None if it is inside."""
        for axis, value, (low, high) in zip("xyz", position, (self.x, self.y, self.z), strict=True):
            if not low <= value <= high:
                return f"{axis} = {value:.4g} m is outside the teleport box [{low:.3f}, {high:.3f}]"
        return None
