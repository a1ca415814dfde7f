"""rosbag2 recordings (``dlgp_bringup.bag``, ``dlgp-record``) and restoring a recorded state."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from dlgp_bringup.bag import BagWriter, bag_topics, message_class, msgtype_name, read_bag, stamp_ns
from dlgp_interfaces.problem import resolve_problem
from dlgp_sim.simulation import Simulation
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, JointState
from support.sim_process import SimProcess
from visualization_msgs.msg import MarkerArray

BIN = Path(sys.executable).parent


def _image(k: int) -> Image:
    msg = Image(width=2, height=1, encoding="rgb8", step=6, data=bytes([k] * 6))
    msg.header.stamp.sec, msg.header.stamp.nanosec = k, 500
    return msg


def test_round_trip_in_stamp_order(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    with BagWriter(bag, {"/img": Image, "/clock": Clock, "/m": MarkerArray}) as writer:
        for k in (2, 0, 1):  # written out of order: read back in time order
            writer.write("/img", _image(k))
        clock = Clock()
        clock.clock.sec = 1
        writer.write("/clock", clock)
        writer.write("/m", MarkerArray(), 1_500_000_000)  # no stamp of its own: given
    assert bag_topics(bag) == {
        "/img": "sensor_msgs/msg/Image",
        "/clock": "rosgraph_msgs/msg/Clock",
        "/m": "visualization_msgs/msg/MarkerArray",
    }
    got = list(read_bag(bag))
    assert [(m.topic, m.t_ns) for m in got] == [
        ("/img", 500),
        ("/clock", 1_000_000_000),
        ("/img", 1_000_000_500),
        ("/m", 1_500_000_000),
        ("/img", 2_000_000_500),
    ]
    assert [bytes(m.msg.data) for m in got if m.topic == "/img"] == [bytes([k] * 6) for k in range(3)]
    assert [m.topic for m in read_bag(bag, ["/clock"])] == ["/clock"]


def test_errors(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    BagWriter(bag, {"/img": Image}).close()
    with pytest.raises(FileExistsError):
        BagWriter(bag, {"/img": Image})
    with pytest.raises(ValueError, match="no topic"):
        list(read_bag(bag, ["/nope"]))
    with pytest.raises(ValueError, match="not installed"):
        message_class("no_such_pkg/msg/Thing")
    with pytest.raises(ValueError, match="pkg/msg/Name"):
        message_class("sensor_msgs/Image")
    assert message_class(msgtype_name(JointState)) is JointState
    assert stamp_ns(MarkerArray()) is None


def test_restore_puts_back_a_recorded_state() -> None:
    problem = resolve_problem("fig3")
    sim = Simulation(problem)
    sim.teleport("A", (0.5, 0.1, 0.025), (1.0, 0.0, 0.0, 0.0))
    sim.step(300)
    _, q, _, _ = sim.joint_state()
    truth = sim.ground_truth()
    other = Simulation(problem)
    other.restore(q, truth)
    np.testing.assert_allclose(other.joint_state()[1], q, atol=1e-12)
    for a, b in zip(other.ground_truth(), truth, strict=True):
        assert a.name == b.name
        np.testing.assert_allclose(a.position, b.position, atol=1e-9)
        assert abs(float(np.dot(a.orientation, b.orientation))) == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(other.tcp_pose()[0], sim.tcp_pose()[0], atol=1e-9)
    with pytest.raises(ValueError):
        other.restore(q[:3], truth)
    sim.close()
    other.close()


def test_dlgp_record_a_running_sim_node(
    tmp_path: Path, sim_process: type[SimProcess], ros_domain: int
) -> None:
    sim_process("fig3", camera_enabled="false")
    bag = tmp_path / "rec"
    cmd = [str(BIN / "dlgp-record"), "-o", str(bag), "--seconds", "2", "--domain", str(ros_domain)]
    r = subprocess.run([*cmd, "/clock", "/joint_states"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    stamps: dict[str, list[int]] = {"/clock": [], "/joint_states": []}
    for m in read_bag(bag):
        stamps[m.topic].append(m.t_ns)
    assert len(stamps["/joint_states"]) > 200 and len(stamps["/clock"]) > 200
    js = stamps["/joint_states"]
    assert js == sorted(js) and js[-1] - js[0] < 10_000_000_000  # sim time stamps, not wall time
    # A topic nobody publishes: exit 1 after the wait; an existing bag is never overwritten: exit 2.
    r = subprocess.run(
        [*cmd[:2], str(tmp_path / "x"), *cmd[3:], "--wait", "1", "/nobody"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 1 and "/nobody" in r.stderr
    r = subprocess.run([*cmd, "/clock"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "never overwritten" in r.stderr


def test_a_closed_bag_has_its_mcap_summary_and_a_cut_one_has_none(tmp_path: Path) -> None:
    """What the Ctrl-C test of ``dlgp run`` checks of its recording: the index a closed bag ends with."""
    from dlgp_bringup.bag import mcap_summary

    bag = tmp_path / "bag"
    with BagWriter(bag, {"/img": Image, "/clock": Clock}) as writer:
        for k in range(30):
            writer.write("/img", _image(k))
    (mcap,) = bag.glob("*.mcap")
    summary = mcap_summary(mcap)
    assert summary is not None and summary.chunk_indexes >= 1
    assert summary.message_count == 30 == len(list(read_bag(bag)))
    assert summary.message_end_ns == 29 * 1_000_000_000 + 500
    data = mcap.read_bytes()
    cut = tmp_path / "cut.mcap"  # a recorder killed before it closed the file: no footer, no index
    cut.write_bytes(data[: len(data) // 2])
    assert mcap_summary(cut) is None
