"""A bounded memo for the tables' lookups: the planner asks them again and again with the same floats
(grid heights and radii, blocks that did not move), and each answer is a pure function of them."""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import TypeVar

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")

MEMO_SIZE = 100_000
"""Entries a memo keeps before it is emptied (a bound on memory)."""


def memoised(memo: dict[K, V], key: K, compute: Callable[[], V]) -> V:
    """``memo[key]``, computed by ``compute()`` the first time (``None`` is a value like any other);
    the memo is emptied when it holds :data:`MEMO_SIZE` entries."""
    if key in memo:
        return memo[key]
    value = compute()
    if len(memo) >= MEMO_SIZE:
        memo.clear()
    memo[key] = value
    return value
