"""Numerical blow-ups of a MuJoCo simulation: detected after every step, undone from a snapshot.

Plain Python over ``mujoco``, no ROS. Times in s of sim time, speeds in m/s or rad/s.

A step has blown up when MuJoCo raised one of its instability warnings (``mjWARN_BADQPOS``,
``mjWARN_BADQVEL``, ``mjWARN_BADQACC``: MuJoCo has then already reset the whole state to the model's
rest pose and the time to 0, which is what stopped the camera for good before this guard existed), or
when ``qpos`` or ``qvel`` holds a non-finite value, or when a joint moves faster than
:data:`~dlgp_sim.disturbance_limits.MAX_SPEED`. The check costs two dot products per step.

:class:`NumericalGuard` keeps a snapshot of the physical state (``qpos``, ``qvel``, ``act``, ``ctrl``,
``qacc_warmstart``, and the sim time it was taken at) every ``snapshot_every`` steps that passed the
check, the last ``keep`` of them plus the initial state. :meth:`NumericalGuard.restore` puts the
newest one back (``mj_resetData``, copy, ``mj_forward``) with every applied force cleared; if the
restored state blows up again before a new snapshot is taken, the next restore goes one snapshot
further back, down to the initial state. The clock is *not* put back: the caller sets ``data.time``
to where it would have been, so that sim time, and every rate paced on it, runs on monotonically.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from dlgp_sim.disturbance_limits import MAX_SPEED

#: MuJoCo's warnings that mean the state was unusable (MuJoCo resets the data when it raises them).
INSTABILITY_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)


@dataclass(frozen=True)
class Snapshot:
    """The physical state of ``MjData`` at sim time ``time`` (s)."""

    time: float
    qpos: NDArray[np.float64]
    qvel: NDArray[np.float64]
    act: NDArray[np.float64]
    ctrl: NDArray[np.float64]
    qacc_warmstart: NDArray[np.float64]

    @classmethod
    def of(cls, data: mujoco.MjData) -> Snapshot:
        return cls(
            float(data.time),
            data.qpos.copy(),
            data.qvel.copy(),
            data.act.copy(),
            data.ctrl.copy(),
            data.qacc_warmstart.copy(),
        )


@dataclass(frozen=True)
class BlowUp:
    """One blow-up: when (s of sim time), what was detected, what had been applied just before, which
    pushes were cancelled, and the sim time of the snapshot the state was restored from."""

    time: float
    reason: str
    recent_inputs: tuple[str, ...]
    cancelled: tuple[str, ...]
    restored_from: float

    def describe(self) -> str:
        """One log line."""
        inputs = "; ".join(self.recent_inputs) or "none"
        cancelled = ", ".join(self.cancelled) or "none"
        return (
            f"t={self.time:.3f}: numerical blow-up: {self.reason}; restored the state of "
            f"t={self.restored_from:.3f}, cancelled pushes: {cancelled}; last inputs: {inputs}"
        )


class NumericalGuard:
    """Checks ``data`` after each step and restores it from its snapshots (see the module docstring)."""

    def __init__(
        self, model: mujoco.MjModel, data: mujoco.MjData, snapshot_every: int = 100, keep: int = 3
    ) -> None:
        if snapshot_every < 1 or keep < 1:
            raise ValueError("snapshot_every and keep must be >= 1")
        self.model, self.data = model, data
        self.snapshot_every = snapshot_every
        self._initial = Snapshot.of(data)
        self._snapshots: deque[Snapshot] = deque(maxlen=keep)
        self._steps = 0
        self._restored_since_snapshot = False
        self._warnings = self._warning_counts()

    def _warning_counts(self) -> tuple[int, ...]:
        return tuple(int(self.data.warning[w].number) for w in INSTABILITY_WARNINGS)

    def check(self) -> str | None:
        """Why the state after the last step is broken, or None if it is good (then it may be kept
        as the next snapshot)."""
        counts = self._warning_counts()
        if counts != self._warnings:
            raised = [
                mujoco.mju_warningText(w, int(self.data.warning[w].lastinfo))
                for w, now, seen in zip(INSTABILITY_WARNINGS, counts, self._warnings, strict=True)
                if now != seen
            ]
            self._warnings = counts
            return "MuJoCo: " + " ".join(raised)
        speed2 = float(self.data.qvel @ self.data.qvel)
        if not math.isfinite(speed2) or not math.isfinite(float(self.data.qpos @ self.data.qpos)):
            return "non-finite joint positions or velocities"
        if speed2 > MAX_SPEED**2:
            dof = int(np.argmax(np.abs(self.data.qvel)))
            return f"speed {abs(float(self.data.qvel[dof])):.3g} of dof {dof} above {MAX_SPEED:g}"
        self._steps += 1
        if self._steps % self.snapshot_every == 0:
            self._snapshots.append(Snapshot.of(self.data))
            self._restored_since_snapshot = False
        return None

    def restore(self) -> float:
        """Put the newest trusted snapshot back (forces cleared, ``mj_forward`` done); the sim time it
        was taken at. ``data.time`` is left for the caller to set."""
        if self._restored_since_snapshot and self._snapshots:
            self._snapshots.pop()  # it blew up again from there: go further back
        snapshot = self._snapshots[-1] if self._snapshots else self._initial
        data = self.data
        mujoco.mj_resetData(self.model, data)
        data.qpos[:] = snapshot.qpos
        data.qvel[:] = snapshot.qvel
        data.act[:] = snapshot.act
        data.ctrl[:] = snapshot.ctrl
        data.qacc_warmstart[:] = snapshot.qacc_warmstart
        data.xfrc_applied[:] = 0.0
        data.qfrc_applied[:] = 0.0
        mujoco.mj_forward(self.model, data)
        self._restored_since_snapshot = True
        self._steps = 0
        self._warnings = self._warning_counts()
        return snapshot.time
