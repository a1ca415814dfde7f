"""MuJoCo simulation of the tabletop: Franka Panda, ArUco blocks, hook, camera, disturbances."""
