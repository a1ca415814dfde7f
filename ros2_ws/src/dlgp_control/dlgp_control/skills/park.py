"""Park: out of the camera's way while the planner sends no action.

After an action is over (done or failed), the planner may have nothing to send: it waits for a pose
that has gone stale, for a back-off to end, or for the world to allow its goal again. Holding still
where the last action left it keeps the hand, and the links of the arm above it, between the camera
and the blocks next to that spot (closed-loop Tower-Tool-4 seed 0 after a drop on the base: a block
parked by the plan 0.12-0.2 m from the tower was never seen again while the arm held still above the
tower, and the planner waited for its pose until the budget ran out). Parking takes the TCP, with
whatever the hand holds, to the park pose (the Panda's ready pose: near the base and high, where no
link hides a block's top from the default camera, docs/launcher.md): first straight up to the
transit height where the TCP is, then over what lies under the path
(:meth:`~dlgp_control.skills.scene.Scene.transit_to`) to the park pose, gripper as it is.
Both phases are named ``park``. Lengths in m, poses in the world frame.
"""

from __future__ import annotations

from dlgp_interfaces.transforms import Pose

from dlgp_control.phases import Observation, Phase, Reach
from dlgp_control.skills.grip import Grip
from dlgp_control.skills.scene import Scene
from dlgp_control.skills.transit import needs_rise, rise

PARK = "park"
"""The phase name of both parking moves."""


def park_phases(scene: Scene, grip: Grip, park: Pose, obs: Observation) -> list[Phase]:
    """The moves from the TCP of ``obs`` to ``park`` (a rise first when the TCP is low), with the
    gripper as the hand's contents want it (closed on a held object, open otherwise)."""
    opening = 0.0 if grip.held is not None else scene.empty_opening
    least_z = float(park.position[2])

    def toward_park(o: Observation) -> Pose:
        return scene.transit_to(o, grip, park, least_z)[0]

    phases: list[Phase] = []
    if needs_rise(scene, obs) or grip.held is not None:
        phases.append(rise(scene, grip, PARK))
    phases.append(Reach(PARK, toward_park, opening, scene.tolerance(False), scene.config.phase_timeout))
    return phases


__all__ = ["PARK", "park_phases"]
