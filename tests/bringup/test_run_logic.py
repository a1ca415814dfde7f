"""The launcher's logic without ROS: disturbance schedules, where a knock puts a block, the goal check
and the run report."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
from dlgp_bringup.disturbances import (
    KNOCK_GAP,
    BodyState,
    DisturbanceError,
    Knock,
    Push,
    Teleport,
    knock_target,
    parse_numbers,
    resolve_teleport,
)
from dlgp_bringup.goal import GoalTolerance, GoalWatch, block_errors, goal_positions, goal_reached, tilt_deg
from dlgp_bringup.launcher import _Tracker
from dlgp_bringup.run_report import (
    CONTRACT,
    AppliedDisturbance,
    PoseFreshnessCount,
    RateMeter,
    RunReport,
    topic_rates,
)
from dlgp_bringup.schedule import ScheduleClock, load_schedule, parse_schedule
from dlgp_interfaces.block_poses import BlockPose
from dlgp_interfaces.documents import DocumentError
from dlgp_interfaces.problem import parse_problem
from dlgp_interfaces.transforms import yaw_quaternion
from support.problems import problem_document


def schedule_doc(*entries: dict[str, object]) -> dict[str, object]:
    return {"format": "dlgp-disturbances/1", "disturbances": list(entries)}


# -- schedules ------------------------------------------------------------------------------------
def test_a_schedule_parses_every_kind_and_trigger() -> None:
    entries = parse_schedule(
        schedule_doc(
            {"at": 4.0, "teleport": {"body": "B", "x": 0.45, "y": -0.3}},
            {"after_actions": 1, "delay": 0.5, "push": {"body": "A", "force": [3.0, -1.0], "duration": 0.4}},
            {"after_actions": 2, "knock": {"body": "A"}},
        )
    )
    assert entries[0].disturbance == Teleport("B", 0.45, -0.3, None) and entries[0].at == 4.0
    assert entries[1].disturbance == Push("A", 3.0, -1.0, 0.4)
    assert (entries[1].after_actions, entries[1].delay) == (1, 0.5)
    assert entries[2].disturbance == Knock("A") and entries[2].at is None


@pytest.mark.parametrize(
    ("entry", "field"),
    [
        ({"teleport": {"body": "B", "x": 0.4, "y": 0.0}}, "disturbances[0]"),  # no trigger
        ({"at": 1.0, "after_actions": 1, "knock": {"body": "A"}}, "disturbances[0]"),  # two triggers
        ({"at": 1.0}, "disturbances[0]"),  # no disturbance
        ({"at": -1.0, "knock": {"body": "A"}}, "disturbances[0].at"),
        ({"after_actions": 0, "knock": {"body": "A"}}, "disturbances[0].after_actions"),
        ({"at": 1.0, "push": {"body": "A", "force": [1.0]}}, "disturbances[0].push.force"),
        ({"at": 1.0, "teleport": {"body": "A", "x": 0.4, "y": 0.0, "z": 1.0}}, "disturbances[0].teleport"),
        ({"at": 1.0, "teleport": {"body": "A", "x": math.nan, "y": 0.0}}, "disturbances[0]"),
        ({"at": 1.0, "push": {"body": "A", "force": [math.inf, 0.0]}}, "disturbances[0]"),
    ],
)
def test_a_bad_schedule_entry_is_rejected_naming_its_field(entry: dict[str, object], field: str) -> None:
    with pytest.raises(DocumentError) as error:
        parse_schedule(schedule_doc(entry))
    assert error.value.field.startswith(field), error.value


def test_a_schedule_without_its_format_is_rejected() -> None:
    with pytest.raises(DocumentError):
        parse_schedule({"disturbances": []})
    with pytest.raises(DocumentError):
        parse_schedule({"format": "dlgp-disturbances/2", "disturbances": []})


def test_yaml_and_json_schedules_read_the_same(tmp_path: Path) -> None:
    yaml_path = tmp_path / "s.yaml"
    yaml_path.write_text(
        "format: dlgp-disturbances/1\ndisturbances:\n  - at: 2.5\n    teleport: {body: B, x: 0.5, y: 0.1, yaw: 0.2}\n"
    )
    json_path = tmp_path / "s.json"
    json_path.write_text(
        json.dumps(schedule_doc({"at": 2.5, "teleport": {"body": "B", "x": 0.5, "y": 0.1, "yaw": 0.2}}))
    )
    assert load_schedule(yaml_path) == load_schedule(json_path)
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(DocumentError, match="not valid JSON"):
        load_schedule(bad)
    with pytest.raises(DocumentError, match="cannot read"):
        load_schedule(tmp_path / "missing.yaml")


def test_the_example_schedules_are_valid() -> None:
    examples = sorted(
        (Path(__file__).resolve().parents[2] / "ros2_ws/src/dlgp_bringup/examples").glob("*.yaml")
    )
    assert examples
    for path in examples:
        assert load_schedule(path)


def test_the_schedule_clock_releases_each_entry_once_at_its_time() -> None:
    entries = parse_schedule(
        schedule_doc(
            {"at": 2.0, "knock": {"body": "A"}},
            {"after_actions": 1, "delay": 0.5, "knock": {"body": "B"}},
            {"after_actions": 1, "knock": {"body": "C"}},
            {"at": 1.0, "delay": 2.1, "knock": {"body": "D"}},
        )
    )
    clock = ScheduleClock(entries)
    assert clock.due(1.9, 0) == []
    assert [e.disturbance.body for e in clock.due(2.0, 0)] == ["A"]
    assert clock.due(2.5, 0) == []  # no action done yet
    assert [e.disturbance.body for e in clock.due(2.6, 1)] == ["C"]  # B armed at 2.6, due at 3.1
    assert clock.due(3.0, 1) == []
    assert [e.disturbance.body for e in clock.due(3.1, 1)] == ["B", "D"]
    assert clock.due(10.0, 5) == [] and clock.pending == 0


# -- disturbances ---------------------------------------------------------------------------------
def scene() -> dict[str, BodyState]:
    """A column of A (bottom) and B at (0.5, 0.0), C on the table at (0.5, 0.1) m."""
    return {
        "A": BodyState((0.5, 0.0, 0.025), 0.1, 0.05, 0.05),
        "B": BodyState((0.5, 0.0, 0.075), 0.1, 0.05, 0.05),
        "C": BodyState((0.5, 0.1, 0.025), 0.0, 0.05, 0.05),
    }


def test_a_knock_puts_the_block_beside_its_column_on_a_free_side() -> None:
    bodies = scene()
    x, y = knock_target("B", bodies)
    # left of the radial line (+y) is taken by C at 0.1 m: the right side (-y) is the next candidate
    assert x == pytest.approx(0.5) and y == pytest.approx(-(0.05 + KNOCK_GAP))
    placed = resolve_teleport(Knock("B"), bodies)
    assert placed.position == pytest.approx((0.5, -(0.05 + KNOCK_GAP), 0.025))  # on the table
    assert placed.yaw == pytest.approx(0.1)  # keeps its yaw
    for name, other in bodies.items():
        if name != "B":
            assert math.dist((x, y), other.position[:2]) >= 0.05 * math.sqrt(2.0)


def test_a_knock_with_every_side_taken_is_refused() -> None:
    d = 0.05 + KNOCK_GAP
    crowded = {"A": BodyState((0.5, 0.0, 0.025), 0.0, 0.05, 0.05)}
    for i, (dx, dy) in enumerate(((0, d), (0, -d), (-d, 0), (d, 0))):
        crowded[f"N{i}"] = BodyState((0.5 + dx, dy, 0.025), 0.0, 0.05, 0.05)
    with pytest.raises(DisturbanceError, match="no free spot"):
        knock_target("A", crowded)


def test_a_teleport_rests_on_the_table_and_keeps_the_yaw_unless_given() -> None:
    placed = resolve_teleport(Teleport("B", 0.4, -0.2), scene())
    assert placed.position == (0.4, -0.2, 0.025) and placed.yaw == pytest.approx(0.1)
    assert resolve_teleport(Teleport("B", 0.4, -0.2, 1.0), scene()).yaw == 1.0


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf", "1e400", "x"])
def test_non_finite_or_non_numbers_are_refused(bad: str) -> None:
    with pytest.raises(DisturbanceError, match="Y"):
        parse_numbers(["0.4", bad], ["X", "Y"])
    with pytest.raises(DisturbanceError):
        Teleport("A", 0.4, float(bad) if bad != "x" else math.nan)


def test_unknown_bodies_and_bad_durations_are_refused() -> None:
    with pytest.raises(DisturbanceError, match=r"unknown body 'Z'.*\['A', 'B', 'C'\]"):
        resolve_teleport(Teleport("Z", 0.4, 0.0), scene())
    with pytest.raises(DisturbanceError, match="positive"):
        Push("A", 1.0, 0.0, 0.0)


# -- the goal -------------------------------------------------------------------------------------
def tower_problem() -> object:
    blocks = [
        {"name": "A", "height": 0.06, "pose": [0.4, 0.1, 0.0]},
        {"name": "B", "height": 0.04, "pose": [0.4, -0.1, 0.0]},
        {"name": "C", "height": 0.05, "pose": [0.3, -0.2, 0.0]},
    ]
    return parse_problem(
        problem_document("t2", "tower", blocks, {"tower": {"base": [0.6, 0.0], "order": ["A", "B"]}})
    )


def pose(name: str, x: float, y: float, z: float, tilt: float = 0.0, yaw: float = 0.0) -> BlockPose:
    if tilt:
        half = math.radians(tilt) / 2.0
        quat = (math.sin(half), 0.0, 0.0, math.cos(half))  # about world x
    else:
        quat = yaw_quaternion(yaw)
    return BlockPose(name, 0, (x, y, z), quat, (0.05, 0.05, 0.05), 0.0)


def test_goal_positions_stack_the_heights() -> None:
    problem = tower_problem()
    assert goal_positions(problem) == {  # type: ignore[arg-type]
        "A": pytest.approx((0.6, 0.0, 0.03)),
        "B": pytest.approx((0.6, 0.0, 0.08)),
    }


def test_the_goal_check_respects_each_tolerance() -> None:
    problem = tower_problem()
    tol = GoalTolerance()
    good = {
        "A": pose("A", 0.6, 0.0, 0.03),
        "B": pose("B", 0.61, 0.01, 0.085, yaw=1.0),
        "C": pose("C", 0.3, -0.2, 0.025),
    }
    assert goal_reached(problem, good, None, tol)  # type: ignore[arg-type]
    assert not goal_reached(problem, good, "B", tol)  # type: ignore[arg-type]  # hand must be empty
    far = dict(good, B=pose("B", 0.6 + 0.0145, 0.0145, 0.08))  # 20.5 mm off in x-y
    assert not goal_reached(problem, far, None, tol)  # type: ignore[arg-type]
    low = dict(good, B=pose("B", 0.6, 0.0, 0.0689))  # 11.1 mm low
    assert not goal_reached(problem, low, None, tol)  # type: ignore[arg-type]
    tilted = dict(good, B=pose("B", 0.6, 0.0, 0.08, tilt=12.0))
    assert tilt_deg(tilted["B"].orientation) == pytest.approx(12.0)
    assert not goal_reached(problem, tilted, None, tol)  # type: ignore[arg-type]
    missing = {"A": good["A"]}
    assert not goal_reached(problem, missing, None, tol)  # type: ignore[arg-type]


def test_the_goal_must_hold_for_the_hold_time_without_a_break() -> None:
    problem = tower_problem()
    good = {"A": pose("A", 0.6, 0.0, 0.03), "B": pose("B", 0.6, 0.0, 0.08)}
    bad = {"A": pose("A", 0.6, 0.0, 0.03), "B": pose("B", 0.4, -0.1, 0.02)}
    watch = GoalWatch(problem, GoalTolerance(hold=1.0))  # type: ignore[arg-type]
    assert not watch.update(10.0, good, None)
    assert not watch.update(10.9, good, None)
    assert not watch.update(11.0, bad, None)  # broken: starts again
    assert not watch.update(11.5, good, None)
    assert not watch.update(12.4, good, None)
    assert watch.update(12.5, good, None) and watch.reached_at == 12.5
    assert watch.update(13.0, bad, None)  # once reached, stays reached


def test_block_errors_cover_every_block_and_only_goal_blocks_have_a_goal() -> None:
    problem = tower_problem()
    truth = {
        "A": pose("A", 0.603, 0.004, 0.032),
        "B": pose("B", 0.6, 0.0, 0.08),
        "C": pose("C", 0.3, -0.2, 0.025),
    }
    errors = {e.name: e for e in block_errors(problem, truth)}  # type: ignore[arg-type]
    assert errors["A"].horizontal == pytest.approx(0.005) and errors["A"].vertical == pytest.approx(0.002)
    assert errors["C"].goal is None and errors["C"].horizontal is None


# -- rates and the report -------------------------------------------------------------------------
def test_rates_are_counted_in_sim_time_per_window() -> None:
    meter = RateMeter()
    meter.open_window("/joint_states")
    for k in range(101):  # 1 kHz for 0.1 s
        meter.add("/joint_states", 1.0 + k * 0.001)
    meter.open_window("/joint_states")  # a gap of 5 s is not counted
    for k in range(51):  # 500 Hz for 0.1 s
        meter.add("/joint_states", 6.0 + k * 0.002)
    assert meter.rate("/joint_states") == pytest.approx(150 / 0.2)
    assert meter.measured_span("/joint_states") == pytest.approx(0.2)
    meter.add("/dlgp/plan", 3.0)
    assert meter.rate("/dlgp/plan") is None  # one message: no rate
    rates = {r.topic: r for r in topic_rates(meter)}
    assert set(rates) == set(CONTRACT)
    assert rates["/joint_states"].ok is True and rates["/dlgp/plan"].ok is None
    slow = RateMeter()
    for k in range(100):
        slow.add("/sim/effort_command", k * 0.0025)  # 400 Hz
    assert {r.topic: r for r in topic_rates(slow)}["/sim/effort_command"].ok is False


def test_the_report_says_what_happened_in_json_and_markdown(tmp_path: Path) -> None:
    meter = RateMeter()
    for k in range(31):
        meter.add("/camera/image_raw", k / 30.0)
    report = RunReport(
        problem="t2",
        outcome="goal reached",
        success=True,
        sim_time=12.0,
        wall_time=48.0,
        settings={"timing": "lock-step"},
        rates=topic_rates(meter),
        actions_done=[{"sim_time": 4.0, "plan_id": "p0", "seq": 0, "kind": "move", "object": "A"}],
        actions_failed=[],
        plan_ids=["p0", "p1", "p2"],
        disturbances=[AppliedDisturbance(1.0, "teleport B to (0.4, 0.0) m", "at t = 1 s")],
        block_errors=[e.to_dict() for e in block_errors(tower_problem(), {"A": pose("A", 0.6, 0.0, 0.03)})],  # type: ignore[arg-type]
        goal_reached_at=11.0,
        pauses={"block poses stale": 2},
        parks=[7.5],
    )
    json_path, md_path = report.write(tmp_path)
    doc = json.loads(json_path.read_text())
    assert doc["success"] is True and doc["real_time_factor"] == 0.25 and doc["replans"] == 2
    camera = next(r for r in doc["rates"] if r["topic"] == "/camera/image_raw")
    assert camera["rate_hz"] == pytest.approx(30.0) and camera["ok"] is True
    assert doc["rates_ok"] is True  # unmeasured topics (None) do not count as failures
    assert doc["disturbances"][0]["sim_time"] == 1.0
    assert doc["block_errors"][0]["name"] == "A" and doc["block_errors"][0]["horizontal_error"] == 0.0
    text = md_path.read_text()
    assert "**goal reached**" in text and "re-plans (plan_id changes): 2" in text
    assert "| `/camera/image_raw` | 30.0 |" in text and "block poses stale: 2" in text
    assert "t = 1.00 s (at t = 1 s): teleport B" in text
    assert (
        doc["controller_parks"] == [7.5] and "controller parks (after an action, with none coming): 1" in text
    )


def test_the_tracker_counts_each_park_once_from_the_status_documents() -> None:
    tracker = _Tracker()
    for t, state, phase in [(1.0, "executing", "retreat"), (2.0, "done", "hold"), (3.1, "done", "park"),
                            (3.2, "done", "park"), (4.0, "done", "hold"), (5.0, "failed", "park")]:  # fmt: skip
        tracker.on_status({"state": state, "phase": phase, "action": None}, t)
    assert tracker.parks == [3.1, 5.0]


def test_pose_freshness_counts_the_planners_cycles_and_ignores_documents_without_the_field(
    tmp_path: Path,
) -> None:
    count = PoseFreshnessCount()
    for poses in (
        {"stale": [], "unseen": [], "shadowed": []},
        {"stale": ["B"], "unseen": [], "shadowed": []},  # B under A
        {"stale": ["A", "B"], "unseen": ["A"], "shadowed": []},
        {"stale": ["A"], "unseen": [], "shadowed": ["A"]},  # under the arm
        None,  # an older planner: not a cycle that says anything
        {"stale": ["A"], "unseen": []},  # without shadowed: not counted
        {"stale": "A", "unseen": [], "shadowed": []},  # malformed: not counted
    ):
        count.add(poses)
    assert (count.cycles, count.all_fresh, count.all_visible_fresh, count.unseen) == (4, 1, 3, {"A": 1})
    report = RunReport("t2", "goal reached", True, 1.0, 2.0, {}, [], [], [], [], [], [], pose_freshness=count)
    json_path, md_path = report.write(tmp_path)
    assert json.loads(json_path.read_text())["pose_freshness"] == {
        "cycles": 4, "all_fresh": 1, "all_visible_fresh": 3, "unseen_cycles_by_block": {"A": 1},
        "rule": "arm shadow not visible",
    }  # fmt: skip
    assert "every block a camera above can see 3/4 (75 %)" in md_path.read_text()


@pytest.mark.parametrize(("given", "expected"), [(None, "LOCALHOST"), ("SUBNET", "SUBNET")])
def test_the_dlgp_command_keeps_the_environments_discovery_range(given: str | None, expected: str) -> None:
    """Unset: LOCALHOST; set: kept, even after every module of the command is imported."""
    env = {k: v for k, v in os.environ.items() if k != "ROS_AUTOMATIC_DISCOVERY_RANGE"}
    if given is not None:
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = given
    code = (
        "import os\n"
        "import dlgp_bringup.bag, dlgp_bringup.bag_play, dlgp_bringup.cli, dlgp_bringup.launcher\n"
        "from dlgp_bringup.launcher import ros_environment\n"
        "ros_environment()\n"
        "print(os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == expected


def test_a_push_is_refreshed_and_ended_on_the_sim_clock() -> None:
    from dlgp_bringup.ros_io import DisturbanceSender, header_stamp

    sent: list[tuple[str, object]] = []
    sender = DisturbanceSender(lambda topic, msg: sent.append((topic, msg)), refresh=0.2)
    sender.send(Push("A", 3.0, -1.0, 0.5), scene(), 10.0)
    forces = [(round(m.wrench.force.x, 3), round(m.wrench.force.y, 3)) for _, m in sent]  # type: ignore[attr-defined]
    assert forces == [(3.0, -1.0)] and sender.busy
    for t in (10.05, 10.1, 10.15, 10.2, 10.3, 10.45, 10.5):
        sender.tick(t)
    forces = [(round(m.wrench.force.x, 3), round(m.wrench.force.y, 3)) for _, m in sent]  # type: ignore[attr-defined]
    # refreshed once refresh / 2 = 0.1 s passed since the last (10.1, 10.2, 10.3, 10.45), zero at 10.5
    assert forces == [(3.0, -1.0)] * 5 + [(0.0, 0.0)]
    assert all(topic == "/sim/wrench" and m.header.frame_id == "A" for topic, m in sent)  # type: ignore[attr-defined]
    assert not sender.busy
    with pytest.raises(DisturbanceError, match="unknown body"):
        sender.send(Push("Z", 1.0, 0.0), scene(), 11.0)
    # a teleport: world frame, resting on the table, yaw as a quaternion about z
    sent.clear()
    sender.send(Teleport("C", 0.3, -0.4, math.pi / 2), scene(), 12.0)
    ((topic, msg),) = sent
    assert topic == "/sim/teleport" and msg.header.frame_id == "world" and msg.child_frame_id == "C"  # type: ignore[attr-defined]
    t, r = msg.transform.translation, msg.transform.rotation  # type: ignore[attr-defined]
    assert (t.x, t.y, t.z) == pytest.approx((0.3, -0.4, 0.025))
    assert (r.x, r.y, r.z, r.w) == pytest.approx((0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5)))
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    stamped = JointState()
    stamped.header.stamp.sec, stamped.header.stamp.nanosec = 12, 345_000_000
    assert header_stamp(serialize_message(stamped)) == pytest.approx(12.345)


def test_the_tracker_records_each_change_of_the_commanded_action_with_its_sim_time() -> None:
    from dlgp_bringup.launcher import _Tracker

    tracker = _Tracker(problem="p")
    for t, plan_id, seq in [(0.1, "a", 0), (0.2, "a", 0), (3.0, "a", 1), (4.0, "b", 0), (5.0, "a", 1)]:
        tracker.on_action({"problem": "p", "plan_id": plan_id, "seq": seq}, t)
    tracker.on_action({"problem": "other", "plan_id": "x", "seq": 0}, 6.0)  # another graph's: ignored
    assert tracker.action_changes == [
        {"sim_time": 0.1, "plan_id": "a", "seq": 0},
        {"sim_time": 3.0, "plan_id": "a", "seq": 1},
        {"sim_time": 4.0, "plan_id": "b", "seq": 0},
        {"sim_time": 5.0, "plan_id": "a", "seq": 1},  # a plan id that comes back is kept
    ]
    assert tracker.plan_ids == ["a", "b"]


def test_the_main_camera_alone_by_default_and_the_side_one_only_when_asked_with_perception() -> None:
    """node_specs: side_camera:=true on sim_node and perception_node only with --cameras 2 and
    perception (with ground-truth poses there is no perception node and no side camera)."""
    from dlgp_bringup.launcher import RunSettings, node_specs

    def side_flags(settings: RunSettings) -> dict[str, bool]:
        return {spec.name: "side_camera:=true" in spec.args for spec in node_specs(settings)}

    base = RunSettings(problem="fig3", out=Path("out"))
    assert not any(side_flags(base).values())
    two = RunSettings(problem="fig3", out=Path("out"), side_camera=True)
    assert side_flags(two) == {"sim": True, "perception": True, "control": False, "planner": False}
    truth = RunSettings(problem="fig3", out=Path("out"), perception=False, side_camera=True)
    assert side_flags(truth) == {"sim": False, "control": False, "planner": False}
