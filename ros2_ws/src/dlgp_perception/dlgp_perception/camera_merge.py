"""Two cameras' tracks as one belief: the main camera's poses, confirmed or corrected by the side camera.

Plain Python, no ROS. Each camera has its own :class:`~dlgp_perception.estimator.BlockPoseEstimator`
(its own detector's biases, depth scale and tracker, whose jump gate and averaging assume one camera's
frames in a row). What the node publishes is, per object (:func:`freshest`):

- the main camera's track, unless the side camera measured the object more than :data:`SIDE_GRACE_S`
  later (a frame the main camera misses switches nothing);
- if it did, and its pose is within :data:`SIDE_AGREE_M` and :data:`SIDE_AGREE_RAD` of the main
  camera's, the main camera's pose *confirmed*: stamped with the side camera's time (the object is
  still there, seen now). The main camera, looking down from above, measures to a fraction of a
  millimetre; the side camera's oblique view to a few (up to 7 mm on an 8-block tower,
  ``dlgp_bench.perception.side_view``), which as the place target on a tall tower, under the hand
  that hides it from above, had toppled the tower in a closed-loop episode;
- otherwise (the object moved, or the main camera never saw it) the side camera's track.

So the side camera keeps the poses of what the arm hides from above fresh, and shows where such an
object went when it is moved, without replacing a good pose by a worse one.

The estimators' support reasoning (what a block rests on, :mod:`dlgp_perception.stacking`) reads the
same merged belief (:func:`stacked_beliefs`), so that a block one camera cannot see is where the other
last saw it. The second camera measures only objects that rest on something and show their top
marker (:func:`side_config`): from its oblique view a free height from one marker's apparent size was
2-3 cm off along the viewing ray (a block on the table seen 27 mm from where it was), where the height
a support implies is exact.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

from dlgp_interfaces.transforms import wrap_angle

from dlgp_perception.estimator import EstimatorConfig
from dlgp_perception.tracker import TrackedBlock, stacked_beliefs

#: The second camera's track counts only when it was measured this much later (s of image time) than
#: the main camera's: more than one frame at 30 Hz, less than a planner cycle.
SIDE_GRACE_S = 0.05
#: Within this distance (m, centres) and yaw (rad) the side camera's pose confirms the main camera's:
#: the planner's own tolerance for a block where its plan expects it (2 cm; 5 deg there, 10 deg here,
#: the side camera's yaw being the less sure).
SIDE_AGREE_M = 0.02
SIDE_AGREE_RAD = math.radians(10.0)


def _newer(a: float | None, b: float | None, grace: float) -> bool:
    """Whether a stamp ``a`` is more than ``grace`` later than ``b`` (None: never seen, older than any)."""
    if a is None:
        return False
    return b is None or a > b + grace


def _agree(main: TrackedBlock, side: TrackedBlock, agree_m: float, agree_rad: float) -> bool:
    a, b = main.pose, side.pose
    close = math.dist((a.x, a.y, a.z), (b.x, b.y, b.z)) <= agree_m
    return close and abs(wrap_angle(a.yaw - b.yaw)) <= agree_rad


def freshest(
    main: Sequence[TrackedBlock],
    side: Sequence[TrackedBlock],
    grace: float = SIDE_GRACE_S,
    agree_m: float = SIDE_AGREE_M,
    agree_rad: float = SIDE_AGREE_RAD,
) -> list[TrackedBlock]:
    """Per object of ``main`` (in its order) the merged track of the module docstring: ``main``'s; its
    pose stamped with ``side``'s time when ``side`` measured it more than ``grace`` (s) later within
    ``agree_m`` (m) and ``agree_rad`` (rad); else, when ``side`` is that much later, ``side``'s.

    ``side`` may lack objects (they are then ``main``'s); objects only in ``side`` are not returned.
    """
    by_name = {t.name: t for t in side}
    out = []
    for track in main:
        other = by_name.get(track.name)
        if other is None or not _newer(other.last_seen, track.last_seen, grace):
            out.append(track)
        elif track.last_seen is not None and _agree(track, other, agree_m, agree_rad):
            out.append(replace(track, last_seen=other.last_seen, seen=other.seen))
        else:
            out.append(other)
    return out


def side_config(config: EstimatorConfig) -> EstimatorConfig:
    """The second camera's estimator settings: ``config`` without free-height fits, supports found
    along the markers' rays, no object from side markers alone."""
    return replace(config, free_height=False, supports_along_ray=True)


__all__ = ["SIDE_AGREE_M", "SIDE_AGREE_RAD", "SIDE_GRACE_S", "freshest", "side_config", "stacked_beliefs"]
