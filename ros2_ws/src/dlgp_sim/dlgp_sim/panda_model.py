"""The Panda of :mod:`dlgp_description` as a MuJoCo spec: its URDF made loadable, armature and
self-collision excludes set.

The controller loads the very same URDF with Pinocchio and sets the same armature, so that both see the
same dynamics. Frames: the robot base (``panda_link0``) is the world origin, x forward, y left, z up.
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

from dlgp_description.panda import (
    ARMATURE,
    JOINT_NAMES,
    SELF_COLLISION_EXCLUDES,
    example_robot_data_share,
    panda_urdf_path,
)

if TYPE_CHECKING:
    import mujoco

_PACKAGE_PREFIX = "package://example-robot-data/"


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
    import mujoco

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
