"""Velocity of a moving TCP target, estimated from its recent positions, for the OSC's feed-forward.

A target given in the frame of a block moves when the block moves, but only in steps: it is
re-resolved every control cycle (1 kHz) from poses that arrive at the camera's rate (30 Hz), so it
holds still for 33 ms and then jumps by the block's motion since the last image. Differencing two
cycles would give spikes; the least-squares slope of the positions over a window of several images
gives the block's velocity with about half a window of lag. Positions in m (world frame), times in s
(sim time), velocities in m/s.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from dlgp_control.panda import Vec


class TargetVelocity:
    """Least-squares linear velocity of a target over the last ``window`` s of its positions.

    The estimate is zero until the samples span ``min_span`` s, after a jump of more than ``jump`` m
    between two consecutive samples (a new phase or action, a teleported block: the history describes
    another target), and below ``deadband`` m/s (pose noise of a block at rest). It is capped at
    ``max_speed``.
    """

    def __init__(
        self,
        window: float = 0.15,
        min_span: float = 0.06,
        jump: float = 0.02,
        deadband: float = 0.005,
        max_speed: float = 0.5,
    ) -> None:
        if not 0.0 < min_span <= window:
            raise ValueError("need 0 < min_span <= window")
        self.window, self.min_span, self.jump = window, min_span, jump
        self.deadband, self.max_speed = deadband, max_speed
        self._times: deque[float] = deque()
        self._positions: deque[Vec] = deque()

    def reset(self) -> None:
        """Forget the history (the target is not a moving object any more)."""
        self._times.clear()
        self._positions.clear()

    def update(self, t: float, position: Vec) -> Vec:
        """Add the target's position (3,) at time ``t`` and return its estimated velocity (3,)."""
        p = np.asarray(position, dtype=float)
        if self._times and (
            t < self._times[-1] or float(np.linalg.norm(p - self._positions[-1])) > self.jump
        ):
            self.reset()
        self._times.append(t)
        self._positions.append(p)
        while t - self._times[0] > self.window:
            self._times.popleft()
            self._positions.popleft()
        zero = np.zeros(3)
        if t - self._times[0] < self.min_span:
            return zero
        ts = np.fromiter(self._times, dtype=float, count=len(self._times))
        ps = np.array(self._positions)
        tc = ts - ts.mean()
        velocity: Vec = (tc @ (ps - ps.mean(axis=0))) / float(tc @ tc)
        speed = float(np.linalg.norm(velocity))
        if speed < self.deadband:
            return zero
        if speed > self.max_speed:
            velocity = velocity * (self.max_speed / speed)
        return velocity
