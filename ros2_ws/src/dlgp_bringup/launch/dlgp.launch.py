"""ROS 2 launch file of the whole stack: ``ros2 launch dlgp_bringup dlgp.launch.py problem:=fig3``.

Starts the same four nodes as ``dlgp run`` (sim_node, perception_node, control_node, planner_node),
each with its package's installed YAML parameter file (``share/PKG/config/NODE.yaml``), the problem and
``use_sim_time``; the arm starting at its ready pose; the simulator in lock-step with the controller by default (``lockstep_timeout``).
Arguments: ``problem`` (path or packaged name), ``lockstep_timeout`` (wall s, 0 = free-running),
``real_time_factor``, ``ground_truth_poses`` (true: no perception, ground truth remapped onto
``/dlgp/block_poses``), ``side_camera`` (false by default, as ``dlgp run``; true: the simulator renders
the second camera and perception merges both, as ``dlgp run --cameras 2``), ``planner_executable``.

Needs a full ROS 2 Jazzy install (``ros2 launch``, ``launch_ros``, a colcon install of the workspace);
it cannot run on the pip-only machine of this project, where ``dlgp run`` does the same job. It does
not watch the goal, apply disturbances or write a report: ``dlgp run`` does.
"""

from __future__ import annotations

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _config(package: str, node: str) -> str:
    return os.path.join(get_package_share_directory(package), "config", f"{node}.yaml")


def generate_launch_description() -> LaunchDescription:
    problem = LaunchConfiguration("problem")
    ground_truth = LaunchConfiguration("ground_truth_poses")
    common = {"problem": problem, "use_sim_time": True}
    to_truth = [("/dlgp/block_poses", "/sim/ground_truth")]
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "problem", default_value="fig3", description="problem file or packaged name"
            ),
            DeclareLaunchArgument(
                "lockstep_timeout",
                default_value="0.5",
                description="sim waits this long (wall s) per answer; 0 = free",
            ),
            DeclareLaunchArgument(
                "real_time_factor", default_value="1.0", description="sim pacing (x real time)"
            ),
            DeclareLaunchArgument(
                "ground_truth_poses",
                default_value="false",
                description="true: ground truth instead of perception",
            ),
            DeclareLaunchArgument(
                "side_camera",
                default_value="false",
                description="true: the second camera too (sim renders it, perception merges both)",
            ),
            DeclareLaunchArgument("planner_executable", default_value="planner_node"),
            Node(
                package="dlgp_sim",
                executable="sim_node",
                parameters=[
                    _config("dlgp_sim", "sim_node"),
                    common,
                    {
                        "lockstep_timeout": LaunchConfiguration("lockstep_timeout"),
                        "real_time_factor": LaunchConfiguration("real_time_factor"),
                        "arm_start": "ready",  # hides no block from the default camera
                        "side_camera": LaunchConfiguration("side_camera"),
                    },
                ],
                output="screen",
            ),
            Node(
                package="dlgp_perception",
                executable="perception_node",
                parameters=[
                    _config("dlgp_perception", "perception_node"),
                    common,
                    {"side_camera": LaunchConfiguration("side_camera")},
                ],
                condition=UnlessCondition(ground_truth),
                output="screen",
            ),
            Node(
                package="dlgp_control",
                executable="control_node",
                parameters=[_config("dlgp_control", "control_node"), common],
                condition=UnlessCondition(ground_truth),
                output="screen",
            ),
            Node(
                package="dlgp_control",
                executable="control_node",
                parameters=[_config("dlgp_control", "control_node"), common],
                remappings=to_truth,
                condition=IfCondition(ground_truth),
                output="screen",
            ),
            Node(
                package="dlgp_planner",
                executable=LaunchConfiguration("planner_executable"),
                parameters=[common],
                condition=UnlessCondition(ground_truth),
                output="screen",
            ),
            Node(
                package="dlgp_planner",
                executable=LaunchConfiguration("planner_executable"),
                parameters=[common],
                remappings=to_truth,
                condition=IfCondition(ground_truth),
                output="screen",
            ),
        ]
    )
