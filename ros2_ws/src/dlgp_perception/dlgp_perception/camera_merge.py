"""Two cameras' tracks as one belief: per object the latest measurement, the main camera's on a tie.

Plain Python, no ROS. Each camera has its own :class:`~dlgp_perception.estimator.BlockPoseEstimator`
(its own detector's biases, depth scale and tracker, whose jump gate and averaging assume one camera's
frames in a row). What the node publishes is, per object, the track of the camera that measured it
last (``last_seen``, s of image time), the second camera's only if more than :data:`SIDE_GRACE_S`
later; where both measured it within that time, or neither ever did, the main camera's. So the second camera changes nothing where the main one sees an
object, and fills in what the main one cannot see (an object under the arm, seen from above).

The estimators' support reasoning (what a block rests on, :mod:`dlgp_perception.stacking`) reads the
same merged belief (:func:`stacked_beliefs`), so that a block one camera cannot see is where the other
last saw it. The second camera measures only objects that rest on something (:func:`side_config`): from
its oblique view a free height from one marker's apparent size was 2-3 cm off along the viewing ray
(a block on the table seen 27 mm from where it was), where the height a support implies is exact.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from dlgp_perception.estimator import EstimatorConfig
from dlgp_perception.stacking import StackedBlock
from dlgp_perception.tracker import TrackedBlock

#: The second camera's track is taken only when it was measured this much later (s of image time) than
#: the main camera's: more than one frame at 30 Hz, so that a frame the main camera misses does not
#: switch an object from one camera's estimate to the other's and back.
SIDE_GRACE_S = 0.05


def _newer(a: float | None, b: float | None, grace: float) -> bool:
    """Whether a stamp ``a`` is more than ``grace`` later than ``b`` (None: never seen, older than any)."""
    if a is None:
        return False
    return b is None or a > b + grace


def freshest(
    main: Sequence[TrackedBlock], side: Sequence[TrackedBlock], grace: float = SIDE_GRACE_S
) -> list[TrackedBlock]:
    """Per object of ``main`` (in its order), ``side``'s track if it was measured more than ``grace``
    (s) later, else ``main``'s.

    ``side`` may lack objects (they are then ``main``'s); objects only in ``side`` are not returned.
    """
    by_name = {t.name: t for t in side}
    out = []
    for track in main:
        other = by_name.get(track.name)
        out.append(other if other is not None and _newer(other.last_seen, track.last_seen, grace) else track)
    return out


def side_config(config: EstimatorConfig) -> EstimatorConfig:
    """The second camera's estimator settings: ``config`` without free-height fits, supports found
    along the markers' rays."""
    return replace(config, free_height=False, supports_along_ray=True)


def stacked_beliefs(tracks: Sequence[TrackedBlock]) -> dict[str, StackedBlock]:
    """The believed boxes of ``tracks`` (centre in world, m; height, m), for stack inference."""
    return {t.name: StackedBlock(t.pose.x, t.pose.y, t.pose.z, t.height) for t in tracks}


__all__ = ["SIDE_GRACE_S", "freshest", "side_config", "stacked_beliefs"]
