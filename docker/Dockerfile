# Container of the D-LGP stack: the same pip-only set-up as `make setup`, headless rendering.
# NOTE: this machine has no Docker engine, so this file has NOT been built or tested here; the
# closed-loop issue will complete and verify it (launcher as the entry point).
FROM python:3.11-slim-bookworm
RUN apt-get update && apt-get install -y --no-install-recommends \
        make git libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri libgles2 libosmesa6 ffmpeg \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /dlgp
COPY . /dlgp
ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST MUJOCO_GL=egl
RUN make setup
# make run: plan Tower-Tool-4, carry it out in MuJoCo (Mesa software EGL: libegl-mesa0, libgl1-mesa-dri)
CMD ["make", "run"]
