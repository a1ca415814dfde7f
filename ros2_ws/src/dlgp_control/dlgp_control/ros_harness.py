"""ROS graphs for the control tests and bench: nodes as subprocesses, an observer in this process.

Each graph has its own ``ROS_DOMAIN_ID`` (70-99), discovery on localhost only, Fast DDS. Not used by
the nodes themselves.
"""

from __future__ import annotations

import json
import os
from typing import Any

from dlgp_planner.node_process import NodeProcess, params
from dlgp_sim.ros_graph import DomainPool, RosGraph
from std_msgs.msg import String

os.environ.setdefault("MUJOCO_GL", "egl")
__all__ = ["Listener", "NodeProcess", "next_domain", "params"]

#: A ROS domain id in 70-99 not used before by this process.
next_domain = DomainPool(70, 30)


class Listener(RosGraph):
    """The control graph's observer: every ``/dlgp/action_status`` document, parsed, in ``statuses``,
    and the ``/dlgp/action`` publisher in ``action``."""

    def __init__(self, domain: int) -> None:
        super().__init__(domain, "control_test")
        self.statuses: list[dict[str, Any]] = []
        self.subscribe(
            "/dlgp/action_status",
            String,
            depth=100,
            callback=lambda msg: self.statuses.append(json.loads(msg.data)),
            keep_all=False,
        )
        self.action = self.publisher("/dlgp/action", String)
