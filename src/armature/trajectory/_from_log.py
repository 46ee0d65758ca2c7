"""A trajectory through a controller's log: the commanded states, one quintic per cycle."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from armature._errors import InputError

if TYPE_CHECKING:
    from armature.trajectory._trajectory import Trajectory

__all__ = ["from_log"]


def from_log(log: Any, joint_names: tuple[str, ...] | None = None) -> Trajectory:
    """The trajectory through a log's commanded ``(q, q̇, q̈)`` (``Trajectory.from_log``).

    Each cycle is the quintic matching position, velocity and acceleration at both of its
    samples: sampled at the log's own times it gives the logged commands exactly, and
    between them it stays within what one cycle of the limits allows. Times start at 0 at
    the first row; a log at a constant period gets breaks exactly ``k · period`` (the
    period as ``1.0 / rate`` for a whole rate in Hz, as the controller's).

    Args:
        log: An :class:`armature.control.Log` (``arm.log()``), or any object with ``t``,
            ``q``, ``qd``, ``qdd`` arrays of shapes (N,), (N, dof).
        joint_names: Names of the joints (default the log's own, else ``q0``, ``q1``, ...).

    Raises:
        InputError: Fewer than two rows, mismatched shapes, non-increasing times.
    """
    from armature.trajectory._trajectory import trusted

    t = np.asarray(log.t, np.float64)
    q, qd, qdd = (np.asarray(getattr(log, k), np.float64) for k in ("q", "qd", "qdd"))
    if t.ndim != 1 or t.size < 2:
        raise InputError("log", "needs at least two rows")
    if q.ndim != 2 or q.shape != qd.shape or q.shape != qdd.shape or q.shape[0] != t.size:
        raise InputError("log", f"q, qd, qdd must be ({t.size}, dof), got {q.shape}")
    if not (np.isfinite(t).all() and np.isfinite(q).all() and np.isfinite(qd).all()):
        raise InputError("log", "non-finite values")
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise InputError("log", "times must increase (one arm's log, one segment of it)")
    step = float(np.median(dt))
    rate = round(1.0 / step)
    if rate > 0 and abs(1.0 / step - rate) < 1e-6 * rate:
        step = 1.0 / rate  # the controller's own period: 1.0 / rate
    if np.allclose(dt, step, rtol=0, atol=1e-9):
        breaks = np.arange(t.size, dtype=np.float64) * step
    else:
        breaks = t - t[0]
    h = np.diff(breaks)[:, None]
    q0, v0, a0 = q[:-1], qd[:-1], qdd[:-1]
    q1, v1, a1 = q[1:], qd[1:], qdd[1:]
    # quintic Hermite: c0..c2 from the start state, c3..c5 from the end state
    dq = q1 - q0 - v0 * h - 0.5 * a0 * h * h
    dv = v1 - v0 - a0 * h
    da = a1 - a0
    c3 = (10 * dq - 4 * dv * h + 0.5 * da * h * h) / h**3
    c4 = (-15 * dq + 7 * dv * h - da * h * h) / h**4
    c5 = (6 * dq - 3 * dv * h + 0.5 * da * h * h) / h**5
    coefs = np.ascontiguousarray(np.stack([q0, v0, 0.5 * a0, c3, c4, c5], axis=1))
    dof = q.shape[1]
    if joint_names is None:
        joint_names = tuple(getattr(log, "joint_names", ()) or ())
    names = tuple(joint_names) if joint_names else tuple(f"q{i}" for i in range(dof))
    if len(names) != dof:
        raise InputError("joint_names", f"expected {dof} names, got {len(names)}")
    return trusted(np.ascontiguousarray(breaks), coefs, names, profile="log")
