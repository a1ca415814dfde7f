"""Warnings about rejected input, throttled per key (a topic): a flood of bad messages costs one log
line a second, and the next line says how many were not logged.

Plain Python: any logger with a ``warning(message)`` method (an rclpy node's ``get_logger()``) will do.
Wall time (``time.monotonic``, s) by default, so that a paused or fast sim clock does not change it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Protocol

#: Least wall time (s) between two warnings of the same key.
DEFAULT_PERIOD_S = 1.0


class WarningLogger(Protocol):
    """What :class:`ThrottledLog` needs of a logger (rclpy's ``RcutilsLogger`` is one)."""

    def warning(self, message: str) -> object: ...


class ThrottledLog:
    """At most one warning per ``period_s`` (s, of ``clock``) for each key; the rest are counted."""

    def __init__(
        self,
        logger: WarningLogger,
        period_s: float = DEFAULT_PERIOD_S,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if not period_s >= 0.0:
            raise ValueError(f"throttle period must be >= 0 s, got {period_s}")
        self._logger = logger
        self._period_s = period_s
        self._clock = clock
        self._last: dict[str, float] = {}
        self._suppressed: dict[str, int] = {}

    def warning(self, key: str, text: str) -> bool:
        """Log ``text`` unless ``key`` was logged less than ``period_s`` ago; True if it was logged.

        A logged line ends with ``(and N more since the last report)`` when N lines of ``key`` were
        suppressed since its previous one."""
        now = self._clock()
        if now - self._last.get(key, -math.inf) < self._period_s:
            self._suppressed[key] = self._suppressed.get(key, 0) + 1
            return False
        self._last[key] = now
        more = self._suppressed.pop(key, 0)
        self._logger.warning(f"{text} (and {more} more since the last report)" if more else text)
        return True

    def rejected(self, topic: str, reason: str) -> bool:
        """``{topic}: ignored: {reason}``, throttled per topic (see :meth:`warning`)."""
        return self.warning(topic, f"{topic}: ignored: {reason}")

    def suppressed(self, key: str) -> int:
        """How many warnings of ``key`` were not logged since its last logged one."""
        return self._suppressed.get(key, 0)
