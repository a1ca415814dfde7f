"""dlgp-fault-bench: hostile input on every input topic of the running stack, then a task.

For each row of :data:`dlgp_bench.faults.hostile.HOSTILE_TOPICS`: ``--count`` hostile messages at up
to ``--rate`` Hz; then whether every node still runs, the wall-time rates of the stack's outputs over
3 s, how many messages the attacked node reported received and rejected in its ``/diagnostics`` (the
difference to ``--count``: lost in the subscription's queue before the node saw them), and whether the
graph still completes a task. The rows of sim, perception and control come first, on a graph of those
three, and their task is the next documented move (``dlgp-action/1`` move of A onto B, or back,
published by the bench as the planner would). Then planner_node is started (its first task is printed,
not tabulated), and the planner's rows follow: their task is the planner's
(:meth:`~dlgp_bench.faults.graph.FaultGraph.planner_task`: A teleported back to its start, the goal
reached by the planner's plan, judged from ground truth). Writes a Markdown
table into the marked section of ``--out``.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from dlgp_bench.faults.graph import FaultGraph, PlannerOutcome
from dlgp_bench.faults.hostile import HOSTILE_TOPICS, HostileTopic
from dlgp_bench.report import recorded_command, replace_marked_section

BEGIN = "<!-- dlgp-fault-bench: begin -->"
END = "<!-- dlgp-fault-bench: end -->"
#: ROS domain of the bench's graph.
DOMAIN = 160
#: Outputs shown in the table (wall-time Hz after the attack).
SHOWN = ("/joint_states", "/camera/image_raw", "/dlgp/block_poses", "/sim/effort_command", "/dlgp/plan")
#: The node whose rows come last, on the graph with it.
PLANNER = "planner_node"


@dataclass(frozen=True)
class AttackResult:
    """One row: what was sent to whom, what the node said, what still worked afterwards."""

    topic: str
    node: str
    sent: int
    rate_hz: float
    received: int
    """Messages of the flood that reached the node's callback (its ``/diagnostics``)."""
    rejected: int
    crashed: tuple[str, ...]
    rates_after: dict[str, float]
    move: str


def attack(
    graph: FaultGraph, hostile: HostileTopic, count: int, rate_hz: float, move: bool = True
) -> AttackResult:
    """One flood on ``graph``, its aftermath measured (see the module docstring)."""
    before = graph.rejected(hostile.node, hostile.topic)
    received_before = graph.received(hostile.node, hostile.topic)
    reached = graph.flood(hostile, count, rate_hz)
    graph.listener.spin_for(2.5)  # the next /diagnostics of every node counts the whole flood
    rejected = graph.rejected(hostile.node, hostile.topic) - before
    received = graph.received(hostile.node, hostile.topic) - received_before
    rates = graph.rates(3.0)
    crashed = tuple(name for name, alive in graph.alive().items() if not alive)
    outcome = "not tried" if not move else "nodes down" if crashed else str(task(graph, hostile.node))
    return AttackResult(
        hostile.topic, hostile.node, count, reached, received, rejected, crashed, rates, outcome
    )


def task(graph: FaultGraph, node: str) -> object:
    """The task after an attack on ``node``: the planner's for its rows, else the next move."""
    return graph.planner_task() if node == PLANNER else graph.move()


def start_planner(graph: FaultGraph) -> PlannerOutcome | None:
    """Start planner_node in ``graph``; once it reports, its first task (None: it did not come up)."""
    graph.start(PLANNER)
    if not graph.wait_ready():
        return None
    return graph.planner_task()


def run(
    folder: Path,
    count: int = 1000,
    rate_hz: float = 1000.0,
    topics: Sequence[str] | None = None,
    real_time_factor: float = 0.5,
    domain: int = DOMAIN,
    move_after_each: bool = True,
) -> tuple[list[AttackResult], dict[str, int], str]:
    """Every attack on one graph; the rows, the nodes' exit statuses, and the last move's outcome."""
    graph = FaultGraph(folder, domain, real_time_factor)
    results: list[AttackResult] = []
    final = "not tried"
    try:
        if not graph.wait_ready():
            raise RuntimeError(f"the graph did not come up: {graph.alive()}, logs in {folder}")
        chosen = [h for h in HOSTILE_TOPICS if topics is None or h.topic in topics]
        chosen.sort(key=lambda h: h.node == PLANNER)  # the planner's rows last (a stable sort)
        for hostile in chosen:
            if hostile.node == PLANNER and PLANNER not in graph.nodes:
                first = start_planner(graph)
                print(f"planner_node started; its first task: {first}", flush=True)
                if first is None:
                    raise RuntimeError(f"planner_node did not come up: {graph.alive()}, logs in {folder}")
            results.append(attack(graph, hostile, count, rate_hz, move_after_each))
            print(_row(results[-1]), flush=True)
            if results[-1].crashed:
                break
        if not move_after_each and all(graph.alive().values()):
            last = results[-1].node if results else ""
            final = str(task(graph, last))
        elif results:
            final = results[-1].move
    finally:
        exits = graph.close()
    return results, exits, final


def _row(r: AttackResult) -> str:
    rates = " | ".join(
        f"{r.rates_after[t]:.0f}" if t != "/dlgp/plan" or r.node == PLANNER else "-" for t in SHOWN
    )
    crashed = ", ".join(r.crashed) or "none"
    return f"| `{r.topic}` | {r.node} | {r.sent} | {r.rate_hz:.0f} | {r.received} | {r.rejected} | {crashed} | {rates} | {r.move} |"


def table(results: Sequence[AttackResult]) -> str:
    head = "| topic | node | sent | sent at (Hz) | received | rejected | crashed | " + " | ".join(
        f"`{t}` after (Hz)" for t in SHOWN
    )
    lines = [head + " | task afterwards |", "|" + "---|" * (9 + len(SHOWN) - 1)]
    lines += [_row(r) for r in results]
    return "\n".join(lines)


def report(
    results: Sequence[AttackResult],
    exits: dict[str, int],
    command: str,
    seconds: float,
    rtf: float,
    load: tuple[float, float] | None = None,
    date: str | None = None,
) -> str:
    """The section of ``--out``; ``load``: the 1-min load average at the start and the end, ``date``
    (YYYY-MM-DD) of the run."""
    machine = (
        f"{platform.machine()}, {os.cpu_count()} cores, {platform.python_implementation()} "
        f"{platform.python_version()}"
    )
    exit_words = ", ".join(f"{name} {code}" for name, code in exits.items())
    when = f" on {date}" if date else ""
    loads = f"; 1-min load average {load[0]:.1f} at the start, {load[1]:.1f} at the end" if load else ""
    return "\n".join(
        [
            "## Hostile input (dlgp-fault-bench)",
            "",
            f"`{command}` ({seconds / 60:.1f} min{when} on {machine}{loads}; sim at real-time factor {rtf}).",
            "Each row: the hostile messages of one input topic (malformed and empty documents, wrong types,",
            "non-finite and absurd numbers, unknown names and frames, 1 MB strings, 10 000 markers; cases in",
            "`dlgp_bench/faults/hostile.py`) sent to the running graph; then the messages the node reported",
            "received and rejected on `/diagnostics`, the nodes that died, wall-time rates of the outputs over",
            "3 s, and the task after it. Sim, perception and control rows: on those three nodes; the task is",
            "the next move of A (onto B, or back), published by the bench at 10 Hz as the planner would.",
            "Planner rows: with `planner_node` started after the others' rows; the task is the planner's: A",
            "teleported back to its start, then done when the problem's goal (A at (0.5, 0) on the table) has",
            "held for 1 s of sim time by ground truth (2 cm, 1 cm, upright, hand empty) while the planner's",
            "last `/dlgp/plan` is a solved plan made after the attack with every action done (`seq` =",
            "`makespan`). `/clock` reaches every node run on sim time at once (perception, control, then also",
            "the planner): each of its rows counts its node. *received*: the messages the node's callback took",
            "during the row, the stack's own traffic on that topic included (`/clock`, `/joint_states`, the",
            "camera's, `/dlgp/block_poses`, `/dlgp/action_status` also carry it); fewer than sent where the",
            "subscription's queue dropped part of the flood before the node saw it (`/camera/image_raw` keeps",
            "3, `/joint_states` on control 1, `/clock` 1, the others 10; 10 000-marker arrays take long to",
            "serialise and send, so that flood runs slower than 1 kHz). *rejected*: fewer than the hostile",
            "messages received where a case is valid and ignored by design (an empty MarkerArray, markers of",
            "unknown names or older than the last, a joint state older than the last, a valid but absurd",
            "`/clock` time: the nodes follow the clock).",
            "",
            table(results),
            "",
            f"Exit statuses at the end (SIGINT): {exit_words}.",
        ]
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument(
        "--out", type=Path, required=True, help="Markdown file whose marked section is rewritten"
    )
    parser.add_argument("--count", type=int, default=1000, help="hostile messages per topic")
    parser.add_argument("--rate", type=float, default=1000.0, help="flood rate (Hz, wall time)")
    parser.add_argument("--topics", nargs="*", help="only these input topics (default: all)")
    parser.add_argument("--rtf", type=float, default=0.5, help="sim_node real_time_factor")
    parser.add_argument("--logs", type=Path, help="folder for the nodes' logs (default: a temporary one)")
    parser.add_argument("--domain", type=int, default=DOMAIN, help=f"ROS_DOMAIN_ID of the graph ({DOMAIN})")
    args = parser.parse_args(argv)
    start, load_start = time.monotonic(), os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="dlgp-fault-bench-") as scratch:
        folder = args.logs if args.logs is not None else Path(scratch)
        folder.mkdir(parents=True, exist_ok=True)
        results, exits, _ = run(folder, args.count, args.rate, args.topics, args.rtf, args.domain)
    given = sys.argv[1:] if argv is None else argv
    topics = {h.topic for h in HOSTILE_TOPICS}  # not paths: recorded as they are
    command = recorded_command("dlgp-fault-bench", [a for a in given if a not in topics])
    if args.topics:
        command = command.replace(" --topics", " --topics " + " ".join(args.topics), 1)
    load = (load_start, os.getloadavg()[0])
    body = report(
        results, exits, command, time.monotonic() - start, args.rtf, load, time.strftime("%Y-%m-%d")
    )
    replace_marked_section(args.out, BEGIN, END, body)
    print(body)


if __name__ == "__main__":
    main()
