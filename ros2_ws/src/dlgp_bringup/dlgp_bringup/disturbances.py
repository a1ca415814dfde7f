"""Disturbances of the simulated scene as plain records, and where each one puts a body (no ROS).

Three kinds, sent to ``sim_node`` on ``/sim/teleport`` and ``/sim/wrench`` (docs/spec/ros-graph.md):

- :class:`Teleport` puts a block or the tool at (x, y) in ``world``, resting on the table (centre at
  half its height), with a yaw (rad; unset: the yaw it has now), at rest.
- :class:`Push` pushes a body with a horizontal force (N, world axes) for ``duration`` s of sim time.
- :class:`Knock` takes a block off its support: a **teleport beside its column**, to the table at
  :data:`KNOCK_GAP` beyond the column's footprint, on the first free side of four (see
  :func:`knock_target`). A teleport rather than a sideways push, because a push's outcome depends on
  friction and on what the block stands on; a knocked block always lands flat, visible and in one piece.

World frame = robot base frame (x forward, y left, z up), table top at z = 0, SI units.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

#: Clearance (m) between a knocked block's footprint and its old column's.
KNOCK_GAP = 0.03


class DisturbanceError(ValueError):
    """A disturbance that cannot be sent; the message says why (unknown body, a non-finite number...)."""


def finite(value: float, what: str) -> float:
    """``value`` as a float, or :class:`DisturbanceError` naming ``what`` if it is not a finite number."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise DisturbanceError(f"{what} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise DisturbanceError(f"{what} must be finite, got {value!r}")
    return number


@dataclass(frozen=True)
class Teleport:
    """Put ``body`` at (``x``, ``y``) m in world on the table, with ``yaw`` rad (None: keep its yaw)."""

    body: str
    x: float
    y: float
    yaw: float | None = None

    def __post_init__(self) -> None:
        finite(self.x, "teleport x")
        finite(self.y, "teleport y")
        if self.yaw is not None:
            finite(self.yaw, "teleport yaw")

    def describe(self) -> str:
        yaw = "" if self.yaw is None else f" yaw {self.yaw:.3f} rad"
        return f"teleport {self.body} to ({self.x:.3f}, {self.y:.3f}) m{yaw}"


@dataclass(frozen=True)
class Push:
    """Push ``body`` at its centre of mass with (``fx``, ``fy``) N in world axes for ``duration`` s."""

    body: str
    fx: float
    fy: float
    duration: float = 0.2

    def __post_init__(self) -> None:
        finite(self.fx, "push fx")
        finite(self.fy, "push fy")
        if finite(self.duration, "push duration") <= 0.0:
            raise DisturbanceError(f"push duration must be positive, got {self.duration}")

    def describe(self) -> str:
        return f"push {self.body} with ({self.fx:.2f}, {self.fy:.2f}) N for {self.duration:.2f} s"


@dataclass(frozen=True)
class Knock:
    """Take block ``body`` off its support: a teleport beside its column (:func:`knock_target`)."""

    body: str

    def describe(self) -> str:
        return f"knock {self.body} off its support (teleport beside its column)"


Disturbance = Teleport | Push | Knock


@dataclass(frozen=True)
class BodyState:
    """What a disturbance needs to know of a body: centre (m, world), yaw (rad), footprint side and
    height (m) (a ground-truth marker's ``scale``: size, size, height; the tool: its handle)."""

    position: tuple[float, float, float]
    yaw: float
    size: float
    height: float


def check_body(body: str, bodies: Mapping[str, BodyState]) -> BodyState:
    """The state of ``body``, or :class:`DisturbanceError` listing the bodies there are."""
    if body not in bodies:
        raise DisturbanceError(f"unknown body {body!r}: the scene has {sorted(bodies)}")
    return bodies[body]


def resting_position(state: BodyState, x: float, y: float) -> tuple[float, float, float]:
    """Centre (m) of a body of ``state``'s height resting on the table at (x, y)."""
    return (x, y, state.height / 2.0)


def knock_target(body: str, bodies: Mapping[str, BodyState]) -> tuple[float, float]:
    """(x, y) on the table where :class:`Knock` puts ``body``: beside its column.

    Candidates lie at ``size + KNOCK_GAP`` from the column's centre, in this order: to the left of the
    line from the robot base to the column (counter-clockwise), to its right, toward the base, away
    from it. The first whose footprint (circumscribed circle) is clear of every other body's on the
    table is taken; :class:`DisturbanceError` if none is clear.
    """
    state = check_body(body, bodies)
    cx, cy = state.position[0], state.position[1]
    radial = math.atan2(cy, cx)
    step = state.size + KNOCK_GAP
    directions = (radial + math.pi / 2.0, radial - math.pi / 2.0, radial + math.pi, radial)
    for angle in directions:
        spot = (cx + step * math.cos(angle), cy + step * math.sin(angle))
        clear = True
        for name, other in bodies.items():
            if name == body:
                continue
            reach = (state.size + other.size) / math.sqrt(2.0) + 0.005
            if math.dist(spot, (other.position[0], other.position[1])) < reach:
                clear = False
                break
        if clear:
            return spot
    raise DisturbanceError(f"no free spot beside {body!r}: every side of its column is taken")


@dataclass(frozen=True)
class PlacedTeleport:
    """A teleport resolved against the scene: ``body`` to ``position`` (m) with ``yaw`` (rad)."""

    body: str
    position: tuple[float, float, float]
    yaw: float


def resolve_teleport(disturbance: Teleport | Knock, bodies: Mapping[str, BodyState]) -> PlacedTeleport:
    """The pose a teleport or a knock gives its body, from the bodies' current states."""
    state = check_body(disturbance.body, bodies)
    if isinstance(disturbance, Knock):
        x, y = knock_target(disturbance.body, bodies)
        return PlacedTeleport(disturbance.body, resting_position(state, x, y), state.yaw)
    yaw = state.yaw if disturbance.yaw is None else disturbance.yaw
    return PlacedTeleport(disturbance.body, resting_position(state, disturbance.x, disturbance.y), yaw)


def parse_numbers(values: Sequence[str], names: Sequence[str]) -> list[float]:
    """Command-line numbers, each finite (:class:`DisturbanceError` naming the bad one)."""
    return [finite(_to_float(v, n), n) for v, n in zip(values, names, strict=True)]


def _to_float(text: str, name: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise DisturbanceError(f"{name} must be a number, got {text!r}") from None
