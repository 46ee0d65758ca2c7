"""Time-optimal path parameterisation by TOPP-RA (Pham & Pham 2018; toppra's algorithm).

A geometric path through the waypoints (a cubic spline ``q(s)`` over normalised chord length
``s ∈ [0, 1]``) is parameterised in time by TOPP-RA under joint velocity and acceleration
limits, in one compiled call (:mod:`._topp_kernel`, toppra's stage constraints with its
default interpolation discretisation, each stage's linear program solved exactly). The
answer is ``ṡ`` at grid points with ``s̈`` constant between them, so
``s(t)`` is piecewise quadratic and ``q(s(t))`` is piecewise polynomial of degree 6: it is
composed exactly here (the grid includes the spline knots, so each grid interval lies in
one spline piece). TOPP-RA enforces the limits at the grid points only; between them the
result can exceed a limit very slightly, so the whole motion is then slowed uniformly by the
smallest factor that makes it meet every limit at every instant.
"""

from __future__ import annotations

import logging

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import InputError, LimitError
from armature.trajectory._limits import all_peaks, check_states, check_trajectory, resolve_limits
from armature.trajectory._topp_kernel import topp_ra
from armature.trajectory._trajectory import Trajectory

__all__ = ["plan_path"]

FloatArray = NDArray[np.float64]
logger = logging.getLogger(__name__)


def _conv(a: FloatArray, b: FloatArray) -> FloatArray:
    """Batched polynomial product: (K, n) * (K, m) -> (K, n + m - 1), ascending powers."""
    out = np.zeros((a.shape[0], a.shape[1] + b.shape[1] - 1))
    for i in range(a.shape[1]):
        out[:, i : i + b.shape[1]] += a[:, i : i + 1] * b
    return out


def plan_path(
    robot,
    waypoints: ArrayLike,
    *,
    v_max: ArrayLike | None = None,
    a_max: ArrayLike | None = None,
    speed_scale: float = 1.0,
    gridpoints: int | None = None,
    soft_limits: bool = True,
) -> Trajectory:
    """Time-optimal motion along a spline through waypoints, from rest to rest.

    Args:
        robot: The :class:`~armature.Robot`.
        waypoints: Configurations [rad | m], shape (M, dof), M ≥ 2; consecutive points must
            differ.
        v_max: Velocity limits [/s], scalar or shape (dof,), replacing the robot's.
        a_max: Acceleration limits [/s²], scalar or shape (dof,), replacing the robot's.
        speed_scale: Global speed override (velocities × s, accelerations × s²).
        gridpoints: Number of TOPP-RA grid points (default ``max(300, 15 M)``); the spline
            knots are always added.
        soft_limits: Honour URDF ``safety_controller`` soft limits.

    Returns:
        The trajectory (``profile="toppra"``, piecewise degree 6).

    Raises:
        InputError: Bad shapes, repeated consecutive waypoints, non-positive limits.
        JointLimitError: A waypoint, or the spline between waypoints, leaves the position
            limits.
        LimitError: A moving joint has no velocity or acceleration limit, or TOPP-RA finds
            the path infeasible.
    """
    from scipy.interpolate import CubicSpline

    Q = np.asarray(waypoints, dtype=np.float64)
    dof = robot.dof
    names = robot.joint_names
    if Q.ndim != 2 or Q.shape[1] != dof or Q.shape[0] < 2:
        raise InputError("waypoints", f"expected shape (M >= 2, {dof}), got {Q.shape}")
    if not np.all(np.isfinite(Q)):
        raise InputError("waypoints", "non-finite entries")
    chord = np.linalg.norm(np.diff(Q, axis=0), axis=1)
    if np.any(chord == 0):
        k = int(np.flatnonzero(chord == 0)[0])
        raise InputError("waypoints", f"points {k} and {k + 1} are equal")
    lim, mim = resolve_limits(robot, v_max=v_max, a_max=a_max, speed_scale=speed_scale,
                              soft_limits=soft_limits)  # fmt: skip
    # one compiled pass over every waypoint (at rest: no boundary velocities to test)
    rest = np.zeros((2, dof))
    check_states(names, lim, Q, rest, rest, what=("waypoints[0]", f"waypoints[{len(Q) - 1}]"))
    moving = np.ptp(Q, axis=0) > 0
    for qn, arr in (("velocity", lim.velocity), ("acceleration", lim.acceleration)):
        for i in np.flatnonzero(moving & ~np.isfinite(arr)):
            raise LimitError(
                f"joint {names[i]!r} has no {qn} limit (inf); plan_path needs one",
                joint=names[i], quantity=qn, value=float(arr[i]),
            )  # fmt: skip
    # joints that do not move get a finite stand-in limit (the kernel needs finite bounds)
    vl = np.where(np.isfinite(lim.velocity), lim.velocity, 1.0)
    al = np.where(np.isfinite(lim.acceleration), lim.acceleration, 1.0)
    ss = np.concatenate([[0.0], np.cumsum(chord)]) / chord.sum()
    ss[-1] = 1.0  # the grid ends exactly at the last knot
    cs = CubicSpline(ss, Q, bc_type="clamped")
    n = gridpoints or max(300, 15 * len(Q))
    gp = np.unique(np.concatenate([np.linspace(0.0, 1.0, n), ss]))
    gp = gp[np.concatenate([[True], np.diff(gp) > 1e-12])]
    gp[-1] = 1.0
    ds = np.diff(gp)
    xs = np.empty(len(gp))
    rc = topp_ra(cs(gp, 1), cs(gp, 2), ds, vl, al, xs)
    if rc != 0 or not np.all(np.isfinite(xs)):
        raise LimitError("TOPP-RA found the path infeasible under the limits", quantity="path")
    sd = np.sqrt(np.maximum(xs, 0.0))
    dt = 2.0 * ds / (sd[:-1] + sd[1:])
    u = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * ds)
    # compose the spline with s(τ) = s_k + ṡ_k τ + u_k τ²/2 on each grid interval
    mid = 0.5 * (gp[:-1] + gp[1:])
    j = np.clip(np.searchsorted(cs.x, mid, side="right") - 1, 0, cs.c.shape[1] - 1)
    w = np.column_stack([gp[:-1] - cs.x[j], sd[:-1], 0.5 * u])  # (K, 3)
    pw = [np.ones((len(j), 1)), w]
    pw.append(_conv(w, w))
    pw.append(_conv(pw[2], w))
    coefs = np.zeros((len(j), 7, dof))
    for m in range(4):
        a_m = cs.c[3 - m, j, :]  # (K, dof): coefficient of (s - x_j)^m
        coefs[:, : pw[m].shape[1], :] += pw[m][:, :, None] * a_m[:, None, :]
    breaks = np.concatenate([[0.0], np.cumsum(dt)])
    traj = Trajectory(breaks, coefs, names, profile="toppra", limits=lim, robot=robot,
                      mimic=tuple((m.name, m.source, m.multiplier, m.offset)
                                  for m in robot.mimic_joints))  # fmt: skip
    # the compiled extremes of velocity and acceleration (one call) set the slow-down
    HI, LO = all_peaks(traj, 3)
    factor = 1.0
    for order, bound in ((1, lim.velocity), (2, lim.acceleration)):
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.nan_to_num(np.maximum(np.abs(HI[order]), np.abs(LO[order])) / bound)
        factor = max(factor, float(r.max()) ** (1.0 / order))
    if factor > 1.0:
        logger.debug("TOPP-RA grid-point limits exceeded between points; slowed by %.6g", factor)
        f = factor * (1 + 1e-12)
        traj = traj.scaled(f)
        # the same path slowed by f: its velocity extremes divide by f, its accelerations
        # by f² (exactly, but for the rounding of the scaled coefficients, ~1e-16 relative:
        # far inside the check's 1e-9), so they are not searched for again
        div = np.array([1.0, f, f * f])[:, None]
        HI, LO = HI / div, LO / div
    check_trajectory(traj, lim, mim, check_jerk=False, peaks=(HI, LO))
    return traj
