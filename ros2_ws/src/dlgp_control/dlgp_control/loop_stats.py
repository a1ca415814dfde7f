"""Timing of the control loop: rate and jitter in sim time and in wall time, compute time, error.

One sample per control cycle: the sim time it acted on (s), the wall time it started (s, monotonic),
how long it took (s) and the TCP's distance to its setpoint (m).
"""

from __future__ import annotations

import json
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np


def _interval_summary(stamps: Any) -> dict[str, float]:
    """Rate (Hz) and interval statistics (ms) of increasing time stamps (s)."""
    if len(stamps) < 3:
        return {"rate_hz": 0.0}
    array = np.asarray(stamps, dtype=float)
    d = np.diff(array)
    span = float(array[-1] - array[0])
    return {
        "rate_hz": (len(array) - 1) / span if span > 0 else 0.0,
        "interval_mean_ms": 1e3 * float(np.mean(d)),
        "interval_std_ms": 1e3 * float(np.std(d)),
        "interval_p99_ms": 1e3 * float(np.percentile(d, 99)),
        "interval_max_ms": 1e3 * float(np.max(d)),
    }


class LoopStats:
    """Accumulates the last ``capacity`` control-cycle samples and summarises them."""

    def __init__(self, capacity: int = 300_000) -> None:
        self.sim: deque[float] = deque(maxlen=capacity)
        self.wall: deque[float] = deque(maxlen=capacity)
        self.compute: deque[float] = deque(maxlen=capacity)
        self.error: deque[float] = deque(maxlen=capacity)

    def add(self, sim_time: float, wall_start: float, compute: float, error: float) -> None:
        self.sim.append(sim_time)
        self.wall.append(wall_start)
        self.compute.append(compute)
        self.error.append(error)

    def summary(self) -> dict[str, Any]:
        """Rates and jitter in sim and wall time, compute time (ms), cycle count."""
        compute = np.asarray(self.compute) * 1e3
        out: dict[str, Any] = {
            "cycles": len(self.sim),
            "sim": _interval_summary(self.sim),
            "wall": _interval_summary(self.wall),
        }
        if len(compute):
            out["compute_ms"] = {
                "mean": float(np.mean(compute)),
                "p99": float(np.percentile(compute, 99)),
                "max": float(np.max(compute)),
            }
        if len(self.sim) > 1 and len(self.wall) > 1 and self.wall[-1] > self.wall[0]:
            out["real_time_factor"] = (self.sim[-1] - self.sim[0]) / (self.wall[-1] - self.wall[0])
        return out

    def summary_line(self) -> str:
        s = self.summary()
        sim, wall = s["sim"], s["wall"]
        compute = s.get("compute_ms", {})
        return (
            f"cycles {s['cycles']} sim {sim.get('rate_hz', 0.0):.0f} Hz (max gap "
            f"{sim.get('interval_max_ms', 0.0):.1f} ms) wall {wall.get('rate_hz', 0.0):.0f} Hz (std "
            f"{wall.get('interval_std_ms', 0.0):.2f} ms) compute {compute.get('mean', 0.0):.3f} ms"
        )

    def write(self, path: str | Path) -> None:
        """The summary and the raw samples as JSON."""
        doc = {
            "summary": self.summary(),
            "sim": list(self.sim),
            "wall": list(self.wall),
            "compute": list(self.compute),
            "error": list(self.error),
        }
        Path(path).write_text(json.dumps(doc))
