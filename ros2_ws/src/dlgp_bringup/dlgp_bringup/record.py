"""``dlgp-record``: record topics of a running graph into a rosbag2 (MCAP), like ``ros2 bag record``.

There is no ``ros2`` CLI in a pip-installed ROS 2; this records from an rclpy node in its own process
(:class:`dlgp_bringup.ros_graph.RosGraph`), in the graph's ``ROS_DOMAIN_ID``, with localhost discovery.
Topic types are discovered from the graph; each message is stored at its own stamp
(:func:`dlgp_bringup.bag.stamp_ns`). Exit codes: 0 recorded, 1 a topic never appeared, 2 bad arguments.

    dlgp-record -o runs/fig3 --seconds 10 /camera/image_raw /camera/camera_info /sim/ground_truth
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from dlgp_bringup.bag import message_class, record
from dlgp_bringup.ros_graph import RosGraph


def _discover(graph: RosGraph, topics: list[str], timeout: float) -> dict[str, type]:
    found: dict[str, str] = {}
    end = time.monotonic() + timeout
    while time.monotonic() < end and len(found) < len(topics):
        for name, types in graph.node.get_topic_names_and_types():
            if name in topics and types:
                found[name] = types[0]
        graph.spin_for(0.1)
    missing = [t for t in topics if t not in found]
    if missing:
        raise LookupError(f"no publisher of {missing} appeared within {timeout:g} s")
    return {t: message_class(found[t]) for t in topics}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="dlgp-record", description=__doc__.split("\n")[0])
    parser.add_argument("topics", nargs="+", help="topics to record")
    parser.add_argument("-o", "--output", required=True, help="bag directory to create (must not exist)")
    parser.add_argument("--seconds", type=float, default=10.0, help="wall time to record (default 10)")
    parser.add_argument("--domain", type=int, help="ROS_DOMAIN_ID (default: the environment's, else 0)")
    parser.add_argument("--wait", type=float, default=10.0, help="how long to wait for the topics (s)")
    args = parser.parse_args(argv)
    if args.seconds <= 0 or args.wait <= 0:
        print("dlgp-record: --seconds and --wait must be positive", file=sys.stderr)
        return 2
    if Path(args.output).exists():
        print(f"dlgp-record: {args.output} exists: a bag is never overwritten", file=sys.stderr)
        return 2
    domain = args.domain if args.domain is not None else int(os.environ.get("ROS_DOMAIN_ID", "0"))
    graph = RosGraph(domain, "dlgp_record")
    try:
        try:
            kinds = _discover(graph, list(dict.fromkeys(args.topics)), args.wait)
        except (LookupError, ValueError) as exc:
            print(f"dlgp-record: {exc}", file=sys.stderr)
            return 1

        def progress(counts: dict[str, int]) -> None:
            print("  " + ", ".join(f"{t} {n}" for t, n in counts.items()), file=sys.stderr, flush=True)

        counts = record(graph, args.output, kinds, args.seconds, progress)
    finally:
        graph.close()
    print(f"wrote {args.output}: " + ", ".join(f"{t} {n} messages" for t, n in counts.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
