"""Geometry and timing of the action executor's phases, and when its inputs count as stale.

Lengths in m, angles in rad, times in s of sim time, speeds in m/s.
"""

from __future__ import annotations

from dataclasses import dataclass

from dlgp_interfaces.hand import GRASP_DEPTH, MIN_GRASP_DEPTH, OPEN_MARGIN
from dlgp_interfaces.hook import HOOK_GAP
from dlgp_interfaces.seating import SEAT_TOLERANCE


@dataclass(frozen=True)
class ExecutorConfig:
    """Geometry and timing of the phases (m, rad, s, m/s)."""

    hover: float = 0.08
    """TCP height above a placed object's top when retreating, and the least above a grasp."""
    safe_margin: float = 0.06
    """Clearance between the lowest point of the hand (or what it holds) and the tallest object, in transit."""
    min_transit_height: float = 0.15
    transit_side_margin: float = 0.02
    """An object counts under the hand's path while the hand (or what it holds) is within this much of
    it sideways (m)."""
    seat_tolerance: float = SEAT_TOLERANCE
    """A block whose perceived centre is within this of half its height stands on the table, its centre
    at half its height (:meth:`~dlgp_control.skills.scene.Scene.seated_z`; the planner's
    ``stack_z_tolerance`` has the same default, :data:`dlgp_interfaces.seating.SEAT_TOLERANCE`)."""
    grasp_depth: float = GRASP_DEPTH
    """The pads close this far below a block's top face (at most half its height)."""
    min_grasp_depth: float = MIN_GRASP_DEPTH
    """A grasp raised to clear the neighbours keeps the TCP at least this far below the block's top."""
    open_margin: float = OPEN_MARGIN
    """Opening beyond the object's width while approaching and after releasing."""
    place_lift: float = 0.004
    """The object is released this far above its goal height."""
    tolerance: float = 0.004
    via_tolerance: float = 0.015
    angle_tolerance: float = 0.04
    settle_speed: float = 0.02
    place_speed: float = 0.08
    """Speed cap (m/s) for the last 3 cm down onto a goal."""
    follow_tolerance: float = 0.015
    """A target that drifts this far sideways during a descent sends the arm back to approach."""
    grasp_time: float = 0.4
    release_time: float = 0.3
    phase_timeout: float = 8.0
    width_tolerance: float = 0.008
    pad_below_tcp: float = 0.0095
    """How far the finger pads reach below the TCP."""
    tool_droop: float = 0.35
    """The hook may pitch in the grasp (its weight against the pads' torsional friction) by up to this
    much (rad): its tip hangs lower than the handle in transit. (In MuJoCo without ``noslip`` it crept
    nose-down at about 6 deg/s to 24 deg; with it, it stays within 0.5 deg: the allowance is kept for
    a real hand.)"""
    hook_gap: float = HOOK_GAP
    """Gap between a block's far face and the hook's foot when the foot comes down (the planner's
    :data:`dlgp_interfaces.hook.HOOK_GAP`)."""
    drag_height: float = 0.003
    """Height of the hook's underside above the table while dragging."""
    drag_speed: float = 0.12
    pull_tolerance: float = 0.01
    goal_check: float = 0.02
    """A placed object further than this from its goal fails the action; so does a pulled one further
    than this along the pull's line."""
    pull_slide: float = 0.035
    """A pulled block further than this from its goal across the pull's line fails the pull. A block
    pulled by a corner turns flush with the foot and slides along it meanwhile (Tower-Tool-8 seed 5: a
    block 36 deg off the pull turned 38 deg and ended 21 mm to the side, 2.5 mm along the line); where
    it ends is what the next actions work from, as they find it."""
    pose_timeout: float = 0.5
    """Block poses older than this (sim time) are stale: the arm holds still."""
