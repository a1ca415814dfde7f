"""The closed loop end to end: sim_node, control_node and planner_node as processes on a 2-block tower,
with the simulator's ground truth standing in for perception, and once with perception_node on the
camera. The planner plans, the controller carries the actions out in MuJoCo, the planner advances on
each done, and the tower stands at the end; a block teleported away while the arm works on the other
one gives a new plan, and the tower still stands."""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from dlgp_bench.control.ros_harness import Listener, NodeProcess, params
from dlgp_bringup.ros_graph import DomainPool
from dlgp_interfaces.block_poses import from_marker_array
from dlgp_interfaces.problem import Problem, save_problem
from dlgp_planner.feasibility import goal_conflicts
from dlgp_planner.generators import generate
from dlgp_planner.perceived_state import latest_poses, perceive_state
from geometry_msgs.msg import TransformStamped
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

#: Wall-time limit (s) of one episode (the sim runs at half real time: the machine is shared).
EPISODE_S = 400.0
#: ROS domains (185-199) of these graphs (the planner's tests have 170-199).
_DOMAINS = DomainPool(185, 15, stride=5)


@dataclass
class Episode:
    problem: Problem
    listener: Listener
    nodes: dict[str, NodeProcess]
    plans: list[dict[str, Any]]

    def alive(self) -> bool:
        return all(node.alive() for node in self.nodes.values())

    def logs(self) -> str:
        return self.nodes["planner"].output()[-3000:] + self.nodes["control"].output()[-2000:]

    def tower_stands(self) -> bool:
        msg = self.listener.last.get("/sim/ground_truth")
        if msg is None or not self.plans:
            return False
        poses, _ = from_marker_array(msg)
        state = perceive_state(self.problem, latest_poses(poses), poses[0].stamp).state
        last = self.plans[-1]
        return (
            state is not None
            and not goal_conflicts(state)
            and last["status"] == "solved"
            and last["seq"] == last["makespan"]
        )

    def solved(self) -> list[dict[str, Any]]:
        return [p for p in self.plans if p["status"] == "solved" and p["plan_id"]]


def start_episode(folder: Path, perception: bool) -> Episode:
    """The graph on tower-2 seed 0: block poses from the ground truth, or from perception_node."""
    problem = generate("tower", 2, 0)  # DTS: A to the tower base, B onto A
    path = folder / "tower-2.json"
    save_problem(problem, path)
    domain = _DOMAINS()
    sim_params = params(problem=str(path), real_time_factor=0.5, stats_period=0.0)
    if not perception:
        sim_params += params(camera_enabled="false")
    common = params(problem=str(path), use_sim_time="true", stats_period=0.0)
    remap = [] if perception else ["-r", "/dlgp/block_poses:=/sim/ground_truth"]
    nodes = {"sim": NodeProcess("dlgp_sim.sim_node", domain, folder / "sim.log", sim_params)}
    if perception:
        nodes["perception"] = NodeProcess(
            "dlgp_perception.perception_node", domain, folder / "perception.log", common
        )
    nodes["control"] = NodeProcess(
        "dlgp_control.control_node", domain, folder / "control.log", [*common, *remap]
    )
    nodes["planner"] = NodeProcess(
        "dlgp_planner.planner_node", domain, folder / "planner.log", [*common, *remap]
    )
    listener = Listener(domain)
    plans: list[dict[str, Any]] = []
    listener.subscribe(
        "/dlgp/plan", String, callback=lambda m: plans.append(json.loads(m.data)), keep_all=False
    )
    listener.subscribe("/sim/ground_truth", MarkerArray, depth=10, keep_all=False)
    return Episode(problem, listener, nodes, plans)


def stop_episode(episode: Episode) -> None:
    episode.listener.close()
    assert episode.nodes["planner"].stop() == 0, episode.nodes["planner"].output()
    for name, node in episode.nodes.items():
        if name != "planner":
            node.stop()


@pytest.fixture
def episode(tmp_path: Path) -> Iterator[Episode]:
    started = start_episode(tmp_path, perception=False)
    yield started
    stop_episode(started)


def assert_built_with_one_plan(episode: Episode) -> None:
    built = episode.listener.spin_until(lambda: episode.tower_stands() or not episode.alive(), EPISODE_S)
    assert built and episode.alive(), episode.logs()
    solved = episode.solved()
    assert len({p["plan_id"] for p in solved}) == 1, {p["plan_id"]: p["monitor"] for p in solved}
    assert [p["seq"] for p in solved] == sorted(p["seq"] for p in solved)
    done = [s for s in episode.listener.statuses if s["state"] == "done"]
    assert {(s["action"]["plan_id"], s["action"]["seq"]) for s in done} == {
        (solved[0]["plan_id"], k) for k in range(solved[0]["makespan"])
    }
    assert solved[-1]["cycle"]["p95_ms"] < 100.0


def test_a_two_block_tower_is_built_by_the_three_nodes(episode: Episode) -> None:
    assert_built_with_one_plan(episode)


def test_a_two_block_tower_is_built_on_perceived_block_poses(tmp_path: Path) -> None:
    """With the camera and perception_node: the block the hand hovers over after placing it is hidden
    from the camera above (believed where the plan put it, kept while under the arm)."""
    started = start_episode(tmp_path, perception=True)
    try:
        assert_built_with_one_plan(started)
    finally:
        stop_episode(started)


def test_a_block_teleported_during_the_next_action_is_planned_around(episode: Episode) -> None:
    listener = episode.listener

    def second_action_runs() -> bool:
        status = listener.statuses[-1] if listener.statuses else {}
        return status.get("state") == "executing" and (status.get("action") or {}).get("seq") == 1

    assert listener.spin_until(lambda: second_action_runs() or not episode.alive(), EPISODE_S), episode.logs()
    first_id = episode.solved()[-1]["plan_id"]
    msg = TransformStamped()
    msg.header.frame_id, msg.child_frame_id = "world", "A"  # the tower's base, moved 12 cm aside
    base_x, base_y = episode.problem.goal.base  # type: ignore[union-attr]
    t = msg.transform.translation
    t.x, t.y, t.z = base_x, base_y - 0.12, episode.problem.block("A").height / 2.0
    msg.transform.rotation.w = 1.0
    listener.publish("/sim/teleport", msg)
    replanned = listener.spin_until(
        lambda: any(p["plan_id"] not in (first_id, None) for p in episode.plans) or not episode.alive(), 30.0
    )
    assert replanned, episode.logs()
    new = next(p for p in episode.plans if p["plan_id"] not in (first_id, None))
    assert new["monitor"]["verdict"] == "replan" and "'A'" in new["monitor"]["reason"], new["monitor"]
    built = listener.spin_until(lambda: episode.tower_stands() or not episode.alive(), EPISODE_S)
    assert built and episode.alive(), episode.logs()
