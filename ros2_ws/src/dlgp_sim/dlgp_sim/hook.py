"""The L-shaped hook (the problem's tool) and its holder, as MuJoCo bodies.

Tool frame (the pose reported on ``/sim/ground_truth`` with ``ns = "tool"``): origin at the grasp point,
on the handle's axis at mid-height; x along the handle toward the hook's tip, z up. The handle runs
from ``x = -rear`` to ``x = hook_reach``; at its tip an elbow pad (``pad x pad``, the tool's ArUco marker
on top, same layout as a block's) and a foot along +y, the part that pulls a block toward the robot.
Resting in its holder the tool frame sits at the holder's (x, y, yaw), ``height / 2`` above the table.
The holder is a pair of low rails beside the handle, clear of the fingers at the grasp point.
"""

from __future__ import annotations

import mujoco
from dlgp_interfaces.hook import HookGeometry, rail_extent
from dlgp_interfaces.problem import ToolSpec
from dlgp_interfaces.transforms import yaw_quaternion_wxyz

__all__ = ["HOLDER_BODY", "add_holder", "add_hook"]

HOLDER_BODY = "tool_holder"


def add_hook(spec: mujoco.MjSpec, tool: ToolSpec, geometry: HookGeometry, pad_material: str) -> None:
    """Add the free-floating hook body (named ``tool.name``) resting at its holder pose."""
    g = geometry
    reach = tool.hook_reach
    x, y, yaw = tool.holder
    body = spec.worldbody.add_body(name=tool.name, pos=[x, y, g.height / 2.0], quat=yaw_quaternion_wxyz(yaw))
    body.add_freejoint(name=tool.name)
    colour = [0.85, 0.35, 0.1, 1.0]
    half_h = g.height / 2.0
    body.add_geom(
        name=f"{tool.name}_handle",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[(reach - g.pad / 2.0 - g.rear) / 2.0, 0.0, 0.0],
        size=[(reach - g.pad / 2.0 + g.rear) / 2.0, g.width / 2.0, half_h],
        density=g.density,
        rgba=colour,
    )
    body.add_geom(
        name=f"{tool.name}_pad",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[reach, 0.0, 0.0],
        size=[g.pad / 2.0, g.pad / 2.0, half_h],
        density=g.density,
        material=pad_material,
    )
    foot_len = g.foot - g.pad / 2.0
    body.add_geom(
        name=f"{tool.name}_foot",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[reach, g.pad / 2.0 + foot_len / 2.0, 0.0],
        size=[g.width / 2.0, foot_len / 2.0, half_h],
        density=g.density,
        rgba=colour,
    )


def add_holder(spec: mujoco.MjSpec, tool: ToolSpec, geometry: HookGeometry) -> None:
    """Add the static holder: two rails either side of the handle, from ``rail_start`` to the pad."""
    g = geometry
    x, y, yaw = tool.holder
    body = spec.worldbody.add_body(name=HOLDER_BODY, pos=[x, y, 0.0], quat=yaw_quaternion_wxyz(yaw))
    extent = rail_extent(tool, g)
    if extent is None:
        return
    x_start, x_end, offset = extent
    for side, sign in (("left", 1.0), ("right", -1.0)):
        body.add_geom(
            name=f"{HOLDER_BODY}_{side}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[(x_start + x_end) / 2.0, sign * offset, g.rail_height / 2.0],
            size=[(x_end - x_start) / 2.0, g.rail_width / 2.0, g.rail_height / 2.0],
            rgba=[0.3, 0.3, 0.35, 1.0],
        )
