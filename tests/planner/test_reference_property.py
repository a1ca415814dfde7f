"""DTS finds a plan wherever the complete reference search does, and says infeasible only where the
reference finds none: a slice of small problems of every family, plain, adversarial and from the
outside generator, under both rule sets (the full set is ``dlgp-dts-bench --reference``)."""

from __future__ import annotations

import math
from typing import Any

import pytest
from dlgp_bench.dts_bench import compare_with_reference, small_problems
from dlgp_bench.problem_rows import Row
from dlgp_interfaces.problem import parse_problem
from dlgp_planner.dts import dynamic_tree_search
from dlgp_planner.reference_search import reference_search, spots
from dlgp_planner.validate import validate_plan

#: Every family's problems of up to 3 objects, seeds 0-2, plain and adversarial; of Tower-Tool-3 only
#: seed 1: its seeds 0 and 2 took 16-51 s of CPU each per rule set (the reference search over the
#: hook's pulls), 130 s of make test; they stay in the bench's full set.
SLICE = [
    (row, seed)
    for row, seed in small_problems(48)
    if Row.parse(row).blocks <= 3 and (Row.parse(row).family != "tower_tool" or seed == 1)
]
#: The outside generator's (``dlgp-outside-gen``) problems of up to 3 objects, seeds 0-1; of
#: Tower-Tool-3 only seed 1 (seed 0 took 41 s of the reference's time under the spec's rules).
OUTSIDE = [
    (row, seed)
    for row, seed in small_problems(16, ("out",))
    if Row.parse(row).blocks <= 3 and (Row.parse(row).family != "tower_tool" or seed == 1)
]


@pytest.mark.parametrize("rules", ["spec", "panda"])
@pytest.mark.parametrize(("row", "seed"), SLICE + OUTSIDE)
def test_dts_is_never_beaten_by_the_reference(row: str, seed: int, rules: str) -> None:
    # no clock: both searches are bounded by states (the slowest here takes 16 s of CPU; a time limit
    # made the outcome depend on the machine's load)
    run = compare_with_reference(row, seed, rules, timeout=math.inf)
    assert not run.violation, run
    assert run.reference != "limit", run  # these small problems are searched to the end


def test_the_reference_finds_a_shortest_valid_plan_and_knows_when_there_is_none(
    fig3_doc: dict[str, Any],
) -> None:
    """Its plans pass the validator and are no longer than DTS's; with a block beyond every reach (and
    no hook) it searches every state to the end and says none."""
    p = parse_problem(fig3_doc)
    ref = reference_search(p)
    assert ref.status == "solved" and validate_plan(p, ref.actions).ok
    assert len(ref.actions) <= dynamic_tree_search(p, rules="spec").makespan
    assert spots(p)[0] == p.goal.base  # type: ignore[union-attr]
    fig3_doc["blocks"][0]["pose"] = [0.8, 0.35, 0.0]  # A at r = 0.87 > r_max, no hook
    none = reference_search(parse_problem(fig3_doc))
    assert none.status == "none" and none.states > 1
