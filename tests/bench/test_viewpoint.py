"""The arm's ready start pose hides no block from the default camera where the old start did
(dlgp_bench.perception.viewpoint: ray casts from the camera to the free top faces, no rendering)."""

from __future__ import annotations

from dataclasses import replace

from dlgp_bench.perception.viewpoint import _free_tops, arm_hides
from dlgp_planner.generators import generate
from dlgp_sim.simulation import ArmStart, SimConfig, Simulation


def hidden_tops(seed: int, arm_start: ArmStart) -> set[str]:
    problem = generate("op", 12, seed)
    sim = Simulation(problem, config=replace(SimConfig(), arm_start=arm_start))
    sim.step(100)
    free = _free_tops(problem)
    hidden = set()
    for truth in sim.ground_truth():
        if truth.name in free:
            x, y, z = truth.position
            if arm_hides(sim, (x, y, z + truth.scale[2] / 2.0 + 0.001)):
                hidden.add(truth.name)
    sim.close()
    return hidden


def test_the_ready_start_hides_no_block_the_old_start_hid() -> None:
    old = {seed: hidden_tops(seed, "above_ee_home") for seed in range(5)}
    assert sum(len(h) for h in old.values()) >= 1  # the old start hides some (3 of 60 measured)
    for seed in range(5):
        assert hidden_tops(seed, "ready") == set(), seed


def test_arm_hides_sees_the_hand_over_a_block() -> None:
    """The ray test itself: a point right under the hand is hidden, one far from the arm is not."""
    sim = Simulation(generate("op", 12, 0))
    tcp = sim.tcp_pose()[0]
    assert arm_hides(sim, (float(tcp[0]), float(tcp[1]), 0.001))
    assert not arm_hides(sim, (0.8, 0.5, 0.001))
    sim.close()
