"""The Franka Panda of example-robot-data: one source of truth for the simulator and the controller.

The simulator loads this URDF into MuJoCo (:func:`panda_spec`); the controller loads the very same file
with Pinocchio (``pinocchio.buildModelFromUrdf(str(panda_urdf_path()))``) and sets
``model.armature[:] = ARMATURE`` so that both see the same dynamics. Frames: the robot base
(``panda_link0``) is the world origin, x forward, y left, z up; joint values in rad (arm) and m (fingers).
"""

from __future__ import annotations

import re
import sys
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import mujoco

ARM_JOINTS: tuple[str, ...] = tuple(f"panda_joint{i}" for i in range(1, 8))
"""The seven revolute arm joints, in kinematic order (also the names of their torque motors)."""
FINGER_JOINTS: tuple[str, ...] = ("panda_finger_joint1", "panda_finger_joint2")
"""The two prismatic finger joints (each 0 .. 0.04 m; opening between the pads = their sum)."""
JOINT_NAMES: tuple[str, ...] = ARM_JOINTS + FINGER_JOINTS
"""Every joint of the robot in MuJoCo's (and Pinocchio's) order: ``qpos[0:9]`` of the scene."""
ARM_EFFORT_LIMITS: tuple[float, ...] = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
"""Torque limits of the arm motors (N·m), from the URDF."""
ARMATURE: tuple[float, ...] = (0.1,) * 7 + (0.0, 0.0)
"""Reflected rotor inertia added to each joint's diagonal of the mass matrix (kg·m², kg for fingers)."""
HOME_Q: tuple[float, ...] = (0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398)
"""The usual 'ready' configuration: hand pointing down, fingers along world y."""
BASE_BODY = "panda_link0"
HAND_BODY = "panda_hand"
TCP_BODY = "panda_hand_tcp"
"""Body of the tool centre point: between the finger pads, z along the approach direction."""
FINGER_BODIES: tuple[str, str] = ("panda_leftfinger", "panda_rightfinger")
MAX_OPENING = 0.08
"""Largest opening between the pads (m): twice a finger joint's upper limit."""
SELF_COLLISION_EXCLUDES: tuple[tuple[str, str], ...] = (
    ("panda_link5", "panda_link7"),
    ("panda_link5", "panda_hand"),
    ("panda_link6", "panda_hand"),
    ("panda_leftfinger", "panda_rightfinger"),
)
"""Body pairs whose collision meshes overlap at rest (MuJoCo already skips parent-child pairs)."""

_URDF_IN_SHARE = Path("robots", "panda_description", "urdf", "panda.urdf")
_PACKAGE_PREFIX = "package://example-robot-data/"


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


def panda_urdf_for_mujoco() -> str:
    """The URDF text made loadable by MuJoCo.

    ``package://`` paths become absolute, visual meshes point at the STL collision meshes (MuJoCo
    reads no .dae), and a ``<mujoco>`` compiler block keeps static bodies apart (otherwise the hand and
    the TCP fuse into link7) and drops the URDF visuals (the collision meshes render well enough).
    """
    text = panda_urdf_path().read_text()
    text = text.replace(_PACKAGE_PREFIX, str(example_robot_data_share()) + "/")
    text = re.sub(r"meshes/visual/(\w+)\.dae", r"meshes/collision/\1.stl", text)
    text, count = re.subn(
        r"(<robot\b[^>]*>)",
        r'\1<mujoco><compiler fusestatic="false" discardvisual="true"/></mujoco>',
        text,
        count=1,
    )
    if count != 1:
        raise ValueError(f"{panda_urdf_path()}: no <robot> element")
    return text


_LINK_RGBA = {
    "panda_link0": (0.92, 0.92, 0.92, 1.0),
    "panda_link7": (0.25, 0.25, 0.25, 1.0),
    "panda_hand": (0.92, 0.92, 0.92, 1.0),
    "panda_leftfinger": (0.2, 0.2, 0.2, 1.0),
    "panda_rightfinger": (0.2, 0.2, 0.2, 1.0),
}


def panda_spec() -> mujoco.MjSpec:
    """The Panda as an :class:`mujoco.MjSpec`: joints with :data:`ARMATURE`, self-collision excludes.

    Actuators and the gripper coupling are added by the scene builder (``gripper.add_gripper`` and
    ``scene_builder``); the model has no actuators yet.
    """
    import mujoco  # only here: the robot's facts above serve the controller without the simulator

    spec = mujoco.MjSpec.from_string(panda_urdf_for_mujoco())
    spec.compiler.discardvisual = False  # geoms added later (markers, pads) are visual-only on purpose
    for name, armature in zip(JOINT_NAMES, ARMATURE, strict=True):
        spec.joint(name).armature = armature
    for first, second in SELF_COLLISION_EXCLUDES:
        spec.add_exclude(bodyname1=first, bodyname2=second)
    for body in spec.bodies:
        rgba = _LINK_RGBA.get(body.name, (0.95, 0.95, 0.95, 1.0))
        for geom in body.geoms:
            geom.rgba = list(rgba)
    return spec
