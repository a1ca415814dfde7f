"""``sim_node`` as a subprocess of a test."""

from __future__ import annotations

from pathlib import Path

from dlgp_bringup.node_process import NodeProcess, params


class SimProcess(NodeProcess):
    """A ``sim_node`` subprocess in ``domain`` on ``problem`` with extra ``-p`` parameters."""

    def __init__(self, problem: str, domain: int, log: Path, **values: object) -> None:
        args = params(problem=problem, use_sim_time="true", **values)
        super().__init__("dlgp_sim.sim_node", domain, log, args)
