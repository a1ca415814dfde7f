# control_node's parameters, at their defaults (dlgp_control/control_node.py, PARAMETERS, has the ranges):
#   python -m dlgp_control.control_node --ros-args --params-file config/control_node.yaml
# installed as share/dlgp_control/config/control_node.yaml. Every parameter is read once, at start-up
# (the node has no parameter services); a bad value stops the node (exit status 2) with a FATAL line
# naming it. Doubles are written as doubles (1.0, not 1).
control_node:
  ros__parameters:
    problem: fig3                # packaged example name, or the path of a problem JSON file
    position_frequency: 20.0     # natural frequency of the OSC's position loop (rad/s), >= 0
    orientation_frequency: 20.0  # natural frequency of the OSC's orientation loop (rad/s), >= 0
    max_linear_speed: 0.4        # TCP speed limit of the OSC (m/s), >= 0
    pose_timeout: 0.5            # block poses older than this are stale: the arm holds still (s of sim time), >= 0
    action_timeout: 1.0          # an action not republished for this long is stale (s of sim time); 0.0 = never
    park: true                   # after an action, with no action for action_timeout: park at the ready pose (out of the camera's view)
    joint_state_timeout: 0.2     # wall time without /joint_states before the status says so (s), >= 0
    status_rate: 10.0            # /dlgp/action_status rate besides every change (Hz of sim time), 0.1 .. 10000
    ee_pose_rate: 100.0          # /dlgp/ee_pose rate (Hz of sim time), 0.1 .. 10000
    gripper_rate: 50.0           # /sim/gripper_command rate besides every change (Hz of sim time), 0.1 .. 10000
    stats_period: 10.0           # wall time between two stats log lines (s); 0.0 = none
    # stats_path: stats.json     # optional: JSON file the loop statistics are written to at exit (unset: none)
