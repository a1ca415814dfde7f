"""The observer node of the test graphs (``dlgp_bringup.ros_graph``)."""

from __future__ import annotations

import pytest
from builtin_interfaces.msg import Time
from dlgp_bringup.ros_graph import DomainPool, RosGraph, sim_rate, stamp_s
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String


def test_domain_pool_stays_in_its_range() -> None:
    pool = DomainPool(200, 20, stride=10)
    ids = []
    with pytest.raises(RuntimeError, match="too many ROS graphs"):
        while True:
            ids.append(pool())
    assert sorted(ids) == list(range(200, 220))  # every domain of the range, whatever the process id
    with pytest.raises(ValueError, match="outside"):
        DomainPool(230, 10)


def test_records_what_it_publishes() -> None:
    with RosGraph(DomainPool(220, 10)(), "ros_graph_test") as graph:
        graph.subscribe("/t/all", String)
        graph.subscribe("/t/last", String, depth=10, keep_all=False)
        texts = [f"m{k}" for k in range(5)]

        def send() -> None:
            for text in texts:
                graph.publish("/t/all", String(data=text))
                graph.publish("/t/last", String(data=text))

        assert graph.spin_until(
            lambda: graph.counts["/t/all"] >= 5 and graph.counts["/t/last"] >= 5, 10.0, send
        )
        assert [m.data for m in graph.messages["/t/all"][:5]] == texts
        assert graph.messages["/t/last"] == [] and graph.last["/t/last"].data in texts
        assert graph.arrivals["/t/all"] == sorted(graph.arrivals["/t/all"])


def test_sim_rate_from_stamps() -> None:
    clocks = [Clock(clock=Time(sec=k // 10, nanosec=(k % 10) * 100_000_000)) for k in range(21)]
    assert stamp_s(clocks[13]) == pytest.approx(1.3)
    assert sim_rate(clocks) == pytest.approx(10.0)
    assert sim_rate(clocks[:1]) == 0.0
