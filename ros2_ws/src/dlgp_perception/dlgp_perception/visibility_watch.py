"""Why a block goes unmeasured: per frame, what became of each block, and a line once it stays so.

Plain Python, no ROS. The planner treats a pose older than its ``max_age`` as unknown and waits, so a
block that the camera stops measuring stalls the loop; the cause then has to be in the log, not
guessed afterwards (closed loop, Tower-8 seed 1 under ``on_base``: a block set down by the arm was not
measured again for 80 s, and nothing said whether its marker was not found, found too small, or
found and then rejected by the fit or held back by the tracker). For every frame
(:class:`~dlgp_perception.estimator.FrameResult`), each object is in one :data:`OUTCOMES`:

- ``measured``: the tracker took the frame's pose;
- ``held back``: the fit was accepted but the tracker held it back as a jump (to be confirmed by the
  next frame, :mod:`dlgp_perception.tracker`);
- ``rejected: REASON``: its marker was found and the estimator rejected the fit (the reason it gives);
- ``too small``: its marker was found, every side shorter than the estimator's ``min_side_px``;
- ``not found``: no marker of its id in the image (hidden, out of view, or missed by the detector).

:meth:`VisibilityWatch.update` returns a line for each object that has gone ``unmeasured_s`` (s of
image time) without being measured, counting the outcomes since it was last measured, and one when it
is measured again after such a line. Times in s (image stamps).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field

from dlgp_perception.estimator import FrameResult

OUTCOMES = ("measured", "held back", "rejected", "too small", "not found")
"""What a frame made of an object (``rejected`` carries the estimator's reason)."""


def frame_outcomes(
    result: FrameResult, names: Iterable[str], ids: dict[str, int], min_side_px: float
) -> dict[str, str]:
    """Each object's outcome in ``result`` (see the module docstring); ``ids``: marker id by name."""
    found: dict[int, float] = {}
    for det in result.detections:
        found[det.marker_id] = max(found.get(det.marker_id, 0.0), det.min_edge_px)
    tracks = {t.name: t for t in result.tracks}
    out = {}
    for name in names:
        if name in result.fits:
            track = tracks.get(name)
            out[name] = "measured" if track is not None and track.seen else "held back"
        elif name in result.rejected:
            out[name] = f"rejected: {result.rejected[name]}"
        elif ids[name] in found:
            out[name] = "too small" if found[ids[name]] < min_side_px else "rejected: no fit"
        else:
            out[name] = "not found"
    return out


@dataclass
class _Gap:
    """An object's run of frames without a measurement: since (s), outcomes counted, reported yet."""

    since: float
    outcomes: Counter[str] = field(default_factory=Counter)
    reported: bool = False


class VisibilityWatch:
    """The objects of a scene watched frame by frame; lines to log when one stays unmeasured."""

    def __init__(self, ids: dict[str, int], min_side_px: float, unmeasured_s: float = 2.0) -> None:
        if not unmeasured_s > 0.0:
            raise ValueError(f"unmeasured_s must be > 0 s, got {unmeasured_s}")
        self.ids = dict(ids)
        self.min_side_px = min_side_px
        self.unmeasured_s = unmeasured_s
        self._gaps: dict[str, _Gap] = {}
        self._last_stamp = -math.inf

    def update(self, result: FrameResult) -> list[str]:
        """Fold in one frame; the lines to log now (an object unmeasured for ``unmeasured_s``, once per
        gap, or measured again after such a gap)."""
        lines = []
        if result.stamp < self._last_stamp:  # the clock went back (a restarted sim): gaps start again
            self._gaps.clear()
        self._last_stamp = result.stamp
        for name, outcome in frame_outcomes(result, self.ids, self.ids, self.min_side_px).items():
            gap = self._gaps.get(name)
            if outcome == "measured":
                if gap is not None and gap.reported:
                    lines.append(f"{name} measured again after {result.stamp - gap.since:.1f} s")
                self._gaps.pop(name, None)
                continue
            if gap is None:
                gap = self._gaps[name] = _Gap(result.stamp)
            gap.outcomes[outcome] += 1
            if not gap.reported and result.stamp - gap.since >= self.unmeasured_s:
                gap.reported = True
                counts = ", ".join(f"{what} {n}" for what, n in gap.outcomes.most_common())
                lines.append(
                    f"{name} not measured for {result.stamp - gap.since:.1f} s (since t = {gap.since:.2f} s); "
                    f"frames since: {counts}"
                )
        return lines

    def unmeasured(self) -> dict[str, float]:
        """The objects in a gap now and the stamp (s) it began."""
        return {name: gap.since for name, gap in self._gaps.items()}


__all__ = ["OUTCOMES", "VisibilityWatch", "frame_outcomes"]
