"""Health of a node on the ROS convention: ``diagnostic_msgs/DiagnosticArray`` on ``/diagnostics``.

The nodes keep plain-Python records of their health and turn them into one message a second:

- :class:`RateMeter`: events per second over a sliding window (wall time, ``time.monotonic`` s by
  default, so that it tells what a listener sees even when the sim runs slower than real time);
- :class:`RejectionCounter`: rejected messages counted per topic and per reason (the reason with its
  numbers blanked, so that "force 1e+09 N" and "force 5e+08 N" are one reason; at most
  :data:`MAX_REASONS` reasons per topic, the rest under ``other``), and the messages each topic's
  callback received (:func:`count_received` puts the count in front of every subscription of a node),
  so that a reader can tell "rejected" from "lost in transport before the node saw it";
- :class:`RejectionLog`: what a node does with a message it ignores: the reason cut to
  :data:`MAX_REASON_CHARS` (:func:`clip_reason`), counted in a :class:`RejectionCounter` and logged,
  throttled (:class:`~dlgp_interfaces.ros.throttled_log.ThrottledLog`);
- :class:`Health`: one status (a name such as ``sim_node: physics``, a :class:`Level`, a message, and
  key/value pairs), and :func:`diagnostic_array` to make the message of several.

A status's level is the worst of what it reports: :meth:`Health.worsen` keeps the worst level and
joins the messages. Levels are ``DiagnosticStatus``'s: OK, WARN, ERROR (and STALE, unused here).
``hardware_id`` is the node's name.
"""

from __future__ import annotations

import re
import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from dlgp_interfaces.ros.throttled_log import ThrottledLog, WarningLogger

#: Distinct reasons kept per topic by :class:`RejectionCounter`; further ones count as ``other``.
MAX_REASONS = 16
#: Longest reason (characters) a log line or a diagnostic key quotes: a 1 MB name stays out.
MAX_REASON_CHARS = 300
#: The topic every node publishes its health on, once a second.
DIAGNOSTICS_TOPIC = "/diagnostics"
#: Period (s, wall time) of the /diagnostics messages.
DIAGNOSTICS_PERIOD_S = 1.0

_NUMBER = re.compile(r"[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|\bnan\b|\binf\b)", re.IGNORECASE)


class Level(IntEnum):
    """``diagnostic_msgs/DiagnosticStatus`` levels."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


class RateMeter:
    """Events per second over the last ``window_s`` seconds of ``clock`` (the window starts at the first
    call of :meth:`tick` or at construction, whichever is later, so a meter younger than its window
    divides by its age)."""

    def __init__(self, window_s: float = 2.0, clock: Callable[[], float] = time.monotonic) -> None:
        if not window_s > 0.0:
            raise ValueError(f"rate window must be > 0 s, got {window_s}")
        self.window_s = window_s
        self._clock = clock
        self._start = clock()
        self._times: deque[float] = deque()
        self.total = 0
        self.last: float | None = None
        """Clock time of the last event (None before the first)."""

    def tick(self) -> None:
        """One event now."""
        now = self._clock()
        self._times.append(now)
        self.total += 1
        self.last = now
        self._drop(now)

    def _drop(self, now: float) -> None:
        while self._times and self._times[0] <= now - self.window_s:
            self._times.popleft()

    def rate(self) -> float:
        """Events per second (Hz) over the window ending now."""
        now = self._clock()
        self._drop(now)
        span = min(self.window_s, now - self._start)
        return len(self._times) / span if span > 0.0 else 0.0

    def age(self) -> float | None:
        """Seconds since the last event (None before the first)."""
        return None if self.last is None else self._clock() - self.last


def reason_key(reason: str) -> str:
    """``reason`` with every number (and nan, inf) replaced by ``#``: one key for one kind of fault."""
    return _NUMBER.sub("#", reason)


@dataclass
class RejectionCounter:
    """Rejected messages by topic and by reason (:func:`reason_key`), and received messages by topic."""

    counts: dict[str, dict[str, int]] = field(default_factory=dict)
    received: dict[str, int] = field(default_factory=dict)
    """Messages each topic's callback was called with (:meth:`take`), rejected ones included."""
    reported: int = 0
    """The total at the last :meth:`report`."""

    def take(self, topic: str) -> None:
        """One message of ``topic`` reached the node's callback."""
        self.received[topic] = self.received.get(topic, 0) + 1

    def add(self, topic: str, reason: str) -> None:
        reasons = self.counts.setdefault(topic, {})
        key = reason_key(reason)
        if key not in reasons and len(reasons) >= MAX_REASONS:
            key = "other"
        reasons[key] = reasons.get(key, 0) + 1

    def total(self, topic: str | None = None) -> int:
        """Rejections of ``topic``, or of every topic."""
        if topic is not None:
            return sum(self.counts.get(topic, {}).values())
        return sum(sum(r.values()) for r in self.counts.values())

    def values(self) -> dict[str, str]:
        """Key/value pairs: ``received TOPIC`` (for the topics :meth:`take` saw), ``rejected TOPIC`` (the
        count, 0 for a topic received and never rejected) and ``rejected TOPIC: REASON`` (each count)."""
        out: dict[str, str] = {}
        for topic in sorted(self.received):
            out[f"received {topic}"] = str(self.received[topic])
        for topic in sorted(self.counts.keys() | self.received.keys()):
            out[f"rejected {topic}"] = str(self.total(topic))
            if topic not in self.counts:
                continue
            for reason, count in sorted(self.counts[topic].items(), key=lambda item: -item[1]):
                out[f"rejected {topic}: {reason}"] = str(count)
        return out

    def report(self, health: Health) -> None:
        """Put the counts into ``health`` (:meth:`values` and the total), WARN if any came since the
        last report."""
        health.values.update(self.values())
        total = self.total()
        health.put("rejected", total)
        if total > self.reported:
            health.worsen(Level.WARN, f"{total - self.reported} message(s) rejected in the last period")
        self.reported = total


def count_received(node: Node, counter: RejectionCounter) -> int:
    """Put ``counter.take(topic)`` in front of the callback of every subscription ``node`` has now (its
    ``/clock`` one included, and a :func:`~dlgp_interfaces.ros.sim_clock.guard_clock` wrapper already
    there); returns how many. Call it at the end of the node's ``__init__``, like ``guard_clock`` (the
    executors read a subscription's ``callback`` at every message)."""
    subscriptions = list(node.subscriptions)
    for sub in subscriptions:
        inner = sub.callback
        topic = sub.topic_name

        def counted(msg: Any, inner: Callable[[Any], None] = inner, topic: str = topic) -> None:
            counter.take(topic)
            inner(msg)

        sub.callback = counted
    return len(subscriptions)


def clip_reason(reason: str, limit: int = MAX_REASON_CHARS) -> str:
    """``reason`` if at most ``limit`` characters, else its first ``limit`` and how long it was."""
    return reason if len(reason) <= limit else reason[:limit] + f"... ({len(reason)} characters)"


class RejectionLog:
    """Messages a node ignores: each reason cut (:func:`clip_reason`), counted in ``counter`` (a new
    :class:`RejectionCounter` unless given) and logged as ``TOPIC: ignored: REASON`` at most once a
    second (of ``clock``, wall time by default) per topic, or per topic and kind of reason
    (:func:`reason_key`) for the topics of ``per_reason`` (a flood costs a line a second, each new kind
    of fault is still seen). ``log`` is the :class:`~dlgp_interfaces.ros.throttled_log.ThrottledLog`,
    for the node's other warnings."""

    def __init__(
        self,
        logger: WarningLogger,
        per_reason: Iterable[str] = (),
        counter: RejectionCounter | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.counter = counter if counter is not None else RejectionCounter()
        self.log = ThrottledLog(logger, clock=clock)
        self.per_reason = frozenset(per_reason)

    def __call__(self, topic: str, reason: str) -> None:
        """One message of ``topic`` ignored because of ``reason``."""
        reason = clip_reason(reason)
        self.counter.add(topic, reason)
        if topic in self.per_reason:
            self.log.warning(f"{topic}: {reason_key(reason)}", f"{topic}: ignored: {reason}")
        else:
            self.log.rejected(topic, reason)


@dataclass
class Health:
    """One ``DiagnosticStatus`` in plain Python: starts OK with ``message`` "ok"."""

    name: str
    hardware_id: str
    level: Level = Level.OK
    message: str = "ok"
    values: dict[str, str] = field(default_factory=dict)

    def worsen(self, level: Level, message: str) -> None:
        """Raise the level to ``level`` if that is worse, and add ``message`` (the first replaces "ok")."""
        if level == Level.OK:
            return
        self.message = message if self.level == Level.OK else f"{self.message}; {message}"
        self.level = max(self.level, level)

    def put(self, key: str, value: object) -> None:
        """A key/value pair; floats with 4 significant digits."""
        self.values[key] = f"{value:.4g}" if isinstance(value, float) else str(value)

    def status(self) -> DiagnosticStatus:
        return DiagnosticStatus(
            level=bytes([int(self.level)]),
            name=self.name,
            message=self.message,
            hardware_id=self.hardware_id,
            values=[KeyValue(key=k, value=v) for k, v in self.values.items()],
        )


def diagnostic_array(records: Iterable[Health], stamp: Time) -> DiagnosticArray:
    """The ``/diagnostics`` message of ``records``, stamped ``stamp``."""
    message = DiagnosticArray(status=[record.status() for record in records])
    message.header.stamp = stamp
    return message


def rate_check(health: Health, what: str, meter: RateMeter, expected_hz: float) -> None:
    """Put ``what rate (Hz)`` and make ``health`` ERROR if nothing came in the window, WARN below half
    of ``expected_hz``."""
    rate = meter.rate()
    health.put(f"{what} rate (Hz)", rate)
    if rate == 0.0:
        health.worsen(Level.ERROR, f"no {what} for {meter.window_s:g} s")
    elif rate < 0.5 * expected_hz:
        health.worsen(Level.WARN, f"{what} at {rate:.1f} Hz, expected {expected_hz:g}")
