"""The Franka Panda as the stack describes it: one source of truth for the simulator and the controller.

``dlgp_description.panda`` holds the robot's facts (URDF, joint names, limits, armature, home
configuration, TCP frame); nothing else in the stack defines them. The simulator loads the URDF into
MuJoCo, the controller into Pinocchio, and both set the same armature.
"""

from dlgp_description.panda import (
    ARM_JOINTS,
    ARMATURE,
    FINGER_BODIES,
    FINGER_JOINTS,
    HOME_Q,
    JOINT_NAMES,
    MAX_OPENING,
    SELF_COLLISION_EXCLUDES,
    TAU_MAX,
    TAU_RATE_MAX,
    TCP_FRAME,
    example_robot_data_share,
    panda_urdf_path,
)

__all__ = [
    "ARMATURE",
    "ARM_JOINTS",
    "FINGER_BODIES",
    "FINGER_JOINTS",
    "HOME_Q",
    "JOINT_NAMES",
    "MAX_OPENING",
    "SELF_COLLISION_EXCLUDES",
    "TAU_MAX",
    "TAU_RATE_MAX",
    "TCP_FRAME",
    "example_robot_data_share",
    "panda_urdf_path",
]
