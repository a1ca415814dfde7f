"""Block tracking: last pose and time last seen, jump rejection, immediate update on reappearance.

Every block of the problem has a track from the start, initialised from the problem file (``last_seen``
None until the camera has measured it). Per frame:

- a block that is not measured keeps its pose and ``last_seen`` (it is under the gripper, lower in a
  stack or out of view);
- a block measured after at least one frame unseen (or never measured before) takes the measurement at
  once: this is how a disturbed block becomes visible to the planner;
- a block seen in the previous frame too (or measured from side markers only) takes a measurement within
  the jump gate (``jump_m`` /
  ``jump_rad`` from its pose) at once; one outside the gate is held back and taken only when the next
  frame confirms it (within ``confirm_m`` / ``confirm_rad``), so one bad detection never moves a block and
  a real jump (a teleport) shows after two frames;
- accepted measurements of a block that has not moved are averaged (:class:`FrameAverager`).

Poses in the world frame (m, rad); times in s (the image stamps).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace

from dlgp_interfaces.transforms import wrap_angle

from dlgp_perception.fusion import FlatPose, FrameAverager
from dlgp_perception.stacking import StackedBlock


@dataclass(frozen=True)
class Measurement:
    """One frame's estimate of a block: pose, what it rests on (None: nothing), fit error (px).

    ``strong``: from a top marker; a measurement from side markers only (whose height is less sure) is
    never taken at once when it is far from the track: it must be confirmed by the next frame.
    """

    pose: FlatPose
    support: str | None
    rms_px: float
    strong: bool = True


@dataclass(frozen=True)
class TrackedBlock:
    """A block as the tracker believes it is.

    ``last_seen``: stamp (s) of the last image that measured it, None if only known from the problem
    file; ``support``: "table", the name of the block it rests on, or None (not resting, or unknown);
    ``seen``: measured in the latest frame.
    """

    name: str
    marker_id: int
    size: float
    height: float
    pose: FlatPose
    support: str | None
    last_seen: float | None
    seen: bool


@dataclass(frozen=True)
class TrackerConfig:
    """Gates of the tracker (m, rad) and the static averaging (see module docstring)."""

    jump_m: float = 0.03
    jump_rad: float = math.radians(20.0)
    confirm_m: float = 0.01
    confirm_rad: float = math.radians(8.0)
    still_m: float = 0.002
    still_rad: float = math.radians(1.5)
    average_window: int = 15


def stacked_beliefs(tracks: Iterable[TrackedBlock]) -> dict[str, StackedBlock]:
    """The believed boxes of ``tracks`` (centre in world, m; height, m), for stack inference."""
    return {t.name: StackedBlock(t.pose.x, t.pose.y, t.pose.z, t.height) for t in tracks}


def _close(a: FlatPose, b: FlatPose, tol_m: float, tol_rad: float) -> bool:
    d = math.dist((a.x, a.y, a.z), (b.x, b.y, b.z))
    return d <= tol_m and abs(wrap_angle(a.yaw - b.yaw)) <= tol_rad


class _Track:
    def __init__(self, spec: TrackedBlock, config: TrackerConfig) -> None:
        self.state = spec
        self.averager = FrameAverager(config.still_m, config.still_rad, config.average_window)
        self.seen_last_frame = False
        self.pending: FlatPose | None = None


class Tracker:
    """The tracks of all blocks of a scene, updated one frame at a time."""

    def __init__(self, initial: Iterable[TrackedBlock], config: TrackerConfig | None = None) -> None:
        self.config = config or TrackerConfig()
        self._tracks = {b.name: _Track(b, self.config) for b in initial}
        self.rejected = 0

    @property
    def blocks(self) -> list[TrackedBlock]:
        """Current belief of every block, in the order given at construction."""
        return [t.state for t in self._tracks.values()]

    def block(self, name: str) -> TrackedBlock:
        return self._tracks[name].state

    def stacked(self, exclude: str | None = None) -> dict[str, StackedBlock]:
        """The believed boxes of all blocks but ``exclude``, for stack inference."""
        return stacked_beliefs(t.state for name, t in self._tracks.items() if name != exclude)

    def accept_measurement(self, name: str, stamp: float, m: Measurement) -> bool:
        """Fold one block's measurement of the frame at ``stamp`` (s); False if held back as a jump."""
        track = self._tracks[name]
        cfg = self.config
        s = track.state
        gated = (track.seen_last_frame and s.last_seen is not None) or not m.strong
        track.seen_last_frame = True
        if gated and not _close(m.pose, s.pose, cfg.jump_m, cfg.jump_rad):
            if track.pending is None or not _close(m.pose, track.pending, cfg.confirm_m, cfg.confirm_rad):
                track.pending = m.pose
                self.rejected += 1
                track.state = replace(s, seen=False)
                return False
            track.averager.reset()
        track.pending = None
        pose = track.averager.add(m.pose)
        track.state = TrackedBlock(s.name, s.marker_id, s.size, s.height, pose, m.support, stamp, True)
        return True

    def end_frame(self, measured: Iterable[str]) -> None:
        """Mark the blocks not in ``measured`` as unseen in this frame (they keep their pose)."""
        done = set(measured)
        for name, track in self._tracks.items():
            if name not in done:
                track.seen_last_frame = False
                track.pending = None
                if track.state.seen:
                    track.state = replace(track.state, seen=False)

    def update(self, stamp: float, measurements: Mapping[str, Measurement]) -> None:
        """One frame: every measured block through :meth:`accept_measurement`, the others unseen."""
        for name, m in measurements.items():
            self.accept_measurement(name, stamp, m)
        self.end_frame(measurements)
