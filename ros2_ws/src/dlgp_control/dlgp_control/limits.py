"""Torque and torque-rate limits of the real Franka applied to every command.

The Franka rejects commands above 87/87/87/87/12/12/12 N·m or changing faster than 1000 N·m/s; the
limiter clips the rate first (relative to the last command sent) and then the magnitude, so that the
command it returns is always one the real robot would accept.
"""

from __future__ import annotations

import numpy as np
from dlgp_description.panda import TAU_MAX, TAU_RATE_MAX

from dlgp_control.panda import Vec


class TorqueLimiter:
    """Clips joint torques (N·m) to ``tau_max`` and their rate of change to ``rate_max`` (N·m/s)."""

    def __init__(self, tau_max: Vec | None = None, rate_max: float = TAU_RATE_MAX) -> None:
        self.tau_max: Vec = np.array(TAU_MAX if tau_max is None else tau_max, dtype=float)
        self.rate_max = float(rate_max)
        self.last: Vec | None = None

    def reset(self, tau: Vec | None = None) -> None:
        """Forget the last command (the next one is rate-limited from ``tau``, or not at all)."""
        self.last = None if tau is None else np.array(tau, dtype=float)

    def __call__(self, tau: Vec, dt: float) -> Vec:
        """The command to send now, ``dt`` (s) after the last one."""
        out = np.array(tau, dtype=float)
        if not np.all(np.isfinite(out)):
            raise ValueError("torque command is not finite")
        if self.last is not None:
            step = self.rate_max * max(dt, 0.0)
            out = np.clip(out, self.last - step, self.last + step)
        out = np.clip(out, -self.tau_max, self.tau_max)
        self.last = out
        return out
