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

__all__ = ["ruckig_pieces", "ruckig_plan"]

FloatArray = NDArray[np.float64]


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
    inp = ruckig.InputParameter(dof)
    inp.current_position = q0.tolist()
    inp.current_velocity = v0.tolist()
    inp.current_acceleration = a0.tolist()
    inp.target_position = q1.tolist()
    inp.target_velocity = v1.tolist()
    inp.target_acceleration = a1.tolist()
    inp.max_velocity = v_max.tolist()
    inp.max_acceleration = a_max.tolist()
    inp.max_jerk = j_max.tolist()
    if lower is not None and upper is not None and np.all(np.isfinite(lower) & np.isfinite(upper)):
        inp.min_position = lower.tolist()
        inp.max_position = upper.tolist()
    modes = {
        "time": ruckig.Synchronization.Time,
        "phase": ruckig.Synchronization.Phase,
        "none": ruckig.Synchronization.No,
    }
    if sync not in modes:
        raise InputError("sync", f"unknown {sync!r}; valid: {', '.join(map(repr, modes))}")
    inp.synchronization = modes[sync]
    if min_duration is not None:
        inp.minimum_duration = float(min_duration)
    traj = ruckig.Trajectory(dof)
    try:
        res = ruckig.Ruckig(dof).calculate(inp, traj)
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


def ruckig_pieces(traj: ruckig.Trajectory) -> list[tuple[FloatArray, FloatArray]]:
    """Each joint's piecewise-cubic profile from a ruckig trajectory.

    Args:
        traj: A calculated ruckig trajectory (one section).

    Returns:
        Per joint ``(breaks, coefs)``: breaks shape (P + 1,) from 0 to the duration, coefs
        shape (P, 4) with ``q, q̇, q̈/2, j/6`` at the start of each piece.
    """
    T = traj.duration
    out = []
    for prof in traj.profiles[0]:
        rows: list[list[float]] = []
        durs: list[float] = []
        br = prof.brake
        for k in range(2):
            if br.duration > 0 and br.t[k] > 0:
                durs.append(br.t[k])
                rows.append([br.p[k], br.v[k], 0.5 * br.a[k], br.j[k] / 6.0])
        for k in range(7):
            if prof.t[k] > 0:
                durs.append(prof.t[k])
                rows.append([prof.p[k], prof.v[k], 0.5 * prof.a[k], prof.j[k] / 6.0])
        used = float(np.sum(durs))
        if T - used > 1e-12 or not rows:
            # the joint rests at its target for the remaining time
            durs.append(max(T - used, 1e-300) if rows else T)
            rows.append([prof.pf, prof.vf, 0.5 * prof.af, 0.0] if rows else
                        [prof.p[0], prof.v[0], 0.5 * prof.a[0], 0.0])  # fmt: skip
        b = np.concatenate([[0.0], np.cumsum(durs)])
        b[-1] = T
        out.append((b, np.array(rows)))
    return out
