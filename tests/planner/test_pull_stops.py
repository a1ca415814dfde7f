"""The stops a pull may end at, as intervals along its ray, against the validator's own check of each
stop; and the columns that leave a pull no stop, which the TaskGraph clears before fetching the hook."""

from __future__ import annotations

import numpy as np
import pytest
from dlgp_interfaces.actions import TableTarget
from dlgp_planner import geometry as geo
from dlgp_planner.feasibility import pull_conflicts, unavoidable_sweep_conflicts
from dlgp_planner.generators import generate, generate_adversarial
from dlgp_planner.pull_stops import column_takes, pull_stop_conflicts, static_stops
from dlgp_planner.state import TABLE, WorldState


def _holding_hook(state: WorldState) -> WorldState:
    held = state.copy()
    assert held.problem.tool is not None
    held.held, held.tool_in_holder = held.problem.tool.name, False
    return held


def _allowed(state: WorldState, obj: str, s: float) -> bool:
    """The intervals' verdict on the stop ``s`` (m along the pull)."""
    left = static_stops(state, obj)
    inside = any(a <= s <= b for a, b in left)
    for intervals in column_takes(state, obj).values():
        if any(lo < s < hi for lo, hi in intervals):
            return False
    return inside


@pytest.mark.parametrize(("adversarial", "seed"), [(a, s) for a in (False, True) for s in range(8)])
def test_the_intervals_agree_with_the_validator_at_every_stop(adversarial: bool, seed: int) -> None:
    """Every 2 mm along the ray of every block beyond reach (and of one within): a stop is allowed by
    the intervals exactly when ``pull_conflicts`` finds nothing wrong with it (stops within 1e-6 m of an
    interval's end are not judged: there the two differ only by the open or closed bound)."""
    p = (generate_adversarial if adversarial else generate)("tower_tool", 4, seed)
    state = _holding_hook(WorldState.initial(p))
    blocks = [b for b in state.columns() if state.is_clear(b)]
    judged = 0
    for obj in blocks:
        start = state.xy(obj)
        r0 = geo.radius(start)
        bounds = [x for a, b in static_stops(state, obj) for x in (a, b)]
        bounds += [x for iv in column_takes(state, obj).values() for lo, hi in iv for x in (lo, hi)]
        for s in np.arange(0.0, r0 - p.r_min + 0.01, 0.002):
            if any(abs(s - x) < 1e-6 for x in bounds):
                continue
            to = start * (r0 - s) / r0
            valid = not pull_conflicts(state, obj, TableTarget((float(to[0]), float(to[1]), state.yaw(obj))))
            assert _allowed(state, obj, float(s)) == valid, (p.name, obj, s)
            judged += 1
    assert judged > 100


def _adv4(seed: int) -> WorldState:
    return WorldState.initial(generate_adversarial("tower_tool", 4, seed))


def test_a_column_in_the_corridor_leaves_no_stop_and_is_named() -> None:
    """Tower-Tool-4 adversarial seed 10 (``in_corridor``): B stands in the way of every pull of A; with
    B gone, A has stops again."""
    state = _adv4(10)
    conflicts = pull_stop_conflicts(state, "A")
    assert [(c.kind, c.blocker) for c in conflicts] == [("pull_stops_blocked", "B")]
    moved = state.copy()
    moved.pose["B"] = (0.2, 0.5, moved.pose["B"][2])
    assert pull_stop_conflicts(moved, "A") == []


def test_a_column_that_takes_every_stop_without_blocking_every_sweep_is_named_too() -> None:
    """Seed 178: B is off the part of A's ray that every pull sweeps, but its keep-out square covers
    the stops its sweep leaves (r in 0.723-0.730 m): no pull of A is possible while B stands there."""
    state = _adv4(178)
    assert unavoidable_sweep_conflicts(state, "A") == []
    assert [c.blocker for c in pull_stop_conflicts(state, "A")] == ["B"]


def test_no_column_is_blamed_when_a_stop_is_left() -> None:
    """In every plain Tower-Tool-4 draw (their pull corridors are kept free) each block beyond reach
    has a stop."""
    for seed in range(10):
        state = WorldState.initial(generate("tower_tool", 4, seed))
        far = [b for b in state.columns() if geo.radius(state.xy(b)) > state.problem.r_max]
        assert far
        for b in far:
            assert state.support[b] == TABLE
            assert pull_stop_conflicts(state, b) == [], (seed, b)
