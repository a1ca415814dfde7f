"""A CI slice of dlgp-fault-bench: two input topics flooded, every node alive, a move still done."""

from __future__ import annotations

from pathlib import Path

from dlgp_bench.faults.bench import BEGIN, END, report, run
from dlgp_bench.faults.hostile import HOSTILE_TOPICS
from dlgp_bringup.ros_graph import DomainPool

#: ROS domains of this test (the bench itself uses 160).
domains = DomainPool(210, 20, stride=5)


def test_every_hostile_topic_has_a_thousand_distinct_messages_to_send() -> None:
    nodes = {h.node for h in HOSTILE_TOPICS}
    assert nodes == {"sim_node", "perception_node", "control_node", "planner_node"}
    inputs = {(h.topic, h.node) for h in HOSTILE_TOPICS}
    for documented in [
        ("/sim/wrench", "sim_node"),
        ("/sim/teleport", "sim_node"),
        ("/sim/effort_command", "sim_node"),
        ("/sim/gripper_command", "sim_node"),
        ("/camera/image_raw", "perception_node"),
        ("/camera/camera_info", "perception_node"),
        ("/clock", "perception_node"),
        ("/joint_states", "control_node"),
        ("/dlgp/action", "control_node"),
        ("/dlgp/block_poses", "control_node"),
        ("/clock", "control_node"),
        ("/dlgp/block_poses", "planner_node"),
        ("/dlgp/action_status", "planner_node"),
        ("/clock", "planner_node"),
    ]:
        assert documented in inputs
    for hostile in HOSTILE_TOPICS:
        sent = [name for name, _ in hostile.schedule(1000)]
        assert len(sent) == 1000 and set(sent) == {c.name for c in hostile.cases}, hostile.topic
        for case in hostile.cases:
            if case.limit is not None:
                assert sent.count(case.name) <= case.limit


def test_a_slice_of_the_fault_bench(tmp_path: Path) -> None:
    topics = ["/sim/wrench", "/dlgp/action"]
    results, exits, final = run(tmp_path, count=1000, topics=topics, domain=domains(), move_after_each=False)
    assert [r.topic for r in results] == topics
    for result in results:
        assert result.crashed == ()
        # what the node did not take of the 1 000 was dropped by the subscription's queue (how many
        # depends on the load); of what it took, every wrench is invalid and rejected, and so is each
        # action but three cases of 13 that are valid documents by design (docs/action-format.md): an
        # unknown object or frame fails at execution ("no pose known"), a 1 MB plan id is a plan id
        assert result.received >= 50, result
        if result.topic == "/sim/wrench":
            assert result.rejected == result.received, result
        else:
            assert 0.6 * result.received <= result.rejected < result.received, result
        assert result.rates_after["/joint_states"] > 100.0, result
        assert result.rates_after["/camera/image_raw"] > 5.0, result
        assert result.rates_after["/dlgp/block_poses"] > 5.0, result
        assert result.rates_after["/sim/effort_command"] > 50.0, result
    assert final == "done"
    assert exits == {"control_node": 0, "perception_node": 0, "sim_node": 0}
    text = report(results, exits, "dlgp-fault-bench --out x.md", 60.0, 0.5)
    assert text.count("\n| `/") == 2 and BEGIN not in text and END not in text
    assert f"| {results[0].received} | {results[0].rejected} |" in text
