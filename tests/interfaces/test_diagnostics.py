"""Health records -> diagnostic_msgs/DiagnosticArray, without spinning ROS."""

from __future__ import annotations

import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
from dlgp_interfaces.ros.diagnostics import (
    MAX_REASONS,
    Health,
    Level,
    RateMeter,
    RejectionCounter,
    diagnostic_array,
    rate_check,
    reason_key,
)


class FakeClock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_the_rate_is_counted_over_the_window_only() -> None:
    clock = FakeClock()
    meter = RateMeter(2.0, clock)
    assert meter.rate() == 0.0 and meter.age() is None
    for _ in range(30):  # 30 Hz for 1 s: the meter is 1 s old
        clock.now += 1.0 / 30.0
        meter.tick()
    assert meter.rate() == pytest.approx(30.0, rel=0.05)
    for _ in range(20):  # then 10 Hz for 2 s: the window holds only those
        clock.now += 0.1
        meter.tick()
    assert meter.rate() == pytest.approx(10.0, rel=0.06)
    clock.now += 0.5
    assert meter.age() == pytest.approx(0.5)
    clock.now += 5.0
    assert meter.rate() == 0.0 and meter.total == 50


def test_reasons_are_keyed_without_their_numbers() -> None:
    assert (
        reason_key("wrench force 1e+09 N is above the limit 10 N")
        == "wrench force # N is above the limit # N"
    )
    assert reason_key("teleport position is not finite: [0.5, nan, -inf]") == reason_key(
        "teleport position is not finite: [1.0, 2.0, inf]"
    )


def test_rejections_are_counted_by_topic_and_reason_and_bounded() -> None:
    counter = RejectionCounter()
    counter.add("/sim/wrench", "wrench force 1e+09 N is above the limit 10 N")
    counter.add("/sim/wrench", "wrench force 5e+08 N is above the limit 10 N")
    counter.add("/sim/wrench", "cannot push 'x': no such body")
    counter.add("/sim/teleport", "frame 'map', expected 'world'")
    assert counter.total() == 4 and counter.total("/sim/wrench") == 3
    values = counter.values()
    assert values["rejected /sim/wrench"] == "3"
    assert values["rejected /sim/wrench: wrench force # N is above the limit # N"] == "2"
    assert list(values)[:2] == [
        "rejected /sim/teleport",
        "rejected /sim/teleport: frame 'map', expected 'world'",
    ]
    for i in range(3 * MAX_REASONS):
        counter.add("/x", f"reason {'abcdefghijklmnopqrstuvwxyz'[i % 26]}{i}")
    assert len(counter.counts["/x"]) == MAX_REASONS + 1 and counter.total("/x") == 3 * MAX_REASONS
    assert counter.counts["/x"]["other"] > 0


def test_a_status_keeps_its_worst_level_and_every_message() -> None:
    health = Health("sim_node: physics", "sim_node")
    health.worsen(Level.OK, "fine")
    assert (health.level, health.message) == (Level.OK, "ok")
    health.worsen(Level.ERROR, "blow-up")
    health.worsen(Level.WARN, "slow")
    assert health.level == Level.ERROR and health.message == "blow-up; slow"
    health.put("rtf", 0.123456)
    health.put("blow-ups", 2)
    array = diagnostic_array([health, Health("sim_node: inputs", "sim_node")], Time(sec=3, nanosec=5))
    assert array.header.stamp.sec == 3 and array.header.stamp.nanosec == 5
    first, second = array.status
    assert first.level == DiagnosticStatus.ERROR and second.level == DiagnosticStatus.OK
    assert (first.name, first.hardware_id, first.message) == (
        "sim_node: physics",
        "sim_node",
        "blow-up; slow",
    )
    assert {kv.key: kv.value for kv in first.values} == {"rtf": "0.1235", "blow-ups": "2"}


def test_rate_check_levels() -> None:
    clock = FakeClock()
    meter = RateMeter(1.0, clock)
    health = Health("x", "n")
    clock.now += 1.0
    rate_check(health, "/camera/image_raw", meter, 30.0)
    assert health.level == Level.ERROR and "no /camera/image_raw for 1 s" in health.message
    for _ in range(10):
        clock.now += 0.1
        meter.tick()
    health = Health("x", "n")
    rate_check(health, "/camera/image_raw", meter, 30.0)
    assert health.level == Level.WARN and health.values["/camera/image_raw rate (Hz)"] == "10"
    health = Health("x", "n")
    rate_check(health, "/camera/image_raw", meter, 15.0)
    assert health.level == Level.OK


def test_a_report_of_rejections_warns_only_for_those_since_the_last_report() -> None:
    from dlgp_interfaces.ros.diagnostics import Health, Level, RejectionCounter

    counter = RejectionCounter()
    counter.add("/sim/wrench", "force 1e9 N beyond 10 N")
    first = Health("n: inputs", "n")
    counter.report(first)
    assert first.level == Level.WARN and first.values["rejected"] == "1"
    quiet = Health("n: inputs", "n")
    counter.report(quiet)
    assert quiet.level == Level.OK and quiet.values["rejected"] == "1"


def test_a_long_reason_is_cut_and_says_how_long_it_was() -> None:
    from dlgp_interfaces.ros.diagnostics import MAX_REASON_CHARS, clip_reason

    assert clip_reason("short") == "short"
    cut = clip_reason("unknown body '" + "x" * 1_000_000 + "'")
    assert cut.startswith("unknown body 'xxx") and cut.endswith("... (1000015 characters)")
    assert len(cut) < MAX_REASON_CHARS + 40


class Lines:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def warning(self, message: str) -> None:
        self.lines.append(message)


def test_a_rejection_log_counts_every_message_and_logs_one_line_a_second() -> None:
    from dlgp_interfaces.ros.diagnostics import RejectionLog

    logger, clock = Lines(), FakeClock()
    reject = RejectionLog(logger, per_reason=("/sim/wrench",), clock=clock)
    for k in range(5):
        reject("/dlgp/action", f"stamp {k} is bad")
        reject("/dlgp/action", "malformed JSON: " + "x" * 500)
        reject("/sim/wrench", f"force {k}e9 N beyond 10 N")
        reject("/sim/wrench", "no such body 'z'")
    assert reject.counter.total("/dlgp/action") == 10 and reject.counter.total("/sim/wrench") == 10
    assert reject.counter.counts["/sim/wrench"] == {"force # N beyond # N": 5, "no such body 'z'": 5}
    (long_reason,) = [r for r in reject.counter.counts["/dlgp/action"] if r.startswith("malformed")]
    assert long_reason.endswith("... (# characters)") and len(long_reason) < 330  # counted by its key
    # within one second: one line for the command topic, one per kind of reason for the disturbance
    assert logger.lines == [
        "/dlgp/action: ignored: stamp 0 is bad",
        "/sim/wrench: ignored: force 0e9 N beyond 10 N",
        "/sim/wrench: ignored: no such body 'z'",
    ]
    clock.now += 1.0
    reject("/dlgp/action", "stamp 9 is bad")
    assert logger.lines[-1] == "/dlgp/action: ignored: stamp 9 is bad (and 9 more since the last report)"
    shared = RejectionLog(logger, counter=reject.counter)  # a second log into the same counts
    shared("/clock", "time -5 s is negative")
    assert reject.counter.total("/clock") == 1
