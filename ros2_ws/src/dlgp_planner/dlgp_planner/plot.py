"""Pictures of plans: a strip of top views (world frame: x to the right, y up), one per action.

Each panel shows the state before the action: blocks (name and top height in cm; colour by height),
the reach annulus r_min..r_max, the shrunk workspace, the tower base, the tool holder, the keep-out
squares K(c, b) of the placement being chosen (for table targets), the moved block's path as an arrow
and its target footprint dashed. With ``hand`` (the default), the Panda hand's footprint at the action's
grasps: the palm (blue) and the open fingers (cyan) at the pick and at the place, with the grasp option
the plan keeps (:func:`dlgp_planner.full_optimization.hand_rules.grasp_events`; the palm drawn at its
widest, the part a tall neighbour meets). A last panel shows the final state.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from dlgp_interfaces.actions import Action, TableTarget
from dlgp_interfaces.hand import GraspSite
from dlgp_interfaces.problem import Problem, TowerGoal
from matplotlib.patches import Circle, Polygon, Rectangle, Wedge

from dlgp_planner import geometry as geo
from dlgp_planner.state import WorldState


def _draw_state(ax: plt.Axes, state: WorldState, highlight: str | None) -> None:
    p = state.problem
    ax.add_patch(Wedge((0, 0), p.r_max, -90, 90, width=p.r_max - p.r_min, color="#e8f4e8", zorder=0))
    bx, by = geo.shrunk_workspace(p.workspace_x, p.workspace_y, p.size)
    ax.add_patch(
        Rectangle((bx[0], by[0]), bx[1] - bx[0], by[1] - by[0], fill=False, ls=":", lw=0.6, color="grey")
    )
    ax.plot([0], [0], marker="o", color="black", ms=3)
    if isinstance(p.goal, TowerGoal):
        ax.plot(*p.goal.base, marker="x", color="crimson", ms=8, mew=2, zorder=5)
    if p.tool is not None:
        hx, hy, _ = p.tool.holder
        ax.add_patch(Circle((hx, hy), geo.HOLDER_CLEARANCE, fill=False, ls="--", lw=0.6, color="purple"))
        ax.text(hx, hy, "hook" if state.tool_in_holder else "(hook)", ha="center", va="center", fontsize=6)
    cmap = plt.get_cmap("viridis")
    for base in state.columns():
        col = state.column(base)
        x, y, yaw = state.pose[base]
        top = state.column_height(base)
        colour = cmap(min(1.0, top / 0.25))
        edge = "red" if highlight in col else "black"
        ax.add_patch(
            Polygon(geo.square_corners((x, y), yaw, p.size), closed=True, fc=colour, ec=edge, lw=1.0)
        )
        label = "/".join(col) + f"\n{100 * top:.0f}"
        ax.text(x, y, label, ha="center", va="center", fontsize=5, color="white" if top < 0.15 else "black")


ARM_DRAWN_ABOVE = 0.25
"""Height above the TCP (m) up to which the arm's footprint is drawn at a grasp."""


def _draw_hand(ax: plt.Axes, site: GraspSite, xy: Sequence[float] | np.ndarray) -> None:
    """The palm (at its widest), the open fingers of ``site`` moved to ``xy``, and the arm's footprint
    within :data:`ARM_DRAWN_ABOVE` of the TCP (dashed)."""
    moved = GraspSite(float(xy[0]), float(xy[1]), site.hand_yaw, site.tcp_z, site.opening)
    ax.add_patch(Polygon(moved.palm(math.inf), closed=True, fill=False, ec="royalblue", lw=0.7))
    ax.add_patch(Polygon(moved.fingers(), closed=True, fill=False, ec="deepskyblue", lw=0.7))
    arm = moved.arm(site.tcp_z + ARM_DRAWN_ABOVE)
    if arm is not None:
        ax.add_patch(Polygon(arm, closed=True, fill=False, ec="royalblue", lw=0.5, ls="--"))


def plot_plan(
    problem: Problem,
    actions: Sequence[Action],
    path: str | os.PathLike[str],
    title: str = "",
    max_cols: int = 6,
    hand: bool = True,
    zoom: float | None = None,
) -> None:
    """Write the plan's strip of top views to ``path`` (PNG); ``zoom`` (m): show only that far around
    the blocks' initial centres (default: the whole workspace)."""
    events: dict[tuple[int, str], GraspSite] = {}
    if hand and actions:
        from dlgp_planner.full_optimization.hand_rules import grasp_events
        from dlgp_planner.full_optimization.slots import world_states

        events = {
            (e.action, e.kind): e.site for e in grasp_events(list(actions), world_states(problem, actions))
        }
    state = WorldState.initial(problem)
    centres = [state.xy(b) for b in state.columns()]
    panels = len(actions) + 1
    cols = min(max_cols, panels)
    rows = math.ceil(panels / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(2.6 * cols, 3.0 * rows + 0.4), squeeze=False)
    a_keep = geo.keepout_half_side(problem.size, problem.clearance)
    for k in range(rows * cols):
        ax = axes[k // cols][k % cols]
        if k >= panels:
            ax.axis("off")
            continue
        action = actions[k] if k < len(actions) else None
        _draw_state(ax, state, action.object if action is not None else None)
        if action is not None:
            ax.set_title(f"{k + 1}. {action.kind} {action.object}", fontsize=7)
            if isinstance(action.to, TableTarget):
                for base in state.columns():
                    if base == action.object:
                        continue
                    x, y, yaw = state.pose[base]
                    sq = geo.square_corners((x, y), yaw, 2 * a_keep)
                    ax.add_patch(Polygon(sq, closed=True, fill=False, ec="orange", lw=0.5, ls="--"))
                tx, ty, tyaw = action.to.pose
                ax.add_patch(
                    Polygon(
                        geo.square_corners((tx, ty), tyaw, problem.size),
                        closed=True,
                        fill=False,
                        ec="red",
                        ls="--",
                    )
                )
            for kind in ("pick", "place"):
                site = events.get((k, kind))
                if site is None:
                    continue
                if kind == "pick" or state.is_tool(action.object):
                    where = state.xy(action.object)
                elif action.to is not None:
                    where = state.target_xy(action.to)
                else:
                    continue
                _draw_hand(ax, site, where)
            if action.to is not None and not (state.is_tool(action.object) and not state.tool_in_holder):
                start = state.xy(action.object)
                end = state.target_xy(action.to)
                ax.annotate(
                    "", xy=end, xytext=start, arrowprops={"arrowstyle": "->", "color": "red", "lw": 1.0}
                )
            state = state.apply(action)
        else:
            ax.set_title("final state", fontsize=7)
            if state.held is not None:
                ax.text(0.02, 0.02, f"hand: {state.held}", transform=ax.transAxes, fontsize=6)
        ax.set_aspect("equal")
        if zoom is None:
            ax.set_xlim(problem.workspace_x[0] - 0.2, problem.workspace_x[1] + 0.05)
            ax.set_ylim(problem.workspace_y[0] - 0.05, problem.workspace_y[1] + 0.05)
        else:
            xs = [xy[0] for xy in centres]
            ys = [xy[1] for xy in centres]
            ax.set_xlim(min(xs) - zoom, max(xs) + zoom)
            ax.set_ylim(min(ys) - zoom, max(ys) + zoom)
        ax.tick_params(labelsize=5)
    fig.suptitle(f"{problem.name}: {title}" if title else problem.name, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
