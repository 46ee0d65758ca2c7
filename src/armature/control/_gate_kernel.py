"""The per-cycle checks of the safety gate and of the measured state, compiled.

Run every cycle for every arm, on the arm's own float64 arrays (no allocation): in Python
the per-joint comparisons cost ~15 µs a cycle each for the command and for the reading,
compiled ~1 µs. Each returns a code (0: passed) and writes the joint, the value and the
bound at fault into ``out``; ``_safety`` and ``_arm`` turn them into messages.

Command codes: 1 not finite, 2 position, 3 velocity, 4 acceleration, 5 position step,
6 velocity step, 7 jerk; 8: passed, but a stop from it may reach a position or velocity
limit — the exact closed-form check (``_stopping``) must decide. Reading codes: 1 not
finite, 2 a jump the velocity limit cannot make, 3 a following error above its bound.
"""

# numba's decorators are untyped for mypy; the kernels are typed by their signatures
# mypy: ignore-errors

from __future__ import annotations

import math

from armature import _jit_cache

_jit_cache.refresh()  # before the kernels below load from numba's cache

from numba import float64, int64, types, void  # noqa: E402

from armature._checks import LAST_ROW_TOL, ORTHONORMAL_TOL  # noqa: E402
from armature.kinematics._kernels._sig import lazy  # noqa: E402

__all__ = ["check_command", "check_reading", "is_pose", "log_row", "publish_row", "take_reading"]

_A = types.Array(float64, 1, "C")
# compiled (or loaded from numba's cache) on first use, not at import: ``warm_kernels``
# readies them before an arm's first cycle, and the cycle calls their entry points.
# numba's default (Python) error model, as these kernels were always built with
_opts = {"nogil": True, "error_model": "python"}

REL = 1e-9  # relative slack of a bound: rounding of a profile evaluated in float64
STEP_REL = 1e-6  # the step checks compare differences of nearly equal numbers


@lazy(int64(_A, _A, _A, _A, _A, _A, _A, _A, _A, _A, _A, float64, _A), **_opts)
def check_command(q, qd, qdd, q0, qd0, qdd0, lo, hi, v, a, j, dt, out):  # noqa: PLR0913
    """The command ``(q, qd, qdd)`` after ``(q0, qd0, qdd0)`` against the limits (a code)."""
    n = q.shape[0]
    moving = False
    fast = False
    t_rest = 0.0
    for i in range(n):
        x, xv, xa = q[i], qd[i], qdd[i]
        out[0] = i
        if not (math.isfinite(x) and math.isfinite(xv) and math.isfinite(xa)):
            out[1] = math.nan
            out[2] = math.nan
            return 1
        span = 1.0 + abs(x)
        if x < lo[i] - REL * span or x > hi[i] + REL * span:
            out[1] = x
            out[2] = lo[i] if x < lo[i] else hi[i]
            return 2
        vm, am, jm = v[i], a[i], j[i]
        if abs(xv) > vm * (1 + REL) + 1e-12:
            out[1], out[2] = xv, vm
            return 3
        if abs(xa) > am * (1 + REL) + 1e-12:
            out[1], out[2] = xa, am
            return 4
        if abs(x - q0[i]) > vm * dt * (1 + STEP_REL) + 1e-12 * span:
            out[1], out[2] = (x - q0[i]) / dt, vm
            return 5
        if abs(xv - qd0[i]) > am * dt * (1 + STEP_REL) + 1e-9:
            out[1], out[2] = (xv - qd0[i]) / dt, am
            return 6
        if abs(xa - qdd0[i]) > jm * dt * (1 + STEP_REL) + 1e-6:
            out[1], out[2] = (xa - qdd0[i]) / dt, jm
            return 7
        if xv != 0.0 or xa != 0.0:
            # the peak speed (after the acceleration is ramped out) and a bound on the
            # time to rest from it
            vp = max(abs(xv), abs(xv + xa * abs(xa) / (2.0 * jm)))
            moving = True
            fast = fast or vp > vm
            t_rest = max(t_rest, abs(xa) / jm + vp / am + am / jm)
    if not moving:
        return 0
    if fast:
        return 8
    # a stop moves each joint at most its velocity limit for t_rest (both kinds of stop
    # respect it): only a state that may reach a limit needs the exact plan
    for i in range(n):
        reach = v[i] * t_rest * (1.0 + 1e-6) + 1e-9
        if q[i] + reach > hi[i] or q[i] - reach < lo[i]:
            return 8
    return 0


@lazy(int64(_A, _A, _A, _A, _A, float64, _A, _A), **_opts)
def check_reading(q, qd, prev, cmd, vel, period, following, out):
    """A driver's reading against the last one and the command (a code)."""
    n = q.shape[0]
    for i in range(n):
        if not (math.isfinite(q[i]) and math.isfinite(qd[i])):
            out[0], out[1], out[2] = i, q[i], qd[i]
            return 1
    for i in range(n):
        bound = 4.0 * vel[i] * period + 1e-6
        step = abs(q[i] - prev[i])
        if step > bound:
            out[0], out[1], out[2] = i, step, bound
            return 2
    for i in range(n):
        err = abs(q[i] - cmd[i])
        if err > following[i]:
            out[0], out[1], out[2] = i, err, following[i]
            return 3
    return 0


@lazy(int64(_A, _A, _A, _A, _A, float64, _A, _A, _A, _A), **_opts)
def take_reading(q, qd, prev, cmd, vel, period, following, out, q_meas, qd_meas):
    """:func:`check_reading`, and where it passes (0) the reading taken.

    ``prev`` and ``q_meas`` set to ``q``, ``qd_meas`` to ``qd``: the arm's three copies,
    in the same call.
    """
    code = check_reading(q, qd, prev, cmd, vel, period, following, out)
    if code == 0:
        for i in range(q.shape[0]):
            prev[i] = q[i]
            q_meas[i] = q[i]
            qd_meas[i] = qd[i]
    return code


@lazy(void(types.Array(float64, 2, "C"), int64, float64, _A, _A, float64), **_opts)
def log_row(ring, i, t, cmd, q_meas, state):
    """Row ``i`` of an arm's log ring: ``[t, q, qd, qdd (cmd), q_measured, state]``."""
    r = ring[i]
    r[0] = t
    n = cmd.shape[0]
    for k in range(n):
        r[1 + k] = cmd[k]
    m = q_meas.shape[0]
    for k in range(m):
        r[1 + n + k] = q_meas[k]
    r[1 + n + m] = state


@lazy(void(_A, _A, _A, _A, int64, int64, int64), **_opts)
def publish_row(row, q_meas, qd_meas, q, at_q, at_qd, at_qcmd):
    """An arm's shared-memory row: measured q and qd, commanded q at their columns."""
    for i in range(q.shape[0]):
        row[at_q + i] = q_meas[i]
        row[at_qd + i] = qd_meas[i]
        row[at_qcmd + i] = q[i]


@lazy(int64(types.Array(float64, 2, "C")), **_opts)
def is_pose(A):
    """1 when the (4, 4) ``A`` passes the pose rule of ``armature._checks`` (its ``_is_pose``).

    The same operations in the same order (Python's ``max`` kept: a later NaN is passed
    over as there, and the finiteness term rejects it), so the verdict is the same; a 0
    sends the caller to ``pose_problem`` for the reason.
    """
    a, b, c, x = A[0, 0], A[0, 1], A[0, 2], A[0, 3]
    d, e, f, y = A[1, 0], A[1, 1], A[1, 2], A[1, 3]
    g, h, i, z = A[2, 0], A[2, 1], A[2, 2], A[2, 3]
    l0, l1, l2, l3 = A[3, 0], A[3, 1], A[3, 2], A[3, 3]
    err = abs(a * a + d * d + g * g - 1.0)
    for v in (
        abs(b * b + e * e + h * h - 1.0),
        abs(c * c + f * f + i * i - 1.0),
        abs(a * b + d * e + g * h),
        abs(a * c + d * f + g * i),
        abs(b * c + e * f + h * i),
    ):
        if v > err:
            err = v
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    fin = 0.0 * (a + b + c + d + e + f + g + h + i + x + y + z + l0 + l1 + l2 + l3)
    dev = abs(l0)
    for v in (abs(l1), abs(l2), abs(l3 - 1.0)):
        if v > dev:
            dev = v
    dev = dev + fin
    return 1 if (err <= ORTHONORMAL_TOL and dev <= LAST_ROW_TOL and det > 0.0) else 0


def kernels() -> tuple:
    """``(check_command, check_reading)``: their compiled entry points, ready.

    Compiled here, or loaded from numba's cache, on the first call (``warm_kernels``
    makes that call before an arm's first cycle); the entry points skip the dispatcher's
    type dispatch each cycle.
    """
    from armature.kinematics._kernels._sig import entry

    return entry(check_command), entry(check_reading)


def cycle() -> tuple:
    """``(take_reading, log_row, publish_row, is_pose)``: the per-cycle kernels, ready."""
    from armature.kinematics._kernels._sig import entry

    return entry(take_reading), entry(log_row), entry(publish_row), entry(is_pose)
