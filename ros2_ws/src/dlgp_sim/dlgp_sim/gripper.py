"""The Panda hand as a friction gripper: coupled fingers, a force-limited opening servo, grippy pads.

- The URDF ``<mimic>`` becomes a MuJoCo equality far too soft to hold a block (the fingers drift apart
  under load); a fixed tendon ``gripper`` (length = finger1 + finger2 = opening between the pads, m)
  carries the actuator, and the equality finger2 = finger1 is made stiff (``solref`` 0.005 s).
- The actuator ``gripper`` is a position servo on the tendon: ``ctrl`` is the commanded opening
  (0 .. 0.08 m); its force is clipped to ``finger_force`` (N), which is the squeeze of *each* finger
  (tendon coefficients 1), so commanding 0 on a block grasps it with that force.
- The URDF's rubber-tip boxes become the pads: friction 1.5, ``condim`` 6 (torsional and rolling
  friction against a block turning in the hand), stiff contact, priority over whatever they touch.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
from dlgp_description.panda import FINGER_BODIES, FINGER_JOINTS, MAX_OPENING

__all__ = ["GRIPPER", "MAX_OPENING", "GripperConfig", "add_gripper"]

GRIPPER = "gripper"
"""Name of the tendon and of the actuator."""
_PAD_HALF_SIZE = (0.00875, 0.0076, 0.00925)
"""Half sizes of the URDF's rubber-tip collision box, the one the pads are made of."""


@dataclass(frozen=True)
class GripperConfig:
    """Gripper parameters: squeeze per finger (N), servo gains, pad contact properties."""

    finger_force: float = 25.0
    kp: float = 2000.0
    """Servo stiffness on the opening (N/m): the force saturates 12.5 mm short of the target."""
    kv: float = 20.0
    """Servo damping (N·s/m)."""
    pad_friction: tuple[float, float, float] = (1.5, 0.01, 0.0001)
    """Sliding, torsional (m) and rolling (m) friction of the pads."""
    pad_solref: tuple[float, float] = (0.004, 1.0)
    equality_solref: tuple[float, float] = (0.005, 1.0)


def _is_pad(geom: mujoco.MjsGeom) -> bool:
    return geom.type == mujoco.mjtGeom.mjGEOM_BOX and all(
        abs(a - b) < 1e-6 for a, b in zip(geom.size, _PAD_HALF_SIZE, strict=True)
    )


def add_gripper(spec: mujoco.MjSpec, config: GripperConfig = GripperConfig()) -> None:
    """Add the coupling tendon, the opening servo and the pad properties to a :func:`panda_spec`."""
    tendon = spec.add_tendon(name=GRIPPER)
    for joint in FINGER_JOINTS:
        tendon.wrap_joint(joint, 1.0)
    couplings = [eq for eq in spec.equalities if eq.type == mujoco.mjtEq.mjEQ_JOINT]
    if len(couplings) != 1:
        raise ValueError(f"expected the URDF's one finger mimic equality, found {len(couplings)}")
    couplings[0].solref = list(config.equality_solref)
    actuator = spec.add_actuator(name=GRIPPER, target=GRIPPER, trntype=mujoco.mjtTrn.mjTRN_TENDON)
    actuator.set_to_position(kp=config.kp, kv=config.kv)
    actuator.ctrllimited = True
    actuator.ctrlrange = [0.0, MAX_OPENING]
    actuator.forcelimited = True
    actuator.forcerange = [-config.finger_force, config.finger_force]
    pads = 0
    for name in FINGER_BODIES:
        for geom in spec.body(name).geoms:
            if _is_pad(geom):
                geom.name = f"{name}_pad"
                geom.friction = list(config.pad_friction)
                geom.condim = 6
                geom.solref = list(config.pad_solref)
                geom.priority = 1
                pads += 1
    if pads != 2:
        raise ValueError(f"expected one rubber-tip pad per finger, found {pads}")
