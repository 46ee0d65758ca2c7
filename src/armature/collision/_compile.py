"""The first call of a collision kernel: compiled (or loaded) under the project's notice."""

from __future__ import annotations

from typing import Any

__all__ = ["first_call"]

_DONE: set[int] = set()


def first_call(kernel: Any, *args: Any) -> Any:
    """``kernel(*args)``; the first time, under ``compiling`` (lock and stderr notice).

    The collision kernels compile for the argument types of their one call site, so only
    the first call can compile; later calls go straight through.
    """
    if id(kernel) in _DONE:
        return kernel(*args)
    from armature.kinematics._kernels._sig import cached, compiling

    if not cached(kernel):
        from armature.collision._warmup import beside

        beside()  # the planner's kernels on the second core while this one compiles
    with compiling(kernel):
        out = kernel(*args)
    _DONE.add(id(kernel))
    return out
