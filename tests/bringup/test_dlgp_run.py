"""``dlgp run`` end to end (the real sim, perception and control nodes as processes, the stand-in
planner), ``dlgp disturb`` on hostile input, and a bag recorded from ``dlgp bag play`` read back."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from dlgp_bringup.bag import BagWriter, mcap_summary, read_bag
from dlgp_bringup.disturbances import Push, Teleport
from dlgp_bringup.ros_graph import DomainPool
from dlgp_interfaces.problem import save_problem
from dlgp_planner.generators import generate
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

TESTS = Path(__file__).resolve().parents[1]
DLGP = [sys.executable, "-m", "dlgp_bringup.cli"]
#: ROS domains of the launcher tests (170-189), a few per test session.
next_domain = DomainPool(170, 20, stride=5)
#: The one domain of the clients that must stop before they talk.
QUIET_DOMAIN = next_domain()


def env_in(domain: int) -> dict[str, str]:
    return dict(
        os.environ,
        ROS_DOMAIN_ID=str(domain),
        PYTHONPATH=os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]),
        PYTHONUNBUFFERED="1",
    )


@pytest.mark.parametrize(
    "args",
    [
        ["teleport", "A", "nan", "0.0"],
        ["teleport", "A", "0.4", "inf"],
        ["teleport", "A", "0.4", "0.0", "-inf"],
        ["push", "A", "1e999", "0"],
        ["push", "A", "1", "0", "--duration", "0"],
        ["teleport", "A", "zero", "0"],
    ],
)
def test_dlgp_disturb_refuses_non_finite_numbers_with_status_2(args: list[str]) -> None:
    result = subprocess.run(
        [*DLGP, "disturb", *args, "--wait", "0.1"], env=env_in(QUIET_DOMAIN), capture_output=True, text=True
    )
    assert result.returncode == 2, result
    assert "Traceback" not in result.stderr
    # "-inf" looks like an option to argparse, which says so itself
    assert result.stderr.startswith("dlgp disturb: ") or "unrecognized arguments: -inf" in result.stderr


def test_negative_numbers_are_numbers_on_the_command_line() -> None:
    from dlgp_bringup.cli import _disturbance, parser

    args = parser().parse_args(["disturb", "teleport", "A", "0.4", "-0.15", "-1.2"])
    assert _disturbance(args) == Teleport("A", 0.4, -0.15, -1.2)
    args = parser().parse_args(["disturb", "push", "A", "-3", "0.5", "--duration", "0.4"])
    assert _disturbance(args) == Push("A", -3.0, 0.5, 0.4)


def test_dlgp_disturb_without_a_simulator_says_so_with_status_1() -> None:
    result = subprocess.run(
        [*DLGP, "disturb", "knock", "A", "--wait", "1"],
        env=env_in(next_domain()),
        capture_output=True,
        text=True,
    )
    assert result.returncode == 1 and "no /sim/ground_truth" in result.stderr, result


def test_dlgp_run_bad_input_gives_status_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: dlgp-disturbances/1\ndisturbances:\n  - at: 1.0\n")
    for args in (
        ["no-such-problem"],
        ["fig3", "--disturb", str(bad)],
        ["fig3", "--budget", "nan"],
        ["fig3", "--planner", "dlgp_planner/no_such_node"],
    ):
        result = subprocess.run(
            [*DLGP, "run", *args], env=env_in(QUIET_DOMAIN), capture_output=True, text=True
        )
        assert result.returncode == 2 and "dlgp run: " in result.stderr, result


HOSTILE_PLANS = """
import time, rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("hostile_plans")
pub = node.create_publisher(String, "/dlgp/plan", 10)
for _ in range(50):  # until the launcher's subscription has matched, then a few more
    if pub.get_subscription_count() > 0:
        break
    time.sleep(0.1)
for text in ("not json", '{"format": "dlgp-plan/1", "status": "bogus"}', "[" * 100000, "null") * 3:
    pub.publish(String(data=text))
    time.sleep(0.05)
time.sleep(0.5)
node.destroy_node()
rclpy.shutdown()
"""
"""Another terminal's process publishing malformed ``/dlgp/plan`` documents into the run's domain."""


def test_dlgp_run_builds_a_two_block_tower_through_a_teleport(tmp_path: Path) -> None:
    """Tower-2 (seed 0) with the stand-in planner and block B teleported at t = 1 s, before its move:
    the goal is reached, every contract rate holds, the report says so; an unknown body sent to the
    running simulator by ``dlgp disturb`` is refused with status 2, and malformed plan documents from
    another process are counted in the report, not taken for plans."""
    problem_path, plan_path = tmp_path / "tower-2.json", tmp_path / "tower-2.plan.json"
    bin_dir = Path(sys.executable).parent
    subprocess.run([bin_dir / "dlgp-gen", "tower", "2", "--seed", "0", "-o", problem_path], check=True)
    subprocess.run([bin_dir / "dlgp-plan", problem_path, "-o", plan_path], check=True)
    schedule = tmp_path / "disturb.json"
    teleport = {"body": "B", "x": 0.42, "y": -0.15, "yaw": 0.3}
    schedule.write_text(
        json.dumps({"format": "dlgp-disturbances/1", "disturbances": [{"at": 1.0, "teleport": teleport}]})
    )
    out = tmp_path / "run"
    domain = next_domain()
    command = [
        *DLGP,
        "run",
        str(problem_path),
        "--disturb",
        str(schedule),
        "--planner-module",
        "support.scripted_planner",
        "--planner-param",
        f"plan:={plan_path}",
        "--budget",
        "40",
        "--timeout",
        "300",  # wall s, a safety stop only: at a load of 6-10 the stack ran at 0.047 x real time
        "--out",
        str(out),
    ]
    run = subprocess.Popen(
        command, env=env_in(domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        time.sleep(8.0)  # the nodes are up: a hostile disturbance from "another terminal"
        hostile = subprocess.run(
            [*DLGP, "disturb", "teleport", "Z", "0.5", "0.0"],
            env=env_in(domain),
            capture_output=True,
            text=True,
        )
        junk = subprocess.run(  # and malformed plan documents: the launcher counts them, nothing else
            [sys.executable, "-c", HOSTILE_PLANS],
            env=env_in(domain),
            capture_output=True,
            text=True,
            timeout=60,
        )
        stdout, stderr = run.communicate(timeout=340)
    finally:
        if run.poll() is None:
            run.kill()
    assert hostile.returncode == 2 and "unknown body 'Z'" in hostile.stderr, hostile
    assert junk.returncode == 0, junk.stderr
    assert run.returncode == 0, stdout + stderr
    report = json.loads((out / "report.json").read_text())
    assert report["success"] and report["outcome"] == "goal reached"
    assert [(a["seq"], a["object"]) for a in report["actions_done"]] == [(0, "A"), (1, "B")]
    assert report["plan_ids"] == ["scripted"] and report["replans"] == 0
    assert report["rejected_documents"]["/dlgp/plan"]["count"] >= 1, report["rejected_documents"]
    (applied,) = report["disturbances"]
    assert applied["sim_time"] >= 1.0 and "teleport B" in applied["disturbance"] and "error" not in applied
    rates = {r["topic"]: r for r in report["rates"]}
    for topic in ("/clock", "/joint_states", "/sim/effort_command", "/camera/image_raw", "/dlgp/block_poses"):
        assert rates[topic]["ok"] is True, rates[topic]
    assert rates["/sim/effort_command"]["rate_hz"] >= 900.0  # lock-step: one answer per joint state
    for error in report["block_errors"]:
        assert error["horizontal_error"] <= 0.02 and abs(error["vertical_error"]) <= 0.01
    assert all(node["exit_status"] == 0 for node in report["nodes"].values()), report["nodes"]
    assert "**goal reached**" in (out / "report.md").read_text()
    assert "[dlgp run] t=" in stderr  # the disturbance was announced


def test_a_bag_played_by_dlgp_is_recorded_by_dlgp_as_it_was(tmp_path: Path) -> None:
    source = tmp_path / "source"
    with BagWriter(source, {"/joint_states": JointState, "/dlgp/note": String}) as bag:
        for k in range(20):
            msg = JointState(name=["j"], position=[0.01 * k])
            msg.header.stamp.sec, msg.header.stamp.nanosec = 5, 50_000_000 * k
            bag.write("/joint_states", msg)
            if k % 5 == 0:
                bag.write("/dlgp/note", String(data=f"note {k}"), 5_000_000_000 + 50_000_000 * k)
    domain = next_domain()
    copy = tmp_path / "copy"
    recorder = subprocess.Popen(
        [*DLGP, "bag", "record", "--topics", "/joint_states", "/clock", "-o", str(copy), "--seconds", "12"],
        env=env_in(domain),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    player = subprocess.run(
        [
            *DLGP,
            "bag",
            "play",
            str(source),
            "--clock",
            "--rate",
            "2",
            "--delay",
            "4",
            "--topics",
            "/joint_states",
        ],
        env=env_in(domain),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert player.returncode == 0, player.stderr
    assert "/joint_states 20" in player.stdout and "/clock 20" in player.stdout
    _out, err = recorder.communicate(timeout=60)
    assert recorder.returncode == 0, err
    played = list(read_bag(copy))
    joints = [m for m in played if m.topic == "/joint_states"]
    clocks = [m for m in played if m.topic == "/clock"]
    assert [m.t_ns for m in joints] == [5_000_000_000 + 50_000_000 * k for k in range(20)]
    assert [list(m.msg.position) for m in joints] == [[0.01 * k] for k in range(20)]
    assert sorted(m.t_ns for m in clocks) == [m.t_ns for m in joints]  # the recorded time on /clock
    assert all(isinstance(m.msg, Clock) for m in clocks)


def _cheap_run(out: Path, planner_module: str, problem: Path | str = "fig3") -> list[str]:
    """``dlgp run PROBLEM`` (fig3 by default) without camera and perception (ground truth as block
    poses)."""
    return [
        *DLGP,
        "run",
        str(problem),
        "--ground-truth-poses",
        "--sim-param",
        "camera_enabled:=false",
        "--planner-module",
        planner_module,
        "--budget",
        "60",
        "--timeout",
        "90",
        "--out",
        str(out),
    ]


def test_a_planner_never_seen_is_named_and_the_simulator_started_anyway(tmp_path: Path) -> None:
    """The simulator starts once the launcher has matched the other nodes' publishers; a planner that
    publishes nothing (the stand-in without a plan) is named after ``--discovery-timeout`` and the run
    goes on (here to its budget)."""
    out = tmp_path / "run"
    command = [*_cheap_run(out, "support.scripted_planner"), "--discovery-timeout", "8", "--budget", "1"]
    result = subprocess.run(command, env=env_in(next_domain()), capture_output=True, text=True, timeout=120)
    assert result.returncode == 1, result.stderr
    # (on a loaded machine control_node, importing Pinocchio, can be named too)
    named = re.search(
        r"no publisher of (.+) seen after 8\.\d s: starting the simulator anyway", result.stderr
    )
    assert named and {"/dlgp/plan", "/dlgp/action"} <= set(named[1].split(", ")), result.stderr
    # the launcher's own rclpy does not parse its command line (``camera_enabled:=false`` was read as
    # a remap rule of the observer's, with rcl's deprecation warning)
    assert "Found remap rule" not in result.stderr, result.stderr
    report = json.loads((out / "report.json").read_text())
    assert report["outcome"] == "budget exhausted" and report["sim_time_s"] >= 1.0
    assert set(report["nodes"]) == {"planner", "control", "sim"}


def test_a_bad_discovery_timeout_is_refused(tmp_path: Path) -> None:
    result = subprocess.run(
        [*_cheap_run(tmp_path / "run", "support.scripted_planner"), "--discovery-timeout", "nan"],
        env=env_in(next_domain()),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2 and "--discovery-timeout must be a finite number >= 0" in result.stderr
    assert not (tmp_path / "run").exists()


def test_a_node_that_dies_stops_the_run_cleanly(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = subprocess.run(
        _cheap_run(out, "support.no_such_planner"),
        env=env_in(next_domain()),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 1, result.stderr
    report = json.loads((out / "report.json").read_text())
    assert report["outcome"] == "node died: planner (exit status 1)" and not report["success"]
    assert "No module named support.no_such_planner" in result.stderr  # the end of its log is shown
    # the others were stopped and their exit statuses recorded (stopped in the middle of their own
    # start-up, a node may exit with an error of its own: control_node -2 when SIGINT hits its imports);
    # the simulator, started once the others are seen, never started
    assert set(report["nodes"]) == {"planner", "control"}
    assert "the simulator not started" in result.stderr
    assert all(isinstance(node["exit_status"], int) for node in report["nodes"].values())


def test_ctrl_c_stops_every_node_and_writes_the_report_and_a_complete_bag(tmp_path: Path) -> None:
    """Ctrl-C mid-run (``--record``): every node stopped by SIGINT (exit status 0, none killed), the
    report says interrupted, and the bag is closed: each MCAP file ends with its summary (chunk
    indexes, statistics), which counts what ``metadata.yaml`` and a full read count, up to the
    interrupt."""
    out = tmp_path / "run"
    # a problem whose plan takes about 40 s of sim time (fig3's 17 s were done before the interrupt
    # on a loaded machine, and the run then ended "goal reached")
    problem, plan = tmp_path / "tt4.json", tmp_path / "tt4.plan.json"
    save_problem(generate("tower_tool", 4, 0), problem)
    subprocess.run([Path(sys.executable).parent / "dlgp-plan", problem, "-o", plan], check=True)
    bag = out / "bag"
    command = [
        *_cheap_run(out, "support.scripted_planner", problem),
        "--planner-param",
        f"plan:={plan}",
        "--record",
        str(bag),
    ]
    run = subprocess.Popen(command, env=env_in(next_domain()), stderr=subprocess.PIPE, text=True)
    assert run.stderr is not None
    for line in run.stderr:  # a progress line 1.5 s of sim time in, an action under way: mid-run
        sim = re.search(r"\bsim +([0-9.]+) s", line)
        if "[dlgp run] wall" in line and " executing/" in line and sim and float(sim[1]) >= 1.5:
            break
    run.send_signal(signal.SIGINT)
    interrupted = time.monotonic()
    run.communicate(timeout=60)
    stopped_in = time.monotonic() - interrupted
    assert run.returncode == 130
    report = json.loads((out / "report.json").read_text())
    assert report["outcome"] == "interrupted" and report["sim_time_s"] > 0.0
    assert "interrupted" in (out / "report.md").read_text()
    assert {name: node["exit_status"] for name, node in report["nodes"].items()} == {
        "planner": 0,
        "control": 0,
        "sim": 0,
    }
    metadata = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    files = sorted(bag.glob("*.mcap"))
    summaries = [mcap_summary(f) for f in files]
    assert files and all(s is not None and s.chunk_indexes >= 1 for s in summaries), summaries
    messages = list(read_bag(bag))
    counted = sum(s.message_count for s in summaries if s is not None)
    assert counted == metadata["message_count"] == len(messages) > 0
    topics = {m.topic for m in messages}
    assert {"/clock", "/joint_states", "/sim/effort_command", "/dlgp/action"} <= topics, topics
    # the planner's first action is in the bag: the simulator starts once the bag's subscriptions
    # have matched the planner (it had missed the planner's first documents of two recordings)
    first = json.loads(next(m for m in messages if m.topic == "/dlgp/action").msg.data)
    logged = re.search(r"first documents at ([0-9.]+) s", (out / "planner.log").read_text())
    assert logged and first["seq"] == 0 and abs(first["stamp"] - float(logged[1])) < 1e-3, (first, logged)
    last = max(s.message_end_ns for s in summaries if s is not None) * 1e-9
    assert abs(last - report["sim_time_s"]) < 1.0, (last, report["sim_time_s"])  # recorded to the end
    print(
        f"Ctrl-C at {report['sim_time_s']:.1f} s of sim time: nodes {report['nodes']['planner']['exit_status']}"
        f"/{report['nodes']['control']['exit_status']}/{report['nodes']['sim']['exit_status']} (planner/"
        f"control/sim), dlgp run exited 130 in {stopped_in:.1f} s; bag: {len(messages)} messages in "
        f"{len(files)} MCAP file(s), {sum(s.chunk_indexes for s in summaries if s is not None)} chunk "
        f"index(es), the last at {last:.2f} s"
    )
