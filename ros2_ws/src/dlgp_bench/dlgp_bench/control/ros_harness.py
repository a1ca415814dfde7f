"""ROS graphs for the control tests and bench: nodes as subprocesses, an observer in this process.

Each graph has its own ``ROS_DOMAIN_ID`` (70-99), discovery on localhost only, Fast DDS. Not used by
the nodes themselves.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from dlgp_bringup.node_process import NodeProcess, params
from dlgp_bringup.ros_graph import DomainPool, RosGraph
from dlgp_interfaces.action_command import make_action_command
from dlgp_interfaces.actions import Action, TableTarget
from dlgp_interfaces.problem import resolve_problem
from std_msgs.msg import String

os.environ.setdefault("MUJOCO_GL", "egl")
__all__ = ["Listener", "MoveShuttle", "NodeProcess", "control_on_ground_truth", "next_domain", "params"]

#: A ROS domain id in 70-99 not used before by this process.
next_domain = DomainPool(70, 30)


class Listener(RosGraph):
    """The control graph's observer: every ``/dlgp/action_status`` message that is a JSON object,
    parsed, in ``statuses`` (the fault bench floods that topic with other text too), and the
    ``/dlgp/action`` publisher in ``action``."""

    def __init__(self, domain: int) -> None:
        super().__init__(domain, "control_test")
        self.statuses: list[dict[str, Any]] = []
        self.subscribe("/dlgp/action_status", String, depth=100, callback=self._on_status, keep_all=False)
        self.action = self.publisher("/dlgp/action", String)

    def _on_status(self, msg: String) -> None:
        try:
            doc = json.loads(msg.data)
        except ValueError:
            return  # not the controller's
        if isinstance(doc, dict):
            self.statuses.append(doc)

    def wait_idle(self, timeout: float) -> bool:
        """Spin until control_node reports ``idle`` (it has its model and joint states)."""
        return self.spin_until(lambda: bool(self.statuses) and self.statuses[-1]["state"] == "idle", timeout)


def control_on_ground_truth(
    domain: int, folder: Path, problem: str = "fig3", **values: object
) -> NodeProcess:
    """control_node with the simulator's ground truth standing in for perception (``/dlgp/block_poses``
    remapped to ``/sim/ground_truth``), ``use_sim_time``, its log in ``folder``; ``values``: more ``-p``."""
    args = params(problem=problem, use_sim_time="true", stats_period=0.0, **values)
    return NodeProcess(
        "dlgp_control.control_node",
        domain,
        folder / "control.log",
        [*args, "-r", "/dlgp/block_poses:=/sim/ground_truth"],
    )


class MoveShuttle:
    """Keeps ``/dlgp/action`` on moving ``block`` back and forth between two table spots (fig3's A by
    default): call it every ~0.1 s; ``done`` counts the moves reported done."""

    def __init__(
        self,
        listener: Listener,
        problem: str = "fig3",
        block: str = "A",
        spots: tuple[tuple[float, float], ...] = ((0.55, 0.1), (0.45, 0.25)),
        plan_id: str = "shuttle",
    ) -> None:
        self.listener, self.block, self.plan_id = listener, block, plan_id
        self.problem = resolve_problem(problem)
        self.goals = [TableTarget((x, y, 0.0)) for x, y in spots]
        self.done = 0

    def __call__(self) -> None:
        status = self.listener.statuses[-1] if self.listener.statuses else {}
        if status.get("state") == "done" and (status.get("action") or {}).get("seq") == self.done:
            self.done += 1
        action = Action("move", self.block, self.goals[self.done % len(self.goals)])
        command = make_action_command(self.plan_id, self.done, 0.0, action, self.problem)
        self.listener.action.publish(String(data=json.dumps(command.to_dict())))
