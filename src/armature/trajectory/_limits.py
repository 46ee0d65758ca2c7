"""Joint limits for planning, and the check every trajectory passes before it is returned.

Limits come from the robot (URDF ``<limit>``, robot config), may be overridden per call, are
scaled by a global ``speed_scale`` ``s`` (velocity × s, acceleration × s², jerk × s³: the
same motion slowed uniformly by 1/s), and are tightened by:

* **mimic joints** — a mimic ``q_m = m·q_s + o`` bounds its source: ``|m|·|q̇_s| ≤ v_m``,
  ``|m|·|q̈_s| ≤ a_m`` and ``q_s`` within ``([lo_m, hi_m] - o) / m``;
* **soft limits** — the URDF ``<safety_controller>`` (wiki.ros.org/pr2_controller_manager/
  safety_limits): the position must stay within ``[soft_lower_limit, soft_upper_limit]`` and
  the velocity within the band ``-k_position·(q - soft_lower) ≤ q̇ ≤ -k_position·(q -
  soft_upper)`` (capped by the velocity limit). ``k_velocity`` bounds effort from velocity
  error, which a kinematic plan cannot affect; it is not used.

Checks are exact for piecewise polynomials up to a relative tolerance (default 1e-9): each
piece is evaluated on a grid and the largest values are refined by Newton steps on the next
derivative, so a peak that touches a limit by construction is found to ~1e-15.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import InputError, JointLimitError, LimitError
from armature.trajectory._kernels import (
    boundary_violation,
    cubic_peaks,
    limit_violation,
    poly_peaks,
    state_violation,
)
from armature.trajectory._trajectory import Limits, Trajectory

__all__ = [
    "MimicLimits",
    "all_finite",
    "all_peaks",
    "check_boundary",
    "check_states",
    "check_trajectory",
    "has_soft_limits",
    "peaks",
    "resolve_limits",
]

FloatArray = NDArray[np.float64]
UNITS = {0: "rad", 1: "rad/s", 2: "rad/s²", 3: "rad/s³"}
QUANTITY = {0: "position", 1: "velocity", 2: "acceleration", 3: "jerk"}
#: Default relative tolerance of :func:`check_trajectory`'s boundary states.
STATE_RTOL = 1e-8


@dataclass(frozen=True, slots=True)
class MimicLimits:
    """The mimic joints' own limits, checked through their source joint."""

    names: tuple[str, ...]
    source: NDArray[np.int64]
    multiplier: FloatArray
    offset: FloatArray
    lower: FloatArray
    upper: FloatArray
    velocity: FloatArray
    acceleration: FloatArray


def _per_joint(value: ArrayLike, name: str, joints: tuple[str, ...]) -> FloatArray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(len(joints), float(arr))
    if arr.shape != (len(joints),):
        raise InputError(name, f"expected a scalar or shape ({len(joints)},), got {arr.shape}")
    if not all(x > 0 for x in arr.tolist()):  # nan compares False
        for i, x in enumerate(arr):
            if not (x > 0):
                raise InputError(name, f"joint {joints[i]!r}: {name} = {x!r} must be > 0")
    return arr


def _frozen(a: ArrayLike, dtype: type = np.float64) -> NDArray:
    arr: NDArray = np.array(a, dtype=dtype)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, slots=True)
class _RobotLimits:
    """What :func:`resolve_limits` needs of a robot, computed once per robot."""

    names: tuple[str, ...]
    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray
    lower: FloatArray  # hard limits
    upper: FloatArray
    soft_lower: FloatArray  # hard limits tightened by the safety_controller soft limits
    soft_upper: FloatArray
    soft_k: FloatArray
    no_k: FloatArray
    mimic: MimicLimits  # at speed scale 1
    # resolve_limits results by override values (bounded; see resolve_limits)
    resolved: dict = field(default_factory=dict, compare=False, repr=False)


def _robot_limits(robot) -> _RobotLimits:
    """The robot's planning limits, derived once and kept with the (immutable) robot."""
    return robot.derived("trajectory.limits", _derive_limits)  # type: ignore[no-any-return]


def _derive_limits(robot) -> _RobotLimits:
    names = robot.joint_names
    lo = robot.lower
    hi = robot.upper
    slo, shi = lo.copy(), hi.copy()
    kp = np.full(robot.dof, np.inf)
    by_name = {jt.name: jt for jt in robot.description.joints}
    for i, n in enumerate(names):
        jt = by_name.get(n)
        sc = None if jt is None else jt.safety
        # continuous joints have no position limits, and a safety_controller without
        # soft limits (the parser's 0, 0) only sets k_velocity: no position band
        if sc is None or not (np.isfinite(lo[i]) and np.isfinite(hi[i])):
            continue
        if not sc.soft_lower_limit < sc.soft_upper_limit:
            continue
        slo[i] = max(lo[i], sc.soft_lower_limit)
        shi[i] = min(hi[i], sc.soft_upper_limit)
        kp[i] = sc.k_position if sc.k_position > 0 else np.inf
    mims = robot.mimic_joints
    ml = MimicLimits(
        names=tuple(m.name for m in mims),
        source=_frozen([m.source for m in mims], np.int64),
        multiplier=_frozen([m.multiplier for m in mims]),
        offset=_frozen([m.offset for m in mims]),
        lower=_frozen([m.lower for m in mims]),
        upper=_frozen([m.upper for m in mims]),
        velocity=_frozen([m.velocity for m in mims]),
        acceleration=_frozen([m.acceleration for m in mims]),
    )
    # rate limits as the model reads them: inf where none is given (a URDF's 0 included)
    base = _RobotLimits(
        names, _frozen(robot.velocity_limits), _frozen(robot.acceleration_limits),
        _frozen(robot.jerk_limits), _frozen(lo), _frozen(hi), _frozen(slo), _frozen(shi),
        _frozen(kp), _frozen(np.full(robot.dof, np.inf)), ml,
    )  # fmt: skip
    return base


def resolve_limits(
    robot,
    *,
    v_max: ArrayLike | None = None,
    a_max: ArrayLike | None = None,
    j_max: ArrayLike | None = None,
    speed_scale: float = 1.0,
    soft_limits: bool = True,
) -> tuple[Limits, MimicLimits]:
    """Effective planning limits of a robot.

    Args:
        robot: The :class:`~armature.Robot`.
        v_max: Velocity limits [rad/s | m/s], scalar or shape (dof,), replacing the robot's.
        a_max: Acceleration limits [/s²], scalar or shape (dof,), replacing the robot's.
        j_max: Jerk limits [/s³], scalar or shape (dof,), replacing the robot's.
        speed_scale: Global scale in (0, 1]·∞: velocities × s, accelerations × s², jerks × s³.
        soft_limits: Honour URDF ``safety_controller`` soft limits.

    Returns:
        ``(limits, mimic_limits)``: the active joints' limits with mimic and soft limits
        folded in, and the mimic joints' own limits (for the check).

    Raises:
        InputError: A limit is not positive, has the wrong shape, or ``speed_scale`` ≤ 0.
    """
    base = _robot_limits(robot)
    # a controller replans with the same limits every cycle: the resolved (immutable)
    # limits are kept per robot, keyed by the override values (nan never matches itself,
    # so a bad value always reaches the checks below)
    try:
        key = (_key(v_max), _key(a_max), _key(j_max), float(speed_scale), bool(soft_limits))
        hit = base.resolved.get(key)
    except (TypeError, ValueError):  # not numbers: the checks below say what is wrong
        return _resolve(base, v_max, a_max, j_max, speed_scale, soft_limits)
    if hit is not None:
        return hit
    out = _resolve(base, v_max, a_max, j_max, speed_scale, soft_limits)
    if len(base.resolved) >= _RESOLVED_MAX:
        base.resolved.clear()
    base.resolved[key] = out
    return out


_RESOLVED_MAX = 32


def _key(x: ArrayLike | None) -> object:
    if x is None:
        return None
    arr = np.asarray(x, dtype=np.float64)
    # the values' bytes: only valid limits are ever kept, so a nan that matched itself
    # here would still find nothing
    return (arr.shape, arr.tobytes())


def _resolve(
    base: _RobotLimits,
    v_max: ArrayLike | None,
    a_max: ArrayLike | None,
    j_max: ArrayLike | None,
    speed_scale: float,
    soft_limits: bool,
) -> tuple[Limits, MimicLimits]:
    names = base.names
    s = speed_scale
    if not (np.isfinite(s) and s > 0):
        raise InputError("speed_scale", f"must be positive and finite, got {speed_scale!r}")
    v = base.velocity if v_max is None else _per_joint(v_max, "v_max", names)
    a = base.acceleration if a_max is None else _per_joint(a_max, "a_max", names)
    j = base.jerk if j_max is None else _per_joint(j_max, "j_max", names)
    if s != 1.0:
        v, a, j = v * s, a * s**2, j * s**3
    if soft_limits:
        lo, hi, kp = base.soft_lower, base.soft_upper, base.soft_k
    else:
        lo, hi, kp = base.lower, base.upper, base.no_k
    ml = base.mimic
    if ml.names:
        if s != 1.0:
            ml = MimicLimits(ml.names, ml.source, ml.multiplier, ml.offset, ml.lower, ml.upper,
                             ml.velocity * s, ml.acceleration * s**2)  # fmt: skip
        v, a, lo, hi = v.copy(), a.copy(), lo.copy(), hi.copy()
        for k in range(len(ml.names)):
            src, mul, off = int(ml.source[k]), float(ml.multiplier[k]), float(ml.offset[k])
            if mul == 0:
                continue
            v[src] = min(v[src], ml.velocity[k] / abs(mul))
            a[src] = min(a[src], ml.acceleration[k] / abs(mul))
            b1 = (ml.lower[k] - off) / mul
            b2 = (ml.upper[k] - off) / mul
            lo[src] = max(lo[src], np.nan_to_num(min(b1, b2), nan=-np.inf))
            hi[src] = min(hi[src], np.nan_to_num(max(b1, b2), nan=np.inf))
    return Limits._frozen(lo, hi, v, a, j, kp), ml


def _horner(cc: FloatArray, tt: FloatArray) -> FloatArray:
    """Evaluate pieces ``cc`` (K, m, dof) at local times ``tt`` (K, G, dof) -> (K, G, dof)."""
    out = np.broadcast_to(cc[:, None, -1, :], tt.shape).copy()
    for m in range(cc.shape[1] - 2, -1, -1):
        out *= tt
        out += cc[:, None, m, :]
    return out


def _effective_degree(c: FloatArray) -> int:
    nz = np.flatnonzero(np.any(c != 0, axis=(0, 2)))
    return int(nz[-1]) if nz.size else 0


def all_peaks(traj: Trajectory, orders: int = 4) -> tuple[FloatArray, FloatArray]:
    """Largest and smallest value of the derivatives ``0 … orders - 1``, per joint.

    Piecewise cubics (ruckig, LSPB, cubic profiles) go through the compiled closed form
    :func:`armature.trajectory._kernels.cubic_peaks`; higher degrees through the compiled
    grid-and-Newton search :func:`armature.trajectory._kernels.poly_peaks` (17 points per
    piece, as :func:`peaks`, then Newton on every order).

    Returns:
        ``(hi, lo)``, each shape (orders, dof).
    """
    c = traj.coefs
    if c.shape[1] <= 4:
        if c.shape[1] < 4:
            c = np.concatenate([c, np.zeros((c.shape[0], 4 - c.shape[1], c.shape[2]))], axis=1)
        hi = np.empty((4, traj.dof))
        lo = np.empty((4, traj.dof))
        cubic_peaks(traj.breaks, c, hi, lo)
        return hi[:orders], lo[:orders]
    hi = np.empty((orders, traj.dof))
    lo = np.empty((orders, traj.dof))
    poly_peaks(traj.breaks, c, 17, orders, hi, lo)
    return hi, lo


def peaks(traj: Trajectory, order: int, grid: int = 17) -> tuple[FloatArray, FloatArray]:
    """Largest and smallest value of a derivative over the whole trajectory, per joint.

    Pieces of degree ≤ 3 are handled in closed form (ends plus the roots of the quadratic
    derivative); higher degrees by a grid per piece refined with Newton steps on the
    derivative.

    Args:
        traj: The trajectory.
        order: 0 position, 1 velocity, 2 acceleration, 3 jerk.
        grid: Grid points per piece before Newton refinement (degree > 3).

    Returns:
        ``(hi, lo)``, each shape (dof,).
    """
    d = traj._derivs()
    c = d[order]  # (K, n+1, dof)
    deg = _effective_degree(c)
    c = c[:, : deg + 1]
    K, _, dof = c.shape
    dur = np.diff(traj.breaks)[:, None, None]  # (K, 1, 1)
    if deg <= 3:
        cand = [np.zeros((K, 1, dof)), np.broadcast_to(dur, (K, 1, dof))]
        if deg >= 2:
            # derivative b0 + b1 τ + b2 τ² with b = (c1, 2 c2, 3 c3)
            b0, b1 = c[:, 1], 2.0 * c[:, 2]
            b2 = 3.0 * c[:, 3] if deg == 3 else np.zeros_like(b0)
            with np.errstate(divide="ignore", invalid="ignore"):
                disc = np.sqrt(np.maximum(b1 * b1 - 4.0 * b0 * b2, 0.0))
                lin = -b0 / b1
                r1 = np.where(b2 != 0, (-b1 + disc) / (2.0 * b2), lin)
                r2 = np.where(b2 != 0, (-b1 - disc) / (2.0 * b2), lin)
            for r in (r1, r2):
                r = np.nan_to_num(r, nan=0.0, posinf=0.0, neginf=0.0)
                cand.append(np.clip(r[:, None, :], 0.0, dur))
        tt = np.concatenate(cand, axis=1)
        vals = _horner(c, tt)
        return vals.max(axis=(0, 1)), vals.min(axis=(0, 1))
    cd = d[order + 1][:, :deg] if order < 3 else None
    cdd = d[order + 2][:, : max(deg - 1, 1)] if order < 2 else None
    tau = np.broadcast_to((dur[:, :, 0] * np.linspace(0.0, 1.0, grid))[:, :, None], (K, grid, dof))
    vals = _horner(c, tau)
    his, los = [vals.max(axis=(0, 1))], [vals.min(axis=(0, 1))]
    if cd is not None and cdd is not None:
        for sign in (1.0, -1.0):
            g = np.argmax(sign * vals, axis=1)[:, None, :]  # (K, 1, dof)
            t = np.take_along_axis(tau, g, axis=1)
            for _ in range(6):
                d1 = _horner(cd, t)
                d2 = _horner(cdd, t)
                safe = np.abs(d2) > 0
                with np.errstate(over="ignore", invalid="ignore"):
                    step = np.divide(d1, d2, out=np.zeros_like(d1), where=safe)
                step = np.nan_to_num(step, nan=0.0, posinf=0.0, neginf=0.0)
                t = np.clip(t - step, 0.0, dur)
            r = _horner(c, t)
            his.append(r.max(axis=(0, 1)))
            los.append(r.min(axis=(0, 1)))
    return np.max(his, axis=0), np.min(los, axis=0)


def check_trajectory(
    traj: Trajectory,
    limits: Limits,
    mimic: MimicLimits | None = None,
    *,
    check_jerk: bool = True,
    rtol: float = 1e-9,
    q_start: ArrayLike | None = None,
    q_goal: ArrayLike | None = None,
    v_start: ArrayLike | None = None,
    v_goal: ArrayLike | None = None,
    a_start: ArrayLike | None = None,
    a_goal: ArrayLike | None = None,
    via: ArrayLike | None = None,
    via_tol: ArrayLike | None = None,
    state_rtol: float = STATE_RTOL,
    state_atol: ArrayLike = (0.0, 0.0, 0.0),
    peaks: tuple[FloatArray, FloatArray] | None = None,
) -> None:
    """Raise if a trajectory breaks a limit or misses its boundary states.

    Boundary states are checked when given: the state at ``t = 0`` against ``q_start``,
    ``v_start``, ``a_start`` and at ``t = duration`` against ``q_goal``, ``v_goal``,
    ``a_goal`` (what is not given is not checked: pass zeros for a motion from or to
    rest; a velocity is not checked where the acceleration and jerk limits are infinite,
    nor an acceleration where the jerk limit is: it may step there). Via points must be
    passed in order: exactly (to the state tolerance) at a breakpoint or inside a piece, or
    within ``via_tol`` for profiles that blend near them (LSPB).

    The state tolerance is relative to the scale of the motion, per joint and per order:
    with ``M_k`` the larger of the trajectory's peak ``|d^k q/dt^k|`` and the finite limit
    of that order, and ``T`` the duration, position ``state_rtol·(M_0 + M_1 T + M_2 T² +
    M_3 T³)``, velocity ``state_rtol·(M_1 + M_2 T + M_3 T²)`` and acceleration
    ``state_rtol·(M_2 + M_3 T)`` (:func:`state_scales`): the size of the terms whose
    rounding makes up the error of an evaluated piece.

    Args:
        traj: The trajectory.
        limits: Limits of the active joints.
        mimic: The mimic joints' own limits (checked through their sources).
        check_jerk: Also check finite jerk limits (only meaningful for profiles whose
            acceleration is continuous: ``"jerk"``, ``"quintic"``).
        rtol: Relative tolerance (absolute ``rtol`` for zero or for position limits near 0).
        q_start: Start positions [rad | m], shape (dof,), or ``None``.
        q_goal: Goal positions [rad | m], shape (dof,), or ``None``.
        v_start: Start velocities [/s], shape (dof,), or ``None``.
        v_goal: Goal velocities [/s], shape (dof,), or ``None``.
        a_start: Start accelerations [/s²], shape (dof,), or ``None``.
        a_goal: Goal accelerations [/s²], shape (dof,), or ``None``.
        via: Via points to pass in order, shape (M, dof), or ``None``.
        via_tol: Per-joint distance [rad | m] within which a via point counts as passed,
            scalar or shape (dof,); ``None``: exactly (the state tolerance).
        state_rtol: Relative tolerance of the boundary states (default 1e-8: the
            precision ruckig's own profile check accepts for its end states, relative to
            the scale above rather than absolute).
        state_atol: Absolute floors of the position, velocity and acceleration
            tolerances [rad, rad/s, rad/s²]: the precision of the solver that planned the
            trajectory where it is absolute (ruckig's, for ``"jerk"``: see
            :data:`armature.trajectory._ruckig_safe.PRECISION`).
        peaks: The trajectory's extremes ``(hi, lo)`` of the orders checked (3 rows, or 4
            with ``check_jerk``), as :func:`all_peaks` gives them, when the caller already
            has them; ``None`` computes them.

    Raises:
        JointLimitError: A position leaves its range (names the joint and the value).
        LimitError: A velocity, acceleration, jerk or soft-limit velocity band is broken
            (``joint``, ``quantity``, ``value``, ``limit`` set), or the trajectory misses a
            boundary state or a via point (``quantity`` is e.g. ``"goal position"``,
            ``"via point 2"``; ``value`` the trajectory's, ``limit`` the one asked for).
        InputError: A boundary state has the wrong shape.
    """
    names = traj.joint_names
    n_orders = 4 if check_jerk else 3
    c = traj.coefs
    if peaks is not None:
        HI, LO = (np.ascontiguousarray(x[:n_orders], dtype=np.float64) for x in peaks)
        if HI.shape != (n_orders, c.shape[2]) or LO.shape != HI.shape:
            raise InputError("peaks", f"expected two arrays of shape ({n_orders}, {c.shape[2]})")
        bad = limit_violation(HI, LO, limits.lower, limits.upper, limits.velocity,
                              limits.acceleration, limits.jerk, rtol)  # fmt: skip
    elif c.shape[1] == 4:
        # piecewise cubics (ruckig, LSPB padded, cubic): extremes in closed form
        HI = np.empty((4, c.shape[2]))
        LO = np.empty((4, c.shape[2]))
        cubic_peaks(traj.breaks, c, HI, LO)
        HI, LO = HI[:n_orders], LO[:n_orders]
        bad = limit_violation(HI, LO, limits.lower, limits.upper, limits.velocity,
                              limits.acceleration, limits.jerk, rtol)  # fmt: skip
    else:
        HI, LO = all_peaks(traj, n_orders)
        bad = limit_violation(HI, LO, limits.lower, limits.upper, limits.velocity,
                              limits.acceleration, limits.jerk, rtol)  # fmt: skip
    if bad:
        _report_violation(names, HI, LO, limits, rtol)
    if mimic is not None and mimic.names:
        _check_mimic(names, HI, LO, mimic, rtol)
    if has_soft_limits(limits):
        _check_soft_band(traj, limits, rtol)
    if (
        q_start is not None
        or q_goal is not None
        or via is not None
        or not (v_start is None and v_goal is None and a_start is None and a_goal is None)
    ):
        check_boundary(traj, limits, HI, LO, q_start, q_goal, v_start, v_goal, a_start,
                       a_goal, via, via_tol, state_rtol, state_atol)  # fmt: skip


def state_scales(traj: Trajectory, limits: Limits, HI: FloatArray, LO: FloatArray) -> FloatArray:
    """Per-joint scales of position, velocity and acceleration errors, shape (3, dof).

    With ``M_k`` the larger of the trajectory's peak ``|d^k q/dt^k|`` (from ``HI, LO``, the
    extremes of :func:`all_peaks`) and the finite limit of that order, and ``T`` the
    duration: ``M_0 + M_1 T + M_2 T² + M_3 T³``, ``M_1 + M_2 T + M_3 T²``, ``M_2 + M_3 T``
    — the terms whose rounding, and whose change over a piece shorter than the breakpoint
    resolution (merged away), make up the error of an end state.
    """
    pk = np.maximum(np.abs(HI), np.abs(LO))
    T = traj.duration
    lims = (np.maximum(np.where(np.isfinite(limits.lower), np.abs(limits.lower), 0.0),
                       np.where(np.isfinite(limits.upper), np.abs(limits.upper), 0.0)),
            limits.velocity, limits.acceleration, limits.jerk)  # fmt: skip
    M = [np.maximum(pk[k] if k < pk.shape[0] else 0.0, np.where(np.isfinite(x), x, 0.0))
         for k, x in enumerate(lims)]  # fmt: skip
    with np.errstate(invalid="ignore", over="ignore"):
        out = np.stack([M[0] + M[1] * T + M[2] * T**2 + M[3] * T**3,
                        M[1] + M[2] * T + M[3] * T**2, M[2] + M[3] * T])  # fmt: skip
    return np.nan_to_num(out, nan=np.inf)


def check_boundary(
    traj: Trajectory,
    limits: Limits,
    HI: FloatArray,
    LO: FloatArray,
    q_start: ArrayLike | None,
    q_goal: ArrayLike | None,
    v_start: ArrayLike | None,
    v_goal: ArrayLike | None,
    a_start: ArrayLike | None,
    a_goal: ArrayLike | None,
    via: ArrayLike | None = None,
    via_tol: ArrayLike | None = None,
    state_rtol: float = STATE_RTOL,
    state_atol: ArrayLike = (0.0, 0.0, 0.0),
) -> None:
    """The boundary-state part of :func:`check_trajectory` (same arguments and errors).

    ``HI, LO`` are the trajectory's extremes (:func:`all_peaks`, 3 or 4 orders).
    """
    dof = traj.dof
    want = np.full((6, dof), np.nan)
    args = (q_start, v_start, a_start, q_goal, v_goal, a_goal)
    for row, x in enumerate(args):
        if x is not None:
            want[row] = _state(x, dof, _BOUNDARY_NAMES[row])
    atol = np.ascontiguousarray(np.broadcast_to(np.asarray(state_atol, np.float64), (3,)))
    hit = boundary_violation(traj.breaks, traj.coefs, np.ascontiguousarray(HI),
                             np.ascontiguousarray(LO), want, limits.lower, limits.upper,
                             limits.velocity, limits.acceleration, limits.jerk,
                             float(state_rtol), atol)  # fmt: skip
    if hit >= 0:
        row, i = divmod(hit, dof)
        order = row % 3
        which = "start" if row < 3 else "goal"
        got = float(traj._eval(0.0 if row < 3 else traj.duration, order)[0, i])
        tol = max(state_rtol * state_scales(traj, limits, HI, LO)[order, i], atol[order])
        qn = f"{which} {QUANTITY[order]}"
        w = float(want[row, i])
        raise LimitError(
            f"joint {traj.joint_names[i]!r}: the trajectory's {qn} is {got:.17g}"
            f" {UNITS[order]}, not {w:.17g} (off by {abs(got - w):.3g}, tolerance {tol:.3g})",
            joint=traj.joint_names[i],
            quantity=qn,
            value=got,
            limit=w,
        )
    if via is not None:
        tol_q = np.maximum(state_rtol * state_scales(traj, limits, HI, LO)[0],
                           max(float(atol[0]), np.finfo(float).tiny))  # fmt: skip
        _check_via(traj, np.asarray(via, dtype=np.float64), via_tol, tol_q)


_BOUNDARY_NAMES = ("q_start", "v_start", "a_start", "q_goal", "v_goal", "a_goal")


def _state(x: ArrayLike, dof: int, name: str) -> FloatArray:
    arr = np.asarray(x, dtype=np.float64)
    if arr.shape != (dof,):
        raise InputError(name, f"expected shape ({dof},), got {arr.shape}")
    return arr


def _check_via(traj: Trajectory, P: FloatArray, via_tol: ArrayLike | None, tol_q: FloatArray):
    """Raise unless the via points ``P`` are passed in order (see check_trajectory)."""
    dof = traj.dof
    if P.ndim != 2 or P.shape[1] != dof:
        raise InputError("via", f"expected shape (M, {dof}), got {P.shape}")
    if via_tol is None:
        allowed = tol_q
    else:
        allowed = np.maximum(np.broadcast_to(np.asarray(via_tol, np.float64), (dof,)), tol_q)
    # candidate times: every breakpoint and piece midpoint (a blend centred on a via point
    # is symmetric about it, so its point of closest approach is a midpoint), and between
    # them the exact closest approach inside each piece is bounded by a dense grid
    b = traj.breaks
    grid = np.linspace(0.0, traj.duration, 2001)
    t = np.unique(np.concatenate([b, 0.5 * (b[1:] + b[:-1]), grid]))
    q = traj.position(t)  # (N, dof)
    k0 = 0
    for m, p in enumerate(P):
        r = np.max(np.abs(q[k0:] - p) / allowed, axis=1)  # ≤ 1 where passed
        hit = np.flatnonzero(r <= 1.0)
        if hit.size == 0:
            w = int(np.argmin(r)) + k0
            i = int(np.argmax(np.abs(q[w] - p) / allowed))
            raise LimitError(
                f"the trajectory does not pass via point {m} (closest at t = {t[w]:.6g} s:"
                f" joint {traj.joint_names[i]!r} {q[w, i]:.6g}, not {p[i]:.6g}, allowed"
                f" {allowed[i]:.3g})",
                joint=traj.joint_names[i],
                quantity=f"via point {m}",
                value=float(q[w, i]),
                limit=float(p[i]),
            )
        k0 += int(hit[0])


def _report_violation(
    names: tuple[str, ...], HI: FloatArray, LO: FloatArray, limits: Limits, rtol: float
) -> None:
    """Raise for the first limit the extremes break (position first, joint order)."""
    n_orders = HI.shape[0]
    lo_q, hi_q = limits.lower, limits.upper
    hi, lo = HI[0], LO[0]
    with np.errstate(invalid="ignore"):
        tol = rtol * np.maximum(
            np.maximum(
                np.where(np.isfinite(lo_q), np.abs(lo_q), 1.0),
                np.where(np.isfinite(hi_q), np.abs(hi_q), 1.0),
            ),
            1.0,
        )
    below = lo < lo_q - tol
    above = hi > hi_q + tol
    if below.any() or above.any():
        i = int(np.flatnonzero(below | above)[0])
        val = lo[i] if below[i] else hi[i]
        raise JointLimitError(
            joint=names[i], value=float(val), lower=float(lo_q[i]), upper=float(hi_q[i])
        )
    bounds = (limits.velocity, limits.acceleration, limits.jerk)
    amax = np.maximum(np.abs(HI[1:]), np.abs(LO[1:]))  # (orders - 1, dof)
    for k in range(1, n_orders):
        lim = bounds[k - 1]
        over = amax[k - 1] > lim * (1 + rtol) + rtol * 1e-3
        if over.any():  # inf limits never compare greater
            i = int(np.flatnonzero(over)[0])
            raise _limit_error(names[i], k, float(amax[k - 1, i]), float(lim[i]))


def _check_mimic(
    names: tuple[str, ...], HI: FloatArray, LO: FloatArray, mimic: MimicLimits, rtol: float
) -> None:
    """Raise if a mimic joint breaks its own position, velocity or acceleration limit."""
    hi0, lo0 = HI[0], LO[0]
    for k, n in enumerate(mimic.names):
        s, m, o = int(mimic.source[k]), mimic.multiplier[k], mimic.offset[k]
        a, b = m * lo0[s] + o, m * hi0[s] + o
        qlo, qhi = min(a, b), max(a, b)
        tol_m = rtol * max(1.0, abs(mimic.lower[k]) if np.isfinite(mimic.lower[k]) else 1.0)
        if qlo < mimic.lower[k] - tol_m or qhi > mimic.upper[k] + tol_m:
            val = qlo if qlo < mimic.lower[k] - tol_m else qhi
            raise JointLimitError(
                joint=n,
                value=float(val),
                lower=float(mimic.lower[k]),
                upper=float(mimic.upper[k]),
            )
        for order, mlim in ((1, mimic.velocity[k]), (2, mimic.acceleration[k])):
            mval = abs(m) * max(abs(HI[order, s]), abs(LO[order, s]))
            if np.isfinite(mlim) and mval > mlim * (1 + rtol) + rtol * 1e-3:
                raise _limit_error(n, order, float(mval), float(mlim), mimic_of=names[s])


def _limit_error(joint: str, order: int, value: float, limit: float, mimic_of: str = ""):
    q = QUANTITY[order]
    extra = f" (mimic of {mimic_of!r})" if mimic_of else ""
    return LimitError(
        f"joint {joint!r}{extra}: peak {q} {value:.6g} {UNITS[order]} exceeds the limit"
        f" {limit:.6g} {UNITS[order]}",
        joint=joint,
        quantity=q,
        value=value,
        limit=limit,
    )


def soft_band_factor(traj: Trajectory, limits: Limits, samples: int = 4001) -> float:
    """Smallest uniform slow-down that keeps the velocity inside the soft-limit band.

    Returns ``max(1, max_t q̇ / band(q))`` over a dense grid (``inf`` when the band is zero
    while the joint moves, e.g. a goal exactly on a soft limit approached with speed).
    """
    kp = limits.soft_k_position
    sel = np.isfinite(kp)
    if not np.any(sel):
        return 1.0
    t = np.unique(np.concatenate([np.linspace(0, traj.duration, samples), traj.breaks]))
    q, qd = traj.position(t)[:, sel], traj.velocity(t)[:, sel]
    up = kp[sel] * (limits.upper[sel] - q)  # allowed positive speed
    dn = kp[sel] * (q - limits.lower[sel])  # allowed negative speed
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(qd > 0, qd / up, np.where(qd < 0, -qd / dn, 0.0))
    r = np.where(np.abs(qd) < 1e-12, 0.0, r)
    return float(max(1.0, np.nanmax(r)))


def has_soft_limits(limits: Limits) -> bool:
    """Whether a joint has a soft-limit velocity band (a finite ``k_position``)."""
    # k_position is positive or inf; on a few entries a list beats numpy's reductions
    kp = limits.soft_k_position.tolist()
    return bool(kp) and min(kp) < math.inf


def all_finite(x: FloatArray) -> bool:
    """Whether every entry is finite (a few entries: faster than ``isfinite().all()``)."""
    return all(map(math.isfinite, x.ravel().tolist()))


def _check_soft_band(traj: Trajectory, limits: Limits, rtol: float) -> None:
    kp = limits.soft_k_position
    t = np.unique(np.concatenate([np.linspace(0, traj.duration, 4001), traj.breaks]))
    q, qd = traj.position(t), traj.velocity(t)
    for i in np.flatnonzero(np.isfinite(kp)):
        up = kp[i] * (limits.upper[i] - q[:, i])
        dn = -kp[i] * (q[:, i] - limits.lower[i])
        over = qd[:, i] - up
        under = dn - qd[:, i]
        tol = rtol * max(1.0, limits.velocity[i] if np.isfinite(limits.velocity[i]) else 1.0)
        w = int(np.argmax(np.maximum(over, under)))
        if max(over[w], under[w]) > tol + 1e-12:
            bound = up[w] if over[w] > under[w] else dn[w]
            raise LimitError(
                f"joint {traj.joint_names[i]!r}: velocity {qd[w, i]:.6g} rad/s at q ="
                f" {q[w, i]:.6g} is outside the safety_controller soft-limit band (k_position ="
                f" {kp[i]:.6g}, bound {bound:.6g} rad/s) at t = {t[w]:.6g} s",
                joint=traj.joint_names[i],
                quantity="velocity (soft limit)",
                value=float(qd[w, i]),
                limit=float(bound),
            )


def check_state(
    names: tuple[str, ...],
    limits: Limits,
    q: FloatArray,
    what: str,
    qd: FloatArray | None = None,
    qdd: FloatArray | None = None,
) -> None:
    """Raise if a boundary state is outside the limits.

    Args:
        names: Joint names.
        limits: Limits.
        q: Positions, shape (dof,).
        what: Argument name for the message (``"q_start"`` ...).
        qd: Velocities, shape (dof,), or ``None``.
        qdd: Accelerations, shape (dof,), or ``None``.

    Raises:
        JointLimitError: A position is out of range.
        LimitError: A velocity or acceleration exceeds its limit.
    """
    for i, n in enumerate(names):
        tol = 1e-12 * max(1.0, abs(q[i]))
        if q[i] < limits.lower[i] - tol or q[i] > limits.upper[i] + tol:
            raise JointLimitError(
                joint=n, value=float(q[i]), lower=float(limits.lower[i]),
                upper=float(limits.upper[i]),
            )  # fmt: skip
    for order, arr, lim in ((1, qd, limits.velocity), (2, qdd, limits.acceleration)):
        if arr is None:
            continue
        for i, n in enumerate(names):
            if abs(arr[i]) > lim[i] * (1 + 1e-12):
                qn = QUANTITY[order]
                raise LimitError(
                    f"{what}: joint {n!r} {qn} {arr[i]:.6g} {UNITS[order]} exceeds the limit"
                    f" {lim[i]:.6g} {UNITS[order]}",
                    joint=n,
                    quantity=qn,
                    value=float(arr[i]),
                    limit=float(lim[i]),
                )


def check_states(
    names: tuple[str, ...],
    limits: Limits,
    Q: FloatArray,
    V: FloatArray,
    A: FloatArray,
    what: tuple[str, str] = ("q_start", "q_goal"),
) -> None:
    """:func:`check_state` for a sequence of states at once (compiled test, same errors).

    Args:
        names: Joint names.
        limits: Limits.
        Q: Positions, shape (M, dof): start, via points, goal.
        V: Velocities at the start and the goal, shape (2, dof).
        A: Accelerations at the start and the goal, shape (2, dof).
        what: Names of the first and last state for messages; via points are
            ``"via point k"``.

    Raises:
        JointLimitError: A position is out of range.
        LimitError: A boundary velocity or acceleration exceeds its limit.
    """
    first = state_violation(Q, limits.lower, limits.upper, V, A, limits.velocity,
                            limits.acceleration)  # fmt: skip
    if first < 0:
        return
    M = len(Q)
    for k in range(first, M):  # report it (check_state raises at the state found)
        w = what[0] if k == 0 else (what[1] if k == M - 1 else f"via point {k}")
        end = 0 if k == 0 else (1 if k == M - 1 else -1)
        check_state(names, limits, Q[k], w, None if end < 0 else V[end],
                    None if end < 0 else A[end])  # fmt: skip
