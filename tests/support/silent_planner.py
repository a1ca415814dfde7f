"""A stand-in planner node that publishes nothing (tests of ``dlgp run``'s wait for the planner).

``python -m support.silent_planner --ros-args -p problem:=P -p use_sim_time:=true`` (``tests`` on
``PYTHONPATH``): a node named ``planner_node`` that only spins until SIGINT.
"""

from __future__ import annotations

import rclpy
from dlgp_interfaces.ros.shutdown import stopping_on_shutdown
from rclpy.node import Node


def main() -> None:
    rclpy.init()
    node = Node("planner_node")
    node.declare_parameter("problem", "fig3")
    try:
        with stopping_on_shutdown():
            rclpy.spin(node)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
