"""The tables' bounded memo: computed once per key, None kept as a value, emptied at its bound."""

from __future__ import annotations

import functools

import pytest
from dlgp_description import memo
from dlgp_description.memo import memoised


def test_a_value_is_computed_once_and_none_is_a_value() -> None:
    calls: list[int] = []
    store: dict[int, int | None] = {}

    def compute() -> int | None:
        calls.append(1)
        return None

    assert memoised(store, 1, compute) is None
    assert memoised(store, 1, compute) is None
    assert len(calls) == 1


def test_the_memo_is_emptied_at_its_bound(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(memo, "MEMO_SIZE", 3)
    store: dict[int, int] = {}
    for k in range(3):
        memoised(store, k, functools.partial(int, 10 * k))
    assert len(store) == 3
    assert memoised(store, 7, lambda: 70) == 70
    assert store == {7: 70}
