"""``sim_node`` with the disturbance limits taken out: what a bug letting an absurd push through would do.

Run as ``python -m support.unchecked_sim_node --ros-args ...`` (``tests`` on ``PYTHONPATH``): a
``/sim/wrench`` is applied as given (finite values only), so that 1e9 N makes MuJoCo's accelerations
overflow, and the node's numerical guard, its log and its ``/diagnostics`` can be tested end to end.
"""

from __future__ import annotations

import mujoco
import numpy as np
from dlgp_sim import sim_node
from dlgp_sim.simulation import SimInputError, Simulation
from numpy.typing import ArrayLike


def unchecked_wrench(
    self: Simulation, body: str, force: ArrayLike, torque: ArrayLike, duration: float | None = None
) -> None:
    """:meth:`Simulation.apply_wrench` without its force, torque and duration limits."""
    body_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, body)
    f, t = np.asarray(force, dtype=float), np.asarray(torque, dtype=float)
    if body_id < 0 or not (np.all(np.isfinite(f)) and np.all(np.isfinite(t))):
        raise SimInputError(f"cannot push {body!r}")
    self._push(body_id, f, t, self.config.wrench_duration if duration is None else duration)


if __name__ == "__main__":
    Simulation.apply_wrench = unchecked_wrench  # type: ignore[method-assign]
    sim_node.main()
