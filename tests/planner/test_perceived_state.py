"""The WorldState from perceived block poses: stacks from heights, the hand, the tool, and the reasons
for every pose that cannot be read as a state (synthetic poses, with and without noise)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_interfaces.actions import Action, BlockTarget, TableTarget
from dlgp_interfaces.block_poses import BlockPose
from dlgp_interfaces.camera import camera_from_problem
from dlgp_interfaces.transforms import yaw_quaternion
from dlgp_planner.perceived_state import (
    ArmView,
    PerceptionTolerances,
    arm_shadow_distance,
    latest_poses,
    perceive_state,
    pose_freshness,
    poses_of_state,
    tilt_deg,
)
from dlgp_planner.state import WorldState
from support.problems import problem_of


def true_poses(
    state: WorldState, stamp: float, rng: np.random.Generator | None = None, noise: float = 0.0
) -> dict[str, BlockPose]:
    """:func:`poses_of_state` with uniform noise of ``noise`` (m on x, y, z; the same number x 1000 in
    deg on the yaw) on the blocks."""
    poses = poses_of_state(state, stamp)
    if rng is None:
        return poses
    for b in state.problem.block_names:
        p = poses[b]
        x, y, z = (v + rng.uniform(-noise, noise) for v in p.position)
        yaw = p.yaw + math.radians(rng.uniform(-1000 * noise, 1000 * noise))
        poses[b] = BlockPose(b, p.marker_id, (x, y, z), yaw_quaternion(yaw), p.scale, stamp)
    return poses


def assert_same_state(got: WorldState, want: WorldState, tol: float = 1e-9) -> None:
    assert got.support == want.support
    assert got.above == want.above
    assert got.held == want.held and got.tool_in_holder == want.tool_in_holder
    for b, (x, y, _yaw) in want.pose.items():
        gx, gy, _ = got.pose[b]
        assert math.hypot(gx - x, gy - y) <= tol, (b, got.pose[b], want.pose[b])


@pytest.mark.parametrize("family", ["fig3", "op", "tower", "tower_tool"])
def test_exact_poses_give_back_the_problems_state(family: str) -> None:
    problem = problem_of(family)
    want = WorldState.initial(problem)
    got = perceive_state(problem, true_poses(want, 1.0), now=1.0)
    assert got.state is not None, got.reason
    assert_same_state(got.state, want)
    # a stacked block takes its column's xy exactly, whatever its own marker says
    for b, s in want.support.items():
        if s not in ("table", "hand"):
            assert got.state.pose[b][:2] == got.state.pose[got.state.column_base(b)][:2]


def test_noisy_poses_give_the_same_supports_and_table_poses_within_the_noise() -> None:
    problem = problem_of("fig3")  # B on C, A alone
    want = WorldState.initial(problem)
    rng = np.random.default_rng(0)
    for _ in range(200):
        got = perceive_state(problem, true_poses(want, 2.0, rng, noise=0.004), now=2.1)
        assert got.state is not None, got.reason
        assert_same_state(got.state, want, tol=0.004 * math.sqrt(2) + 1e-12)


def _fig3_tower() -> WorldState:
    """fig3 with its three blocks stacked C-B-A, C at (0.6, 0)."""
    tower = WorldState.initial(problem_of("fig3"))
    tower = tower.apply(_move("B", "table", (0.53, -0.25, 0.0))).apply(_move("C", "table", (0.6, 0.0, 0.0)))
    return tower.apply(_move("B", "C")).apply(_move("A", "B"))


def test_a_three_block_tower_is_inferred_from_heights_and_its_hidden_blocks_may_be_stale() -> None:
    tower = _fig3_tower()
    problem = tower.problem
    poses = true_poses(tower, 10.0)
    # C and B are hidden under A: their poses were last seen long ago
    for b in ("B", "C"):
        poses[b] = _restamped(poses[b], 3.0)
    got = perceive_state(problem, poses, now=10.05)
    assert got.state is not None, got.reason
    assert got.state.support == {"C": "table", "B": "C", "A": "B"}
    assert got.state.column("C") == ["C", "B", "A"]
    # the top one stale too: unknown, with the reason
    poses["A"] = _restamped(poses["A"], 9.0)
    got = perceive_state(problem, poses, now=10.05)
    assert got.state is None and "'A'" in got.reason and "1.05 s old" in got.reason


def test_pose_freshness_names_the_stale_blocks_and_those_a_camera_above_should_see() -> None:
    tower = _fig3_tower()
    problem = tower.problem
    poses = true_poses(tower, 10.0)
    fresh = pose_freshness(problem, poses, 10.2)
    assert fresh.stale == () and fresh.unseen == ()
    for b in ("B", "C"):  # under A: stale, but no camera above sees them
        poses[b] = _restamped(poses[b], 3.0)
    fresh = pose_freshness(problem, poses, 10.2)
    assert fresh.stale == ("B", "C") and fresh.unseen == ()
    poses["A"] = _restamped(poses["A"], 9.0)  # the top one too: the camera should see it
    fresh = pose_freshness(problem, poses, 10.2)
    assert fresh.stale == ("A", "B", "C") and fresh.unseen == ("A",)
    # A in the hand: hidden itself, and B, under it a moment ago, is open to the camera now
    assert pose_freshness(problem, poses, 10.2, "A").unseen == ("B",)
    del poses["C"]  # never seen: stale, and not known to be covered
    fresh = pose_freshness(problem, poses, 10.2, "A")
    assert fresh.stale == ("A", "B", "C") and fresh.unseen == ("B", "C")
    # the arm over B (its TCP beyond B, seen from above): B is in its shadow, C was never seen
    bx, by = poses["B"].position[0], poses["B"].position[1]
    fresh = pose_freshness(problem, poses, 10.2, "A", hand_xy=(1.05 * bx, 1.05 * by))
    assert fresh.unseen == ("C",) and fresh.shadowed == ("B",)


def test_the_held_block_is_in_the_hand_whatever_its_last_pose_and_age() -> None:
    problem = problem_of("fig3")
    start = WorldState.initial(problem)
    poses = true_poses(start, 0.0)
    poses["A"] = _restamped(poses["A"], 0.0)  # last seen on the table, seconds ago
    for b in ("B", "C"):
        poses[b] = _restamped(poses[b], 5.0)
    got = perceive_state(problem, poses, now=5.0, holds="A")
    assert got.state is not None, got.reason
    assert got.state.support["A"] == "hand" and got.state.held == "A"
    assert got.state.support["B"] == "C"


def test_the_tool_is_in_its_holder_or_in_the_hand_and_anywhere_else_a_reason() -> None:
    problem = problem_of("tower_tool")
    assert problem.tool is not None
    start = WorldState.initial(problem)
    poses = true_poses(start, 1.0)
    got = perceive_state(problem, poses, now=1.0)
    assert got.state is not None and got.state.tool_in_holder and got.state.held is None
    held = perceive_state(problem, poses, now=1.0, holds=problem.tool.name)
    assert held.state is not None and not held.state.tool_in_holder and held.state.held == problem.tool.name
    tool = poses[problem.tool.name]
    poses[problem.tool.name] = BlockPose(
        tool.name,
        tool.marker_id,
        (tool.position[0] + 0.1, tool.position[1], 0.01),
        tool.orientation,
        tool.scale,
        1.0,
        "tool",
    )
    lying = perceive_state(problem, poses, now=1.0)
    assert lying.state is None and "neither in the hand nor in its holder (0.100 m" in lying.reason
    del poses[problem.tool.name]
    assert "no pose known for the tool" in perceive_state(problem, poses, now=1.0).reason


@pytest.mark.parametrize(
    ("change", "says"),
    [
        ("missing", "no pose known for 'A'"),
        ("stale", "pose of 'A' is 0.80 s old"),
        ("tilted", "'A' is tilted 30 deg"),
        ("fallen", "'A' fell off the table"),
        ("floating", "'A' is floating"),
        ("off_centre", "'B' lies 0.030 m off the centre of 'C'"),
        ("unknown_hand", "the hand holds 'Z'"),
    ],
)
def test_poses_that_make_no_state_say_why(change: str, says: str) -> None:
    problem = problem_of("fig3")
    poses = true_poses(WorldState.initial(problem), 1.0)
    holds: str | None = None
    a = poses["A"]
    if change == "missing":
        del poses["A"]
    elif change == "stale":
        poses["A"] = _restamped(a, 0.2)
    elif change == "tilted":
        half = math.radians(30.0) / 2.0
        poses["A"] = _with(a, orientation=(math.sin(half), 0.0, 0.0, math.cos(half)))
    elif change == "fallen":
        poses["A"] = _with(a, position=(1.2, 0.0, -0.5))
    elif change == "floating":
        poses["A"] = _with(a, position=(a.position[0], a.position[1], a.position[2] + 0.04))
    elif change == "off_centre":
        b = poses["B"]
        poses["B"] = _with(b, position=(b.position[0] + 0.03, b.position[1], b.position[2]))
    elif change == "unknown_hand":
        holds = "Z"
    got = perceive_state(problem, poses, now=1.0, holds=holds)
    assert got.state is None
    assert says in got.reason, got.reason


def test_a_block_perceived_inside_the_table_stands_on_it() -> None:
    # closed loop, OP-6 seed 0: O1's centre perceived at z = 0.019 m, a block 0.0736 m tall
    problem = problem_of("fig3")
    state = WorldState.initial(problem)
    poses = true_poses(state, 1.0)
    on_table = next(b for b in problem.blocks if state.support[b.name] == "table" and state.is_clear(b.name))
    p = poses[on_table.name]
    low = on_table.height / 2.0 - 0.018
    poses[on_table.name] = _with(p, position=(p.position[0], p.position[1], low))
    got = perceive_state(problem, poses, now=1.0)
    assert got.known, got.reason
    assert got.state is not None and got.state.support[on_table.name] == "table"
    assert got.state.pose[on_table.name][:2] == pytest.approx(state.pose[on_table.name][:2], abs=1e-9)
    poses[on_table.name] = _with(p, position=(p.position[0], p.position[1], -0.001))
    assert "fell off the table" in perceive_state(problem, poses, now=1.0).reason


def test_the_tolerances_are_the_documented_thresholds() -> None:
    problem = problem_of("fig3")
    poses = true_poses(WorldState.initial(problem), 1.0)
    tol = PerceptionTolerances()
    b = poses["B"]
    inside = dict(poses, B=_with(b, position=(b.position[0] + 0.019, b.position[1], b.position[2] + 0.014)))
    outside = dict(poses, B=_with(b, position=(b.position[0], b.position[1], b.position[2] + 0.016)))
    assert perceive_state(problem, inside, 1.0, tolerances=tol).known
    assert not perceive_state(problem, outside, 1.0, tolerances=tol).known
    assert perceive_state(problem, poses, now=1.0 + 0.5, tolerances=tol).known
    assert not perceive_state(problem, poses, now=1.0 + 0.51, tolerances=tol).known


def test_two_blocks_on_one_block_are_refused() -> None:
    problem = problem_of("fig3")
    poses = true_poses(WorldState.initial(problem), 1.0)
    b = poses["B"]
    poses["A"] = _with(poses["A"], position=(b.position[0] + 0.005, b.position[1], b.position[2]))
    got = perceive_state(problem, poses, now=1.0)
    assert got.state is None and "both rest on 'C'" in got.reason


def test_tilt_and_latest_poses() -> None:
    assert tilt_deg(yaw_quaternion(1.0)) == pytest.approx(0.0, abs=1e-6)
    half = math.radians(40.0) / 2.0
    assert tilt_deg((0.0, math.sin(half), 0.0, math.cos(half))) == pytest.approx(40.0)
    old = BlockPose("A", 0, (0, 0, 0), (0, 0, 0, 1), (1, 1, 1), 1.0)
    new = BlockPose("A", 0, (1, 0, 0), (0, 0, 0, 1), (1, 1, 1), 2.0)
    assert latest_poses([new, old])["A"] is new


def _move(obj: str, on: str, pose: tuple[float, float, float] | None = None) -> Action:
    target = TableTarget(pose) if on == "table" and pose is not None else BlockTarget(on)
    return Action("move", obj, target)


def _restamped(p: BlockPose, stamp: float) -> BlockPose:
    return BlockPose(p.name, p.marker_id, p.position, p.orientation, p.scale, stamp, p.kind)


def _with(p: BlockPose, **fields: object) -> BlockPose:
    values = {
        "name": p.name,
        "marker_id": p.marker_id,
        "position": p.position,
        "orientation": p.orientation,
        "scale": p.scale,
        "stamp": p.stamp,
        "kind": p.kind,
    }
    values.update(fields)
    return BlockPose(**values)  # type: ignore[arg-type]


def test_a_stale_pose_under_the_arm_is_kept_and_elsewhere_unknown() -> None:
    problem = problem_of("fig3")  # A alone at (0.45, 0.25)
    poses = true_poses(WorldState.initial(problem), 1.0)
    poses["A"] = _restamped(poses["A"], 0.0)
    assert not perceive_state(problem, poses, now=1.4).known  # no hand position: unknown
    over = perceive_state(problem, poses, now=1.4, hand_xy=(0.45, 0.25 + 0.14))
    assert over.state is not None and over.state.pose["A"][:2] == poses["A"].position[:2]
    # the arm reaches from the base over A to beyond it: A lies under the arm, 0.1 m from the TCP's line
    beyond = perceive_state(problem, poses, now=1.4, hand_xy=(0.9, 0.3))
    assert beyond.known
    away = perceive_state(problem, poses, now=1.4, hand_xy=(0.45, -0.25))
    assert not away.known and "pose of 'A' is 1.40 s old" in away.reason
    assert arm_shadow_distance(0.45, 0.25, (0.9, 0.5)) == pytest.approx(0.0, abs=1e-12)  # under the arm
    assert arm_shadow_distance(0.6, 0.0, (0.5, 0.0)) == pytest.approx(0.1)  # beyond the TCP
    assert arm_shadow_distance(-0.1, 0.0, (0.5, 0.0)) == pytest.approx(0.1)  # behind the base


def test_a_stale_pose_the_arm_hides_from_the_camera_is_kept_with_a_view_of_them() -> None:
    """A, 0.2 m from the arm seen from above (base to TCP), lies in the shadow of the high wrist and
    forearm seen from the camera above the workspace's centre: kept with the camera and the TCP
    (an :class:`ArmView`), unknown with the TCP's xy alone; the same stale pose far from the arm's
    shadow is unknown either way."""
    problem = problem_of("fig3")  # A alone at (0.45, 0.25)
    poses = true_poses(WorldState.initial(problem), 1.0)
    poses["A"] = _restamped(poses["A"], 0.0)
    camera = camera_from_problem(problem).position
    tcp = (0.5, 0.05, 0.3)
    assert arm_shadow_distance(0.45, 0.25, tcp[:2]) > 0.15
    assert not perceive_state(problem, poses, now=1.4, hand_xy=tcp[:2]).known
    seen = perceive_state(problem, poses, now=1.4, hand_xy=tcp[:2], view=ArmView(camera, tcp))
    assert seen.state is not None and seen.state.pose["A"][:2] == poses["A"].position[:2]
    freshness = pose_freshness(problem, poses, 1.4, hand_xy=tcp[:2], view=ArmView(camera, tcp))
    assert freshness.shadowed == ("A",) and freshness.unseen == ()
    away = (0.45, -0.3, 0.05)  # the arm over the other side of the table
    far = perceive_state(problem, poses, now=1.4, hand_xy=away[:2], view=ArmView(camera, away))
    assert not far.known and "pose of 'A' is 1.40 s old" in far.reason


def test_a_stale_pose_beyond_the_tcp_is_kept_while_the_hand_holds_the_hook() -> None:
    """During a pull the hook's foot lies behind the block it drags, out past the TCP, and hides it from
    the camera: within the hook's reach beyond the TCP a stale pose counts as hidden, only then."""
    problem = problem_of("tower_tool")
    assert problem.tool is not None
    state = WorldState.initial(problem)
    poses = true_poses(state, 1.0)
    name = problem.block_names[0]
    x, y = poses[name].position[:2]
    r = math.hypot(x, y)
    hand = (x * (r - 0.25) / r, y * (r - 0.25) / r)  # the TCP 0.25 m nearer the base than the block
    poses[name] = _restamped(poses[name], 0.0)
    assert not perceive_state(problem, poses, now=1.4, hand_xy=hand).known  # an empty hand: unknown
    with_hook = perceive_state(problem, poses, now=1.4, holds=problem.tool.name, hand_xy=hand)
    assert with_hook.state is not None and with_hook.state.pose[name][:2] == pytest.approx((x, y))
    assert arm_shadow_distance(0.9, 0.0, (0.5, 0.0), beyond=0.3) == pytest.approx(0.1)
    assert arm_shadow_distance(0.7, 0.0, (0.5, 0.0), beyond=0.3) == pytest.approx(0.0)


def test_a_block_on_a_low_column_perceived_low_is_no_state_not_a_second_block_on_the_table() -> None:
    """Closed loop, Tower-Tool-4 s1: B, seen again on A (3 cm tall) after 5 s under the hand, perceived
    low enough that its bottom was within the table's tolerance, read as standing on the table at A's
    place; the planner re-planned and proved B could never be taken. Two blocks inside each other are
    no state; two blocks side by side, touching under perception noise, are."""
    problem = problem_of("fig3")
    state = WorldState.initial(problem)
    upper = next(
        b for b, s in state.support.items() if s not in ("table", "hand") and state.support[s] == "table"
    )
    base = state.support[upper]
    poses = true_poses(state, 1.0)
    p = poses[upper]
    low = problem.block(upper).height / 2.0 + 0.01  # bottom 1 cm above the table: the table's tolerance
    poses[upper] = _with(p, position=(p.position[0] + 0.004, p.position[1], low))
    got = perceive_state(problem, poses, now=1.0)
    assert got.state is None and "inside each other" in got.reason, got.reason
    assert repr(base) in got.reason and repr(upper) in got.reason
    # side by side on the table, 5 cm apart less 3 mm of noise: a state
    side = WorldState.initial(problem)
    side.support[upper] = "table"
    side._rebuild_above()
    x, y, yaw = side.pose[base]
    side.pose[upper] = (x + problem.block(base).size / 2.0 + problem.block(upper).size / 2.0 - 0.003, y, yaw)
    for b in side.column(upper)[1:]:
        side.pose[b] = (*side.pose[upper][:2], side.pose[b][2])
    assert perceive_state(problem, true_poses(side, 1.0), now=1.0).known


@pytest.mark.parametrize("offset", [0.018, -0.012])
def test_a_stale_pose_under_a_newer_block_takes_the_height_that_block_implies(offset: float) -> None:
    """Closed loop, adversarial Tower-Tool-4 s9: D's last pose before A covered it was taken as the
    hand let D go, 1.8 cm high; D floated under A and the planner had no world state for good. The
    block on it says where its top is: the state is the true one."""
    problem = problem_of("tower")
    state = WorldState.initial(problem)
    upper = next(b for b in problem.block_names if state.support[b] in problem.block_names)
    lower = state.support[upper]  # a block something stands on
    poses = true_poses(state, 2.0)
    p = poses[lower]
    poses[lower] = _with(p, position=(p.position[0], p.position[1], p.position[2] + offset), stamp=1.0)
    got = perceive_state(problem, poses, now=2.0)
    assert got.state is not None, got.reason
    assert_same_state(got.state, state)
    # far more than half its height off is no seating error: the rules judge the pose as it is
    height = problem.block(lower).height
    poses[lower] = _with(
        p, position=(p.position[0], p.position[1], p.position[2] + 0.6 * height + 0.02), stamp=1.0
    )
    assert not perceive_state(problem, poses, now=2.0).known
    # a pose as new as the block's on it is taken as it is
    poses[lower] = _with(p, position=(p.position[0], p.position[1], p.position[2] + offset), stamp=2.0)
    fresh = perceive_state(problem, poses, now=2.0)
    assert (not fresh.known) if abs(offset) > 0.015 else fresh.known
