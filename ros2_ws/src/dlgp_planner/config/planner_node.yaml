# planner_node's parameters, at their defaults (dlgp_planner/planner_node.py, PARAMETERS, has the ranges):
#   python -m dlgp_planner.planner_node --ros-args --params-file config/planner_node.yaml -p use_sim_time:=true
# installed as share/dlgp_planner/config/planner_node.yaml. Every parameter is read once, at start-up;
# a bad value stops the node (exit status 2) with a FATAL line naming it. Doubles are written as
# doubles (1.0, not 1).
planner_node:
  ros__parameters:
    problem: fig3                # packaged example name, or the path of a problem JSON file
    rate: 10.0                   # planning cycles per second (Hz of sim time), 0.1 .. 1000
    pose_max_age: 0.5            # older block poses are unknown unless held or covered (s of sim time), >= 0
    stack_z_tolerance: 0.015     # largest gap between a block's bottom and its support's top (m), 0 .. 1
    stack_xy_tolerance: 0.02     # largest xy offset of a stacked block from its column's centre (m), 0 .. 1
    max_tilt_deg: 10.0           # largest lean of a block from vertical to rest flat (deg), 0 .. 90
    holder_tolerance: 0.03       # largest xy distance of the tool from its holder to be there (m), 0 .. 1
    occlusion_radius: 0.15       # a stale pose this close to the arm seen from above is kept (m), 0 .. 1
    camera_occlusion: true       # a stale pose the arm's links hide from the problem's camera is kept too
    position_tolerance: 0.02     # the plan is kept while blocks are this close to where it expects them (m), 0 .. 1
    yaw_tolerance_deg: 5.0       # ... and their yaw this close, modulo 90 deg (deg), 0 .. 45
    landing_tolerance: 0.05      # a block the last action done left this far from the plan's place keeps the plan if the rest holds (m), 0 .. 1
    landing_yaw_tolerance_deg: 20.0  # ... and turned up to this from the plan's yaw, modulo 90 deg (deg), 0 .. 45
    dts_timeout: 1.0             # time limit of one DTS search (s of wall time), 0.001 .. 600
    rules: panda                 # DTS's rules: panda (the robot's hand and arm) or spec
    full_opt: false              # improve each new plan with the full optimisation in a background thread
    full_opt_time_limit: 10.0    # time limit of one full optimisation (s of wall time), 0.1 .. 3600
    full_opt_solver: highs       # MILP solver of the full optimisation: highs, scip or gurobi
    stats_period: 10.0           # wall time between two stats log lines (s); 0.0 = none
