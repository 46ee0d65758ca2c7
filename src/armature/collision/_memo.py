"""Results made once per process, kept by the bytes of the arrays they were made from.

Every ``Scene`` of a robot loads its meshes afresh and repacks on every edit; what is made
from a mesh alone (its sphere cover, its hull's neighbour table) is made once and found by
its inputs' bytes, so a second scene or an edit costs a hash, not the numpy work again.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from typing import Any, Generic, TypeVar

import numpy as np

__all__ = ["Memo"]

T = TypeVar("T")


class Memo(Generic[T]):
    """A bounded store of ``make()``'s results by the bytes of their input arrays.

    Args:
        limit: Entries kept; the store is emptied when full (a process with more distinct
            meshes than this makes them again, never holds them all).
    """

    def __init__(self, limit: int = 1024) -> None:
        self._made: dict[bytes, T] = {}
        self._limit = limit

    def get(self, parts: tuple[Any, ...], make: Callable[[], T]) -> T:
        """``make()``'s result for the inputs ``parts`` (arrays or values), made once."""
        h = hashlib.blake2b(digest_size=20)
        for part in parts:
            a = np.ascontiguousarray(part)
            h.update(f"{a.dtype.str}{a.shape}".encode())
            h.update(a.tobytes())
        key = h.digest()
        if key not in self._made:
            if len(self._made) >= self._limit:
                self._made.clear()
            self._made[key] = make()
        return self._made[key]
