"""Each skill's phases and targets, on scripted observations (no MuJoCo): a pick follows a block that
moves, a place releases above its goal, a pull drags along the radial line and its retreat lifts."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pytest
from dlgp_control.executor_config import ExecutorConfig
from dlgp_control.grasp_selection import GraspChoice, grasp_height
from dlgp_control.phases import Actuate, Observation, Phase, Reach
from dlgp_control.skills.grip import Grip
from dlgp_control.skills.pick import pick_phases
from dlgp_control.skills.place import place_phases
from dlgp_control.skills.pull import pull_phases
from dlgp_control.skills.scene import ActionRefusedError, Scene
from dlgp_control.skills.sequence import action_phases
from dlgp_control.skills.transit import StraightUp
from dlgp_interfaces.action_command import make_action_command
from dlgp_interfaces.actions import Action, BlockTarget, HolderTarget, TableTarget
from dlgp_interfaces.hook import HookGeometry
from dlgp_interfaces.problem import Problem
from dlgp_interfaces.transforms import Pose, top_down_hand, wrap_angle
from support.scripted_arm import Driver, ScriptedWorld, distance_xy, scripted_problem

CFG = ExecutorConfig()
SIZE = 0.05


def setup(problem: Problem) -> tuple[Scene, Grip]:
    scene = Scene(problem, CFG, HookGeometry())
    return scene, Grip({n: d.width for n, d in scene.dims.items()}, CFG.width_tolerance)


def observe(world: ScriptedWorld, **changes: Any) -> Observation:
    """The world's observation with some fields replaced (a TCP put elsewhere, another finger width)."""
    return replace(world.observation(), **changes)


def names(phases: list[Phase]) -> list[str]:
    return [p.name for p in phases]


def high_over(world: ScriptedWorld, xy: Any, z: float = 0.6) -> Observation:
    """The world's observation with the TCP ``z`` high over ``xy``: where a transit's last leg starts
    (nothing is in its way; the target is then over its goal at the goal's own clearance)."""
    tcp = world.observation().tcp
    return observe(world, tcp=Pose(np.array([float(xy[0]), float(xy[1]), z]), tcp.rotation))


# ------------------------------------------------------------------------------------------------ pick
def two_blocks() -> Problem:
    return scripted_problem([("A", 0.5, 0.1, 0.3, 0.05), ("B", 0.45, -0.3, 0.0, 0.04)])


def pick_of_a(world: ScriptedWorld, scene: Scene, grip: Grip) -> list[Phase]:
    command = make_action_command("t", 0, 0.0, Action("pick", "A"), world.problem)
    grasp = command.target("grasp")
    assert grasp is not None
    return pick_phases(scene, grip, "A", grasp, None, world.observation())


def test_a_pick_approaches_descends_grasps_and_lifts() -> None:
    world = ScriptedWorld(two_blocks())
    scene, grip = setup(world.problem)
    phases = pick_of_a(world, scene, grip)
    assert names(phases) == ["approach", "descend", "grasp", "lift"]
    assert isinstance(phases[2], Actuate) and not phases[2].interruptible
    obs = world.observation()
    approach, descend = (p.setpoint(obs) for p in phases[:2])
    block = world.objects["A"]
    top = float(block.position[2]) + 0.025
    assert distance_xy(descend.tcp.position, block.position) < 1e-12  # straight above the centre
    assert float(descend.tcp.position[2]) == pytest.approx(top - CFG.grasp_depth)
    # from where the TCP is, B is not under the way to A: the approach heads straight for over A
    assert approach.tcp.position[:2] == pytest.approx(descend.tcp.position[:2], abs=1e-12)
    last = phases[0].setpoint(high_over(world, block.position[:2]))
    assert last.tcp.position[:2] == pytest.approx(descend.tcp.position[:2], abs=1e-12)
    over_a = high_over(world, block.position[:2])
    assert float(last.tcp.position[2]) == pytest.approx(scene.transit_z(over_a, None))
    assert approach.opening == descend.opening == pytest.approx(SIZE + CFG.open_margin)
    assert last.feed_forward and descend.feed_forward  # both follow the block (on the last leg)
    # the hand is top-down at one of the block's 4 symmetric yaws
    assert np.allclose(descend.tcp.rotation[:, 2], [0.0, 0.0, -1.0])
    turn = wrap_angle(descend.tcp.yaw - block.yaw)
    assert min(abs(wrap_angle(turn - k * math.pi / 2)) for k in range(4)) < 1e-9


def test_the_descend_target_follows_a_block_that_moves_between_cycles() -> None:
    world = ScriptedWorld(two_blocks())
    scene, grip = setup(world.problem)
    descend = pick_of_a(world, scene, grip)[1]
    before = descend.setpoint(world.observation()).tcp
    world.move("A", dx=0.03, dy=-0.02, dyaw=0.25)
    after = descend.setpoint(world.observation()).tcp
    assert after.position - before.position == pytest.approx([0.03, -0.02, 0.0], abs=1e-12)
    assert wrap_angle(after.yaw - before.yaw) == pytest.approx(0.25)  # the hand turns with it


def test_a_descent_goes_back_to_the_approach_when_the_block_drifts_sideways() -> None:
    world = ScriptedWorld(two_blocks())
    scene, grip = setup(world.problem)
    descend = pick_of_a(world, scene, grip)[1]
    at_grasp = descend.setpoint(world.observation()).tcp
    obs = observe(world, tcp=at_grasp)
    assert not descend.goes_back(obs)
    world.move("A", dx=CFG.follow_tolerance * 0.8)
    assert not descend.goes_back(observe(world, tcp=at_grasp))
    world.move("A", dx=CFG.follow_tolerance * 0.4)
    assert descend.goes_back(observe(world, tcp=at_grasp))


def test_a_pick_through_the_executor_takes_a_block_moved_during_the_descent() -> None:
    world = ScriptedWorld(two_blocks(), speed=0.3)
    driver = Driver(world)
    driver.command(Action("pick", "A"))
    assert driver.run(10.0, lambda: driver.executor.phase == "descend")
    driver.run(0.05)
    world.move("A", dx=0.01, dy=0.008)  # within follow_tolerance: the descent follows it
    assert driver.run_until_finished()
    assert driver.executor.state == "done", driver.executor.reason
    assert world.held == "A" and driver.executor.holds(world.finger_width) == "A"
    assert driver.phases() == ["approach", "descend", "grasp", "lift"]
    grasp = driver.cycles_in("grasp")
    assert distance_xy(grasp[0].setpoint.tcp.position, grasp[0].obs.poses["A"].position) < 1e-9
    lift = driver.cycles_in("lift")[-1].setpoint.tcp
    assert distance_xy(lift.position, grasp[-1].setpoint.tcp.position) < 1e-9  # straight up
    transit = driver.executor.scene.transit_z(world.observation(), driver.executor.grip)
    assert float(lift.position[2]) == pytest.approx(transit)  # clears the others with A below the hand


def test_a_missed_grasp_fails_and_a_held_object_lost_in_the_lift_fails_it() -> None:
    world = ScriptedWorld(two_blocks())
    scene, grip = setup(world.problem)
    phases = pick_of_a(world, scene, grip)
    grasp, lift = phases[2], phases[3]
    assert grasp.done(observe(world, finger_width=0.001)) == (
        "grasp of A missed (finger width 0.001 m, expected 0.050)"
    )
    assert grip.held is None
    assert grasp.done(observe(world, finger_width=0.049)) is None
    assert grip.held == "A" and grip.offset is not None
    assert lift.failure(observe(world, finger_width=0.049)) is None
    assert lift.failure(observe(world, finger_width=0.002)) == "dropped A (finger width 0.002 m)"


# ------------------------------------------------------------------------------------------------ place
def held_by(world: ScriptedWorld, grip: Grip, name: str, choice: GraspChoice | None = None) -> Pose:
    """Put ``name`` in the scripted hand, grasped the usual way; returns the grasp's TCP offset."""
    scene, _ = setup(world.problem)
    offset = scene.grasp_offset(name, choice or GraspChoice(0.0, 0.0))
    world.tcp = world.objects[name] @ offset
    world.held, world.held_in_tcp = name, offset.inverse()
    world.finger_width = scene.dims[name].width
    grip.take(name, offset)
    return offset


def test_a_place_releases_place_lift_above_its_goal_then_retreats_up() -> None:
    world = ScriptedWorld(two_blocks())
    scene, grip = setup(world.problem)
    offset = held_by(world, grip, "A")
    goal_xy_yaw = (0.55, -0.05, 0.3)
    command = make_action_command("t", 0, 0.0, Action("place", "A", TableTarget(goal_xy_yaw)), world.problem)
    goal = command.target("goal")
    assert goal is not None
    phases = place_phases(scene, grip, "A", goal)
    assert names(phases) == ["transit", "place", "release", "retreat"]
    obs = world.observation()
    goal_pose = Pose.from_xyz_yaw(0.55, -0.05, 0.025, 0.3)
    transit, place, release = (p.setpoint(obs) for p in phases[:3])
    expected = (goal_pose @ offset).position + np.array([0.0, 0.0, CFG.place_lift])
    assert place.tcp.position == pytest.approx(expected, abs=1e-12)
    assert release.tcp.position == pytest.approx(expected, abs=1e-12)
    assert release.opening == pytest.approx(SIZE + CFG.open_margin) and place.opening == 0.0
    assert place.max_speed is None  # far above it: at the controller's speed
    near = Pose(expected + np.array([0.0, 0.0, 0.02]), place.tcp.rotation)
    assert phases[1].setpoint(observe(world, tcp=near)).max_speed == CFG.place_speed  # slow near the goal
    last = phases[0].setpoint(high_over(world, expected[:2])).tcp
    assert last.position[:2] == pytest.approx(expected[:2], abs=1e-12)
    assert float(last.position[2]) == pytest.approx(scene.transit_z(high_over(world, expected[:2]), grip))
    assert not transit.feed_forward and not place.feed_forward  # never fed back through the hand
    # the object's centre is place_lift above its goal when the fingers open
    object_at_release = Pose(release.tcp.position, release.tcp.rotation) @ offset.inverse()
    assert object_at_release.position - goal_pose.position == pytest.approx([0, 0, CFG.place_lift], abs=1e-12)


def test_a_place_through_the_executor_ends_on_the_goal_and_judges_it() -> None:
    world = ScriptedWorld(two_blocks())
    driver = Driver(world)
    driver.command(Action("move", "A", BlockTarget("B")))
    assert driver.run_until_finished() and driver.executor.state == "done", driver.executor.reason
    assert driver.phases()[-4:] == ["transit", "place", "release", "retreat"]
    first_release = driver.cycles_in("release")[0]
    a, b = first_release.obs.poses["A"], world.objects["B"]
    assert distance_xy(a.position, b.position) < 1e-9
    assert float(a.position[2]) == pytest.approx(0.04 + 0.025 + CFG.place_lift)
    # on a block: the one of its 4 yaws nearest the held block's (no quarter turn of the wrist)
    assert abs(wrap_angle(4 * (a.yaw - b.yaw))) < 1e-9
    retreat = driver.cycles_in("retreat")[-1].setpoint.tcp
    released_at = driver.cycles_in("retreat")[0].obs.tcp.position
    assert distance_xy(retreat.position, released_at) == 0.0  # straight up
    assert float(retreat.position[2]) == pytest.approx(float(released_at[2]) + 0.025 + CFG.hover)
    assert world.held is None and driver.executor.holds(world.finger_width) is None


def test_a_placed_block_knocked_away_during_the_retreat_fails_the_move() -> None:
    world = ScriptedWorld(two_blocks())
    driver = Driver(world)
    driver.command(Action("move", "A", TableTarget((0.55, -0.05, 0.3))))
    assert driver.run(10.0, lambda: driver.executor.phase == "retreat")
    world.move("A", dx=0.05)
    assert driver.run_until_finished()
    assert driver.executor.state == "failed"
    assert driver.executor.reason == "A ended 0.050 m from its goal"


def test_an_object_not_seen_since_the_release_is_not_judged() -> None:
    world = ScriptedWorld(two_blocks())
    driver = Driver(world)
    driver.command(Action("move", "A", TableTarget((0.55, -0.05, 0.3))))
    assert driver.run(10.0, lambda: driver.executor.phase == "place")
    world.hidden = {"A"}  # under the hand: its last pose is from before the release
    assert driver.run(10.0, lambda: driver.executor.phase == "retreat")
    world.move("A", dx=0.05)
    assert driver.run_until_finished()
    assert driver.executor.state == "done", driver.executor.reason


# ------------------------------------------------------------------------------------------------ pull
def pull_world(angle: float = 0.35, turn: float = 0.1) -> tuple[ScriptedWorld, tuple[float, float, float]]:
    x, y = 0.85 * math.cos(angle), 0.85 * math.sin(angle)
    world = ScriptedWorld(scripted_problem([("P", x, y, angle + turn, 0.05)], tool=True))
    return world, (0.70 * math.cos(angle), 0.70 * math.sin(angle), angle + turn)


@dataclass
class PullCase:
    """A block 0.85 m out, the hook in the hand, and the phases of its pull to 0.70 m."""

    world: ScriptedWorld
    scene: Scene
    grip: Grip
    phases: list[Phase]
    offset: Pose
    """The TCP's pose in the tool frame."""
    goal_xy: np.ndarray


def pull_setup(angle: float = 0.35) -> PullCase:
    world, to = pull_world(angle)
    scene, grip = setup(world.problem)
    offset = held_by(world, grip, "hook")
    command = make_action_command("t", 0, 0.0, Action("pull", "P", TableTarget(to)), world.problem)
    goal = command.target("goal")
    assert goal is not None
    return PullCase(world, scene, grip, pull_phases(scene, grip, "P", goal), offset, np.array(to[:2]))


def test_a_pull_approaches_hooks_drags_and_retreats() -> None:
    case = pull_setup()
    world, phases = case.world, case.phases
    assert names(phases) == ["approach", "hook", "drag", "retreat"]
    obs = world.observation()
    hook = phases[1].setpoint(obs)
    over = high_over(world, hook.tcp.position[:2])
    approach = phases[0].setpoint(over)
    assert approach.tcp.position[:2] == pytest.approx(hook.tcp.position[:2], abs=1e-12)
    assert float(approach.tcp.position[2]) == pytest.approx(case.scene.transit_z(over, case.grip))
    tool_at_hook = hook.tcp @ case.offset.inverse()
    assert float(tool_at_hook.position[2]) == pytest.approx(0.015 + CFG.drag_height)
    assert not approach.feed_forward and not hook.feed_forward


@pytest.mark.parametrize("angle", [0.35, -0.5])
def test_the_drag_target_lies_on_the_radial_line_frozen_when_the_drag_starts(angle: float) -> None:
    case = pull_setup(angle)
    world, phases = case.world, case.phases
    hook_geometry = HookGeometry()
    block_xy = world.objects["P"].position[:2]
    u = (block_xy - case.goal_xy) / np.linalg.norm(block_xy - case.goal_xy)
    v = np.array([-u[1], u[0]])
    drag = phases[2]
    drag.start(world.observation())
    world.move("P", dx=0.02, dy=-0.03)  # after the drag began, the line stays where it was
    target = drag.setpoint(world.observation()).tcp
    tool = target @ case.offset.inverse()
    assert wrap_angle(tool.yaw - math.atan2(u[1], u[0])) == pytest.approx(0.0, abs=1e-9)  # handle along u
    foot = tool.position[:2] + v * (hook_geometry.pad / 2.0 + hook_geometry.foot) / 2.0
    along = float((foot - case.goal_xy) @ u)
    across = float((foot - case.goal_xy) @ v)
    assert across == pytest.approx(0.0, abs=1e-12)  # on the radial line through the goal
    assert along == pytest.approx(-(0.30 - hook_geometry.width / 2.0), abs=0.04)  # foot beyond the block
    assert drag.setpoint(world.observation()).max_speed == CFG.drag_speed


def test_the_hook_follows_the_block_before_the_drag_and_goes_back_when_it_drifts() -> None:
    case = pull_setup()
    world, phases = case.world, case.phases
    hook = phases[1]
    at = hook.setpoint(world.observation()).tcp
    assert not hook.goes_back(observe(world, tcp=at))
    world.move("P", dx=0.02)
    moved = hook.setpoint(world.observation()).tcp
    assert distance_xy(moved.position, at.position) > 0.015
    assert hook.goes_back(observe(world, tcp=at))


def test_a_drag_ends_when_the_block_is_seen_at_its_goal() -> None:
    case = pull_setup()
    world, phases = case.world, case.phases
    drag = phases[2]
    assert isinstance(drag, Reach)
    drag.start(world.observation())
    obs = world.observation()
    assert not drag.finished(obs, drag.setpoint(obs))
    world.objects["P"] = Pose.from_xyz_yaw(float(case.goal_xy[0]) + 0.005, float(case.goal_xy[1]), 0.025, 0.0)
    world.t += 0.01
    world.seen["P"] = world.t
    world.reported["P"] = world.objects["P"]
    obs = world.observation()
    assert drag.finished(obs, drag.setpoint(obs))


def test_the_pull_retreat_lifts_the_hook_straight_up_and_judges_the_block() -> None:
    case = pull_setup()
    world, phases = case.world, case.phases
    drag, retreat = phases[2], phases[3]
    assert isinstance(retreat, StraightUp)
    drag.start(world.observation())
    start = world.tcp
    retreat.start(world.observation())
    up = retreat.setpoint(world.observation()).tcp
    assert distance_xy(up.position, start.position) == 0.0
    assert float(up.position[2]) == pytest.approx(case.scene.transit_z(world.observation(), case.grip))
    assert float(up.position[2]) > float(start.position[2])
    assert np.array_equal(up.rotation, start.rotation)
    world.t += 0.01
    world.seen["P"] = world.t
    assert retreat.done(world.observation()) is not None  # the block is still 15 cm out
    assert "from its goal" in str(retreat.done(world.observation()))


@pytest.mark.parametrize(
    ("along", "across", "fails"),
    [(0.0, 0.0, False), (0.015, 0.0, False), (0.025, 0.0, True), (0.0, 0.03, False), (0.005, 0.04, True)],
)
def test_a_pulled_block_is_judged_along_its_line_and_may_slide_across_it(
    along: float, across: float, fails: bool
) -> None:
    """A block ends within ``goal_check`` along the pull, within ``pull_slide`` across it (it turns
    flush with the foot and slides along it)."""
    case = pull_setup()
    world, phases = case.world, case.phases
    drag, retreat = phases[2], phases[3]
    u = world.objects["P"].position[:2] - case.goal_xy
    u = u / np.linalg.norm(u)
    v = np.array([-u[1], u[0]])
    drag.start(world.observation())
    retreat.start(world.observation())
    end = case.goal_xy + along * u + across * v
    world.objects["P"] = Pose.from_xyz_yaw(float(end[0]), float(end[1]), 0.025, 0.6)
    world.t += 0.01
    world.seen["P"] = world.t
    world.reported["P"] = world.objects["P"]
    verdict = retreat.done(world.observation())
    assert (verdict is not None) == fails, verdict
    assert CFG.pull_slide > CFG.goal_check


def test_a_pull_through_the_executor_brings_the_block_to_its_goal() -> None:
    world, to = pull_world()
    driver = Driver(world)
    driver.command(Action("pick", "hook"))
    assert driver.run_until_finished() and driver.executor.state == "done", driver.executor.reason
    driver.command(Action("pull", "P", TableTarget(to)))

    def drag_it() -> bool:
        world.dragged = {"P"} if driver.executor.phase == "drag" else set()
        return driver.executor.finished

    assert driver.run(30.0, drag_it)
    assert driver.executor.state == "done", driver.executor.reason
    assert driver.phases()[-4:] == ["approach", "hook", "drag", "retreat"]
    assert distance_xy(world.objects["P"].position, to) < CFG.pull_tolerance + 1e-9
    driver.command(Action("place", "hook", HolderTarget()))
    assert driver.run_until_finished() and driver.executor.state == "done", driver.executor.reason
    hook = world.objects["hook"]
    assert distance_xy(hook.position, (0.30, -0.55)) < 1e-6 and abs(hook.yaw) < 1e-6


@pytest.mark.parametrize(
    ("heading", "refused"), [(0.0, False), (0.6, False), (-1.2, False), (math.pi, True), (-2.3, True)]
)
def test_a_pull_the_wrist_cannot_make_is_refused_before_the_arm_moves(heading: float, refused: bool) -> None:
    """The hand's yaw follows the pull's heading (goal to block) turned from radial by ``heading``: the
    planner's radial pulls (0) and headings within the wrist's window run; a block pulled away from the
    base (pi) or turned past joint 7's clockwise limit (-2.3 rad < REL_MIN) is refused with the angle."""
    angle = 0.35
    world, _ = pull_world(angle)
    scene, grip = setup(world.problem)
    held_by(world, grip, "hook")
    block = world.objects["P"].position[:2]
    away = angle + heading  # direction from the goal toward the block
    to = (float(block[0] - 0.12 * math.cos(away)), float(block[1] - 0.12 * math.sin(away)), 0.0)
    command = make_action_command("t", 0, 0.0, Action("pull", "P", TableTarget(to)), world.problem)
    goal = command.target("goal")
    assert goal is not None
    if not refused:
        assert names(pull_phases(scene, grip, "P", goal, world.observation())) == [
            "approach",
            "hook",
            "drag",
            "retreat",
        ]
        return
    with pytest.raises(ActionRefusedError, match=r"deg from radial .*beyond the wrist's window"):
        pull_phases(scene, grip, "P", goal, world.observation())
    with pytest.raises(ActionRefusedError):
        action_phases(command, world.observation(), scene, grip)


def test_a_pull_fails_at_once_when_the_block_seen_again_takes_the_heading_out_of_the_wrists_window() -> None:
    """The pull starts on the pose the controller has (the planner's radial pull); the block then shows
    up beyond its goal, on the far side (it had been moved while hidden): the approach and the hook's
    lowering fail with the angle at that cycle instead of stalling at joint 7's limit."""
    case = pull_setup()
    world, phases = case.world, case.phases
    approach, lower = phases[0], phases[1]
    assert approach.failure(world.observation()) is None and lower.failure(world.observation()) is None
    block = world.objects["P"].position[:2]
    beyond = case.goal_xy + 0.8 * (case.goal_xy - block)  # past the goal, seen from the block
    world.move("P", dx=float(beyond[0] - block[0]), dy=float(beyond[1] - block[1]))
    for phase in (approach, lower):
        reason = phase.failure(world.observation())
        assert reason is not None and "beyond the wrist's window" in reason, reason


# ------------------------------------------------------------------------------------------------ start
def test_an_action_that_starts_low_rises_first_and_a_pick_of_the_held_object_has_nothing_to_do() -> None:
    world = ScriptedWorld(two_blocks())
    scene, grip = setup(world.problem)
    world.tcp = Pose(np.array([0.3, 0.2, 0.05]), top_down_hand(0.4))
    command = make_action_command("t", 0, 0.0, Action("pick", "A"), world.problem)
    phases = action_phases(command, world.observation(), scene, grip)
    assert names(phases) == ["retreat", "approach", "descend", "grasp", "lift"]
    rise = phases[0]
    rise.start(world.observation())
    up = rise.setpoint(world.observation())
    assert distance_xy(up.tcp.position, world.tcp.position) == 0.0
    assert float(up.tcp.position[2]) == pytest.approx(scene.transit_z(world.observation(), grip))
    assert up.opening == scene.empty_opening
    offset = held_by(world, grip, "A")
    assert float(offset.position[2]) == pytest.approx(grasp_height(0.05, False, CFG.grasp_depth))
    assert action_phases(command, world.observation(), scene, grip) == []


def test_a_place_done_remembers_where_the_block_was_put() -> None:
    """The controller keeps the goal pose of what it put down, with the release time: the arm hovering
    over it then hides it from a camera above, and a later action on it must not use its old pose."""
    world = ScriptedWorld(two_blocks())
    driver = Driver(world)
    assert not driver.executor.scene.placed
    driver.command(Action("move", "A", BlockTarget("B")))
    assert driver.run_until_finished() and driver.executor.state == "done", driver.executor.reason
    pose, since = driver.executor.scene.placed["A"]
    assert distance_xy(pose.position, world.objects["B"].position) < 1e-9
    first = driver.cycles_in("retreat")[0].obs.t  # the retreat starts in the cycle the release ends
    assert first - 0.011 <= since <= first


def ring_around_t() -> Problem:
    """Adversarial OP-6 seed 1 of the closed-loop bench after its plan's four moves (positions to
    0.1 mm): the 4 cm target T among four 10-12 cm blocks that leave the hand and the arm just room."""
    return scripted_problem(
        [
            ("T", 0.2641, 0.3601, -0.4660, 0.04),
            ("O1", 0.3416, 0.3369, -0.3833, 0.1072),
            ("O2", 0.3811, 0.4285, -0.6517, 0.10087),
            ("O3", 0.1854, 0.4527, -0.5088, 0.11639),
            ("O4", 0.2913, 0.2520, -0.5745, 0.10634),
        ]
    )


def test_a_block_on_the_table_is_seated_there_whatever_its_perceived_height() -> None:
    """The camera's depth is its least precise coordinate: T perceived 1 cm low (or a neighbour 1 cm
    high) made the arm's check refuse a pick that the hand's rules allow where the blocks stand. A
    block within ``seat_tolerance`` of standing on the table stands there; one held higher does not."""
    problem = ring_around_t()
    scene, grip = setup(problem)
    world = ScriptedWorld(problem)
    command = make_action_command("t", 0, 0.0, Action("pick", "T"), problem)
    grasp = command.target("grasp")
    assert grasp is not None
    assert pick_phases(scene, grip, "T", grasp, None, world.observation())  # allowed where they stand
    for name, dz in (("T", -0.01), ("O1", 0.01), ("O3", 0.012)):
        seen = dict(world.observation().poses)
        p = seen[name]
        seen[name] = Pose(p.position + np.array([0.0, 0.0, dz]), p.rotation)
        obs = observe(world, poses=seen)
        assert scene.frame_pose(name, obs).position[2] == pytest.approx(problem.block(name).height / 2.0)
        assert pick_phases(scene, grip, "T", grasp, None, obs)
        unseated = Scene(problem, replace(CFG, seat_tolerance=0.0), HookGeometry())
        with pytest.raises(ActionRefusedError, match="the arm would touch"):
            pick_phases(unseated, grip, "T", grasp, None, obs)
    lifted = dict(world.observation().poses)
    p = lifted["T"]
    lifted["T"] = Pose(p.position + np.array([0.0, 0.0, 0.03]), p.rotation)
    assert scene.frame_pose("T", observe(world, poses=lifted)).position[2] == pytest.approx(0.02 + 0.03)


def test_a_block_over_another_is_not_seated_on_the_table_however_low_it_is_seen() -> None:
    """B on the 3 cm tall A, perceived 1.5 cm low (closed loop, Tower-Tool-4 s1): its bottom is within
    the table's tolerance, but A's footprint lies under it, so it is still on A."""
    problem = scripted_problem([("A", 0.5, 0.1, 0.3, 0.03), ("B", 0.45, -0.3, 0.0, 0.05)])
    scene, _ = setup(problem)
    world = ScriptedWorld(problem)
    seen = dict(world.observation().poses)
    a = seen["A"]
    low = 0.03 + 0.025 - 0.015
    seen["B"] = Pose(np.array([a.position[0] + 0.004, a.position[1], low]), a.rotation)
    obs = observe(world, poses=seen)
    assert scene.frame_pose("B", obs).position[2] == pytest.approx(low)
    assert scene.frame_pose("A", obs).position[2] == pytest.approx(0.015)
    beside = dict(seen, B=Pose(np.array([a.position[0] + 0.05, a.position[1], low]), a.rotation))
    assert scene.frame_pose("B", observe(world, poses=beside)).position[2] == pytest.approx(0.025)
