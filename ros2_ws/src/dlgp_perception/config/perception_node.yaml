# perception_node's parameters, at their defaults (dlgp_perception/perception_node.py, PARAMETERS, has
# the ranges):
#   python -m dlgp_perception.perception_node --ros-args --params-file config/perception_node.yaml
# installed as share/dlgp_perception/config/perception_node.yaml. Every parameter is read once, at
# start-up; a bad value stops the node (exit status 2) with a FATAL line naming it. Doubles are written
# as doubles (1.0, not 1).
perception_node:
  ros__parameters:
    problem: fig3                      # packaged example name, or the path of a problem JSON file
    # Optional camera extrinsics, unset unless given (default: the problem's camera). Either camera_pose,
    # or camera_position / camera_lookat as given to sim_node; neither with extrinsics: board.
    # camera_pose: [0.5, 0.0, 1.2, 1.0, 0.0, 0.0, 0.0]   # optical frame in world: x y z (m), qx qy qz qw
    # camera_position: [0.5, 0.0, 1.2]                   # camera position in world (m)
    # camera_lookat: [0.5, 0.0, 0.0]                     # point in world the camera looks at (m)
    image_topic: /camera/image_raw     # sensor_msgs/Image in
    camera_info_topic: /camera/camera_info  # sensor_msgs/CameraInfo in
    side_camera: false                 # also the second camera (sim_node side_camera:=true), merged per object
    side_image_topic: /camera_side/image_raw  # the second camera's sensor_msgs/Image in
    side_camera_info_topic: /camera_side/camera_info  # the second camera's sensor_msgs/CameraInfo in
    output_topic: /dlgp/block_poses    # visualization_msgs/MarkerArray out
    snap_tolerance: 0.02               # largest measured-vs-support centre height difference to rest there (m), >= 0
    max_reprojection_px: 1.5           # largest RMS reprojection error of an accepted fit (px), >= 0
    jump_distance: 0.03                # jump gate: farther from the track waits for the next frame (m), >= 0
    jump_angle_deg: 20.0               # jump gate in yaw (deg), 0 .. 180
    stats_period: 10.0                 # wall time between two stats log lines (s); 0.0 = none
    extrinsics: problem                # camera pose: problem (as above) or board (measured from the marker board)
    board_frames: 5                    # extrinsics: board: board images solved before the best fit is kept, 1 .. 1000
