"""Which skills an action runs, given what the hand holds: its phases, or why it cannot run.

- pick X: the pick skill (nothing to do if X is already in the hand); move X: pick X (unless held) then
  place X; place X: the place skill, X in the hand; pull X: the pull skill, the tool in the hand.
- Any other hand contents refuse the action (pick B while holding A, place with an empty hand, pull
  without the tool), so that a held object is never let go unless the action places it; so does a
  pick that no grasp the hand's rules allow can carry out (its reason names what is in the way).
- An action that starts with the TCP well below transit height begins by rising where it is.
"""

from __future__ import annotations

from dlgp_interfaces.action_command import ActionCommand

from dlgp_control.phases import Observation, Phase
from dlgp_control.skills.grip import Grip
from dlgp_control.skills.pick import pick_phases
from dlgp_control.skills.place import place_phases
from dlgp_control.skills.pull import pull_phases
from dlgp_control.skills.scene import ActionRefusedError, Scene
from dlgp_control.skills.transit import needs_rise, rise


def action_phases(command: ActionCommand, obs: Observation, scene: Scene, grip: Grip) -> list[Phase]:
    """The phases that carry out ``command`` from this cycle on (empty: nothing left to do).

    Raises :class:`ActionRefusedError` if the hand's contents forbid it, and
    :class:`dlgp_control.skills.scene.UnknownFrameError` if a pose it needs has never been seen."""
    action = command.action
    name = action.object
    if not scene.knows(name):
        raise ActionRefusedError(f"unknown object {name!r}")
    holds = grip.holds(obs.finger_width)
    goal = command.target("goal")
    phases: list[Phase] = []
    if action.kind in ("pick", "move"):
        if holds == name:
            if action.kind == "pick":
                return []
        elif holds is not None:
            raise ActionRefusedError(f"hand holds {holds}: cannot pick {name}")
        else:
            grasp = command.target("grasp")
            assert grasp is not None, "a pick or move document has a grasp target"
            phases += pick_phases(scene, grip, name, grasp, goal, obs)
        if action.kind == "move":
            assert goal is not None, "a move document has a goal target"
            phases += place_phases(scene, grip, name, goal)
    elif action.kind == "place":
        if holds != name:
            raise ActionRefusedError(
                f"hand holds {holds}, not {name}: cannot place it" if holds else "hand is empty"
            )
        assert goal is not None, "a place document has a goal target"
        phases += place_phases(scene, grip, name, goal)
    else:  # pull
        if scene.tool is None or holds != scene.tool:
            raise ActionRefusedError(f"a pull needs the tool in the hand (holds {holds})")
        if scene.dims[name].is_tool:
            raise ActionRefusedError("cannot pull the tool with itself")
        assert goal is not None, "a pull document has a goal target"
        phases += pull_phases(scene, grip, name, goal, obs)
    if needs_rise(scene, obs):
        phases.insert(0, rise(scene, grip))
    return phases


__all__ = ["ActionRefusedError", "action_phases"]
