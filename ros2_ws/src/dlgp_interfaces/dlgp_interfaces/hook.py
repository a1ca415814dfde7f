"""The hook's physical dimensions, read by the simulator, the controller, perception and the planner.

The spec only keeps table targets 0.10 m from the holder point, but the resting hook is an L about
0.4 m long: the planner also keeps blocks off its footprint (``resting_footprint``), a project rule
stricter than the spec, so that plans stay valid for the spec's checker and physically free.
Tool frame: origin at the grasp point, x along the handle toward the hook's tip, z up; resting in its
holder the tool frame sits at the holder's (x, y, yaw).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dlgp_interfaces.problem import ToolSpec
from dlgp_interfaces.transforms import rotation_2d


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


def tool_scale(tool: ToolSpec, geometry: HookGeometry | None = None) -> tuple[float, float, float]:
    """The ``scale`` reported for the tool on the block-pose topics: handle length, handle width, height (m)."""
    g = geometry or HookGeometry()
    return (tool.hook_reach + g.rear, g.width, g.height)
