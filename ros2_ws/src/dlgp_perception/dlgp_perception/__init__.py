"""ArUco block pose estimation from the camera."""
