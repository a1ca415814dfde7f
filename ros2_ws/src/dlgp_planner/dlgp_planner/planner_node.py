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

``/dlgp/block_poses`` is taken serialised and refused unread when it is longer than
:func:`max_poses_bytes` of the problem: rclpy needs 2.4 s of this node's one thread to turn an array of
10 000 markers (2.4 MB) into Python objects, and a flood of them would stop the planning cycle.

Bad input (a message too long for the problem's layout or that does not deserialise, a marker
breaking the layout, a marker of an object the problem does not have, a status that is not JSON,
breaks its schema or names an unknown object, a pose or status stamped more than
:data:`~dlgp_planner.closed_loop.MAX_LEAD` ahead of the clock, a ``/clock`` message that is no time) is
logged with its reason, at most once a second per topic, counted on ``/diagnostics`` (one count per
message, under its first reason) and ignored; no input crashes the node.

``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``, 1 Hz of wall time, also when the clock stops;
stamped with the node's sim time): ``planner_node: cycle`` (cycle rate in wall time and in sim time,
last / p50 / p95 cycle time, failed cycles), ``planner_node: inputs`` (for ``/dlgp/block_poses`` and
``/dlgp/action_status``: wall time since the last message, sim-time age of the newest stamp taken;
messages rejected by topic and reason) and ``planner_node: plan`` (the plan document's status and
reason, plan id, ``seq`` of ``makespan``, the monitor's verdict, re-plans). Levels: docs/faults.md.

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
import re
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from dlgp_interfaces.block_poses import from_marker_array
from dlgp_interfaces.documents import DocumentError
from dlgp_interfaces.problem import Problem
from dlgp_interfaces.ros.diagnostics import (
    DIAGNOSTICS_PERIOD_S,
    DIAGNOSTICS_TOPIC,
    Health,
    Level,
    RateMeter,
    RejectionLog,
    clip_reason,
    count_received,
    diagnostic_array,
    rate_check,
)
from dlgp_interfaces.ros.parameters import (
    PROBLEM,
    NodeParameters,
    ParameterSpec,
    construct_node_or_exit,
    problem_parameter,
)
from dlgp_interfaces.ros.shutdown import stopping_on_shutdown
from dlgp_interfaces.ros.sim_clock import guard_clock
from dlgp_interfaces.ros.spinning import spin_events
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from dlgp_planner.closed_loop import ClosedLoopPlanner, CycleOutput, LoopConfig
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
        "camera_occlusion",
        True,
        "a stale pose whose top the arm's links hide from the problem's camera (its camera field, else the "
        "default one) is kept too: the camera's lines of sight against the arm's capsules at the status's TCP",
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
        "landing_tolerance",
        MonitorTolerances.landing_position,
        "a block the last action done put down this far (xy) from the plan's place keeps the plan if the rest holds from there (m)",
        (0.0, 1.0),
    ),
    ParameterSpec(
        "landing_yaw_tolerance_deg",
        MonitorTolerances.landing_yaw_deg,
        "... and turned up to this from the plan's yaw, modulo 90 deg (deg)",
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

#: The inputs whose staleness ``/diagnostics`` reports.
INPUTS = ("/dlgp/block_poses", "/dlgp/action_status")
#: Wall time (s) without a message after which an input is reported stale (WARN): the rate window.
STALE_AFTER_S = 2.0
#: Serialised bytes allowed per object of the problem in one ``/dlgp/block_poses`` message: a marker of
#: the layout takes 240 bytes with a short name (perception's, the simulator's).
BYTES_PER_OBJECT = 1024


def max_poses_bytes(problem: Problem) -> int:
    """Longest ``/dlgp/block_poses`` message (serialised bytes) read for ``problem``: four markers' worth
    of :data:`BYTES_PER_OBJECT` per block and tool, at least 8 KB."""
    objects = len(problem.block_names) + (1 if problem.tool is not None else 0)
    return BYTES_PER_OBJECT * max(8, 4 * objects)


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
                position=params.get_float("position_tolerance"),
                yaw_deg=params.get_float("yaw_tolerance_deg"),
                landing_position=params.get_float("landing_tolerance"),
                landing_yaw_deg=params.get_float("landing_yaw_tolerance_deg"),
            ),
            dts_timeout=params.get_float("dts_timeout"),
            rules=params.get_str("rules"),
            camera_occlusion=params.get_bool("camera_occlusion"),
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

        self.rate = rate
        self.pub_plan = self.create_publisher(String, "/dlgp/plan", 10)
        self.pub_action = self.create_publisher(String, "/dlgp/action", 10)
        self.max_poses_bytes = max_poses_bytes(self.problem)
        self.create_subscription(MarkerArray, "/dlgp/block_poses", self._on_poses, 10, raw=True)
        self.create_subscription(String, "/dlgp/action_status", self._on_status, 10)
        self.create_timer(1.0 / rate, self._cycle)  # the node's clock: sim time with use_sim_time

        self.reject = RejectionLog(self.get_logger())
        self._warnings = self.reject.log
        self.input_meters = {topic: RateMeter() for topic in INPUTS}
        self.cycle_meter = RateMeter()
        self.cycle_sim_meter = RateMeter(clock=self._now)
        self.last_output: CycleOutput | None = None
        self.failed_cycles = 0
        self._failed_reported = 0
        self.pub_diagnostics = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        # Wall-time timer: the health is reported also when /clock (and so the cycle) stops.
        self.create_timer(
            DIAGNOSTICS_PERIOD_S, self._publish_diagnostics, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )
        guard_clock(self, self.reject)
        count_received(self, self.reject.counter)
        self._last_event: tuple[str, str | None, str | None] | None = None
        self._stats_wall = time.monotonic()
        self.get_logger().info(
            f"problem {self.problem.name}: planning at {rate:g} Hz, DTS ({config.rules} rules) up to "
            f"{config.dts_timeout:g} s, full optimisation {'on' if improver else 'off'}"
        )

    def _now(self) -> float:
        """The node's clock (s; sim time with ``use_sim_time``)."""
        return float(self.get_clock().now().nanoseconds) * 1e-9

    # -- inputs --------------------------------------------------------------------------------------
    def _on_poses(self, data: bytes) -> None:
        """A serialised ``MarkerArray`` (``raw=True``): its length checked before rclpy reads it."""
        self.input_meters["/dlgp/block_poses"].tick()
        if len(data) > self.max_poses_bytes:
            self.reject(
                "/dlgp/block_poses",
                f"message of {len(data)} bytes, longer than the {self.max_poses_bytes} bytes of this "
                "problem's layout: not read",
            )
            return
        try:
            msg = deserialize_message(data, MarkerArray)
        except Exception as exc:  # bytes the middleware passed on that are no MarkerArray
            self.reject("/dlgp/block_poses", f"not a MarkerArray: {type(exc).__name__}: {exc}")
            return
        records, errors = from_marker_array(msg)
        errors += self.loop.update_poses(records, self._now())
        if errors:  # one rejection per message, under its first reason: 10 000 bad markers are one
            more = f" (and {len(errors) - 1} more marker(s))" if len(errors) > 1 else ""
            self.reject("/dlgp/block_poses", clip_reason(errors[0]) + more)

    def _on_status(self, msg: String) -> None:
        self.input_meters["/dlgp/action_status"].tick()
        try:
            status = parse_controller_status(msg.data, self.problem)
        except (DocumentError, ValueError, TypeError, KeyError) as exc:
            self.reject("/dlgp/action_status", str(exc))
            return
        refused = self.loop.update_status(status, self._now())
        if refused is not None:
            self.reject("/dlgp/action_status", refused)

    # -- the cycle -----------------------------------------------------------------------------------
    def _cycle(self) -> None:
        now = self._now()
        self.cycle_meter.tick()
        self.cycle_sim_meter.tick()
        try:
            out = self.loop.cycle(now)
        except Exception as exc:  # a cycle must never take the node down
            self.failed_cycles += 1
            self._warnings.warning(
                "cycle",
                f"planning cycle at {now:.3f} s failed: {type(exc).__name__}: {clip_reason(str(exc))}",
            )
            return
        self.last_output = out
        self.pub_plan.publish(String(data=json.dumps(out.plan)))
        if out.action is not None:
            self.pub_action.publish(String(data=json.dumps(out.action.to_dict())))
        # a keep's reason class too ("action 2 in progress", "world state unknown during the action"),
        # so that the log says when and why the plan went unwatched, not only when it changed
        keep = re.sub(r"\d+", "k", out.reason.split(" (")[0]) if out.verdict == "keep" else None
        event = (out.plan["status"], out.plan["plan_id"], keep)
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

    # -- health --------------------------------------------------------------------------------------
    def health(self) -> list[Health]:
        """The three statuses of ``/diagnostics`` now (see the module docstring; levels in docs/faults.md)."""
        node = self.get_name()
        cycle = Health(f"{node}: cycle", node)
        # the wall-time rate depends on the sim's real-time factor, unknown here: only "none" is judged
        rate_check(cycle, "cycle", self.cycle_meter, 0.0)
        sim_rate = self.cycle_sim_meter.rate()
        cycle.put("cycle rate (Hz of sim time)", sim_rate)
        if self.cycle_meter.rate() > 0.0 and sim_rate < 0.5 * self.rate:
            cycle.worsen(Level.WARN, f"{sim_rate:.1f} cycles per s of sim time, expected {self.rate:g}")
        times = self.last_output.plan["cycle"] if self.last_output is not None else None
        if times is not None:
            cycle.put("last cycle (ms)", float(times["last_ms"]))
            cycle.put("p50 cycle (ms)", float(times["p50_ms"]))
            cycle.put("p95 cycle (ms)", float(times["p95_ms"]))
            cycle.put("cycles in p50 / p95", times["count"])
            period_ms = 1e3 / self.rate
            if times["p95_ms"] > period_ms:
                cycle.worsen(Level.WARN, f"p95 cycle {times['p95_ms']:.0f} ms > period {period_ms:.0f} ms")
        cycle.put("failed cycles", self.failed_cycles)
        if self.failed_cycles > self._failed_reported:
            cycle.worsen(Level.ERROR, f"{self.failed_cycles - self._failed_reported} cycle(s) failed")
        self._failed_reported = self.failed_cycles

        inputs = Health(f"{node}: inputs", node)
        stamp_ages = dict(zip(INPUTS, self.loop.input_ages(self._now()), strict=True))
        for topic in INPUTS:
            age = self.input_meters[topic].age()
            inputs.put(f"{topic} age (s)", -1.0 if age is None else age)
            stamp_age = stamp_ages[topic]
            inputs.put(f"{topic} stamp age (s of sim time)", -1.0 if stamp_age is None else stamp_age)
            if age is None:
                inputs.worsen(Level.WARN, f"no {topic} yet")
            elif age > STALE_AFTER_S:
                inputs.worsen(Level.WARN, f"no {topic} for {age:.1f} s")
        self.reject.counter.report(inputs)

        plan = Health(f"{node}: plan", node)
        if self.last_output is None:
            plan.put("status", "none")
            plan.worsen(Level.WARN, "no planning cycle yet")
        else:
            doc, out = self.last_output.plan, self.last_output
            plan.put("status", doc["status"])
            plan.put("plan_id", doc["plan_id"])
            plan.put("seq", doc["seq"])
            plan.put("makespan", doc["makespan"])
            plan.put("verdict", out.verdict)
            plan.put("verdict reason", clip_reason(out.reason))
            if doc.get("reason"):
                plan.put("reason", clip_reason(str(doc["reason"])))
            plan.put("plan stamp (s of sim time)", float(doc["stamp"]))
            if doc["status"] != "solved":
                plan.worsen(Level.WARN, clip_reason(f"{doc['status']}: {doc.get('reason') or out.reason}"))
        plan.put("re-plans", self.loop.replans)
        plan.put("improvements adopted", self.loop.improvements)
        return [cycle, inputs, plan]

    def _publish_diagnostics(self) -> None:
        self.pub_diagnostics.publish(diagnostic_array(self.health(), self.get_clock().now().to_msg()))


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    node = construct_node_or_exit(PlannerNode, "planner_node")
    try:
        # a timer that publishes while SIGINT shuts the context down: the node is stopping anyway
        with stopping_on_shutdown():
            spin_events(node)
    finally:
        node.loop.close()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
