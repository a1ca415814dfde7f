"""The grasp choice from plain inputs: the wrist's neutral heading, neighbours along the closing axis
(turn or raise, checked against dlgp_interfaces.hand.lowest_tcp), the tool's two options."""

from __future__ import annotations

import math

import pytest
from dlgp_control.executor_config import ExecutorConfig
from dlgp_control.grasp_selection import (
    GoalHint,
    GraspDepth,
    GraspedObject,
    NearbyObject,
    choose_grasp,
    grasp_height,
    grasp_options,
    wrist_turn,
)
from dlgp_description.panda import MAX_OPENING
from dlgp_interfaces.hand import Neighbour, lowest_tcp
from dlgp_interfaces.transforms import wrap_angle

CFG = ExecutorConfig()
DEPTH = GraspDepth(CFG.grasp_depth, CFG.min_grasp_depth, CFG.open_margin)
SIZE = 0.05


def block(x: float = 0.5, y: float = 0.0, yaw: float = 0.0, height: float = 0.05) -> GraspedObject:
    return GraspedObject(x, y, height / 2.0, yaw, SIZE, height)


def neighbour(x: float, y: float, top: float, yaw: float = 0.0) -> NearbyObject:
    return NearbyObject(x, y, yaw, SIZE, top)


def closing_axis(psi: float) -> tuple[float, float]:
    """World (x, y) direction along which the pads close for a hand at yaw ``psi`` (its TCP y axis)."""
    return math.sin(psi), -math.cos(psi)


def lowest_for(obj: GraspedObject, psi: float, nearby: list[NearbyObject]) -> float:
    opening = min(MAX_OPENING, obj.width + DEPTH.open_margin)
    neighbours = [Neighbour(n.x, n.y, n.yaw, n.width, n.top) for n in nearby if not n.is_tool]
    return lowest_tcp(obj.x, obj.y, psi, opening, neighbours)[0]


def test_the_usual_grasp_height_is_grasp_depth_below_the_top_and_at_most_down_to_the_centre() -> None:
    assert grasp_height(0.05, False, 0.02) == pytest.approx(0.005)
    assert grasp_height(0.03, False, 0.02) == pytest.approx(0.0)  # a flat block: at its centre
    assert grasp_height(0.03, True, 0.02) == 0.0
    assert grasp_options(True) == [0.0, math.pi]
    assert grasp_options(False) == pytest.approx([0.0, math.pi / 2, math.pi, 3 * math.pi / 2])


@pytest.mark.parametrize("yaw", [0.0, 0.4, 1.2, -0.9, 2.8])
@pytest.mark.parametrize("where", [(0.5, 0.0), (0.4, 0.35), (0.45, -0.4)])
def test_with_nothing_near_the_grasp_is_nominal_and_the_wrist_turns_least(
    yaw: float, where: tuple[float, float]
) -> None:
    obj = block(*where, yaw=yaw)
    choice = choose_grasp(obj, [], None, DEPTH)
    assert choice.raise_by == 0.0
    turns = [wrist_turn(yaw + d, *where) for d in grasp_options(False)]
    assert wrist_turn(yaw + choice.yaw, *where) == pytest.approx(min(turns))
    assert wrist_turn(yaw + choice.yaw, *where) <= math.pi / 4 + 1e-9  # 4 options: never worse than 45 deg


def test_a_short_neighbour_below_the_pads_changes_nothing() -> None:
    obj = block(yaw=0.2)
    short = [neighbour(0.5, 0.08, top=0.012), neighbour(0.58, 0.0, top=0.012)]
    assert choose_grasp(obj, short, None, DEPTH) == choose_grasp(obj, [], None, DEPTH)


def test_a_tall_neighbour_along_the_closing_axis_turns_the_hand() -> None:
    """Without a neighbour the hand would close along world y (psi = 0); a tall block 8.5 cm along
    +y would meet the palm, so the hand turns to close along x, at the usual depth."""
    obj = block()
    assert choose_grasp(obj, [], None, DEPTH).yaw == 0.0
    tall = [neighbour(0.5, 0.085, top=0.12)]
    choice = choose_grasp(obj, tall, None, DEPTH)
    psi = obj.yaw + choice.yaw
    ax, ay = closing_axis(psi)
    assert abs(ay) < 1e-9 and abs(abs(ax) - 1.0) < 1e-9  # closing along x, across the neighbour
    assert choice.raise_by == 0.0
    assert lowest_for(obj, psi, tall) <= obj.z + grasp_height(obj.height, False, DEPTH.grasp_depth)
    # the turned-away axis would have needed more than the highest grasp allowed
    assert lowest_for(obj, 0.0, tall) > obj.top - DEPTH.min_grasp_depth


def test_neighbours_on_both_axes_leave_no_grasp_and_say_which() -> None:
    """A block 1 cm taller on each side, 10 cm away (beyond the fingers, under the palm): every grasp
    the hand's rules allow would put the palm on a neighbour, so the choice says so, naming them (the
    planner's rule, dlgp_interfaces.hand.GraspSite.blocked_by, which the pick then refuses at once)."""
    obj = block()
    around = [
        NearbyObject(0.5, 0.10, 0.0, SIZE, 0.06, name="N"),
        NearbyObject(0.60, 0.0, 0.0, SIZE, 0.06, name="E"),
    ]
    choice = choose_grasp(obj, around, None, DEPTH)
    assert choice.blocked is not None
    assert "N" in choice.blocked and "E" in choice.blocked
    # one of them gone: the other axis is usable, and chosen whatever the wrist turn
    alone = choose_grasp(obj, around[:1], None, DEPTH)
    assert alone.blocked is None
    ax, ay = closing_axis(obj.yaw + alone.yaw)
    assert (
        abs(ay) < 1e-9 and abs(abs(ax) - 1.0) < 1e-9
    )  # closing along x: the neighbour at +y is across the palm


def test_a_usable_grasp_is_still_raised_where_the_widest_palm_would_touch() -> None:
    """A neighbour just outside the palm's lower, narrower part but inside its widest part (a raised
    hand meets it higher up): the grasp stays usable and is raised as lowest_tcp says."""
    obj = block()
    nominal = obj.z + grasp_height(obj.height, False, DEPTH.grasp_depth)
    # across the palm (world x for psi = 0), 5.6 cm away: its face 3.1 cm from the centre
    side = [NearbyObject(0.556, 0.0, 0.0, SIZE, 0.075, name="S")]
    choice = choose_grasp(obj, side, None, DEPTH)
    assert choice.blocked is None
    psi = obj.yaw + choice.yaw
    lowest = lowest_for(obj, psi, side)
    assert choice.raise_by == pytest.approx(max(0.0, min(lowest, obj.top - DEPTH.min_grasp_depth) - nominal))


def test_a_neighbour_too_tall_to_clear_on_the_wrists_axis_wins_over_the_wrist_turn() -> None:
    """At (0.4, 0.35) the neutral wrist is at 41 deg; with the block at yaw 0.7 the best axis needs no
    turn. A tall neighbour along that axis costs more than turning 90 degrees."""
    x, y, yaw = 0.4, 0.35, 0.7
    obj = block(x, y, yaw=yaw)
    free = choose_grasp(obj, [], None, DEPTH)
    ax, ay = closing_axis(yaw + free.yaw)
    tall = [neighbour(x + 0.085 * ax, y + 0.085 * ay, top=0.2, yaw=yaw)]
    choice = choose_grasp(obj, tall, None, DEPTH)
    assert abs(wrap_angle(choice.yaw - free.yaw)) == pytest.approx(math.pi / 2)
    assert lowest_for(obj, yaw + choice.yaw, tall) <= obj.top - DEPTH.min_grasp_depth


def test_the_goal_steers_the_yaw_too() -> None:
    """A block at yaw 0.7 in front of the base: alone, the hand takes it at psi = 0.7 (0.87 rad the
    other way round). Going to a goal at yaw 1.9 there, psi = 0.7 would turn the wrist by 1.9 at the
    goal: the hand takes it a quarter turn round instead, the larger of both turns then least."""
    obj = block(yaw=0.7)
    assert choose_grasp(obj, [], None, DEPTH).yaw == 0.0
    goal = GoalHint(1.9, 0.5, 0.0)
    choice = choose_grasp(obj, [], goal, DEPTH)
    assert choice.yaw == pytest.approx(3 * math.pi / 2)

    def worst(delta: float) -> float:
        return max(wrist_turn(obj.yaw + delta, obj.x, obj.y), wrist_turn(goal.yaw + delta, goal.x, goal.y))

    assert worst(choice.yaw) == pytest.approx(min(worst(d) for d in grasp_options(False)))


def test_the_tool_has_two_options_and_is_never_raised() -> None:
    hook = GraspedObject(0.3, -0.55, 0.015, 0.0, 0.03, 0.03, is_tool=True)
    around = [neighbour(0.3, -0.47, top=0.2), neighbour(0.38, -0.55, top=0.2)]
    choice = choose_grasp(hook, around, None, DEPTH)
    assert choice.yaw in (0.0, math.pi)
    assert choice.raise_by == 0.0
    turned = GraspedObject(0.3, -0.55, 0.015, math.pi, 0.03, 0.03, is_tool=True)
    assert choose_grasp(turned, [], None, DEPTH).yaw == pytest.approx(math.pi)  # handle pointing back


def test_the_tool_nearby_steers_the_closing_axis_but_is_not_cleared_as_a_block() -> None:
    obj = block()
    hook = NearbyObject(0.5, 0.07, 0.0, 0.03, top=0.1, is_tool=True)
    choice = choose_grasp(obj, [hook], None, DEPTH)
    _, ay = closing_axis(obj.yaw + choice.yaw)
    assert abs(ay) < 1e-9  # pads close along x, away from the hook beside it
    assert choice.raise_by == 0.0


def test_a_grasp_under_the_arm_is_refused_at_once_and_says_the_arm() -> None:
    """Tower-8 seed 18's pick of H, made plain: a block on the table at 0.65 m with a tower of seven
    5 cm blocks 0.1 m nearer the base on the same radial line. With the pads closing across the radial
    line (yaw 0) the palm is clear of the tower, but the wrist and the forearm would come down on it;
    turned a quarter, the palm's length lies along the line and meets it: every option is refused,
    naming the tower's blocks tall enough and the part. A short tower (two blocks) leaves yaw 0."""
    obj = block(0.65, 0.0)
    tower = [NearbyObject(0.55, 0.0, 0.0, SIZE, 0.05 * (k + 1), name=f"T{k}") for k in range(7)]
    choice = choose_grasp(obj, tower, None, DEPTH)
    assert choice.blocked is not None
    assert "yaw +0 deg: the arm would touch T2, T3, T4, T5, T6;" in choice.blocked
    assert "yaw +90 deg: the hand would touch" in choice.blocked and "T0" not in choice.blocked
    assert choose_grasp(obj, tower[:2], None, DEPTH).blocked is None
