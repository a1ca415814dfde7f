"""Where MuJoCo's own warnings go: a logger of ours, never ``MUJOCO_LOG.TXT`` in the working directory.

MuJoCo prints a warning (e.g. ``Nan, Inf or huge value in QACC at DOF 11. The simulation is
unstable.``) to stdout and appends it to ``MUJOCO_LOG.TXT`` in the current directory unless a user
warning handler is installed; ``mujoco.set_mju_user_warning`` installs one (process-wide).
MuJoCo's errors need no handler: the Python bindings raise them as ``mujoco.FatalError``.

:func:`route_mujoco_warnings` sends every warning to a callable (an rclpy logger's ``warning`` in
``sim_node``); :class:`dlgp_sim.simulation.Simulation` routes them to the Python logger
``dlgp_sim.mujoco`` when nothing else has been installed.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import mujoco

#: The Python logger MuJoCo's warnings go to by default.
LOGGER_NAME = "dlgp_sim.mujoco"


def route_mujoco_warnings(sink: Callable[[str], object]) -> None:
    """Send every MuJoCo warning of this process to ``sink`` (its text, without the trailing newline)."""

    def handler(message: str) -> None:
        sink(f"MuJoCo: {message.strip()}")

    mujoco.set_mju_user_warning(handler)


def ensure_mujoco_warnings_routed() -> None:
    """Route MuJoCo's warnings to the Python logger :data:`LOGGER_NAME` unless a handler is installed."""
    if mujoco.get_mju_user_warning() is None:
        route_mujoco_warnings(logging.getLogger(LOGGER_NAME).warning)
