"""The planner's :class:`~dlgp_planner.state.WorldState` from perceived block poses and the hand's contents.

Plain Python, no ROS. Input: the latest :class:`~dlgp_interfaces.block_poses.BlockPose` of each object
(world frame, m, unit quaternion; ``stamp`` = sim time it was last seen, s), the current sim time and
what the controller says the hand holds (``dlgp-action-status/1``'s ``hand.holds``; None = empty, also
before the first status). Output: a :class:`PerceivedState` whose ``state`` is the WorldState, or None
with the ``reason`` why none can be built; never a guess.

Rules, in order (tolerances in :class:`PerceptionTolerances`):

1. **Held**: the block the hand holds has ``support = hand`` and keeps its last pose, however old (it
   is hidden under the hand); the tool in the hand makes ``held`` the tool and ``tool_in_holder`` false.
2. **Unknown**: a block the problem has and no pose names, or (not held) whose pose is older than
   ``max_age`` (0.5 s of sim time), that no block stands on and that is not under the hand, is
   unknown: no state. A stale block under another one is kept (a block lower in a stack is hidden
   from the camera and keeps its old stamp, docs/spec/ros-graph.md), so a column is known while its top
   block is fresh; a block counts as standing on another when rule 4 finds it stacked there. So is a
   stale block (or tool) within ``occlusion_radius`` (0.15 m) in xy of the arm seen from above, the
   segment from the robot's base (the world origin) to the TCP (the status's ``ee``), continued by the
   hook's reach when the hand holds the hook: the arm hides it from a camera above (after a place, the
   arm hovers over the block and its neighbours; during a pull the hook covers the block it drags).
   With an :class:`ArmView` (the camera's position and the TCP's), so is one whose top the arm's links
   hide from that camera (:func:`~dlgp_planner.arm_occlusion.arm_hides`: seen from above the
   workspace's centre, the high wrist and forearm hide blocks far from the arm's footprint).
3. **Not flat**: a block (not held) whose z axis leans more than ``max_tilt_deg`` (10 deg) from the
   vertical is tilted: no state. One whose centre is below the table top (z < 0) fell off the table:
   no state. One whose centre is above the table top but lower than ``height / 2`` would stand inside
   the table, which a rigid block cannot: its perceived z is wrong (closed loop, OP-6: a block perceived
   18-20 mm low for 30 s while it stood untouched) and it counts as standing on the table (rule 4).
4. **Supports, from the heights**: first, a block whose pose is older than that of the block right on
   it (within ``STACK_XY_TOLERANCE`` in xy, above it) was last seen before it was covered, perhaps as
   it moved: its centre z becomes that block's bottom less half its own height, where that moves it
   by at most half its height (:func:`_seated_under`). Then bottom up: a block whose bottom
   (centre z - height / 2) lies within ``z_tolerance`` (1.5 cm) of the table (z = 0) stands on the table and takes its perceived
   (x, y, yaw); otherwise it stands on the clear block whose top (the sum of the heights of that
   block's column, as the rules compute it) is within ``z_tolerance`` of its bottom and whose column
   centre is within ``xy_tolerance`` (2 cm) of its centre in xy (the nearest such one); it then takes
   its column's (x, y) (as the WorldState wants) and its own perceived yaw. A block that rests on
   neither is floating (no block top at its bottom's height within one block size in xy), or lies
   off-centre on a block (more than ``xy_tolerance``, less than a block size): no state.
5. **No two blocks inside each other**: two blocks on the table whose centres are so close that their
   inscribed discs overlap by more than ``xy_tolerance`` cannot both stand there: a pose is wrong, no
   state (closed loop, Tower-Tool-4 s1: B, seen again on A after 5 s under the hand, perceived 1.5 cm
   low for a cycle, read as standing on the table at A's place, and the planner re-planned, then
   proved B could never be taken; the next frame had it on A again).
6. **The tool**: in the hand (rule 1), or in its holder when its perceived grasp point is within
   ``holder_tolerance`` (3 cm) of the holder's (x, y); anywhere else, unknown or stale (and not under
   the hand): no state (the WorldState has no place for a tool lying on the table).

A block on a held block, two blocks on one block, a hand holding something while the problem says it
cannot, are all reasons too. The reason always names the block and the measured number.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace

from dlgp_description.arm_skeleton import Capsule, arm_capsules
from dlgp_interfaces.block_poses import TOOL_ID, BlockPose
from dlgp_interfaces.problem import Problem
from dlgp_interfaces.seating import SEAT_TOLERANCE, STACK_XY_TOLERANCE, inside_each_other
from dlgp_interfaces.transforms import yaw_quaternion

from dlgp_planner.arm_occlusion import arm_hides
from dlgp_planner.state import HAND, TABLE, WorldState


@dataclass(frozen=True)
class PerceptionTolerances:
    """How the perceived poses are read (lengths in m, angles in deg, ages in s of sim time)."""

    max_age: float = 0.5
    """A pose older than this is unknown unless the block is held or a fresh block stands on it."""
    z_tolerance: float = SEAT_TOLERANCE
    """Largest gap between a block's bottom and its support's top (the table or a column's top)."""
    xy_tolerance: float = STACK_XY_TOLERANCE
    """Largest xy distance between a stacked block's centre and its support column's centre."""
    max_tilt_deg: float = 10.0
    """Largest lean of a block's z axis from the vertical for it to count as resting flat."""
    holder_tolerance: float = 0.03
    """Largest xy distance of the tool's grasp point from the holder for it to count as in the holder."""
    occlusion_radius: float = 0.15
    """A stale pose within this xy distance of the arm seen from above (the segment from the base to the
    TCP) is kept: the arm hides it from a camera above."""


@dataclass(frozen=True)
class PerceivedState:
    """A WorldState built from perception (``state``), or None and the ``reason`` why not."""

    state: WorldState | None
    reason: str = ""

    @property
    def known(self) -> bool:
        return self.state is not None


@dataclass(frozen=True)
class ArmView:
    """What a cycle knows of the camera and the arm for telling which stale poses the arm hides: the
    camera's optical centre and the TCP (world, m), the TCP's from the controller's status (``ee``)."""

    camera: tuple[float, float, float]
    tcp: tuple[float, float, float]

    @functools.cached_property
    def capsules(self) -> list[Capsule]:
        """The arm's capsules for :attr:`tcp`, placed once for every pose a cycle asks about."""
        return arm_capsules(self.tcp)


def interpenetrating(
    problem: Problem, support: dict[str, str], pose: dict[str, tuple[float, float, float]], slack: float
) -> tuple[str, str, float] | None:
    """Two blocks that ``support`` puts on the table with centres (``pose``) so close that their
    inscribed discs overlap by more than ``slack`` (m): squares that must then intersect, which rigid
    blocks cannot (:func:`dlgp_interfaces.seating.inside_each_other`); (first, second, centre distance
    in m) of the first such pair, or None."""
    table = sorted(b for b, s in support.items() if s == TABLE)
    for i, a in enumerate(table):
        for b in table[i + 1 :]:
            a_xy, b_xy = pose[a][:2], pose[b][:2]
            if inside_each_other(a_xy, problem.block(a).size, b_xy, problem.block(b).size, slack):
                return a, b, math.hypot(a_xy[0] - b_xy[0], a_xy[1] - b_xy[1])
    return None


def tilt_deg(orientation: tuple[float, float, float, float]) -> float:
    """Angle (deg) between an object's z axis and the world's z axis; quaternion (x, y, z, w)."""
    x, y, _, _ = orientation
    cos_tilt = 1.0 - 2.0 * (x * x + y * y)
    return math.degrees(math.acos(max(-1.0, min(1.0, cos_tilt))))


def arm_shadow_distance(x: float, y: float, hand_xy: tuple[float, float], beyond: float = 0.0) -> float:
    """Distance (m) in xy from (x, y) to the arm seen from above: the segment from the robot's base (the
    world origin) to the TCP at ``hand_xy``, continued ``beyond`` (m) further out along the same
    direction (the hook in the hand reaches out past the TCP: during a pull its foot lies behind the
    block it drags, which the camera then cannot see)."""
    hx, hy = hand_xy
    length2 = hx * hx + hy * hy
    if length2 == 0.0:
        return math.hypot(x, y)
    t_max = 1.0 + beyond / math.sqrt(length2)
    t = max(0.0, min(t_max, (x * hx + y * hy) / length2))
    return math.hypot(x - t * hx, y - t * hy)


def in_arm_shadow(
    problem: Problem,
    pose: BlockPose,
    holds: str | None,
    hand_xy: tuple[float, float] | None,
    tolerances: PerceptionTolerances,
    view: ArmView | None = None,
) -> bool:
    """Whether a stale ``pose`` is taken as hidden by the arm: within ``occlusion_radius`` of the arm
    seen from above, the TCP at ``hand_xy`` (None: not known, nothing is), continued by the hook's reach
    when the hand ``holds`` the tool; or, with a ``view`` (the camera's position and the TCP's), its
    top hidden from the camera by the arm's links (:func:`~dlgp_planner.arm_occlusion.arm_hides`)."""
    if hand_xy is None and view is None:
        return False
    tool = problem.tool
    holds_tool = tool is not None and holds == tool.name
    if hand_xy is not None:
        beyond = tool.hook_reach if tool is not None and holds_tool else 0.0
        if (
            arm_shadow_distance(pose.position[0], pose.position[1], hand_xy, beyond)
            <= tolerances.occlusion_radius
        ):
            return True
    if view is None:
        return False
    if tool is not None and pose.name == tool.name:
        point, half = pose.position, 0.0
    else:
        block = problem.block(pose.name)
        x, y, z = pose.position
        point, half = (x, y, z + block.height / 2.0), block.size / math.sqrt(2.0)
    reach = tool.hook_reach if tool is not None and holds_tool else None
    return arm_hides(view.camera, view.tcp, point, half, reach, view.capsules)


def _seated_under(
    problem: Problem, poses: Mapping[str, BlockPose], resting: list[str]
) -> dict[str, BlockPose]:
    """Rule 4's first step: the stale poses under a newer one, at the height that newer block implies.

    A block covered by another (its centre within ``STACK_XY_TOLERANCE`` in xy, lower) is hidden from a
    camera above and keeps the pose it was last seen at, which may have been taken while it moved: the
    closed loop's adversarial Tower-Tool-4 s9 (a drop on the base) set D on the base and A on D, and D's
    last pose, from the moment the hand let it go, was 1.8 cm high, so D "floated" under A for good
    and the planner had no world state for 265 s. What stands on it says where its top is: top-down,
    each such block's centre z becomes the bottom of the newer block above it less half its height,
    when that moves it by at most half its height (more is no seating error; the rules then judge
    the pose as it is)."""
    out: dict[str, BlockPose] = {}
    order = sorted(resting, key=lambda n: poses[n].position[2], reverse=True)
    for i, upper in enumerate(order):
        c = out.get(upper, poses[upper])
        c_bottom = c.position[2] - problem.block(upper).height / 2.0
        under = next(
            (
                n
                for n in order[i + 1 :]
                if math.dist(out.get(n, poses[n]).position[:2], c.position[:2]) <= STACK_XY_TOLERANCE
                and out.get(n, poses[n]).position[2] < c.position[2]
            ),
            None,
        )
        if under is None or under in out:
            continue
        b = poses[under]
        half = problem.block(under).height / 2.0
        z = c_bottom - half
        if b.stamp < c.stamp and abs(z - b.position[2]) <= half:
            out[under] = replace(b, position=(b.position[0], b.position[1], z))
    return out


def latest_poses(poses: Iterable[BlockPose]) -> dict[str, BlockPose]:
    """The newest pose of each name (a later record wins on equal stamps)."""
    out: dict[str, BlockPose] = {}
    for pose in poses:
        old = out.get(pose.name)
        if old is None or pose.stamp >= old.stamp:
            out[pose.name] = pose
    return out


def perceive_state(
    problem: Problem,
    poses: Mapping[str, BlockPose],
    now: float,
    holds: str | None = None,
    tolerances: PerceptionTolerances | None = None,
    hand_xy: tuple[float, float] | None = None,
    view: ArmView | None = None,
) -> PerceivedState:
    """The WorldState of ``problem`` that ``poses`` (by name) show at sim time ``now`` (s), with the hand
    holding ``holds`` (a block, the tool, or None) and its TCP at ``hand_xy`` (world, m; None: not
    known, then no pose counts as hidden by the arm seen from above) and, with ``view``, the camera
    and the TCP for the arm's links; see the module docstring for the rules."""
    tol = tolerances if tolerances is not None else PerceptionTolerances()

    tool = problem.tool

    def hidden_by_hand(pose: BlockPose) -> bool:
        return in_arm_shadow(problem, pose, holds, hand_xy, tol, view)

    names = problem.block_names
    if holds is not None and holds not in names and (tool is None or holds != tool.name):
        return PerceivedState(None, f"the hand holds {holds!r}, which the problem does not have")

    support: dict[str, str] = {}
    pose: dict[str, tuple[float, float, float]] = {}
    missing = [b for b in names if b not in poses]
    if missing:
        return PerceivedState(None, f"no pose known for {', '.join(repr(b) for b in missing)}")
    if holds is not None and holds in names:
        held_pose = poses[holds]
        support[holds] = HAND
        pose[holds] = (held_pose.position[0], held_pose.position[1], held_pose.yaw)

    resting = [b for b in names if b != holds]
    for b in resting:
        p = poses[b]
        tilt = tilt_deg(p.orientation)
        if tilt > tol.max_tilt_deg:
            return PerceivedState(
                None, f"{b!r} is tilted {tilt:.0f} deg (more than {tol.max_tilt_deg:g}): not flat"
            )
        if p.position[2] < 0.0:
            return PerceivedState(
                None, f"{b!r} fell off the table (centre at z = {p.position[2]:.3f} m, below the table top)"
            )

    poses = {**poses, **_seated_under(problem, poses, resting)}

    # Bottom up: the table's blocks first, then each block onto the clear column top under it.
    top_of_column: dict[str, float] = {}  # every placed block -> height (m) of its top by the rules
    base_of: dict[str, str] = {}
    carries: dict[str, str] = {}
    for b in sorted(resting, key=lambda n: poses[n].position[2] - problem.block(n).height / 2.0):
        p = poses[b]
        height = problem.block(b).height
        # a centre above the table top but lower than a block standing on it can be (a perceived
        # z a few cm low, seen in the closed loop): the block cannot be inside the table, it stands on it
        bottom = max(p.position[2] - height / 2.0, 0.0)
        if abs(bottom) <= tol.z_tolerance:
            support[b] = TABLE
            pose[b] = (p.position[0], p.position[1], p.yaw)
            top_of_column[b] = height
            base_of[b] = b
            continue
        best: tuple[float, str] | None = None
        for s, top in top_of_column.items():
            if abs(top - bottom) > tol.z_tolerance:
                continue
            bx, by, _ = pose[base_of[s]]
            dist = math.hypot(p.position[0] - bx, p.position[1] - by)
            if dist >= problem.size:
                continue  # the footprints do not overlap: it cannot rest on that block
            if best is None or dist < best[0]:
                best = (dist, s)
        if best is None:
            return PerceivedState(
                None,
                f"{b!r} is floating: its bottom at z = {bottom:.3f} m rests on neither the table nor a block",
            )
        dist, s = best
        if dist > tol.xy_tolerance:
            return PerceivedState(
                None,
                f"{b!r} lies {dist:.3f} m off the centre of {s!r} (more than {tol.xy_tolerance:g}): not stacked",
            )
        if s in carries:
            return PerceivedState(None, f"{b!r} and {carries[s]!r} both rest on {s!r}")
        carries[s] = b
        support[b] = s
        base = base_of[s]
        pose[b] = (pose[base][0], pose[base][1], p.yaw)
        top_of_column[b] = top_of_column[s] + height
        base_of[b] = base

    for b in resting:
        age = now - poses[b].stamp
        if age > tol.max_age and b not in carries and not hidden_by_hand(poses[b]):
            return PerceivedState(
                None, f"pose of {b!r} is {age:.2f} s old (more than {tol.max_age:g} s): unknown"
            )
    overlap = interpenetrating(problem, support, pose, tol.xy_tolerance)
    if overlap is not None:
        a, b, dist = overlap
        return PerceivedState(
            None,
            f"{a!r} and {b!r} would both stand on the table {dist:.3f} m apart, inside each other: a pose is wrong",
        )

    tool_in_holder = False
    if tool is not None and holds != tool.name:
        tp = poses.get(tool.name)
        if tp is None:
            return PerceivedState(None, f"no pose known for the tool {tool.name!r}")
        age = now - tp.stamp
        if age > tol.max_age and not hidden_by_hand(tp):
            return PerceivedState(None, f"pose of the tool {tool.name!r} is {age:.2f} s old: unknown")
        off = math.hypot(tp.position[0] - tool.holder[0], tp.position[1] - tool.holder[1])
        if off > tol.holder_tolerance:
            return PerceivedState(
                None, f"the tool {tool.name!r} is neither in the hand nor in its holder ({off:.3f} m from it)"
            )
        tool_in_holder = True

    state = WorldState(
        problem=problem,
        support={b: support[b] for b in names},
        pose={b: pose[b] for b in names},
        held=holds,
        tool_in_holder=tool_in_holder,
        above={s: b for s, b in carries.items()},
    )
    return PerceivedState(state)


#: Height (m) of the tool's grasp point above the table in :func:`poses_of_state` (half the hook's height).
TOOL_REST_Z = 0.01
#: Height (m) at which :func:`poses_of_state` puts a held block's centre.
HELD_Z = 0.3


@dataclass(frozen=True)
class PoseFreshness:
    """Which of the problem's blocks have no pose younger than ``max_age`` at a cycle: ``stale`` (all of
    them, never seen included) and ``unseen``, those of them a camera above should see: not in the
    hand, no other block's last pose above them (the top of a stack is visible, what is under it is
    not), and not in the arm's shadow (:func:`in_arm_shadow`, as :func:`perceive_state` keeps such
    poses). A block in ``unseen`` is one the camera should have seen
    and did not: out of its view, or hidden by something the rules do not know."""

    stale: tuple[str, ...]
    unseen: tuple[str, ...]
    shadowed: tuple[str, ...]
    """The stale blocks in the arm's shadow (not in ``unseen``)."""


def pose_freshness(
    problem: Problem,
    poses: Mapping[str, BlockPose],
    now: float,
    holds: str | None = None,
    tolerances: PerceptionTolerances | None = None,
    hand_xy: tuple[float, float] | None = None,
    view: ArmView | None = None,
) -> PoseFreshness:
    """:class:`PoseFreshness` of ``poses`` (the latest record of each block, as perception sent them)
    at sim time ``now`` (s), the hand holding ``holds`` with its TCP at ``hand_xy`` (world, m; None: not
    known, then no block is in the arm's shadow seen from above) and, with ``view``, the camera and the
    TCP for the arm's links (:func:`in_arm_shadow`)."""
    tol = tolerances if tolerances is not None else PerceptionTolerances()
    stale = [b for b in problem.block_names if b not in poses or now - poses[b].stamp > tol.max_age]

    def covered(b: str) -> bool:
        p = poses[b].position
        return any(
            c != b
            and c != holds
            and poses[c].position[2] > p[2] + problem.block(b).height / 2.0
            and math.hypot(poses[c].position[0] - p[0], poses[c].position[1] - p[1]) < problem.size
            for c in poses
            if c in problem.block_names
        )

    visible = [b for b in stale if b != holds and (b not in poses or not covered(b))]
    in_shadow = [
        b for b in visible if b in poses and in_arm_shadow(problem, poses[b], holds, hand_xy, tol, view)
    ]
    unseen = [b for b in visible if b not in in_shadow]
    return PoseFreshness(tuple(stale), tuple(unseen), tuple(in_shadow))


def poses_of_state(state: WorldState, stamp: float) -> dict[str, BlockPose]:
    """Ground-truth-like poses of ``state`` (the inverse of :func:`perceive_state`), all stamped
    ``stamp``: every block at its column's (x, y) and the yaw it has on the robot's table
    (:meth:`~dlgp_planner.state.WorldState.seated_yaw`: a pulled block turned), its centre at its support's top plus
    half its height (a held block at :data:`HELD_Z`); the tool, when in its holder, at the holder's pose.
    For tests and benchmarks that replay states as perception would report them."""
    problem = state.problem
    out: dict[str, BlockPose] = {}
    for b in problem.block_names:
        spec = problem.block(b)
        x, y, _ = state.pose[b]
        held = state.support[b] == HAND
        yaw = state.pose[b][2] if held else state.seated_yaw(b)
        z = HELD_Z if held else state.top_height(b) - spec.height / 2.0
        out[b] = BlockPose(
            b, spec.marker_id, (x, y, z), yaw_quaternion(yaw), (spec.size, spec.size, spec.height), stamp
        )
    tool = problem.tool
    if tool is not None and state.tool_in_holder:
        hx, hy, hyaw = tool.holder
        out[tool.name] = BlockPose(
            tool.name, TOOL_ID, (hx, hy, TOOL_REST_Z), yaw_quaternion(hyaw), (0.4, 0.03, 0.02), stamp, "tool"
        )
    return out
