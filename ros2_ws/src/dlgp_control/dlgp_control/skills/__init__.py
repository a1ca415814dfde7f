"""The controller's skills: each action as a sequence of phases (:mod:`dlgp_control.phases`).

- :mod:`.pick`: approach, descend, grasp, lift; :mod:`.place`: transit, place, release, retreat;
  :mod:`.pull`: approach, hook, drag, retreat (the hook in the hand); :mod:`.transit`: straight-up moves
  and the rise that starts an action from low down; :mod:`.sequence`: which of them an action runs.
- :mod:`.scene`: the objects' dimensions, target frames, transit height; :mod:`.grip`: what the hand
  holds. Skills read the latest observation at every cycle; their phases keep their own state.
"""
