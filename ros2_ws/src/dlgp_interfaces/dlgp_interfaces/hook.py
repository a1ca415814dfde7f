"""The hook's physical dimensions, read by the simulator, the controller, perception and the planner.

The spec only keeps table targets 0.10 m from the holder point, but the resting hook is an L about
0.4 m long: the planner also keeps blocks off its footprint (``resting_footprint``), a project rule
stricter than the spec, so that plans stay valid for the spec's checker and physically free.
Tool frame: origin at the grasp point, x along the handle toward the hook's tip, z up; resting in its
holder the tool frame sits at the holder's (x, y, yaw).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dlgp_interfaces.problem import ToolSpec
from dlgp_interfaces.transforms import rotation_2d, wrap_angle


@dataclass(frozen=True)
class HookGeometry:
    """Dimensions of the hook and its holder (m) and the hook's density (kg/m³)."""

    width: float = 0.03
    """Width of the handle across the grasp (between the finger pads)."""
    height: float = 0.03
    rear: float = 0.05
    """Handle length behind the grasp point."""
    pad: float = 0.05
    """Side of the square elbow pad that carries the marker."""
    foot: float = 0.12
    """Length of the foot along +y, from the handle's axis."""
    density: float = 500.0
    rail_gap: float = 0.01
    """Free gap between the handle and each rail of the holder."""
    rail_width: float = 0.01
    rail_height: float = 0.015
    rail_start: float = 0.08
    """Rails begin this far along x from the grasp point, clear of the fingers."""


DRAG_HEIGHT = 0.003
"""Height (m) of the hook's underside above the table while it drags a block."""
HOOK_GAP = 0.025
"""Gap (m) between a block's far face and the hook's foot when the foot comes down behind it."""


def tool_grasp_delta(tool: ToolSpec) -> float:
    """How the hand holds the hook: its TCP x axis turned by this (0 or π, rad) from the tool's x axis.

    The one of the two nearer the radial direction at the holder (the arm's neutral wrist), 0 on a tie;
    the hand keeps it for the whole tool episode, so pulls are made with it too."""
    x, y, yaw = tool.holder
    radial = math.atan2(y, x)
    return (
        0.0 if abs(wrap_angle(yaw - radial)) <= abs(wrap_angle(yaw + math.pi - radial)) + 1e-12 else math.pi
    )


def resting_footprint(
    tool: ToolSpec, geometry: HookGeometry | None = None, margin: float = 0.0
) -> np.ndarray:
    """World-frame rectangle (ccw, m) covering the resting hook and its holder rails, grown by ``margin``."""
    g = geometry or HookGeometry()
    x0, x1 = -g.rear - margin, tool.hook_reach + g.pad / 2.0 + margin
    y0 = -(g.width / 2.0 + g.rail_gap + g.rail_width) - margin
    y1 = g.foot + margin
    local = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    x, y, yaw = tool.holder
    return np.asarray(local @ rotation_2d(yaw).T + np.array([x, y]))


def rail_extent(tool: ToolSpec, geometry: HookGeometry | None = None) -> tuple[float, float, float] | None:
    """The holder's two rails in the holder's frame (x along the resting handle): (x start, x end, y of
    each rail's centre line, ±); None when the hook is too short for rails (m)."""
    g = geometry or HookGeometry()
    x_end = tool.hook_reach - g.pad / 2.0 - 0.01
    if x_end <= g.rail_start:
        return None
    return g.rail_start, x_end, g.width / 2.0 + g.rail_gap + g.rail_width / 2.0


def holder_rails(tool: ToolSpec, geometry: HookGeometry | None = None) -> list[np.ndarray]:
    """World-frame rectangles (4 x 2, ccw, m) of the holder's rails, which stay on the table when the
    hook is taken (``rail_height`` tall): a fixture the hook and the hand must not sweep into."""
    g = geometry or HookGeometry()
    extent = rail_extent(tool, g)
    if extent is None:
        return []
    x0, x1, offset = extent
    x, y, yaw = tool.holder
    out = []
    for sign in (1.0, -1.0):
        c, h = sign * offset, g.rail_width / 2.0
        local = np.array([[x0, c - h], [x1, c - h], [x1, c + h], [x0, c + h]])
        out.append(np.asarray(local @ rotation_2d(yaw).T + np.array([x, y])))
    return out


def tool_scale(tool: ToolSpec, geometry: HookGeometry | None = None) -> tuple[float, float, float]:
    """The ``scale`` reported for the tool on the block-pose topics: handle length, handle width, height (m)."""
    g = geometry or HookGeometry()
    return (tool.hook_reach + g.rear, g.width, g.height)
