"""The Franka Panda of example-robot-data: its URDF and the facts the stack reads about it.

Frames: the robot base (``panda_link0``) is the world origin, x forward, y left, z up. Joint values in
rad (arm) and m (fingers), torques in N·m. The simulator (MuJoCo) and the controller (Pinocchio) load the
very same URDF and set the same :data:`ARMATURE`, so that both see the same dynamics.
"""

from __future__ import annotations

import sys
from functools import cache
from pathlib import Path

ARM_JOINTS: tuple[str, ...] = tuple(f"panda_joint{i}" for i in range(1, 8))
"""The seven revolute arm joints, in kinematic order (also the names of the simulator's torque motors)."""
FINGER_JOINTS: tuple[str, ...] = ("panda_finger_joint1", "panda_finger_joint2")
"""The two prismatic finger joints (each 0 .. 0.04 m; opening between the pads = their sum)."""
JOINT_NAMES: tuple[str, ...] = ARM_JOINTS + FINGER_JOINTS
"""Every joint of the robot in the URDF's order (MuJoCo's ``qpos[0:9]`` of the scene)."""
TAU_MAX: tuple[float, ...] = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
"""Joint torque limits of the arm (N·m), joints 1..7: the URDF's effort limits, which the real Franka
enforces too."""
TAU_RATE_MAX = 1000.0
"""Torque-rate limit of the real Franka (N·m/s), every arm joint."""
ARMATURE: tuple[float, ...] = (0.1,) * 7 + (0.0, 0.0)
"""Reflected rotor inertia added to each joint's diagonal of the mass matrix (kg·m², kg for fingers),
in :data:`JOINT_NAMES` order."""
HOME_Q: tuple[float, ...] = (0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398)
"""The 'ready' configuration (rad): TCP at about (0.307, 0, 0.487) m pointing down, hand yaw 0,
fingers closing along world y."""
ARM_LOWER: tuple[float, ...] = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973)
"""Lower position limits of the arm joints (rad), joints 1..7, as the URDF gives them."""
ARM_UPPER: tuple[float, ...] = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973)
"""Upper position limits of the arm joints (rad), joints 1..7, as the URDF gives them."""
TCP_FRAME = "panda_hand_tcp"
"""URDF frame of the tool centre point: between the finger pads, 0.1034 m beyond the flange, z along the
approach direction."""
FINGER_BODIES: tuple[str, str] = ("panda_leftfinger", "panda_rightfinger")
MAX_OPENING = 0.08
"""Largest opening between the pads (m): twice a finger joint's upper limit."""
SELF_COLLISION_EXCLUDES: tuple[tuple[str, str], ...] = (
    ("panda_link5", "panda_link7"),
    ("panda_link5", "panda_hand"),
    ("panda_link6", "panda_hand"),
    ("panda_leftfinger", "panda_rightfinger"),
)
"""Link pairs whose collision meshes overlap at rest (parent-child pairs aside)."""

_URDF_IN_SHARE = Path("robots", "panda_description", "urdf", "panda.urdf")


@cache
def example_robot_data_share() -> Path:
    """The ``share/example-robot-data`` directory installed by the example-robot-data wheel (cmeel)."""
    candidates = [Path(entry) for entry in sys.path if entry]
    candidates.append(Path(sys.prefix) / "lib")
    for entry in candidates:
        # cmeel puts its sitelib at <site-packages>/cmeel.prefix/lib/pythonX.Y/site-packages
        for share in (
            entry.parent.parent.parent / "share" / "example-robot-data",
            entry / "cmeel.prefix" / "share" / "example-robot-data",
        ):
            if (share / _URDF_IN_SHARE).is_file():
                return share.resolve()
    raise FileNotFoundError("example-robot-data is not installed (pip install example-robot-data)")


def panda_urdf_path() -> Path:
    """Absolute path of example-robot-data's ``panda.urdf`` (9 joints: arm and two fingers)."""
    return example_robot_data_share() / _URDF_IN_SHARE
