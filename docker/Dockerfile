# Container of the D-LGP stack: exactly what `make setup` installs (requirements.txt, then every
# package of ros2_ws/src editable), rendering headless through Mesa's software EGL, `dlgp` as the entry
# point (docs/launcher.md).
# NOTE: this machine has no Docker engine: this file has NOT been built or run here.
#   docker build -f docker/Dockerfile -t dlgp .          # from the repository root
#   docker run --rm -v "$PWD/out:/dlgp/out" dlgp run fig3 --out out/fig3
FROM python:3.11-slim-bookworm
# make + git for `make setup`; EGL/GL (Mesa) for MuJoCo's headless renderer; ffmpeg for the videos
RUN apt-get update && apt-get install -y --no-install-recommends \
        make git libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri libgles2 libosmesa6 ffmpeg \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /dlgp
COPY . /dlgp
# The same environment as the Makefile's: DDS on loopback only, Fast DDS, headless EGL rendering.
ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
    RMW_IMPLEMENTATION=rmw_fastrtps_cpp \
    MUJOCO_GL=egl \
    PYTHONUNBUFFERED=1
RUN make setup
ENV PATH=/dlgp/.venv/bin:$PATH
ENTRYPOINT ["dlgp"]
# The whole stack on the packaged fig3 (needs the planner node, dlgp_planner/planner_node)
CMD ["run", "fig3", "--out", "out/fig3"]
