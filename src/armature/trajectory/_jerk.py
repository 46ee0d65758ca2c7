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

import numpy as np
import ruckig
from numpy.typing import NDArray

from armature._errors import InputError, LimitError
from armature.trajectory._kernels import RUCKIG_ROW, merge_ruckig

__all__ = ["ruckig_pieces", "ruckig_plan"]

FloatArray = NDArray[np.float64]


_MODES = {
    "time": ruckig.Synchronization.Time,
    "phase": ruckig.Synchronization.Phase,
    "none": ruckig.Synchronization.No,
}
_CALCULATORS: dict[int, ruckig.Ruckig] = {}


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

    Returns:
        The ruckig trajectory.

    Raises:
        LimitError: ruckig found no trajectory within the limits (e.g. the position limits).
        InputError: ``sync`` is unknown.
    """
    dof = q0.size
    if sync not in _MODES:
        raise InputError("sync", f"unknown {sync!r}; valid: {', '.join(map(repr, _MODES))}")
    inp = ruckig.InputParameter(dof)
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
    if (
        lower is not None
        and upper is not None
        and np.isfinite(lower).all()
        and np.isfinite(upper).all()
    ):
        inp.min_position = lower.tolist()
        inp.max_position = upper.tolist()
    if sync != "time":
        inp.synchronization = _MODES[sync]
    if min_duration is not None:
        inp.minimum_duration = float(min_duration)
    traj = ruckig.Trajectory(dof)
    calc = _CALCULATORS.get(dof)
    if calc is None:  # offline calculation keeps no state between calls: reuse one per dof
        calc = _CALCULATORS[dof] = ruckig.Ruckig(dof)
    try:
        res = calc.calculate(inp, traj)
    except RuntimeError as exc:  # ruckig's own input validation
        raise _ruckig_error(str(exc), names) from None
    if res not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise _ruckig_error(str(res), names)
    return traj


def _ruckig_error(text: str, names: tuple[str, ...]) -> LimitError:
    joint = None
    for i, n in enumerate(names):
        if f"DoF {i}" in text or f"dof {i}" in text.lower():
            joint = n
            break
    quantity = None
    for q in ("position", "velocity", "acceleration", "jerk"):
        if q in text.lower():
            quantity = q
            break
    if "Positional" in text:
        quantity = "position"
    return LimitError(
        f"no jerk-limited trajectory within the limits (ruckig: {text.strip()})",
        joint=joint,
        quantity=quantity,
    )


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
    (breakpoints closer than 1e-13 of the duration are one).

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
