"""A stand-in planner node for tests of ``dlgp run``: a fixed plan's actions, one after the other.

``python -m support.scripted_planner --ros-args -p problem:=P -p plan:=PLAN.json -p use_sim_time:=true``
(``tests`` on ``PYTHONPATH``). At 10 Hz of sim time it publishes the plan (``/dlgp/plan``, the
``dlgp-plan/1`` document with a ``plan_id``) and its current action (``/dlgp/action``, a
``dlgp-action/1`` document, as the planner node will); it moves to the next action when
``/dlgp/action_status`` reports the current one done, and publishes no action once all are done. It
never re-plans: a disturbance that breaks the plan is not repaired. It logs the sim time of its first
documents (``first documents at T s``: its clock starts at the first ``/clock`` it receives). Without
a ``plan`` it publishes nothing (a planner the launcher never sees).
"""

from __future__ import annotations

import json
from typing import Any

import rclpy
from dlgp_interfaces.action_command import make_action_command
from dlgp_interfaces.plan import load_plan
from dlgp_interfaces.problem import resolve_problem
from dlgp_interfaces.ros.shutdown import stopping_on_shutdown
from rclpy.node import Node
from std_msgs.msg import String

PLAN_ID = "scripted"


class ScriptedPlanner(Node):
    """Parameters ``problem`` and ``plan`` (path of a ``dlgp-plan/1`` file)."""

    def __init__(self) -> None:
        super().__init__("planner_node")
        self.declare_parameter("problem", "fig3")
        self.declare_parameter("plan", "")
        self.problem = resolve_problem(str(self.get_parameter("problem").value))
        plan = str(self.get_parameter("plan").value)
        if not plan:  # silent: a planner that never publishes (the launcher's wait for it)
            self.get_logger().info(f"no plan for {self.problem.name}: publishing nothing")
            return
        doc, self.actions = load_plan(plan)
        self.plan_doc: dict[str, Any] = {**doc, "plan_id": PLAN_ID}
        self.next = 0
        self.published = False
        self.pub_plan = self.create_publisher(String, "/dlgp/plan", 10)
        self.pub_action = self.create_publisher(String, "/dlgp/action", 10)
        self.create_subscription(String, "/dlgp/action_status", self._on_status, 10)
        self.create_timer(0.1, self._publish)
        self.get_logger().info(f"scripted plan of {len(self.actions)} actions for {self.problem.name}")

    def _on_status(self, msg: String) -> None:
        doc = json.loads(msg.data)
        action = doc.get("action") or {}
        if doc.get("state") == "done" and action.get("plan_id") == PLAN_ID and action.get("seq") == self.next:
            self.get_logger().info(f"action {self.next} done")
            self.next += 1

    def _publish(self) -> None:
        stamp = self.get_clock().now().nanoseconds * 1e-9
        if not self.published:
            self.published = True
            self.get_logger().info(f"first documents at {stamp:.3f} s")
        self.pub_plan.publish(String(data=json.dumps(self.plan_doc)))
        if self.next < len(self.actions):
            command = make_action_command(PLAN_ID, self.next, stamp, self.actions[self.next], self.problem)
            self.pub_action.publish(String(data=json.dumps(command.to_dict())))


def main() -> None:
    rclpy.init()
    node = ScriptedPlanner()
    try:
        # a timer that publishes while SIGINT shuts the context down (on a loaded machine the Ctrl-C
        # test saw this node exit 1 before it stopped on it as planner_node does)
        with stopping_on_shutdown():
            rclpy.spin(node)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
