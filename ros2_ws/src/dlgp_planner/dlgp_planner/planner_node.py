"""ROS 2 node ``planner_node``: the thin rclpy adapter over :class:`dlgp_planner.closed_loop.ClosedLoopPlanner`.

At ``rate`` (10 Hz of sim time, ``use_sim_time:=true``) it builds the world state from the latest block
poses and the controller's status, keeps, advances or re-plans the plan (DTS from the perceived state),
and publishes the plan and its current action. Every stamp is sim time.

Subscribes: ``/dlgp/block_poses`` (MarkerArray of :mod:`dlgp_interfaces.block_poses`),
``/dlgp/action_status`` (std_msgs/String, ``dlgp-action-status/1``).
Publishes, every cycle: ``/dlgp/plan`` (std_msgs/String, a ``dlgp-plan/1`` document with the node's
fields: ``plan_id``, ``seq``, ``stamp``, ``revision``, ``monitor``, ``cycle``; see
:mod:`dlgp_planner.closed_loop`) and, while there is an action to carry out, ``/dlgp/action``
(std_msgs/String, ``dlgp-action/1`` of the plan's current action, the same ``plan_id`` / ``seq`` while
unchanged). When the goal cannot be reached or no world state can be built, the plan document says why
and no action is sent: the controller then pauses after its ``action_timeout`` (the arm holds still),
and the node plans again by itself every cycle.

Bad input (a marker breaking the layout, a marker of an object the problem does not have, a status
that is not JSON, breaks its schema or names an unknown object) is logged with its reason, at most once
a second per topic, and ignored; no input crashes the node.

With ``full_opt:=true`` the full optimisation (:mod:`dlgp_planner.plan_improvement`) improves each new
plan in a background thread; its placements are adopted for the actions not started yet, when the
world still agrees with the plan.

Parameters: :data:`PARAMETERS` (descriptions, units and ranges; ``config/planner_node.yaml`` holds the
defaults), all read-only. A bad value stops the node at start-up with exit status 2 and a FATAL line
naming the parameter.
"""

from __future__ import annotations

import json
import math
import time

import rclpy
from dlgp_interfaces.block_poses import from_marker_array
from dlgp_interfaces.documents import DocumentError
from dlgp_interfaces.ros.parameters import (
    PROBLEM,
    NodeParameters,
    ParameterSpec,
    construct_node_or_exit,
    problem_parameter,
)
from dlgp_interfaces.ros.throttled_log import ThrottledLog
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from dlgp_planner.closed_loop import ClosedLoopPlanner, LoopConfig
from dlgp_planner.controller_status import parse_controller_status
from dlgp_planner.perceived_state import PerceptionTolerances
from dlgp_planner.plan_improvement import PlanImprover
from dlgp_planner.plan_monitor import MonitorTolerances

#: Every parameter of planner_node (config/planner_node.yaml holds the defaults); all read once at
#: start-up.
PARAMETERS = (
    PROBLEM,
    ParameterSpec("rate", 10.0, "planning cycles per second (Hz of sim time)", (0.1, 1000.0)),
    ParameterSpec(
        "pose_max_age",
        PerceptionTolerances.max_age,
        "a block pose older than this is unknown, unless the block is held or a block stands on it "
        "(s of sim time)",
        (0.0, math.inf),
    ),
    ParameterSpec(
        "stack_z_tolerance",
        PerceptionTolerances.z_tolerance,
        "largest gap between a block's bottom and its support's top (table or column) (m)",
        (0.0, 1.0),
    ),
    ParameterSpec(
        "stack_xy_tolerance",
        PerceptionTolerances.xy_tolerance,
        "largest xy distance of a stacked block's centre from its column's centre (m)",
        (0.0, 1.0),
    ),
    ParameterSpec(
        "max_tilt_deg",
        PerceptionTolerances.max_tilt_deg,
        "largest lean of a block's z axis from vertical for it to rest flat (deg)",
        (0.0, 90.0),
    ),
    ParameterSpec(
        "holder_tolerance",
        PerceptionTolerances.holder_tolerance,
        "largest xy distance of the tool's grasp point from its holder for it to be there (m)",
        (0.0, 1.0),
    ),
    ParameterSpec(
        "occlusion_radius",
        PerceptionTolerances.occlusion_radius,
        "a stale pose this close (xy) to the arm seen from above (base to TCP) is kept: the arm hides it (m)",
        (0.0, 1.0),
    ),
    ParameterSpec(
        "position_tolerance",
        MonitorTolerances.position,
        "the plan is kept while every block is within this xy distance of where it expects it (m)",
        (0.0, 1.0),
    ),
    ParameterSpec(
        "yaw_tolerance_deg",
        MonitorTolerances.yaw_deg,
        "the plan is kept while every block's yaw is within this of the plan's, modulo 90 deg (deg)",
        (0.0, 45.0),
    ),
    ParameterSpec(
        "dts_timeout",
        1.0,
        "time limit of one DTS search from the perceived state (s of wall time)",
        (0.001, 600.0),
    ),
    ParameterSpec(
        "rules", "panda", "DTS's rules: panda (the robot's hand and arm) or spec", choices=("panda", "spec")
    ),
    ParameterSpec(
        "full_opt", False, "improve each new plan with the full optimisation in a background thread"
    ),
    ParameterSpec(
        "full_opt_time_limit", 10.0, "time limit of one full optimisation (s of wall time)", (0.1, 3600.0)
    ),
    ParameterSpec(
        "full_opt_solver",
        "highs",
        "MILP solver of the full optimisation",
        choices=("highs", "scip", "gurobi"),
    ),
    ParameterSpec(
        "stats_period", 10.0, "wall time between two stats log lines (s); 0 = none", (0.0, math.inf)
    ),
)


class PlannerNode(Node):
    """Parameters: :data:`PARAMETERS`, declared first in ``__init__``; the work happens in :meth:`_cycle`."""

    def __init__(self) -> None:
        super().__init__("planner_node")
        params = NodeParameters(self, PARAMETERS)

        self.problem = problem_parameter(params)
        config = LoopConfig(
            perception=PerceptionTolerances(
                max_age=params.get_float("pose_max_age"),
                z_tolerance=params.get_float("stack_z_tolerance"),
                xy_tolerance=params.get_float("stack_xy_tolerance"),
                max_tilt_deg=params.get_float("max_tilt_deg"),
                holder_tolerance=params.get_float("holder_tolerance"),
                occlusion_radius=params.get_float("occlusion_radius"),
            ),
            monitor=MonitorTolerances(
                position=params.get_float("position_tolerance"), yaw_deg=params.get_float("yaw_tolerance_deg")
            ),
            dts_timeout=params.get_float("dts_timeout"),
            rules=params.get_str("rules"),
        )
        improver = None
        if params.get_bool("full_opt"):
            improver = PlanImprover(
                solver=params.get_str("full_opt_solver"),
                time_limit=params.get_float("full_opt_time_limit"),
                rules=config.rules,
            )
        self.loop = ClosedLoopPlanner(self.problem, config, improver=improver)
        self.stats_period = params.get_float("stats_period")
        rate = params.get_float("rate")

        self.pub_plan = self.create_publisher(String, "/dlgp/plan", 10)
        self.pub_action = self.create_publisher(String, "/dlgp/action", 10)
        self.create_subscription(MarkerArray, "/dlgp/block_poses", self._on_poses, 10)
        self.create_subscription(String, "/dlgp/action_status", self._on_status, 10)
        self.create_timer(1.0 / rate, self._cycle)  # the node's clock: sim time with use_sim_time

        self._warnings = ThrottledLog(self.get_logger())
        self._last_event: tuple[str, str | None] | None = None
        self._stats_wall = time.monotonic()
        self.get_logger().info(
            f"problem {self.problem.name}: planning at {rate:g} Hz, DTS ({config.rules} rules) up to "
            f"{config.dts_timeout:g} s, full optimisation {'on' if improver else 'off'}"
        )

    # -- inputs --------------------------------------------------------------------------------------
    def _on_poses(self, msg: MarkerArray) -> None:
        records, errors = from_marker_array(msg)
        for error in errors:
            self._warnings.rejected("/dlgp/block_poses", error)
        for reason in self.loop.update_poses(records):
            self._warnings.rejected("/dlgp/block_poses", reason)

    def _on_status(self, msg: String) -> None:
        try:
            status = parse_controller_status(msg.data, self.problem)
        except (DocumentError, ValueError, TypeError, KeyError) as exc:
            self._warnings.rejected("/dlgp/action_status", str(exc))
            return
        self.loop.update_status(status)

    # -- the cycle -----------------------------------------------------------------------------------
    def _cycle(self) -> None:
        now = self.get_clock().now().nanoseconds * 1e-9
        try:
            out = self.loop.cycle(now)
        except Exception as exc:  # a cycle must never take the node down
            self._warnings.warning(
                "cycle", f"planning cycle at {now:.3f} s failed: {type(exc).__name__}: {exc}"
            )
            return
        self.pub_plan.publish(String(data=json.dumps(out.plan)))
        if out.action is not None:
            self.pub_action.publish(String(data=json.dumps(out.action.to_dict())))
        event = (out.plan["status"], out.plan["plan_id"])
        if out.verdict in ("replan", "advance") or event != self._last_event:
            self.get_logger().info(
                f"{out.verdict}: {out.reason} -> {out.plan['status']} plan {out.plan['plan_id']} "
                f"seq {out.plan['seq']} of {out.plan['makespan']}"
                + (f" ({out.plan['reason']})" if out.plan.get("reason") else "")
                + f", {1e3 * out.cycle_s:.1f} ms"
            )
        self._last_event = event
        if self.stats_period > 0.0 and time.monotonic() - self._stats_wall >= self.stats_period:
            self._stats_wall = time.monotonic()
            cycle = out.plan["cycle"]
            self.get_logger().info(
                f"cycle p50 {cycle['p50_ms']:.2f} ms, p95 {cycle['p95_ms']:.2f} ms over {cycle['count']}; "
                f"{self.loop.replans} re-plans"
            )


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    node = construct_node_or_exit(PlannerNode, "planner_node")
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.loop.close()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
