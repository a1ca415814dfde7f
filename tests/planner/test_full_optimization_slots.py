"""Slots of a skeleton: the variables are the free placements and pull stops, and every keyframe of
the plan is fixed or exactly one slot's position (affine in the variables), checked by replaying
the plan with moved placements through the world state."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_interfaces.actions import TableTarget
from dlgp_planner.full_optimization.slots import Slot, build_skeleton, is_goal_fixed
from dlgp_planner.metrics import keyframes
from dlgp_planner.placement import feasible_region
from support.skeletons import INSTANCES, instance


def _random_values(skeleton, rng: np.random.Generator) -> list[np.ndarray]:
    """A value for every slot: a point of P's bounding box, or a point of a pull's ray."""
    values = []
    for slot in skeleton.slots:
        if slot.line is None:
            region = feasible_region(skeleton.states[slot.action])
            values.append(rng.uniform(region.min(axis=0), region.max(axis=0)))
        else:
            _, _, s_lo, s_hi = slot.line
            values.append(slot.point(float(rng.uniform(s_lo, s_hi))))
    return values


@pytest.mark.parametrize("name", INSTANCES)
def test_keyframes_are_the_slots_positions_at_any_values(name: str) -> None:
    problem, actions = instance(name)
    skeleton = build_skeleton(problem, list(actions))
    init = skeleton.states[0]
    # at the DTS values the chain is the plan's own keyframes
    replayed = keyframes(init, list(actions))
    assert len(replayed) == len(skeleton.frames)
    np.testing.assert_allclose(skeleton.keyframes_at(skeleton.dts_values()), replayed, atol=1e-12)
    rng = np.random.default_rng(7)
    for _ in range(5):
        values = _random_values(skeleton, rng)
        moved = keyframes(init, skeleton.with_values(values))
        np.testing.assert_allclose(skeleton.keyframes_at(values), moved, atol=1e-12)


@pytest.mark.parametrize("name", INSTANCES)
def test_replayed_keyframes_are_affine_in_the_variables(name: str) -> None:
    """K(a v1 + (1 - a) v2) = a K(v1) + (1 - a) K(v2) for the real replay (pull stops through s)."""
    problem, actions = instance(name)
    skeleton = build_skeleton(problem, list(actions))
    init = skeleton.states[0]
    rng = np.random.default_rng(3)
    v1, v2 = _random_values(skeleton, rng), _random_values(skeleton, rng)
    for a in (0.0, 0.3, 1.0, 1.7):
        mixed = [a * p + (1.0 - a) * q for p, q in zip(v1, v2, strict=True)]
        k_mixed = np.array(keyframes(init, skeleton.with_values(mixed)))
        k1 = np.array(keyframes(init, skeleton.with_values(v1)))
        k2 = np.array(keyframes(init, skeleton.with_values(v2)))
        np.testing.assert_allclose(k_mixed, a * k1 + (1.0 - a) * k2, atol=1e-12)


@pytest.mark.parametrize("name", INSTANCES)
def test_slots_are_the_free_table_targets(name: str) -> None:
    problem, actions = instance(name)
    skeleton = build_skeleton(problem, list(actions))
    assert [slot.index for slot in skeleton.slots] == list(range(len(skeleton.slots)))
    assert {i: s.index for i, s in skeleton.slot_of_action.items()} == {
        s.action: s.index for s in skeleton.slots
    }
    for i, a in enumerate(actions):
        slot = skeleton.slot_of_action.get(i)
        if slot is None:
            # not a variable: no table target, the goal's base, or a pull of a block at a slot
            assert not isinstance(a.to, TableTarget) or is_goal_fixed(problem, a) or a.kind == "pull"
        else:
            assert isinstance(a.to, TableTarget) and not is_goal_fixed(problem, a)
            np.testing.assert_array_equal(slot.dts, np.asarray(a.to.pose[:2]))
        # a slot's own keyframe is its action's target: the one after the object's
        if slot is not None:
            k = _target_frame_index(list(actions), i)
            assert skeleton.frames[k] is slot


def _target_frame_index(actions, i: int) -> int:
    """Index in the chain of action i's target keyframe (home, then 1 or 2 keyframes per action)."""
    k = 0
    for a in actions[: i + 1]:
        k += 1 if a.to is None else 2
    return k


def test_the_tower_base_is_fixed_by_the_goal() -> None:
    problem, actions = instance("fig3")
    skeleton = build_skeleton(problem, list(actions))
    to_base = [i for i, a in enumerate(actions) if is_goal_fixed(problem, a)]
    assert len(to_base) == 1 and to_base[0] not in skeleton.slot_of_action
    frame = skeleton.frames[_target_frame_index(list(actions), to_base[0])]
    assert not isinstance(frame, Slot)
    np.testing.assert_allclose(frame, problem.goal.base)


def test_a_pull_slot_moves_along_its_ray_toward_the_origin() -> None:
    problem, actions = instance("tower_tool")
    skeleton = build_skeleton(problem, list(actions))
    pulls = [s for s in skeleton.slots if s.line is not None]
    assert len(pulls) == 1
    slot = pulls[0]
    p0, d, s_lo, s_hi = slot.line
    assert actions[slot.action].kind == "pull"
    np.testing.assert_allclose(p0, skeleton.states[slot.action].xy(actions[slot.action].object))
    np.testing.assert_allclose(d, -p0 / np.linalg.norm(p0), atol=1e-12)
    s_dts = slot.stop_of(slot.dts)
    assert s_lo <= s_dts <= s_hi
    np.testing.assert_allclose(slot.point(s_dts), slot.dts, atol=1e-9)
    # the stop's radius is r(p0) - s: the ray goes straight to the origin
    for s in (s_lo, 0.5 * (s_lo + s_hi), s_hi):
        assert math.isclose(
            float(np.linalg.norm(slot.point(s))), float(np.linalg.norm(p0)) - s, abs_tol=1e-12
        )


def test_consecutive_slots_share_a_gap() -> None:
    """The shared-gap skeleton: A placed twice, so its two slots follow each other in the chain."""
    problem, actions = instance("fig3-shared-gap")
    skeleton = build_skeleton(problem, list(actions))
    assert len(skeleton.slots) == 3
    first, second = skeleton.slots[0], skeleton.slots[1]
    # home, A0, u1 | A at u1 (picked where it was put), u2 | B0, u3 | ...
    assert skeleton.frames[2] is first and skeleton.frames[3] is first and skeleton.frames[4] is second


def test_a_block_stacked_on_a_slot_moves_with_it() -> None:
    """B put on A where A was placed: B's target, and the later picks of B and A, are A's slot."""
    problem, actions = instance("fig3-stacked-on-slot")
    skeleton = build_skeleton(problem, list(actions))
    (slot,) = skeleton.slots
    assert [k for k, f in enumerate(skeleton.frames) if f is slot] == [2, 4, 7, 9]
