"""The per-process store of results by their inputs' bytes (``collision._memo``)."""

from __future__ import annotations

import numpy as np

from armature.collision._memo import Memo


def test_made_once_per_input_and_told_apart_by_bytes_shape_and_dtype() -> None:
    made: list[int] = []
    memo: Memo[int] = Memo()

    def make(k: int):  # type: ignore[no-untyped-def]
        return lambda: made.append(k) or k

    a = np.arange(6.0)
    assert memo.get((a,), make(1)) == 1
    assert memo.get((a.copy(),), make(2)) == 1  # the same bytes: not made again
    assert memo.get((a.reshape(2, 3),), make(3)) == 3  # another shape
    assert memo.get((a.astype(np.float32),), make(4)) == 4  # another dtype
    assert memo.get((2, a), make(5)) == 5  # another leading value
    assert made == [1, 3, 4, 5]


def test_a_full_store_is_emptied_not_grown() -> None:
    memo: Memo[int] = Memo(limit=2)
    for k in range(5):
        memo.get((np.array([k]),), lambda k=k: k)
        assert len(memo._made) <= 2
    assert memo.get((np.array([4]),), lambda: -1) == 4
