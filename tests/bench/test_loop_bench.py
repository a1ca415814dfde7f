"""dlgp-loop-bench: the schedules of its conditions (pure logic), its metrics from a run report, and one
short closed-loop episode (Tower-2, no disturbance) through the bench's own code path."""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path

import numpy as np
import pytest
from dlgp_bench.loop.bench import (
    BEGIN,
    END,
    Episode,
    csv_rows,
    episode_folder,
    offline_plan,
    problem_of,
    read_csv_episodes,
    run_episode,
    run_problem_episode,
    section,
    write_csv,
)
from dlgp_bench.loop.conditions import ADVERSARIAL_ROWS, ALL_ROWS, ROWS
from dlgp_bench.loop.metrics import (
    EpisodeMetrics,
    Response,
    episode_metrics,
    plan_returns,
    unprovoked_replans,
)
from dlgp_bench.loop.schedules import (
    EARLY_DROP,
    OUT_OF_REACH_FRACTION,
    SPOT_GAP,
    NotApplicableError,
    block_to_disturb,
    schedule_for,
    supports_after,
    tower_after,
)
from dlgp_bench.report import replace_marked_section
from dlgp_bringup.ros_graph import DomainPool
from dlgp_bringup.schedule import Knock, Teleport, parse_schedule
from dlgp_interfaces.actions import Action, BlockTarget, TableTarget
from dlgp_interfaces.hand import grasp_depth, reach_annulus
from dlgp_interfaces.hook import resting_footprint
from dlgp_interfaces.problem import BlockSpec, HoldingGoal, Problem, TowerGoal, initial_block_pose
from dlgp_planner.generators import generate
from dlgp_planner.polygons import point_polygon_distance

#: ROS domains of this file's episode (below the other tests' pools and the bench's own 20..119).
_DOMAINS = DomainPool(10, 10, stride=5)
CASES = [(row, seed) for row in ALL_ROWS for seed in range(4)]


def _start(problem: Problem, name: str) -> tuple[float, float]:
    (x, y, _), _ = initial_block_pose(problem, name)
    return x, y


def _clear_of_others(problem: Problem, body: str, spot: tuple[float, float]) -> bool:
    size = next(b.size for b in problem.blocks if b.name == body)
    for other in problem.blocks:
        if other.name != body:
            gap = math.dist(spot, _start(problem, other.name)) - (size + other.size) / math.sqrt(2.0)
            if gap < SPOT_GAP - 1e-3:  # the schedule rounds to 0.1 mm
                return False
    return True


def _in_workspace(problem: Problem, spot: tuple[float, float]) -> bool:
    (x0, x1), (y0, y1) = problem.workspace_x, problem.workspace_y
    return x0 <= spot[0] <= x1 and y0 <= spot[1] <= y1


def _plan(problem: Problem) -> list[Action]:
    result = offline_plan(problem)
    return result.actions if result.solved else []


@pytest.mark.parametrize(("row", "seed"), CASES)
def test_none_is_no_schedule_and_every_other_schedule_is_a_valid_document(row: str, seed: int) -> None:
    problem = problem_of(row, seed)
    actions = _plan(problem)
    assert schedule_for(problem, "none", actions) is None
    for condition in ("knock", "out_of_reach", "on_base"):
        try:
            doc = schedule_for(problem, condition, actions)
        except NotApplicableError:
            continue
        assert doc is not None
        (entry,) = parse_schedule(doc)  # the launcher's own parser and JSON Schema
        if entry.at is None:
            assert entry.after_actions is not None and entry.after_actions >= (
                2 if condition == "knock" else 1
            )


def _tower_problem() -> Problem:
    """Three blocks, tower C, B, A on the base (0.5, 0.1); B starts on A."""
    blocks = (
        BlockSpec("A", 0, 0.05, 0.05, (0.40, -0.20, 0.0)),
        BlockSpec("B", 1, 0.05, 0.05, on="A"),
        BlockSpec("C", 2, 0.05, 0.05, (0.60, -0.20, 0.0)),
    )
    return Problem(
        "t", "tower", (0.15, 0.85), (-0.6, 0.6), 0.25, 0.75, 0.02, (0.4, 0.0), blocks,
        TowerGoal((0.5, 0.1), ("C", "B", "A")),
    )  # fmt: skip


def test_tower_after_replays_the_plans_moves() -> None:
    problem = _tower_problem()
    plan = [
        Action("move", "C", TableTarget((0.5, 0.1, 0.0))),
        Action("move", "B", BlockTarget("C")),
        Action("move", "A", BlockTarget("B")),
    ]
    assert [tower_after(problem, plan, k) for k in range(4)] == [[], ["C"], ["C", "B"], ["C", "B", "A"]]
    assert supports_after(problem, plan, 0)["B"] == "A" and supports_after(problem, plan, 2)["B"] == "C"
    off_base = [Action("move", "C", TableTarget((0.5 + 0.02, 0.1, 0.0)))]  # 2 cm off: not on the base
    assert tower_after(problem, off_base, 1) == []
    # knock: the top after 2 actions; on_base: during action 1 (it begins the tower), the block the
    # plan places last and that carries nothing (A carries B at the start, but not after action 2...)
    (knock,) = parse_schedule(schedule_for(problem, "knock", plan))
    assert knock.after_actions == 2 and knock.disturbance == Knock("B")
    (drop,) = parse_schedule(schedule_for(problem, "on_base", plan))
    assert drop.at == EARLY_DROP and drop.disturbance == Teleport("B", 0.5, 0.1)
    # a plan that clears first: the tower is empty after 2 actions, so the knock waits for action 3
    clearing = [Action("move", "B", TableTarget((0.3, 0.3, 0.0))), Action("pick", "A"), *plan]
    (late,) = parse_schedule(schedule_for(problem, "knock", clearing))
    assert late.after_actions == 3 and late.disturbance == Knock("C")
    (after_one,) = parse_schedule(schedule_for(problem, "on_base", clearing))
    assert after_one.after_actions == 1 and after_one.disturbance.body == "A"  # B was just moved


@pytest.mark.parametrize(("row", "seed"), [c for c in CASES if ALL_ROWS[c[0]][0] != "op"])
def test_tower_knock_takes_the_planned_towers_top_block_off(row: str, seed: int) -> None:
    problem = problem_of(row, seed)
    actions = _plan(problem)
    if not actions:
        pytest.skip("no offline plan (infeasible or exhausted)")
    (entry,) = parse_schedule(schedule_for(problem, "knock", actions))
    assert entry.after_actions is not None
    tower = tower_after(problem, actions, entry.after_actions)
    assert isinstance(entry.disturbance, Knock) and tower and entry.disturbance.body == tower[-1]
    assert entry.after_actions == 2 or not tower_after(problem, actions, entry.after_actions - 1)


@pytest.mark.parametrize(("row", "seed"), [c for c in CASES if ALL_ROWS[c[0]][0] != "op"])
def test_on_base_drops_a_block_still_to_be_placed_onto_the_tower_base(row: str, seed: int) -> None:
    problem = problem_of(row, seed)
    assert isinstance(problem.goal, TowerGoal)
    actions = _plan(problem)
    (entry,) = parse_schedule(schedule_for(problem, "on_base", actions))
    body = block_to_disturb(problem, actions)
    assert entry.disturbance == Teleport(body, *(round(v, 4) for v in problem.goal.base))
    # still to be placed: not in the tower after action 1, nothing stands on it, not action 1's block
    assert body in problem.goal.order and body not in tower_after(problem, actions, 1)
    assert body not in supports_after(problem, actions, 1).values()
    assert not actions or actions[0].object != body


@pytest.mark.parametrize("seed", range(10))
def test_out_of_reach_lies_beyond_r_max_within_the_hooks_reach_on_a_free_spot(seed: int) -> None:
    """Seeds 3 and 6 drew a spot by the holder's rails under the rule before, where no pull could
    bring the block back (seed 6: the planner proved it)."""
    problem = generate("tower_tool", 4, seed)
    assert problem.tool is not None
    doc = schedule_for(problem, "out_of_reach", _plan(problem))
    assert doc is not None
    (entry,) = parse_schedule(doc)
    assert isinstance(entry.disturbance, Teleport)
    spot = (entry.disturbance.x, entry.disturbance.y)
    radius = math.hypot(*spot)
    assert problem.r_max < radius < problem.r_max + problem.tool.hook_reach
    assert radius == pytest.approx(problem.r_max + OUT_OF_REACH_FRACTION * problem.tool.hook_reach, abs=1e-3)
    assert _in_workspace(problem, spot)
    assert _clear_of_others(problem, entry.disturbance.body, spot)
    size = next(b.size for b in problem.blocks if b.name == entry.disturbance.body)
    away = point_polygon_distance(np.asarray(spot), resting_footprint(problem.tool))
    assert away >= problem.tool.hook_reach + size / math.sqrt(2.0)


@pytest.mark.parametrize("family", ["tower", "op"])
def test_out_of_reach_is_not_applicable_without_the_hook(family: str) -> None:
    problem = generate(family, 4, 0)
    assert problem.tool is None
    with pytest.raises(NotApplicableError, match="no hook"):
        schedule_for(problem, "out_of_reach")


@pytest.mark.parametrize("seed", [*range(4), 7])
def test_op_knock_puts_the_target_beside_the_obstacle_farthest_from_it(seed: int) -> None:
    """Seed 7's first side (nearest the base) lies at r = 0.257 m, inside the arm's inner reach: the
    spot is the next side the arm reaches."""
    problem = generate("op", 6, seed)
    assert isinstance(problem.goal, HoldingGoal)
    target = problem.goal.block
    with pytest.raises(NotApplicableError, match="no tower base"):
        schedule_for(problem, "on_base")
    doc = schedule_for(problem, "knock")
    assert doc is not None
    (entry,) = parse_schedule(doc)
    assert isinstance(entry.disturbance, Teleport) and entry.disturbance.body == target
    spot = (entry.disturbance.x, entry.disturbance.y)
    others = [b for b in problem.blocks if b.name != target]
    far = max(others, key=lambda b: math.dist(_start(problem, b.name), _start(problem, target)))
    assert math.dist(spot, _start(problem, far.name)) == pytest.approx(
        far.size * math.sqrt(2.0) + SPOT_GAP, abs=1e-3
    )
    assert _in_workspace(problem, spot) and _clear_of_others(problem, target, spot)
    height = problem.block(target).height
    lo, hi = reach_annulus(height - grasp_depth(height), math.pi / 4.0)
    assert lo <= math.hypot(*spot) <= hi
    if seed == 7:
        assert lo > 0.26 and math.hypot(*spot) > 0.35


def test_unknown_condition_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown condition"):
        schedule_for(generate("tower", 2, 0), "earthquake")


def _change(t: float, plan_id: str, seq: int) -> dict[str, object]:
    return {"sim_time": t, "plan_id": plan_id, "seq": seq}


def test_adversarial_rows_draw_the_adversarial_generators_layouts(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import dlgp_planner.generators as generators

    for row, (family, size) in ADVERSARIAL_ROWS.items():
        assert row.startswith("adv:") and row not in ROWS
        assert problem_of(row, 1).to_dict() == generators.generate_adversarial(family, size, 1).to_dict()
        assert ":" not in episode_folder(tmp_path, row, 1, "knock").name

    def no_layout(family: str, x: int, seed: int) -> Problem:
        raise generators.GenerationError("no layout of the pattern in 200 draws")

    monkeypatch.setattr(generators, "generate_adversarial", no_layout)
    e = run_episode("adv:OP-6", 0, "none", tmp_path, 10.0, 0, report_only=True)
    assert e.metrics is None and e.note == "n/a: the adversarial generator drew no layout"


def test_an_earlier_runs_csv_reads_back_as_the_same_rows(tmp_path: Path) -> None:
    """--previous: what write_csv wrote comes back as episodes that write the same CSV lines."""
    ran = EpisodeMetrics(
        success=False, outcome="budget exhausted", sim_time=60.0, wall_time=301.5, rtf=0.2, replans=3,
        actions_done=2, responses=[Response(6.5, "teleport A", 0.8), Response(9.0, "knock B", None)],
        returns=1, unprovoked_replans=2, failure="budget exhausted; pick A: slipped", visible_fresh=0.75,
    )  # fmt: skip
    episodes = [
        Episode("Tower-8", 3, "knock", ran),
        Episode("OP-6", 0, "none", EpisodeMetrics(True, "goal reached", 17.0, 43.6, None, 0, 4, [], 0, 0)),
        Episode("OP-12", 1, "none", None, "not run: infeasible from the start", "proof"),
        Episode("OP-6", 0, "out_of_reach", None, "n/a: no hook in this problem"),
    ]
    write_csv(tmp_path / "loop.csv", episodes)
    back = read_csv_episodes(tmp_path / "loop.csv")
    assert set(back) == {("Tower-8", 3, "knock"), ("OP-6", 0, "none")}  # only episodes that ran
    strip = [{k: v for k, v in r.items() if k != "note"} for r in csv_rows(episodes[:2])]
    assert [{k: v for k, v in r.items() if k != "note"} for r in csv_rows(list(back.values()))] == strip
    assert [r.cycles for r in back[("Tower-8", 3, "knock")].metrics.responses] == [pytest.approx(8.0), None]
    assert all(e.note == "from CSV" for e in back.values())
    (tmp_path / "other.csv").write_text("row,seed\nOP-6,0\n")
    with pytest.raises(ValueError, match="not a dlgp-loop-bench CSV"):
        read_csv_episodes(tmp_path / "other.csv")
    lines = (tmp_path / "loop.csv").read_text().splitlines()
    (tmp_path / "cut.csv").write_text("\n".join([lines[0], lines[1].replace("60.0", "sixty", 1)]) + "\n")
    with pytest.raises(ValueError, match="line 2"):
        read_csv_episodes(tmp_path / "cut.csv")
    (tmp_path / "short.csv").write_text("\n".join([lines[0], lines[1][:40]]) + "\n")
    with pytest.raises(ValueError, match="line 2"):
        read_csv_episodes(tmp_path / "short.csv")


def test_metrics_response_returns_and_unprovoked_replans_from_a_report() -> None:
    changes = [
        _change(1.0, "p1", 0),
        _change(5.0, "p1", 1),
        _change(7.3, "p2", 0),  # 0.8 s after the teleport at 6.5 s: the response
        _change(9.0, "p3", 0),  # no world change since p2: unprovoked
        _change(9.5, "p2", 1),  # p2 comes back: a return
        _change(12.0, "p4", 0),  # after the failed action at 11 s: a failure changes no world, unprovoked
    ]
    report = {
        "success": False,
        "outcome": "budget exhausted",
        "sim_time_s": 60.0,
        "wall_time_s": 300.0,
        "real_time_factor": 0.2,
        "replans": 3,
        "actions_done": [{}, {}],
        "actions_failed": [
            {"sim_time": 11.0, "plan_id": "p2", "seq": 1, "kind": "pick", "object": "A", "reason": "slipped"}
        ],
        "action_changes": changes,
        "disturbances": [{"sim_time": 6.5, "disturbance": "teleport A to (0.9, 0.2) m", "trigger": "x"}],
    }
    log = (
        "[INFO] [1.0] [planner_node]: replan: no plan -> solved plan p1 seq 0 of 4, 3 ms\n"
        "[INFO] [2.0] [planner_node]: wait: no world state: no pose known for 'A' -> exhausted plan None\n"
    )
    m = episode_metrics(report, log)
    assert [r.latency for r in m.responses] == [pytest.approx(0.8)]
    assert m.responses[0].cycles == pytest.approx(8.0)
    assert (m.returns, m.unprovoked_replans, m.flip_flops) == (1, 2, 3)
    assert m.sim_time == 60.0 and not m.success and m.actions_done == 2
    assert "budget exhausted" in m.failure and "pick A: slipped" in m.failure
    assert "wait: no world state" in m.failure  # the planner's last complaint
    assert m.replan_reasons == ["replan: no plan -> solved plan p1 seq 0 of 4, 3 ms"]
    assert m.visible_fresh is None  # the report has no pose_freshness
    report["pose_freshness"] = {"cycles": 40, "all_fresh": 10, "all_visible_fresh": 30}
    assert episode_metrics(report, log).visible_fresh is None  # counted by a planner of another rule
    report["pose_freshness"]["rule"] = "arm shadow not visible"
    assert episode_metrics(report, log).visible_fresh == pytest.approx(0.75)


def test_a_disturbance_without_a_new_plan_has_no_response() -> None:
    changes = [_change(1.0, "p1", 0), _change(8.0, "p1", 1)]
    report = {"success": True, "goal_reached_at": 20.0, "action_changes": changes,
              "disturbances": [{"sim_time": 5.0, "disturbance": "push B", "trigger": "x"}]}  # fmt: skip
    m = episode_metrics(report)
    assert m.responses[0].latency is None and m.responses[0].cycles is None
    assert m.sim_time == 20.0 and m.failure == "" and m.flip_flops == 0


def test_plan_returns_and_unprovoked_replans_count_only_what_they_define() -> None:
    changes = [_change(0, "a", 0), _change(1, "b", 0), _change(2, "a", 1), _change(3, "b", 1)]
    assert plan_returns(changes) == 2
    assert unprovoked_replans(changes, [0.5]) == 0  # a -> b after a disturbance
    assert unprovoked_replans(changes, [1.5]) == 1  # the disturbance came after b: b is unprovoked
    assert unprovoked_replans(changes, []) == 1
    assert unprovoked_replans(changes[:1], []) == 0  # the first plan is no re-plan


def test_one_short_episode_through_the_bench(tmp_path: Path) -> None:
    """Tower-2, no disturbance, ground truth for perception and no camera (CI-sized): the real sim,
    control and planner nodes; the bench reads back its report, writes its CSV and Markdown section."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    problem = generate("tower", 2, 0)
    episode = run_problem_episode(
        "Tower-2",
        0,
        problem,
        "none",
        tmp_path / "runs",
        budget=60.0,
        domain=_DOMAINS(),
        run_args=("--ground-truth-poses", "--sim-param", "camera_enabled:=false", "--timeout", "100"),
    )
    m = episode.metrics
    assert m is not None, episode.note
    assert m.success, (
        m.failure,
        (tmp_path / "runs" / "Tower-2-s0-none" / "dlgp-run.log").read_text()[-3000:],
    )
    assert m.replans == 0 and m.flip_flops == 0 and m.responses == []
    assert m.actions_done >= 2 and 0.0 < m.sim_time < 60.0 and m.wall_time > 0.0
    write_csv(tmp_path / "loop.csv", [episode])
    with open(tmp_path / "loop.csv") as handle:
        (line,) = list(csv.DictReader(handle))
    assert (line["row"], line["condition"], line["success"], line["replans"]) == (
        "Tower-2",
        "none",
        "True",
        "0",
    )
    out = tmp_path / "bench.md"
    out.write_text("# Closed loop\n\nkept\n")
    replace_marked_section(out, BEGIN, END, section([episode], "dlgp-loop-bench --rows Tower-2", 1.0))
    text = out.read_text()
    assert text.startswith("# Closed loop\n\nkept\n") and text.count(BEGIN) == 1 and text.count(END) == 1
    assert "| Tower-2 | none | 0 | 1/1 |" in text
