# `docker compose -f docker/compose.yaml up`: `dlgp run` headless in a container (docs/launcher.md).
# NOTE: this machine has no Docker engine: this file has NOT been run here.
# The nodes, the launcher and any client meet on the container's loopback (discovery LOCALHOST), so a
# second terminal disturbs or records the running stack from inside the same container:
#   docker compose -f docker/compose.yaml exec dlgp dlgp disturb knock B
#   docker compose -f docker/compose.yaml exec dlgp dlgp bag record -o out/extra --seconds 10
services:
  dlgp:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: dlgp
    environment:
      ROS_DOMAIN_ID: "${ROS_DOMAIN_ID:-0}"
      ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
      MUJOCO_GL: egl
    # the problem is generated first, then the run; report, logs and bag land in ../out on the host
    entrypoint: ["/bin/sh", "-c"]
    command:
      - >-
        rm -rf out/run && dlgp-gen tower_tool 4 --seed 0 -o out/tower_tool-4-s0.json &&
        dlgp run out/tower_tool-4-s0.json
        --disturb ros2_ws/src/dlgp_bringup/examples/tower_tool-4-s0-out-of-reach.yaml
        --out out/run --record out/run/bag
    volumes:
      - ../out:/dlgp/out
    # Fast DDS shares memory between the processes of one container
    shm_size: "512m"
    init: true
