# sim_node's parameters, at their defaults (dlgp_sim/sim_node.py, PARAMETERS, has the ranges):
#   python -m dlgp_sim.sim_node --ros-args --params-file config/sim_node.yaml [-p name:=value ...]
# installed as share/dlgp_sim/config/sim_node.yaml. Every parameter is read once, at start-up; a bad
# value stops the node (exit status 2) with a FATAL line naming it. Doubles are written as doubles
# (1000.0, not 1000). Sim time is what /clock says; wall time is the machine's.
sim_node:
  ros__parameters:
    problem: fig3                # packaged example name, or the path of a problem JSON file
    physics_rate: 1000.0         # physics steps per second of sim time (Hz), 50 .. 20000
    real_time_factor: 1.0        # sim seconds per wall-clock second the loop is paced to; 0.0 = unpaced
    clock_every: 1               # physics steps per /clock message, >= 1
    joint_state_rate: 1000.0     # /joint_states rate (Hz of sim time, at most one per step), 1 .. 20000
    ground_truth_rate: 30.0      # /sim/ground_truth rate (Hz of sim time), 0.1 .. 1000
    camera_enabled: true         # render and publish /camera/image_raw and /camera/camera_info
    camera_rate: 30.0            # camera frame rate (Hz of sim time), 0.1 .. 1000
    side_camera: false           # also the second camera (dlgp_interfaces.camera.side_camera): /camera_side/*
    side_camera_rate: 10.0       # its frame rate (Hz of sim time, taken with main frames), 0.1 .. 1000
    # Optional, unset unless given: each replaces that field of the problem's camera.
    # camera_position: [0.5, 0.0, 1.2]   # camera position in world (m)
    # camera_lookat: [0.5, 0.0, 0.0]     # point in world the camera looks at (m)
    # camera_fovy: 45.0                  # vertical field of view (deg), 1 .. 170
    # camera_width: 640                  # image width (px), 8 .. 8192
    # camera_height: 480                 # image height (px), 8 .. 8192
    effort_timeout: 0.05         # an effort command older than this is stale: the arm holds still (s of sim time), >= 0
    wrench_duration: 0.2         # how long a /sim/wrench disturbance pushes (s of sim time), 0 .. 1
    # video_path: camera.mp4     # optional: mp4 file the camera frames are recorded to (unset: no video)
    stats_period: 10.0           # wall time between two stats log lines (s); 0.0 = none
    lockstep_timeout: 0.0        # > 0: after each joint state, wait up to this long (s, wall time) for the
                                 # effort command answering it before stepping on; 0.0 = free-running
    marker_board: false          # print the marker board (dlgp_interfaces.marker_board) on the table
    arm_start: above_ee_home     # where the arm starts at rest: above_ee_home (TCP 0.30 m above ee_home) or ready (HOME_Q)
