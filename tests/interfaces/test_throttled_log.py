"""Warnings about rejected input: at most one a second per topic, the next one counting the rest."""

from __future__ import annotations

import pytest
from dlgp_interfaces.ros.throttled_log import ThrottledLog


class Lines:
    """A logger that keeps its warnings."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def warning(self, message: str) -> None:
        self.lines.append(message)


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_one_line_a_second_per_topic_then_the_count_of_the_rest() -> None:
    logger, clock = Lines(), Clock()
    log = ThrottledLog(logger, clock=clock)
    assert log.rejected("/a", "bad 1")
    clock.now += 0.5
    assert not log.rejected("/a", "bad 2")
    assert log.rejected("/b", "other topic")  # topics are throttled apart
    clock.now += 0.4
    assert not log.rejected("/a", "bad 3")
    assert log.suppressed("/a") == 2
    clock.now += 0.1  # a full second after the first
    assert log.rejected("/a", "bad 4")
    clock.now += 5.0
    assert log.rejected("/a", "bad 5")  # nothing suppressed since: no count
    assert logger.lines == [
        "/a: ignored: bad 1",
        "/b: ignored: other topic",
        "/a: ignored: bad 4 (and 2 more since the last report)",
        "/a: ignored: bad 5",
    ]
    assert log.suppressed("/a") == 0


def test_warning_keeps_the_text_and_the_period_is_configurable() -> None:
    logger, clock = Lines(), Clock()
    log = ThrottledLog(logger, period_s=0.0, clock=clock)
    assert log.warning("image", "image dropped: short data")
    assert log.warning("image", "image dropped: short data")  # period 0: every one
    assert logger.lines == ["image dropped: short data"] * 2
    with pytest.raises(ValueError):
        ThrottledLog(logger, period_s=-1.0)
