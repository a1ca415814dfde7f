"""The spec's removal relaxation (proofs that no plan exists under the spec's rules) held to the
reference search: no proof on a problem the reference solves, and proofs where it finds none.

The problems are small enough for the reference to search to the end: two blocks beyond reach one
behind the other along the pull, at gaps on both sides of the sweep clearance (0.0907 m); a short block
next to a taller one just beyond reach, with and without the obstruction; and the adversarial
generator's Tower-Tool-3 ``far_pair`` draws."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_interfaces.problem import Problem, parse_problem
from dlgp_planner import geometry as geo
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.generators import generate_adversarial
from dlgp_planner.reference_search import reference_search
from dlgp_planner.spec_relaxation import relax_spec, spec_relaxation_proof
from dlgp_planner.state import WorldState
from dlgp_planner.validate import validate_plan
from support.problems import problem_document

SWEEP = geo.pull_sweep_clearance(0.05, 0.02)


def _problem(blocks: list[tuple[str, float, float, float]], order: list[str]) -> Problem:
    """A Tower-Tool problem with the family's table, reach and hook; ``blocks``: (name, r, angle, height)."""
    name = "relaxation-" + "-".join(f"{n}{r:.3f}" for n, r, _, _ in blocks)
    entries = [
        {"name": n, "height": h, "pose": [r * math.cos(ang), r * math.sin(ang), ang]}
        for n, r, ang, h in blocks
    ]
    doc = problem_document(name, "tower_tool", entries, {"tower": {"base": [0.5, -0.1], "order": order}})
    return parse_problem(doc)


def _far_pair(spacing: float) -> Problem:
    """A at r = 0.85 m and B ``spacing`` m behind it on the same ray, both beyond reach; tower A-B."""
    return _problem([("A", 0.85, 0.15, 0.05), ("B", 0.85 + spacing, 0.15, 0.05)], ["A", "B"])


def _short_next_to_tall(tall: float) -> Problem:
    """A (0.03 m high) at r = 0.70 m, B ``tall`` m high 0.057 m behind it on the ray (r = 0.757 m, beyond
    reach): B obstructs A when it is taller, and each is in the way of every pull of the other."""
    return _problem([("A", 0.70, 0.2, 0.03), ("B", 0.757, 0.2, tall)], ["A", "B"])


CASES = {
    "far pair 0.062 m (the generator's)": (_far_pair(0.062), True),
    "far pair 0.089 m": (_far_pair(SWEEP - 0.002), True),
    "far pair 0.093 m": (_far_pair(SWEEP + 0.002), False),
    "far pair 0.110 m": (_far_pair(0.11), False),
    "short block obstructed by a taller one beyond reach": (_short_next_to_tall(0.06), True),
    "the same, the block beyond reach shorter": (_short_next_to_tall(0.025), False),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_proof_fires_exactly_where_the_reference_finds_no_plan(name: str) -> None:
    """Where the proof fires the reference, searching every state it can reach (the spots, the pull
    stops), finds no plan; on the near misses the proof stays silent, the reference finds a plan, and
    so does DTS (a valid one)."""
    problem, proved = CASES[name]
    proof = spec_relaxation_proof(WorldState.initial(problem))
    ref = reference_search(problem, "spec", max_depth=10, timeout=math.inf)
    assert ref.status != "limit", (name, ref)
    assert (proof is not None) == proved, (name, proof)
    if proved:
        assert ref.status == "none", (name, ref.actions)
        r = dynamic_tree_search(problem, rules="spec")
        assert r.status == "infeasible" and r.reason == proof
    else:
        assert ref.status == "solved" and validate_plan(problem, ref.actions).ok
        r = dynamic_tree_search(problem, rules="spec")
        assert r.solved and validate_plan(problem, r.actions).ok, (name, r.reason)


@pytest.mark.parametrize("seed", [5, 11])
def test_the_generators_far_pairs_have_no_plan(seed: int) -> None:
    """Tower-Tool-3 ``far_pair`` draws: proved, and the reference (its whole reachable state space,
    which a longer depth bound does not grow) finds no plan."""
    problem = generate_adversarial("tower_tool", 3, seed)
    assert spec_relaxation_proof(WorldState.initial(problem)) is not None
    short = reference_search(problem, "spec", timeout=math.inf)
    longer = reference_search(problem, "spec", max_depth=16, timeout=math.inf)
    assert short.status == longer.status == "none"
    assert short.states == longer.states


def test_the_relaxation_removes_what_can_be_pulled_and_a_block_in_the_hand() -> None:
    """In the far pair 0.11 m apart both blocks can be pulled (A first, then B); with the hook in the
    hand they still can; a block in the hand counts as removed."""
    problem = _far_pair(0.11)
    state = WorldState.initial(problem)
    assert relax_spec(state).removed == ("A", "B")
    holding = state.copy()
    holding.held, holding.tool_in_holder = "hook", False
    assert set(relax_spec(holding).removed) == {"A", "B"}
    assert spec_relaxation_proof(holding) is None
    near = _problem([("A", 0.5, 0.3, 0.05), ("B", 0.5, -0.3, 0.05)], ["B", "A"])
    taken = WorldState.initial(near).copy()
    taken.support["A"], taken.held = "hand", "A"
    assert "A" not in relax_spec(taken).stuck.support
    assert spec_relaxation_proof(taken) is None


def test_a_block_whose_every_pull_is_blocked_is_named_in_the_proof() -> None:
    proof = spec_relaxation_proof(WorldState.initial(_far_pair(0.062)))
    assert proof is not None
    assert proof.startswith("proof (the spec's rules): ")
    assert "in the way of every pull" in proof
    assert np.isclose(SWEEP, 2 * 0.05 / math.sqrt(2) + 0.02)
