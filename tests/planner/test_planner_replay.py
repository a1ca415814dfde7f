"""A real closed-loop run's recording replayed into ``planner_node``: the same decisions, valid plans.

Each fixture under ``tests/support/data/bags/`` (``dlgp-bag-fixture``) holds what the planner node read
during a recorded run of the four nodes (sim clock, perceived block poses, controller statuses) and
what it wrote (plans and actions). The inputs go into a fresh planner node in lock-step with its
cycles (:class:`support.bag_replay.LockstepReplay`). Checked:

- one plan document per cycle, each of the ``dlgp-plan/1`` schema, at the recorded cycles' stamps;
- every solved plan passes :func:`dlgp_planner.validate.validate_plan` (with its reported metrics)
  from the state it was made in, rebuilt with :func:`dlgp_planner.perceived_state.perceive_state` from
  the poses and the status the replay had published before that cycle, and the "done, not yet seen"
  belief (:func:`support.bag_replay.plans_made`);
- the sequence of actions sent (kind, object, kind of target; consecutive duplicates collapsed) is
  the recorded one, and so is the number of plans made (plan ids), each within a cycle of the
  recorded one; and every cycle decides as the recorded one did (status, plan number, ``seq``,
  verdict).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from dlgp_bringup.node_process import NodeProcess, params
from dlgp_bringup.ros_graph import DomainPool, RosGraph
from dlgp_interfaces.documents import check_schema
from dlgp_interfaces.plan import parse_plan
from dlgp_planner.validate import validate_plan
from support.bag_replay import (
    Fixture,
    LockstepReplay,
    collapsed,
    fixture_names,
    load_fixture,
    plans_made,
    skeleton,
)

#: ROS domains (10-19) of the replays' graphs.
_DOMAINS = DomainPool(10, 10, stride=5)


@pytest.fixture(params=fixture_names())
def replayed(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[tuple[Fixture, LockstepReplay]]:
    fixture = load_fixture(request.param)
    domain = _DOMAINS()
    node = NodeProcess(
        "dlgp_planner.planner_node",
        domain,
        tmp_path / "planner.log",
        params(problem=str(fixture.folder / "problem.json"), use_sim_time="true", stats_period=0.0),
    )
    graph = RosGraph(domain, "planner_replay")
    try:
        replay = LockstepReplay(graph, fixture)
        assert replay.connect(), node.output()
        try:
            replay.run()
        except AssertionError as exc:
            raise AssertionError(f"{exc}\n{node.output()}") from exc
        yield fixture, replay
    finally:
        graph.close()
        assert node.stop() == 0, node.output()


def _first_documents(plans: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The first document of each solved plan: the cycle that made it."""
    seen: set[str] = set()
    made = []
    for doc in plans:
        if doc["status"] == "solved" and doc["plan_id"] not in seen:
            seen.add(doc["plan_id"])
            made.append(doc)
    return made


def test_the_replayed_planner_makes_the_recorded_decisions(replayed: tuple[Fixture, LockstepReplay]) -> None:
    fixture, replay = replayed
    problem = fixture.problem
    assert len(replay.plans) == len(replay.cycle_stamps) > 0
    for doc, stamp in zip(replay.plans, replay.cycle_stamps, strict=True):
        check_schema(doc, "plan")
        assert abs(doc["stamp"] - stamp) < 1e-6, (doc["stamp"], stamp)
    assert [p["stamp"] for p in replay.plans] == [p["stamp"] for p in fixture.plans]

    made = plans_made(problem, replay)
    assert made, [p["monitor"] for p in replay.plans[:5]]
    for plan in made:
        doc = plan.doc
        assert plan.state is not None, (doc["plan_id"], doc["stamp"], plan.reason)
        assert doc["seq"] == 0, doc
        _, actions = parse_plan(doc)
        report = validate_plan(problem, actions, doc=doc, initial=plan.state)
        assert report.ok, (doc["plan_id"], doc["stamp"], report.errors)

    sent = collapsed([skeleton(a["action"]) for a in sorted(replay.actions, key=lambda a: a["stamp"])])
    recorded = collapsed([skeleton(a["action"]) for a in fixture.actions])
    assert sent == recorded
    recorded_made = _first_documents(fixture.plans)
    assert len(made) == len(recorded_made), (
        [(p.doc["stamp"], p.doc["monitor"]["reason"]) for p in made],
        [(p["stamp"], p["monitor"]["reason"]) for p in recorded_made],
    )
    # each made in the recorded plan's cycle, or the next or previous one
    assert [p.doc["stamp"] for p in made] == pytest.approx([p["stamp"] for p in recorded_made], abs=0.101)
    # and in fact every cycle decides as the recorded one did
    differ = [
        (r["stamp"], _decision(r), _decision(p))
        for p, r in zip(replay.plans, fixture.plans, strict=True)
        if _decision(p) != _decision(r)
    ]
    assert not differ, differ


def _decision(doc: dict[str, Any]) -> tuple[Any, ...]:
    """What a cycle decided: status, the plan's number (``N`` of ``p-XXXXXX-N``), seq, verdict."""
    number = None if doc["plan_id"] is None else doc["plan_id"].rsplit("-", 1)[1]
    return doc["status"], number, doc["seq"], doc["monitor"]["verdict"]
