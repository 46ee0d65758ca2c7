"""Via points: choosing the velocities to pass through them, and blended LSPB.

* :func:`via_velocities` — the velocity heuristic of Craig (*Introduction to Robotics*,
  §7.3): at a via point a joint keeps moving when the segments before and after go the same
  way, at the smaller of the two average speeds (so it neither overshoots nor has to brake
  hard), and stops where its direction reverses.
* :func:`lspb_via` — Craig's linear segments with parabolic blends through a sequence of
  points: every joint blends at its acceleration limit around each via point, so the path
  passes *near* via points (within the blend) and never stops.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from armature._errors import LimitError

__all__ = ["lspb_via", "lspb_via_tolerance", "via_velocities"]

FloatArray = NDArray[np.float64]


def via_velocities(Q: FloatArray, seg_times: FloatArray, v_max: FloatArray) -> FloatArray:
    """Velocities at each point of a via-point sequence (zero at the ends).

    Args:
        Q: Points, shape (M, dof).
        seg_times: Estimated segment durations [s], shape (M - 1,), > 0.
        v_max: Velocity limits, shape (dof,).

    Returns:
        Velocities, shape (M, dof).
    """
    slopes = np.diff(Q, axis=0) / seg_times[:, None]  # (M-1, dof)
    V = np.zeros_like(Q)
    a, b = slopes[:-1], slopes[1:]
    same = np.sign(a) * np.sign(b) > 0
    mag = np.minimum(np.abs(a), np.abs(b))
    V[1:-1] = np.where(same, np.sign(a) * np.minimum(mag, v_max), 0.0)
    return V


def lspb_via_tolerance(v_max: FloatArray, a_max: FloatArray) -> FloatArray:
    """How far :func:`lspb_via` may pass from a via point, per joint [rad | m].

    ``Δv²/(8a)`` with ``|Δv| ≤ 2 v_max`` (module docstring); 0 where a limit is infinite
    (no bound is promised there: the check then asks for the point itself).

    Args:
        v_max: Velocity limits, shape (dof,).
        a_max: Acceleration limits, shape (dof,).

    Returns:
        Distances, shape (dof,).
    """
    with np.errstate(invalid="ignore"):
        d = np.asarray(v_max, np.float64) ** 2 / (2.0 * np.asarray(a_max, np.float64))
    return np.where(np.isfinite(d), d, 0.0)


def lspb_via(
    Q: FloatArray, v_max: FloatArray, a_max: FloatArray, names: tuple[str, ...]
) -> tuple[FloatArray, FloatArray]:
    """Linear segments with parabolic blends through via points (Craig §7.3).

    Segment durations ``td`` start at the slowest joint's cruise time and grow by 2 % until
    every joint's blends fit (blend durations non-negative, non-overlapping) at its
    acceleration limit and every linear velocity is within its limit.

    Args:
        Q: Points, shape (M, dof), M ≥ 2.
        v_max: Velocity limits, shape (dof,), finite, > 0.
        a_max: Acceleration limits, shape (dof,), finite, > 0.
        names: Joint names.

    Returns:
        ``(breaks, coefs)`` as for :class:`~armature.trajectory.Trajectory` (quadratic).

    Raises:
        LimitError: No timing found (never expected for finite positive limits).
    """
    M, dof = Q.shape
    dQ = np.diff(Q, axis=0)
    td = np.max(np.abs(dQ) / v_max, axis=1)
    td = np.maximum(td, 1e-6)
    # per joint, the minimal durations where a single segment's blends fit
    td = np.maximum(td, np.max(2.0 * np.sqrt(np.abs(dQ) / a_max), axis=1))
    for _ in range(2000):
        sol = _craig(Q, td, a_max)
        if sol is not None:
            tb, vlin, acc, tlin = sol
            if np.all(np.abs(vlin) <= v_max * (1 + 1e-12)):
                break
        td = td * 1.02
    else:
        raise LimitError("no LSPB timing found for the via points", joint=names[0])
    # assemble per joint: blend_0, lin_01, blend_1, lin_12, ..., blend_{M-1}
    per_joint = []
    for i in range(dof):
        t = 0.0
        q = Q[0, i]
        v = 0.0
        br, cf = [0.0], []
        for k in range(M):
            if tb[k, i] > 0:
                cf.append([q, v, 0.5 * acc[k, i]])
                q = q + v * tb[k, i] + 0.5 * acc[k, i] * tb[k, i] ** 2
                v = v + acc[k, i] * tb[k, i]
                t += tb[k, i]
                br.append(t)
            if k < M - 1 and tlin[k, i] > 0:
                v = vlin[k, i]
                cf.append([q, v, 0.0])
                q = q + v * tlin[k, i]
                t += tlin[k, i]
                br.append(t)
        per_joint.append((np.array(br), np.array(cf)))
    from armature.trajectory._trajectory import merge_joints

    return merge_joints(per_joint)


def _craig(Q: FloatArray, td: FloatArray, a_max: FloatArray):
    """Craig's blend times for given segment durations, or None where they do not fit."""
    M, dof = Q.shape
    n = M - 1
    tb = np.zeros((M, dof))
    acc = np.zeros((M, dof))
    vlin = np.zeros((n, dof))
    d = np.diff(Q, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        if n == 1:
            a = np.sign(d[0]) * a_max
            disc = td[0] ** 2 - 4.0 * np.abs(d[0]) / a_max
            if np.any(disc < 0):
                return None
            t1 = np.where(d[0] == 0, 0.0, 0.5 * (td[0] - np.sqrt(disc)))
            tb[0] = tb[1] = t1
            acc[0], acc[1] = a, -a
            vlin[0] = np.where(d[0] == 0, 0.0, a * t1)
            tlin = np.maximum(td[0] - 2 * t1, 0.0)[None, :]
            # total time: td; blends at the ends are inside it
            return tb, vlin, acc, tlin
        # first segment
        a0 = np.sign(d[0]) * a_max
        disc = td[0] ** 2 - 2.0 * np.abs(d[0]) / a_max
        if np.any(disc < 0):
            return None
        t1 = np.where(d[0] == 0, 0.0, td[0] - np.sqrt(disc))
        vlin[0] = np.where(d[0] == 0, 0.0, d[0] / (td[0] - 0.5 * t1))
        tb[0], acc[0] = t1, a0
        # last segment
        an = np.sign(-d[-1]) * a_max
        disc = td[-1] ** 2 - 2.0 * np.abs(d[-1]) / a_max
        if np.any(disc < 0):
            return None
        tn = np.where(d[-1] == 0, 0.0, td[-1] - np.sqrt(disc))
        vlin[-1] = np.where(d[-1] == 0, 0.0, d[-1] / (td[-1] - 0.5 * tn))
        tb[-1], acc[-1] = tn, an
        for k in range(1, n - 1):
            vlin[k] = d[k] / td[k]
        for k in range(1, n):
            dv = vlin[k] - vlin[k - 1]
            acc[k] = np.sign(dv) * a_max
            tb[k] = np.abs(dv) / a_max
        tlin = np.zeros((n, dof))
        for k in range(n):
            first = tb[k] if k == 0 else 0.5 * tb[k]
            last = tb[k + 1] if k == n - 1 else 0.5 * tb[k + 1]
            tlin[k] = td[k] - first - last
            if k == 0:
                tlin[k] = td[k] - tb[0] - 0.5 * tb[1] if n > 1 else tlin[k]
            if k == n - 1:
                tlin[k] = td[k] - tb[-1] - 0.5 * tb[-2]
        if np.any(tlin < -1e-12):
            return None
        tlin = np.maximum(tlin, 0.0)
    return tb, vlin, acc, tlin
