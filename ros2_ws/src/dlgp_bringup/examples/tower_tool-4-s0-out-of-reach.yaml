# dlgp-disturbances/1 schedule for `make run-loop` (Tower-Tool-4, seed 0; docs/launcher.md).
# Once the first action is done, the tower's top block A is teleported to (0.85, 0.25) m: 0.886 m from
# the robot base, beyond r_max = 0.75 m but within r_max + hook_reach = 1.05 m, so the planner must
# re-plan with the hook (a pull) to finish the tower.
format: dlgp-disturbances/1
disturbances:
  - after_actions: 1
    delay: 0.5
    teleport: {body: A, x: 0.85, y: 0.25}
