"""What the loop's forkserver imports before it forks the loop (its preload).

The loop's modules and, of the kernels an arm's warm-up asks for (the loop's checks and
joint rates, FK and Jacobian, the closed forms' nearest solution and their FK check, the
numeric solver), those already in numba's on-disk cache, loaded. For the first controller
of a program that is the work its loop's process would do anyway; every later one (the
server stays) starts with it done. The server does this while the user's process goes on
to attach (``Controller.start`` does not wait for it; the demo starts the server before
its own imports); the loop's process, forked from it, then has them, and its warm-up finds
them ready. Nothing here compiles a kernel: one not cached yet is left to the warm-up (the
user's process compiles it first). Best effort: whatever fails here is done again, and
reported, by the warm-up.
"""

from __future__ import annotations

import contextlib

import armature.control._loop  # noqa: F401 - the preload itself


def cycle_kernels() -> tuple:
    """The loop's own kernels that an arm's warm-up (``_arm.warm_kernels``) readies."""
    from armature.control import _gate_kernel, _rates_kernel

    return (
        _gate_kernel.check_command,
        _gate_kernel.check_reading,
        _rates_kernel.twist,
        _rates_kernel.jdot_correct,
        _rates_kernel.solve_min_norm,
        _rates_kernel.rates_first,
        _rates_kernel.rates_second,
        # the cycle's own (reading, log and shared-memory rows, pose check), a Cartesian
        # and a joint line's, a moving goal's
        _gate_kernel.take_reading,
        _gate_kernel.log_row,
        _gate_kernel.publish_row,
        _gate_kernel.is_pose,
        _rates_kernel.pose_of,
        _rates_kernel.unwrap_shift,
        _rates_kernel.fd_point,
        _rates_kernel.line_point,
        _rates_kernel.follow_pre,
        _rates_kernel.goal_coords,
        _rates_kernel.follow_post,
    )


def _load_cached() -> None:
    from armature.ik import _warmup
    from armature.kinematics._kernels._sig import cached, ready

    # no refresh of numba's CPU target (its lowering registries, 0.4 s or more): cached
    # kernels load without it (armature._jit_cache._light_loads), a compile does it itself
    # robot-independent parts only: a closed-form family's own kernel waits for an arm of
    # that family (loading all of them made the first start slower)
    parts = ["kinematics", "numeric", "cf-verify"]
    missing = set(_warmup.missing(parts))
    _warmup.compile_parts([p for p in parts if p not in missing])
    for k in cycle_kernels():
        if cached(k):
            ready(k)
    from armature.control import _stop_kernel

    # the gate's exact stop check: not in the warm-up's list (it compiles in a helper,
    # where not cached yet, and the gate checks on Python floats until it is)
    if _stop_kernel.cached():
        ready(_stop_kernel.stop_violation)


with contextlib.suppress(Exception):
    _load_cached()
