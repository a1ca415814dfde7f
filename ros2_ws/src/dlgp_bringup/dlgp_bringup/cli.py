"""``dlgp``: run the stack, disturb it, record and play bags (docs/launcher.md).

    dlgp run PROBLEM [--disturb SCHEDULE] [--record BAG] [--video FILE] [--rtf R] [--budget SIM_S]
                     [--perception | --ground-truth-poses] [--cameras 1|2] [--out DIR]
    dlgp disturb teleport BODY X Y [YAW]      # in world (m, rad), resting on the table
    dlgp disturb push BODY FX FY [--duration S]
    dlgp disturb knock BODY                   # teleport beside its column
    dlgp bag record [--topics T ...] -o BAG [--seconds S]
    dlgp bag play BAG [--clock] [--topics T ...] [--rate R] [--delay S]

Every subcommand joins the ROS graph of the environment's ``ROS_DOMAIN_ID`` (0 when unset) with
``ROS_AUTOMATIC_DISCOVERY_RANGE`` (LOCALHOST when unset). Exit status: 0 done (``run``: goal reached),
1 failed (``run``: goal not reached; ``disturb``: no simulator answered; ``bag record``: no topic
appeared), 2 bad input (arguments, unknown body, a non-finite number, a bad schedule, an existing bag),
130 interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import shlex
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from dlgp_bringup.disturbances import Disturbance, DisturbanceError, Knock, Push, Teleport, parse_numbers

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130


class _Client:
    """A one-shot rclpy node of a ``dlgp`` subcommand, on its own context in the environment's domain."""

    def __init__(self, name: str) -> None:
        from dlgp_bringup.launcher import ros_environment

        domain = ros_environment()
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node

        self._rclpy = rclpy
        self.context = Context()
        rclpy.init(args=[], context=self.context, domain_id=domain)  # not sys.argv: the CLI's own
        self.node = Node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.publishers: dict[str, Any] = {}

    def publish(self, topic: str, msg: Any) -> None:
        if topic not in self.publishers:
            self.publishers[topic] = self.node.create_publisher(type(msg), topic, 10)
        self.publishers[topic].publish(msg)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)


# -- dlgp run -------------------------------------------------------------------------------------
def _run(args: argparse.Namespace) -> int:
    from dlgp_interfaces.documents import DocumentError
    from dlgp_interfaces.problem import resolve_problem

    from dlgp_bringup.launcher import NodeSpec, RunSettings, run
    from dlgp_bringup.schedule import load_schedule

    try:
        problem = resolve_problem(args.problem)
        schedule = tuple(load_schedule(args.disturb)) if args.disturb else ()
    except (FileNotFoundError, DocumentError) as exc:
        print(f"dlgp run: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    for name, value in (
        ("--budget", args.budget),
        ("--rtf", args.rtf),
        ("--timeout", args.timeout),
        ("--discovery-timeout", args.discovery_timeout),
    ):
        if value is not None and not (value >= 0.0 and value < float("inf")):
            print(f"dlgp run: {name} must be a finite number >= 0, got {value}", file=sys.stderr)
            return EXIT_BAD_INPUT
    problem_arg = str(Path(args.problem).resolve()) if Path(args.problem).is_file() else args.problem
    out = Path(args.out) if args.out else Path("runs") / f"{problem.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    record = Path(args.record) if args.record else None
    video = Path(args.video) if args.video else None
    if video is not None and record is None:
        record = out / "bag"  # the video is rendered from the recording
    if record is not None and record.exists():
        print(f"dlgp run: {record} exists: a bag is never overwritten", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.planner_module:
        planner = NodeSpec(
            "planner", "dlgp_planner", "planner_node", tuple(_params(args.planner_param)), args.planner_module
        )
    else:
        package, _, executable = args.planner.partition("/")
        planner = NodeSpec(
            "planner", package, executable or "planner_node", tuple(_params(args.planner_param))
        )
        if not _startable(planner.package, planner.executable):
            print(
                f"dlgp run: no planner executable {planner.package}/{planner.executable} (neither installed "
                f"nor a module {planner.package}.{planner.executable}); give --planner PKG/EXE or "
                "--planner-module MODULE",
                file=sys.stderr,
            )
            return EXIT_BAD_INPUT
    settings = RunSettings(
        problem=problem_arg,
        out=out,
        budget=args.budget,
        rtf=args.rtf,
        lockstep_timeout=args.lockstep_timeout,
        perception=not args.ground_truth_poses,
        side_camera=args.cameras == 2,
        planner=planner,
        schedule=schedule,
        record=record,
        video=video,
        timeout=args.timeout,
        discovery_timeout=args.discovery_timeout,
        sim_params=tuple(_params(args.sim_param)),
        control_params=tuple(_params(args.control_param)),
        perception_params=tuple(_params(args.perception_param)),
    )
    try:
        report = run(settings, problem)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    rtf = report.real_time_factor
    print(
        f"dlgp run: {report.outcome}; sim {report.sim_time:.2f} s in {report.wall_time:.1f} s wall "
        f"(rtf {rtf or 0:.3f}); {len(report.actions_done)} actions done, {report.replans} re-plans, "
        f"{len(report.disturbances)} disturbances; report: {out / 'report.md'}"
    )
    for rate in report.rates:
        measured = "-" if rate.rate is None else f"{rate.rate:.1f}"
        print(
            f"  {rate.topic:22s} {measured:>8s} Hz (contract {rate.contract.nominal:g}, least {rate.contract.minimum:g})"
        )
    if video is not None and record is not None:
        command = [
            sys.executable,
            "-m",
            "dlgp_bench.run_video",
            str(record),
            str(args.problem),
            "-o",
            str(video),
        ]
        print(f"dlgp run: rendering {video}: {shlex.join(command)}", file=sys.stderr)
        if subprocess.run(command).returncode != 0:
            print("dlgp run: the video could not be rendered", file=sys.stderr)
    if report.outcome == "interrupted":
        return EXIT_INTERRUPTED
    return EXIT_OK if report.success else EXIT_FAILED


def _startable(package: str, executable: str) -> bool:
    """Whether ``executable`` of ``package`` can be started: installed, or a module of that name."""
    import importlib.util

    from dlgp_bringup.launcher import executable_command

    if executable_command(package, executable) is not None:
        return True
    try:
        return importlib.util.find_spec(f"{package}.{executable}") is not None
    except ModuleNotFoundError:
        return False


def _params(values: list[str] | None) -> list[str]:
    out: list[str] = []
    for value in values or []:
        out += ["-p", value]
    return out


# -- dlgp disturb ---------------------------------------------------------------------------------
def _disturbance(args: argparse.Namespace) -> Disturbance:
    if args.kind == "teleport":
        values = [args.x, args.y] + ([args.yaw] if args.yaw is not None else [])
        numbers = parse_numbers(values, ["X", "Y", "YAW"][: len(values)])
        return Teleport(args.body, numbers[0], numbers[1], numbers[2] if len(numbers) > 2 else None)
    if args.kind == "push":
        fx, fy, duration = parse_numbers([args.fx, args.fy, args.duration], ["FX", "FY", "--duration"])
        return Push(args.body, fx, fy, duration)
    return Knock(args.body)


def _disturb(args: argparse.Namespace) -> int:
    try:
        disturbance = _disturbance(args)
    except DisturbanceError as exc:
        print(f"dlgp disturb: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from visualization_msgs.msg import MarkerArray

    from dlgp_bringup.ros_io import DisturbanceSender, body_states

    client = _Client("dlgp_disturb")
    truth: list[Any] = []
    client.node.create_subscription(MarkerArray, "/sim/ground_truth", truth.append, 10)
    try:
        end = time.monotonic() + args.wait
        while not truth and time.monotonic() < end:
            client.spin_for(0.05)
        if not truth:
            print(
                f"dlgp disturb: no /sim/ground_truth within {args.wait:g} s: is sim_node running "
                "in this ROS_DOMAIN_ID?",
                file=sys.stderr,
            )
            return EXIT_FAILED
        from dlgp_interfaces.block_poses import stamp_to_seconds

        def sim_time() -> float:
            markers = truth[-1].markers
            return stamp_to_seconds(markers[0].header.stamp) if markers else 0.0

        sender = DisturbanceSender(client.publish)
        try:
            done = sender.send(disturbance, body_states(truth[-1]), sim_time())
        except DisturbanceError as exc:
            print(f"dlgp disturb: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        while sender.busy:  # a push: refreshed and ended on the sim's clock
            client.spin_for(0.02)
            sender.tick(sim_time())
        client.spin_for(0.3)  # let the last message go out before the node goes away
        print(f"dlgp disturb: {done} (t = {sim_time():.3f} s)")
        return EXIT_OK
    finally:
        client.close()


# -- dlgp bag -------------------------------------------------------------------------------------
def _bag_record(args: argparse.Namespace) -> int:
    from dlgp_bringup.bag import BagWriter, message_class
    from dlgp_bringup.launcher import RECORDED_TOPICS

    output = Path(args.output)
    if output.exists():
        print(f"dlgp bag record: {output} exists: a bag is never overwritten", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.seconds is not None and not args.seconds > 0:
        print("dlgp bag record: --seconds must be positive", file=sys.stderr)
        return EXIT_BAD_INPUT
    wanted = list(dict.fromkeys(args.topics or RECORDED_TOPICS))
    client = _Client("dlgp_bag_record")
    try:
        found: dict[str, str] = {}
        end = time.monotonic() + args.wait
        while time.monotonic() < end and len(found) < len(wanted):
            for name, types in client.node.get_topic_names_and_types():
                if name in wanted and types:
                    found[name] = types[0]
            client.spin_for(0.1)
        if not found:
            print(f"dlgp bag record: none of {wanted} appeared within {args.wait:g} s", file=sys.stderr)
            return EXIT_FAILED
        missing = [t for t in wanted if t not in found]
        if missing:
            print(f"dlgp bag record: not recorded (no publisher): {missing}", file=sys.stderr)
        kinds = {t: message_class(found[t]) for t in wanted if t in found}
        from rclpy.qos import QoSProfile

        with BagWriter(output, kinds) as bag:

            def writer_of(topic: str) -> Any:
                return lambda msg: bag.write(topic, msg)

            for topic, kind in kinds.items():
                client.node.create_subscription(kind, topic, writer_of(topic), QoSProfile(depth=1000))
            start = time.monotonic()
            with contextlib.suppress(KeyboardInterrupt):
                while args.seconds is None or time.monotonic() - start < args.seconds:
                    client.spin_for(0.2)
            counts = dict(bag.counts)
    finally:
        client.close()
    print(f"wrote {output}: " + ", ".join(f"{t} {n}" for t, n in counts.items()))
    return EXIT_OK


def _bag_play(args: argparse.Namespace) -> int:
    from dlgp_bringup.bag_play import play, topic_classes

    path = Path(args.bag)
    if not path.exists():
        print(f"dlgp bag play: no bag {path}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not args.rate > 0 or args.rate == float("inf"):
        print("dlgp bag play: --rate must be a positive number", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        kinds = topic_classes(path, args.topics, args.clock)
    except ValueError as exc:
        print(f"dlgp bag play: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    client = _Client("dlgp_bag_play")
    try:
        for topic, kind in kinds.items():
            client.publishers[topic] = client.node.create_publisher(kind, topic, 1000)
        client.spin_for(args.delay)
        try:
            counts = play(path, client.publish, args.topics, args.rate, args.clock)
        except KeyboardInterrupt:
            return EXIT_INTERRUPTED
        client.spin_for(0.5)
    finally:
        client.close()
    print(f"played {path}: " + ", ".join(f"{t} {n}" for t, n in counts.items()))
    return EXIT_OK


# -- the parser -----------------------------------------------------------------------------------
def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(prog="dlgp", description=(__doc__ or "").split("\n")[0])
    sub = top.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run the whole stack on a problem until the goal, the budget or a failure")
    r.add_argument("problem", help="problem file or packaged problem name (e.g. fig3)")
    r.add_argument(
        "--disturb", metavar="SCHEDULE", help="disturbance schedule (dlgp-disturbances/1, JSON or YAML)"
    )
    r.add_argument("--record", metavar="BAG", help="record the run into this rosbag2 (MCAP) folder")
    r.add_argument(
        "--video", metavar="FILE", help="MP4: camera view beside a 3D view, rendered from the recording"
    )
    r.add_argument("--rtf", type=float, help="free-running sim at this real-time factor instead of lock-step")
    r.add_argument(
        "--lockstep-timeout", type=float, default=0.5, help="lock-step: wall s the sim waits for each answer"
    )
    r.add_argument("--budget", type=float, default=300.0, help="sim-time budget (s, default 300)")
    r.add_argument("--timeout", type=float, help="wall-time limit (s; default none)")
    r.add_argument(
        "--discovery-timeout",
        type=float,
        default=30.0,
        help="wall s to wait for the other nodes' publishers before the simulator starts (default 30)",
    )
    poses = r.add_mutually_exclusive_group()
    poses.add_argument(
        "--perception", action="store_true", default=True, help="block poses from perception (default)"
    )
    poses.add_argument(
        "--ground-truth-poses", action="store_true", help="ground truth stands in for perception"
    )
    r.add_argument(
        "--cameras",
        type=int,
        choices=(1, 2),
        default=1,
        help="cameras perception uses: 1 (default) the main one above, 2 also the side one "
        "(dlgp_interfaces.camera.side_camera; not the default yet: docs/closed-loop-bench.md)",
    )
    r.add_argument("--out", help="folder of the report and the logs (default runs/PROBLEM-TIME)")
    r.add_argument("--planner", default="dlgp_planner/planner_node", help="planner executable as PKG/EXE")
    r.add_argument("--planner-module", help="start the planner as `python -m MODULE` instead (a stand-in)")
    for node in ("planner", "sim", "control", "perception"):
        r.add_argument(
            f"--{node}-param",
            action="append",
            metavar="NAME:=VALUE",
            help=f"extra parameter of the {node} node",
        )
    r.set_defaults(handler=_run)

    d = sub.add_parser("disturb", help="one disturbance of a running simulator")
    dsub = d.add_subparsers(dest="kind", required=True)
    tp = dsub.add_parser("teleport", help="put BODY at (X, Y) m in world on the table, yaw YAW rad")
    tp.add_argument("body")
    tp.add_argument("x")
    tp.add_argument("y")
    tp.add_argument("yaw", nargs="?")
    pp = dsub.add_parser("push", help="push BODY with (FX, FY) N in world axes")
    pp.add_argument("body")
    pp.add_argument("fx")
    pp.add_argument("fy")
    pp.add_argument("--duration", default="0.2", help="s of sim time (default 0.2)")
    kp = dsub.add_parser("knock", help="take BODY off its support: a teleport beside its column")
    kp.add_argument("body")
    for p in (tp, pp, kp):
        p.add_argument("--wait", type=float, default=10.0, help="wall s to wait for the simulator")
        p.set_defaults(handler=_disturb)

    b = sub.add_parser("bag", help="record or play rosbag2 (MCAP) recordings")
    bsub = b.add_subparsers(dest="bag_command", required=True)
    rec = bsub.add_parser("record", help="record topics of the live graph")
    rec.add_argument("--topics", nargs="+", help="topics (default: the run's recorded topics)")
    rec.add_argument("-o", "--output", required=True, help="bag folder to create (must not exist)")
    rec.add_argument("--seconds", type=float, help="wall time to record (default: until Ctrl-C)")
    rec.add_argument("--wait", type=float, default=10.0, help="wall s to wait for the topics to appear")
    rec.set_defaults(handler=_bag_record)
    play_p = bsub.add_parser("play", help="publish a recording at its recorded times")
    play_p.add_argument("bag")
    play_p.add_argument("--clock", action="store_true", help="publish /clock with the recorded time")
    play_p.add_argument("--topics", nargs="+", help="only these topics")
    play_p.add_argument("--rate", type=float, default=1.0, help="playback speed factor (default 1)")
    play_p.add_argument(
        "--delay", type=float, default=0.0, help="wall s between creating publishers and playing"
    )
    play_p.set_defaults(handler=_bag_play)
    return top


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        code: int = args.handler(args)
    except KeyboardInterrupt:
        code = EXIT_INTERRUPTED
    except ValueError as exc:  # e.g. a bad ROS_DOMAIN_ID
        print(f"dlgp: {exc}", file=sys.stderr)
        code = EXIT_BAD_INPUT
    return code


if __name__ == "__main__":
    sys.exit(main())
