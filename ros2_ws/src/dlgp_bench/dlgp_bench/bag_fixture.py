"""``dlgp-bag-fixture``: cut a small replay fixture out of a recorded run's rosbag2 (MCAP).

A fixture is a folder holding what a test needs to replay a run into one node, and nothing else:

- ``bag/``: a rosbag2 (MCAP) of the chosen topics within a window of the recording, each message
  copied byte for byte (CDR) at its recorded time; a topic given a thinning period keeps the first
  message of each period of bag time (e.g. ``/clock`` at 1 kHz cut to one per 10 ms, at 0.000,
  0.010, ... s when recorded: the 10 Hz cycles' own stamps are kept);
- ``problem.json``: the problem file of the run (copied);
- ``fixture.json``: where it comes from (the last two parts of the source bag's and problem's paths,
  a note on how the run was made, window, thinning) and what it holds (the count and the first and
  last time of each topic), ``dlgp-bag-fixture/1``.

Times are those of the bag: sim time of the recording (ns in the bag, s on the command line). The
source is read without deserialising a message (the camera images of a closed-loop recording are most
of its size). Not a runtime tool: the tests' fixtures under ``tests/support/data/bags/`` are made
with it.

    dlgp-bag-fixture runs/loop2/bag -o tests/support/data/bags/tower_tool-4-s0-out-of-reach \\
        --problem out/tower_tool-4-s0.json --thin /clock=0.01 \\
        --topics /clock /dlgp/block_poses /dlgp/action_status /dlgp/plan /dlgp/action
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dlgp_bringup.bag import BagWriter, message_class
from rosbags.rosbag2 import Reader

#: The topics ``planner_node`` reads (clock, poses, status) and writes (plan, action): the default cut.
PLANNER_TOPICS: tuple[str, ...] = (
    "/clock",
    "/dlgp/block_poses",
    "/dlgp/action_status",
    "/dlgp/plan",
    "/dlgp/action",
)
FIXTURE_FORMAT = "dlgp-bag-fixture/1"
NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class Cut:
    """What to keep of a bag: ``topics``, the window ``[start_ns, end_ns]`` of bag time (None: open),
    and per topic a period (ns of bag time) of which only the first message is kept (``thin``)."""

    topics: tuple[str, ...] = PLANNER_TOPICS
    start_ns: int | None = None
    end_ns: int | None = None
    thin: Mapping[str, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.topics:
            raise ValueError("a cut keeps at least one topic")
        if self.start_ns is not None and self.end_ns is not None and self.end_ns < self.start_ns:
            raise ValueError(f"window ends ({self.end_ns} ns) before it starts ({self.start_ns} ns)")
        for topic, period in self.thin.items():
            if topic not in self.topics:
                raise ValueError(f"thinning {topic}, which the cut does not keep")
            if period <= 0:
                raise ValueError(f"thinning period of {topic} must be positive, got {period} ns")


@dataclass
class TopicSummary:
    """What a cut kept of one topic: message type, count, first and last time (ns of bag time)."""

    msgtype: str
    count: int = 0
    first_ns: int | None = None
    last_ns: int | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.msgtype, "count": self.count, "first_ns": self.first_ns, "last_ns": self.last_ns}


def cut_bag(source: str | Path, target: str | Path, cut: Cut) -> dict[str, TopicSummary]:
    """Write the bag ``target`` (must not exist) with what ``cut`` keeps of ``source``; returns the
    summary per topic. Messages are copied raw, in the source's time order."""
    with Reader(Path(source)) as reader:
        by_topic = {c.topic: c for c in reader.connections}
        missing = sorted(set(cut.topics) - set(by_topic))
        if missing:
            raise ValueError(f"{source}: no topic {missing} (it has {sorted(by_topic)})")
        wanted = [by_topic[t] for t in cut.topics]
        summary = {t: TopicSummary(by_topic[t].msgtype) for t in cut.topics}
        kinds = {t: message_class(by_topic[t].msgtype) for t in cut.topics}
        last_period: dict[str, int] = {}
        with BagWriter(target, kinds) as bag:
            for connection, t_ns, raw in reader.messages(
                connections=wanted, start=cut.start_ns, stop=None if cut.end_ns is None else cut.end_ns + 1
            ):
                topic = connection.topic
                period = cut.thin.get(topic)
                if period is not None:
                    if last_period.get(topic) == t_ns // period:
                        continue
                    last_period[topic] = t_ns // period
                bag.write_raw(topic, bytes(raw), t_ns)
                kept = summary[topic]
                kept.count += 1
                kept.first_ns = t_ns if kept.first_ns is None else kept.first_ns
                kept.last_ns = t_ns
    return summary


def make_fixture(
    source: str | Path, folder: str | Path, problem: str | Path, cut: Cut, note: str = ""
) -> dict[str, Any]:
    """The fixture ``folder`` (must not exist): ``bag/`` cut from ``source``, ``problem.json`` copied from
    ``problem``, ``fixture.json`` (returned) describing both, with ``note`` (how the run was made)."""
    folder = Path(folder)
    if folder.exists():
        raise FileExistsError(f"{folder} exists: a fixture is never overwritten")
    json.loads(Path(problem).read_text())  # a problem file, at least JSON, before anything is written
    folder.mkdir(parents=True)
    summary = cut_bag(source, folder / "bag", cut)
    shutil.copyfile(problem, folder / "problem.json")
    manifest = {
        "format": FIXTURE_FORMAT,
        "source": {"bag": _machine_free(source), "problem": _machine_free(problem)},
        "note": note,
        "window_ns": [cut.start_ns, cut.end_ns],
        "thin_ns": dict(cut.thin),
        "topics": {t: s.to_dict() for t, s in summary.items()},
    }
    (folder / "fixture.json").write_text(json.dumps(manifest, indent=2) + "\n")
    return manifest


def _machine_free(path: str | Path) -> str:
    """``path`` as a fixture records it: its last two parts (``loop2/bag``), no machine's folders."""
    return "/".join(Path(path).parts[-2:])


def _thinning(items: Sequence[str]) -> dict[str, int]:
    thin: dict[str, int] = {}
    for item in items:
        topic, sep, period = item.partition("=")
        if not sep:
            raise ValueError(f"--thin takes TOPIC=SECONDS, got {item!r}")
        thin[topic] = round(float(period) * NS_PER_S)
    return thin


def _ns(seconds: float | None) -> int | None:
    return None if seconds is None else round(seconds * NS_PER_S)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="dlgp-bag-fixture", description=__doc__.split("\n")[0])
    parser.add_argument("bag", help="the recorded rosbag2 folder")
    parser.add_argument("-o", "--output", required=True, help="fixture folder to create (must not exist)")
    parser.add_argument("--problem", required=True, help="the run's problem file (copied as problem.json)")
    parser.add_argument("--topics", nargs="+", default=list(PLANNER_TOPICS), help="topics to keep")
    parser.add_argument("--note", default="", help="how the run was made (kept in fixture.json)")
    parser.add_argument("--start", type=float, help="first bag time kept (s of sim time)")
    parser.add_argument("--end", type=float, help="last bag time kept (s of sim time)")
    parser.add_argument(
        "--thin", nargs="*", default=[], metavar="TOPIC=S", help="keep one message of TOPIC per S seconds"
    )
    args = parser.parse_args(argv)
    try:
        cut = Cut(tuple(dict.fromkeys(args.topics)), _ns(args.start), _ns(args.end), _thinning(args.thin))
        manifest = make_fixture(args.bag, args.output, args.problem, cut, args.note)
    except (ValueError, FileExistsError, FileNotFoundError) as exc:
        print(f"dlgp-bag-fixture: {exc}", file=sys.stderr)
        return 2
    for topic, kept in manifest["topics"].items():
        print(f"  {topic:22s} {kept['count']:6d} messages")
    size = sum(p.stat().st_size for p in Path(args.output).rglob("*") if p.is_file())
    print(f"wrote {args.output}: {size / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
