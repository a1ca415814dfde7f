"""``dlgp-bag-fixture``: what a cut keeps (topics, window, thinned periods), byte for byte, and the
fixture folder it writes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from dlgp_bench.bag_fixture import Cut, cut_bag, main
from dlgp_bringup.bag import BagWriter, bag_topics
from rosbags.rosbag2 import Reader
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from support.bag_replay import BAGS

MS = 1_000_000


def _raw(path: Path) -> list[tuple[str, int, bytes]]:
    with Reader(path) as reader:
        return [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]


@pytest.fixture
def source(tmp_path: Path) -> Path:
    """A bag with /clock at 1 kHz for 0.1 s (a gap at 40-52 ms) and /dlgp/plan every 25 ms."""
    path = tmp_path / "source"
    with BagWriter(path, {"/clock": Clock, "/dlgp/plan": String, "/other": String}) as bag:
        for t_ms in range(100):
            if not 40 <= t_ms < 52:
                clock = Clock()
                clock.clock.nanosec = t_ms * MS
                bag.write("/clock", clock)
            if t_ms % 25 == 0:
                bag.write("/dlgp/plan", String(data=json.dumps({"at": t_ms})), t_ms * MS)
            bag.write("/other", String(data="x" * 1000), t_ms * MS)
    return path


def test_a_cut_keeps_its_topics_in_its_window_and_the_first_message_of_each_period(
    source: Path, tmp_path: Path
) -> None:
    target = tmp_path / "cut"
    summary = cut_bag(source, target, Cut(("/clock", "/dlgp/plan"), 20 * MS, 90 * MS, {"/clock": 10 * MS}))
    assert bag_topics(target) == {"/clock": "rosgraph_msgs/msg/Clock", "/dlgp/plan": "std_msgs/msg/String"}
    kept = _raw(target)
    clocks = [t // MS for topic, t, _ in kept if topic == "/clock"]
    # 20, 30, 52 (the first of 50-59: 50 and 51 are missing), 60, 70, 80, 90 (the window's end is kept)
    assert clocks == [20, 30, 52, 60, 70, 80, 90]
    assert [t // MS for topic, t, _ in kept if topic == "/dlgp/plan"] == [25, 50, 75]
    assert summary["/clock"].count == 7 and summary["/clock"].first_ns == 20 * MS
    assert summary["/clock"].last_ns == 90 * MS and summary["/dlgp/plan"].count == 3
    # byte for byte what the source holds at those times
    original = {(topic, t): raw for topic, t, raw in _raw(source)}
    assert all(original[(topic, t)] == raw for topic, t, raw in kept)


def test_a_cut_refuses_what_it_cannot_do(source: Path, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no topic"):
        cut_bag(source, tmp_path / "a", Cut(("/clock", "/nothing")))
    with pytest.raises(ValueError, match="does not keep"):
        Cut(("/clock",), thin={"/dlgp/plan": MS})
    with pytest.raises(ValueError, match="before it starts"):
        Cut(("/clock",), 5, 4)
    with pytest.raises(ValueError, match="positive"):
        Cut(("/clock",), thin={"/clock": 0})


def test_the_command_writes_a_fixture_folder_and_never_overwrites_one(
    source: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    problem = tmp_path / "problem.json"
    problem.write_text(json.dumps({"format": "dlgp-problem/1"}))
    out = tmp_path / "fixture"
    argv = [str(source), "-o", str(out), "--problem", str(problem), "--topics", "/clock", "/dlgp/plan"]
    assert main([*argv, "--thin", "/clock=0.05", "--end", "0.08", "--note", "made by hand"]) == 0
    manifest = json.loads((out / "fixture.json").read_text())
    assert manifest["format"] == "dlgp-bag-fixture/1" and manifest["window_ns"] == [None, 80 * MS]
    assert manifest["note"] == "made by hand" and manifest["source"]["bag"] == f"{tmp_path.name}/source"
    assert manifest["thin_ns"] == {"/clock": 50 * MS}
    assert manifest["topics"]["/clock"]["count"] == 2  # 0 and 52 ms
    assert manifest["topics"]["/dlgp/plan"]["count"] == 4  # 0, 25, 50, 75 ms
    assert (out / "problem.json").read_text() == problem.read_text()
    assert main(argv) == 2 and "exists" in capsys.readouterr().err
    assert main([*argv[:2], str(tmp_path / "other"), *argv[3:], "--thin", "/clock"]) == 2


def test_the_stored_fixtures_are_small_and_hold_the_planner_topics() -> None:
    fixtures = sorted(BAGS.glob("*/fixture.json"))
    assert fixtures
    for manifest_path in fixtures:
        folder = manifest_path.parent
        size = sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())
        assert size <= 5_000_000, (folder.name, size)
        manifest = json.loads(manifest_path.read_text())
        counts = {t: s["count"] for t, s in manifest["topics"].items()}
        assert set(counts) >= {
            "/clock",
            "/dlgp/block_poses",
            "/dlgp/action_status",
            "/dlgp/plan",
            "/dlgp/action",
        }
        assert all(n > 0 for n in counts.values()), counts
        assert bag_topics(folder / "bag").keys() == counts.keys()
        assert json.loads((folder / "problem.json").read_text())["format"].startswith("dlgp-problem/")
