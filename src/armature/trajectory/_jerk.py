"""Jerk-limited motions with ruckig (community edition, https://ruckig.com, MIT licence).

ruckig computes the time-optimal, time- (or phase-) synchronised seven-segment profile from
any start state ``(q, q̇, q̈)`` to any target state under velocity, acceleration and jerk
limits. Its profiles are piecewise cubic: each joint's segment durations, jerks and boundary
states are read out of ``Trajectory.profiles`` and become the coefficients of a
:class:`~armature.trajectory.Trajectory` exactly, so sampling never calls back into ruckig.

Intermediate waypoints are a feature of ruckig's paid edition; here a via-point motion is a
chain of open-edition segments whose via-point velocities are chosen (see
:mod:`armature.trajectory._via`), so the robot passes through every via point without
stopping.
"""

from __future__ import annotations

import math
import threading

import numpy as np
import ruckig
from numpy.typing import NDArray

from armature._errors import InputError
from armature.trajectory._kernels import RUCKIG_ROW, merge_ruckig
from armature.trajectory._ruckig_safe import calculate_safe

__all__ = ["ruckig_pieces", "ruckig_plan"]

FloatArray = NDArray[np.float64]


_MODES = {
    "time": ruckig.Synchronization.Time,
    "phase": ruckig.Synchronization.Phase,
    "none": ruckig.Synchronization.No,
}


def ruckig_plan(
    q0: FloatArray,
    q1: FloatArray,
    v0: FloatArray,
    v1: FloatArray,
    a0: FloatArray,
    a1: FloatArray,
    v_max: FloatArray,
    a_max: FloatArray,
    j_max: FloatArray,
    *,
    lower: FloatArray | None = None,
    upper: FloatArray | None = None,
    sync: str = "time",
    min_duration: float | None = None,
    names: tuple[str, ...] = (),
    at_rest: bool = False,
) -> ruckig.Trajectory:
    """Run ruckig's offline calculation for one segment.

    Args:
        q0: Start positions, shape (dof,).
        q1: Target positions, shape (dof,).
        v0: Start velocities, shape (dof,).
        v1: Target velocities, shape (dof,).
        a0: Start accelerations, shape (dof,).
        a1: Target accelerations, shape (dof,).
        v_max: Velocity limits, shape (dof,), finite.
        a_max: Acceleration limits, shape (dof,) (``inf`` allowed: velocity-limited).
        j_max: Jerk limits, shape (dof,) (``inf`` allowed: acceleration-limited).
        lower: Position lower limits, shape (dof,), or ``None``.
        upper: Position upper limits, shape (dof,), or ``None``.
        sync: ``"time"`` (all finish together), ``"phase"`` (straight line when possible) or
            ``"none"`` (each joint on its own; the trajectory lasts as long as the slowest).
        min_duration: Smallest allowed duration [s], or ``None``.
        names: Joint names for messages.
        at_rest: The caller knows ``v0, v1, a0, a1`` are all zero (saves testing them).

    Returns:
        The ruckig trajectory.

    Raises:
        LimitError: ruckig found no trajectory within the limits (e.g. the position limits),
            also after :func:`~armature.trajectory._ruckig_safe.calculate_safe` moved the
            input off ruckig's numerical boundary cases; never a raw ``RuckigError``.
        InputError: ``sync`` is unknown.
    """
    dof = q0.size
    if sync not in _MODES:
        raise InputError("sync", f"unknown {sync!r}; valid: {', '.join(map(repr, _MODES))}")
    bounded = (
        lower is not None
        and upper is not None
        and all(map(math.isfinite, lower.tolist()))
        and all(map(math.isfinite, upper.tolist()))
    )
    if sync == "time" and min_duration is None:
        slot = _slot(dof, bounded)
        inp = slot.inp
        slot.assign(inp, q0, q1, v0, v1, a0, a1, v_max, a_max, j_max,
                    lower if bounded else None, upper if bounded else None, at_rest)  # fmt: skip
        calc = slot.calc
    else:  # the rarer settings ruckig cannot unset on a reused input: a fresh one
        inp = ruckig.InputParameter(dof)
        _Slot.assign_fresh(inp, q0, q1, v0, v1, a0, a1, v_max, a_max, j_max,
                           lower if bounded else None, upper if bounded else None)  # fmt: skip
        if sync != "time":
            inp.synchronization = _MODES[sync]
        if min_duration is not None:
            inp.minimum_duration = float(min_duration)
        calc = _slot(dof, bounded).calc
    traj = ruckig.Trajectory(dof)
    calculate_safe(calc, inp, traj, names=names)
    return traj


class _Slot:
    """A reusable ruckig calculator and input for one dof (offline calculation is stateless).

    Building ``Ruckig(dof)`` and ``InputParameter(dof)`` costs as much as a calculation,
    and every setter converts a list; the slot keeps both and sets only what changed since
    its last use. The boundary velocities and accelerations it last set to non-zero are
    reset to zero when the next call has none.
    """

    __slots__ = ("calc", "inp", "last", "dirty")

    def __init__(self, dof: int) -> None:
        self.calc = ruckig.Ruckig(dof)
        self.inp = ruckig.InputParameter(dof)
        self.last: list[list[float] | None] = [None] * 5  # v, a, j, lower, upper
        self.dirty = [False] * 4  # v0, a0, v1, a1 set non-zero

    def assign(self, inp, q0, q1, v0, v1, a0, a1, v_max, a_max, j_max, lower, upper,
               at_rest) -> None:  # fmt: skip
        inp.current_position = q0.tolist()
        inp.target_position = q1.tolist()
        dirty = self.dirty
        for k, (x, name) in enumerate(
            ((v0, "current_velocity"), (a0, "current_acceleration"),
             (v1, "target_velocity"), (a1, "target_acceleration"))
        ):  # fmt: skip
            if not at_rest and x.any():
                setattr(inp, name, x.tolist())
                dirty[k] = True
            elif dirty[k]:
                setattr(inp, name, _zeros(x.size))
                dirty[k] = False
        last = self.last
        vals = (v_max, a_max, j_max, lower, upper)
        for k, name in enumerate(_LIMIT_FIELDS):
            arr = vals[k]
            if arr is None:  # only position limits; the slot is keyed by boundedness
                continue
            lst = arr.tolist()
            if lst != last[k]:
                setattr(inp, name, lst)
                last[k] = lst

    @staticmethod
    def assign_fresh(inp, q0, q1, v0, v1, a0, a1, v_max, a_max, j_max, lower, upper) -> None:
        inp.current_position = q0.tolist()
        inp.target_position = q1.tolist()
        # the other boundary states default to zero
        if v0.any():
            inp.current_velocity = v0.tolist()
        if a0.any():
            inp.current_acceleration = a0.tolist()
        if v1.any():
            inp.target_velocity = v1.tolist()
        if a1.any():
            inp.target_acceleration = a1.tolist()
        inp.max_velocity = v_max.tolist()
        inp.max_acceleration = a_max.tolist()
        inp.max_jerk = j_max.tolist()
        if lower is not None and upper is not None:
            inp.min_position = lower.tolist()
            inp.max_position = upper.tolist()


_LIMIT_FIELDS = ("max_velocity", "max_acceleration", "max_jerk", "min_position", "max_position")
_LOCAL = threading.local()


def _zeros(n: int) -> list[float]:
    return [0.0] * n


def _slot(dof: int, bounded: bool) -> _Slot:
    # per thread: two threads planning at once never share a calculator's input
    cache = getattr(_LOCAL, "slots", None)
    if cache is None:
        cache = _LOCAL.slots = {}
    slot = cache.get((dof, bounded))
    if slot is None:
        slot = cache[(dof, bounded)] = _Slot(dof)
    return slot  # type: ignore[no-any-return]


def ruckig_pieces(
    traj: ruckig.Trajectory,
    target: tuple[FloatArray, FloatArray, FloatArray] | None = None,
    *,
    from_rest: bool = False,
) -> tuple[FloatArray, FloatArray]:
    """The piecewise-cubic profile of a ruckig trajectory, all joints on common breaks.

    Each joint's profile (an optional two-segment brake, seven segments, then rest at its
    target until the trajectory's end) is read out of ``Trajectory.profiles`` as durations
    and boundary states ``q, q̇, q̈, j`` exactly as ruckig stores them, and merged onto the
    union of all joints' breakpoints by :func:`armature.trajectory._kernels.merge_ruckig`
    (breakpoints closer than 1e-13 of the duration are one). A rest-to-rest plan under
    finite limits does not come here (``_kernels.jerk_rest_plan`` plans it in closed form).

    Args:
        traj: A calculated ruckig trajectory (one section).
        target: The target ``(q, q̇, q̈)`` given to ruckig (each profile's ``pf, vf, af``),
            to save reading them back; ``None`` reads them.
        from_rest: The start velocities and accelerations were zero: no brake segments
            (ruckig brakes only a start state beyond the velocity/acceleration limits).

    Returns:
        ``(breaks, coefs)``: shapes (K + 1,) from 0 to the duration and (K, 4, dof) with
        ``q, q̇, q̈/2, j/6`` at the start of each piece.
    """
    T = traj.duration
    profs = traj.profiles[0]
    dof = len(profs)
    flat: list[float] = []
    tq: list[float] | None = None
    tv: list[float] = []
    ta: list[float] = []
    if target is not None:
        tq, tv, ta = (x.tolist() for x in target)
    for i, prof in enumerate(profs):
        if from_rest:
            flat += _NO_BRAKE
        else:
            br = prof.brake
            if br.duration > 0:
                flat += br.t
                flat += br.p
                flat += br.v
                flat += br.a
                flat += br.j
            else:
                flat += _NO_BRAKE
        flat += prof.t
        flat += prof.p[:7]
        flat += prof.v[:7]
        flat += prof.a[:7]
        flat += prof.j
        if tq is None:
            flat += (prof.pf, prof.vf, prof.af)
        else:
            flat += (tq[i], tv[i], ta[i])
    out_b = np.empty(10 * dof + 1)
    out_c = np.empty((10 * dof, 4, dof))
    prof_arr = np.fromiter(flat, np.float64, len(flat)).reshape(dof, RUCKIG_ROW)
    K = merge_ruckig(T, prof_arr, 1e-13 * T, out_b, out_c)
    return out_b[: K + 1], out_c[:K]


_NO_BRAKE = [0.0] * 10
