"""The closed loop end to end: sim_node, control_node and planner_node as processes on a 2-block tower,
the simulator's ground truth standing in for perception. The planner plans, the controller carries the
actions out in MuJoCo, the planner advances on each done, and the tower stands at the end."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from dlgp_bench.control.ros_harness import Listener, NodeProcess, control_on_ground_truth, next_domain, params
from dlgp_interfaces.block_poses import from_marker_array
from dlgp_interfaces.problem import save_problem
from dlgp_planner.feasibility import goal_conflicts
from dlgp_planner.generators import generate
from dlgp_planner.perceived_state import latest_poses, perceive_state
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray


def test_a_two_block_tower_is_built_by_the_three_nodes(tmp_path: Path) -> None:
    problem = generate("tower", 2, 0)  # DTS: A to the tower base, B onto A
    path = tmp_path / "tower-2.json"
    save_problem(problem, path)
    domain = next_domain()
    sim = NodeProcess(
        "dlgp_sim.sim_node",
        domain,
        tmp_path / "sim.log",
        params(problem=str(path), camera_enabled="false", real_time_factor=0.5, stats_period=0.0),
    )
    control = control_on_ground_truth(domain, tmp_path, problem=str(path))
    planner = NodeProcess(
        "dlgp_planner.planner_node",
        domain,
        tmp_path / "planner.log",
        [
            *params(problem=str(path), use_sim_time="true", stats_period=0.0),
            "-r",
            "/dlgp/block_poses:=/sim/ground_truth",
        ],
    )
    listener = Listener(domain)
    plans: list[dict[str, Any]] = []
    listener.subscribe(
        "/dlgp/plan", String, callback=lambda m: plans.append(json.loads(m.data)), keep_all=False
    )
    listener.subscribe("/sim/ground_truth", MarkerArray, depth=10, keep_all=False)

    def tower_stands() -> bool:
        msg = listener.last.get("/sim/ground_truth")
        if msg is None or not plans:
            return False
        poses, _ = from_marker_array(msg)
        state = perceive_state(problem, latest_poses(poses), poses[0].stamp).state
        last = plans[-1]
        return (
            state is not None
            and not goal_conflicts(state)
            and last["status"] == "solved"
            and last["seq"] == last["makespan"]
        )

    try:
        alive = lambda: sim.alive() and control.alive() and planner.alive()  # noqa: E731
        built = listener.spin_until(lambda: tower_stands() or not alive(), 400.0)
        logs = planner.output()[-3000:] + control.output()[-2000:]
        assert built and alive(), logs
        solved = [p for p in plans if p["status"] == "solved" and p["plan_id"]]
        assert len({p["plan_id"] for p in solved}) == 1, {p["plan_id"]: p["monitor"] for p in solved}
        assert [p["seq"] for p in solved] == sorted(p["seq"] for p in solved)
        done = [s for s in listener.statuses if s["state"] == "done"]
        assert {(s["action"]["plan_id"], s["action"]["seq"]) for s in done} == {
            (solved[0]["plan_id"], k) for k in range(solved[0]["makespan"])
        }
        assert solved[-1]["cycle"]["p95_ms"] < 100.0
    finally:
        listener.close()
        assert planner.stop() == 0, planner.output()
        control.stop()
        sim.stop()
