"""Stack inference from heights: what a seen block rests on, and so the height of its centre.

A block rests flat on the table (top at z = 0) or centred on another block, whose top is at that block's
centre height plus half its height. A freely fitted centre height (m, world z, noisy by a few mm) is
snapped to the nearest such support under the block, which fixes the block's top plane; a block far
from every support (in the gripper, falling) is left unsnapped. Lengths in m, world frame.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

TABLE = "table"


@dataclass(frozen=True)
class SupportCandidate:
    """Something a block may rest on: ``name`` (a block or :data:`TABLE`) and its top height (m)."""

    name: str
    top_z: float


@dataclass(frozen=True)
class StackedBlock:
    """Where another block is believed to be: centre (x, y, z) in m and its height (m)."""

    x: float
    y: float
    z: float
    height: float

    @property
    def top_z(self) -> float:
        return self.z + self.height / 2.0


def support_candidates(
    x: float, y: float, size: float, others: Mapping[str, StackedBlock], overlap: float = 0.5
) -> list[SupportCandidate]:
    """The table and every other block whose centre is within ``overlap * size`` of (x, y)."""
    out = [SupportCandidate(TABLE, 0.0)]
    for name, other in others.items():
        if math.hypot(other.x - x, other.y - y) <= overlap * size:
            out.append(SupportCandidate(name, other.top_z))
    return out


def snap_to_support(
    z_free: float, height: float, candidates: list[SupportCandidate], tolerance: float
) -> tuple[SupportCandidate, float] | None:
    """The support whose implied centre height is nearest ``z_free`` and within ``tolerance`` (m).

    Returns the candidate and the snapped centre height ``top_z + height / 2``, or None when the block
    rests on none of them.
    """
    best: tuple[SupportCandidate, float] | None = None
    best_err = tolerance
    for cand in candidates:
        z = cand.top_z + height / 2.0
        err = abs(z - z_free)
        if err <= best_err:
            best, best_err = (cand, z), err
    return best
