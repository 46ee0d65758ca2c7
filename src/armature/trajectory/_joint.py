"""Joint-space planning: :func:`plan_joint`."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import InputError, LimitError
from armature.trajectory._jerk import ruckig_pieces, ruckig_plan
from armature.trajectory._kernels import (
    boundary_violation,
    cubic_peaks,
    jerk_rest,
    limit_violation,
    poly_peaks,
    quintic_rest_plan,
)
from armature.trajectory._limits import (
    STATE_RTOL,
    MimicLimits,
    all_finite,
    all_peaks,
    check_states,
    check_trajectory,
    has_soft_limits,
    peaks,
    resolve_limits,
    soft_band_factor,
)
from armature.trajectory._profiles import (
    cubic_coefficients,
    lspb_coefficients,
    min_time_cubic,
    min_time_jerk,
    min_time_quintic,
    min_time_trapezoid,
    quintic_coefficients,
)
from armature.trajectory._ruckig_safe import PRECISION
from armature.trajectory._trajectory import (
    Limits,
    Trajectory,
    assembled,
    concatenate,
    merge_joints,
    planned,
    trusted,
)
from armature.trajectory._via import lspb_via, lspb_via_tolerance, via_velocities

__all__ = ["PROFILES", "plan_joint"]

FloatArray = NDArray[np.float64]
PROFILES = ("quintic", "cubic", "trapezoid", "jerk")


def _floats(x: ArrayLike, name: str) -> FloatArray:
    try:
        return np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:  # strings, objects: numpy's own error otherwise
        raise InputError(name, f"not an array of numbers ({e})") from None


def _vec(x: ArrayLike | None, dof: int, name: str, default: float = 0.0) -> FloatArray:
    if x is None:
        return np.full(dof, default)
    arr = _floats(x, name)
    if arr.shape != (dof,):
        raise InputError(name, f"expected shape ({dof},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(name, "non-finite entries")
    return arr


def plan_joint(
    robot,
    q_start: ArrayLike,
    q_goal: ArrayLike | None = None,
    profile: str = "quintic",
    *,
    duration: float | None = None,
    v_max: ArrayLike | None = None,
    a_max: ArrayLike | None = None,
    j_max: ArrayLike | None = None,
    speed_scale: float = 1.0,
    v_start: ArrayLike | None = None,
    v_goal: ArrayLike | None = None,
    a_start: ArrayLike | None = None,
    a_goal: ArrayLike | None = None,
    sync: str = "time",
    soft_limits: bool = True,
) -> Trajectory:
    """Plan a synchronised joint motion, through via points when given a sequence.

    All joints start and finish together; without ``duration`` the slowest joint sets the
    (minimum) time. Limits are the robot's (URDF ``<limit>`` / robot config) unless
    overridden, scaled by ``speed_scale``, tightened by mimic joints' own limits and by
    URDF soft limits (see :mod:`armature.trajectory._limits`). The result is checked against
    every limit before it is returned.

    Profiles:
        * ``"cubic"`` / ``"quintic"``: one polynomial time scaling shared by all joints
          (a straight line in joint space for rest-to-rest), with the given boundary
          velocities (and accelerations for quintic). Minimum time in closed form at rest,
          else by bracketing and bisection on the exact limit check.
        * ``"trapezoid"``: LSPB, time-optimal per joint under velocity and acceleration
          limits; ``sync="time"`` keeps each joint's full acceleration and lowers its
          cruise speed to finish with the slowest joint (duration = the analytic minimum),
          ``sync="phase"`` shares the blend times (a straight line in joint space). Rest to
          rest only; acceleration steps, so jerk limits do not apply.
        * ``"jerk"``: time-optimal seven-segment profiles under velocity, acceleration and
          jerk limits, by ruckig (any boundary states). From rest to rest under finite
          limits (no mimic joints, no soft-limit band), ruckig's time-synchronised profile
          is computed in closed form in one compiled call that also checks it; for joints
          that move less than about 1e-4 it can differ from ruckig's own (whose root
          finding drops to a lower-jerk profile there): same duration, within the limits,
          at the goal.

    Via points (``q_start`` of shape (M, dof), ``q_goal`` None): ``"jerk"``, ``"cubic"``
    and ``"quintic"`` pass through every point without stopping, with via velocities from
    Craig's heuristic (stopping only where a joint reverses); ``"trapezoid"`` blends near
    them (Craig's LSPB with parabolic blends).

    Args:
        robot: The :class:`~armature.Robot`.
        q_start: Start configuration [rad | m], shape (dof,); or all points, shape (M, dof).
        q_goal: Goal configuration, shape (dof,); ``None`` when ``q_start`` holds them all.
        profile: ``"quintic"`` (default), ``"cubic"``, ``"trapezoid"`` or ``"jerk"``.
        duration: Duration [s]; ``None`` for the minimum. A duration shorter than the
            minimum raises :class:`LimitError`.
        v_max: Velocity limits [rad/s | m/s], scalar or shape (dof,), replacing the robot's.
        a_max: Acceleration limits [/s²], scalar or shape (dof,), replacing the robot's.
        j_max: Jerk limits [/s³], scalar or shape (dof,), replacing the robot's.
        speed_scale: Global speed override in (0, ∞): velocity limits × s, accelerations ×
            s², jerks × s³ (an explicit ``duration`` is divided by s).
        v_start: Start velocities, shape (dof,) (cubic, quintic, jerk); default 0.
        v_goal: Goal velocities, shape (dof,) (cubic, quintic, jerk); default 0.
        a_start: Start accelerations, shape (dof,) (quintic, jerk); default 0.
        a_goal: Goal accelerations, shape (dof,) (quintic, jerk); default 0.
        sync: ``"time"`` or ``"phase"`` synchronisation (trapezoid, jerk).
        soft_limits: Honour URDF ``safety_controller`` soft limits (default True).

    Returns:
        The trajectory, ``traj.sample(t) -> (q, qd, qdd)``.

    Raises:
        InputError: Bad shapes, an unknown profile, a non-positive limit or duration.
        JointLimitError: A start, via or goal position is outside the (soft) limits.
        LimitError: A boundary velocity/acceleration exceeds its limit, a needed limit is
            missing (infinite), or no motion within the limits fits the request; names the
            joint, the quantity and the value.
    """
    at_rest = v_start is None and v_goal is None and a_start is None and a_goal is None
    if at_rest and q_goal is not None:
        # rest to rest: planned and checked in one compiled call, or None for the path below
        fast = None
        if profile == "jerk" and duration is None and sync == "time":
            fast = _jerk_rest_to_rest(robot, q_start, q_goal, v_max, a_max, j_max,
                                      speed_scale, soft_limits)  # fmt: skip
        elif profile == "quintic" and sync in ("time", "phase"):
            fast = _quintic_rest_to_rest(robot, q_start, q_goal, duration, v_max, a_max,
                                         j_max, speed_scale, soft_limits)  # fmt: skip
        if fast is not None:
            return fast
    if profile not in PROFILES:
        raise InputError("profile", f"unknown {profile!r}; valid: {', '.join(PROFILES)}")
    dof = robot.dof
    names = robot.joint_names
    Q = _floats(q_start, "q_start")
    if q_goal is None:
        if Q.ndim != 2 or Q.shape[1] != dof or Q.shape[0] < 2:
            raise InputError("q_start", f"expected a sequence of points, shape (M >= 2, {dof})")
    else:
        Q0 = Q
        if Q0.shape != (dof,):
            raise InputError("q_start", f"expected shape ({dof},), got {Q.shape}")
        G = _floats(q_goal, "q_goal")
        if G.shape != (dof,):
            raise InputError("q_goal", f"expected shape ({dof},), got {G.shape}")
        Q = np.empty((2, dof))
        Q[0] = Q0
        Q[1] = G
    if not all_finite(Q):
        raise InputError("q_start" if q_goal is None else "q_goal", "non-finite entries")
    if duration is not None and not (np.isfinite(duration) and duration > 0):
        raise InputError("duration", f"must be a positive time in s, got {duration!r}")
    if sync not in ("time", "phase"):
        raise InputError("sync", f"unknown {sync!r}; valid: 'time', 'phase'")
    lim, mim = resolve_limits(
        robot, v_max=v_max, a_max=a_max, j_max=j_max, speed_scale=speed_scale,
        soft_limits=soft_limits,
    )  # fmt: skip
    zero = np.zeros(dof)
    v0 = zero if v_start is None else _vec(v_start, dof, "v_start")
    v1 = zero if v_goal is None else _vec(v_goal, dof, "v_goal")
    a0 = zero if a_start is None else _vec(a_start, dof, "a_start")
    a1 = zero if a_goal is None else _vec(a_goal, dof, "a_goal")
    has_v = (v_start is not None or v_goal is not None) and bool(np.any(v0) or np.any(v1))
    has_a = (a_start is not None or a_goal is not None) and bool(np.any(a0) or np.any(a1))
    V = np.stack([v0, v1]) if has_v else np.zeros((2, dof))
    A = np.stack([a0, a1]) if has_a else np.zeros((2, dof))
    check_states(names, lim, Q, V, A)
    if mim.names:
        _check_mimic_states(mim, Q, names)
    if profile in ("trapezoid", "cubic") and has_a:
        raise InputError("a_start", f"profile {profile!r} cannot take boundary accelerations")
    if profile == "trapezoid" and has_v:
        raise InputError("v_start", "profile 'trapezoid' is rest to rest (use 'jerk')")
    if len(Q) > 2 and (has_v or has_a):
        raise InputError("v_start", "via-point motions start and end at rest")
    T_req = None if duration is None else duration / speed_scale

    if profile in ("cubic", "quintic") and T_req is None and len(Q) > 2:
        # a via chain's segment times come from the limits: a moving joint needs one
        moving = np.any(Q[1:] != Q[:-1], axis=0)
        free = moving & ~np.isfinite(lim.velocity) & ~np.isfinite(lim.acceleration)
        if profile == "quintic":
            free &= ~np.isfinite(lim.jerk)
        if np.any(free):
            _raise_no_rate_limit(names, int(np.flatnonzero(free)[0]))
    # limits are positive or inf (never nan): a finite max means all are finite
    if profile in ("jerk", "trapezoid") and not (
        max(lim.velocity.tolist()) < np.inf
        and (profile == "jerk" or max(lim.acceleration.tolist()) < np.inf)
    ):
        moving = np.any(Q[1:] != Q[:-1], axis=0)
        _require(profile, lim, moving | (v0 != 0) | (v1 != 0), names)

    if len(Q) == 2:
        from_rest = not ((has_v or has_a) and (v0.any() or a0.any()))
        traj = _segment(profile, Q[0], Q[1], v0, v1, a0, a1, lim, T_req, sync, names,
                        at_rest=not (has_v or has_a), from_rest=from_rest)  # fmt: skip
    elif not np.any(Q[1:] != Q[:-1]):
        # via points that all coincide: no motion, whatever the limits (none may be given)
        traj = _hold(Q[0], names, T_req or 0.0)
    elif profile == "trapezoid":
        br, cf = lspb_via(Q, lim.velocity, lim.acceleration, names)
        traj = Trajectory(br, cf, names, profile="trapezoid")
        if T_req is not None:
            traj = _stretch_to(traj, T_req, names, lim)
    else:
        traj = _via_chain(profile, Q, lim, names)
        if T_req is not None:
            traj = _stretch_to(traj, T_req, names, lim)
    # every trajectory above was built inside this call and is seen by no one yet: its
    # metadata is set in place rather than through a copy (frozen for users, not its maker)
    mimic = (
        tuple((m.name, m.source, m.multiplier, m.offset) for m in robot.mimic_joints)
        if mim.names
        else ()
    )
    for field, value in (("limits", lim), ("mimic", mimic), ("robot", robot),
                         ("profile", profile)):  # fmt: skip
        object.__setattr__(traj, field, value)
    if has_soft_limits(lim):
        f = soft_band_factor(traj, lim)
        # slowing down scales boundary velocities and accelerations: only from rest to rest
        if f > 1.0 and np.isfinite(f) and not (has_v or has_a):
            traj = traj.scaled(f * (1 + 1e-9))
    # the boundary states too: a planner that returns a motion missing its goal is a bug
    # that no limit check sees (a profile that never moves respects every limit)
    check_trajectory(traj, lim, mim, check_jerk=profile in ("jerk", "quintic"),
                     q_start=Q[0], q_goal=Q[-1], v_start=v0, v_goal=v1,
                     a_start=a0 if profile in ("jerk", "quintic") else None,
                     a_goal=a1 if profile in ("jerk", "quintic") else None,
                     via=Q[1:-1] if len(Q) > 2 else None,
                     via_tol=lspb_via_tolerance(lim.velocity, lim.acceleration)
                     if profile == "trapezoid" else None,
                     state_atol=PRECISION if profile == "jerk" else 0.0)  # fmt: skip
    return traj


# packed limits of the rest-to-rest kernels, by the (immutable, kept) resolved limits
_PACKS: dict[int, tuple[Limits, FloatArray | None, bool, tuple[str, ...]]] = {}


def _rest_pack(
    robot, lim: Limits, mim: MimicLimits
) -> tuple[FloatArray | None, bool, tuple[str, ...]]:
    """The packed limits of the rest-to-rest kernels (or None), their finiteness, the names.

    The pack's rows are lower, upper, velocity, acceleration and jerk limits; None where
    a kernel does not check everything the general path checks: a mimic joint (its own
    limits), a soft-limit velocity band. The flag says whether every rate limit is finite
    (what :func:`jerk_rest_plan` needs: under an infinite jerk or acceleration limit
    ruckig plans steps of acceleration or velocity, not this profile family). ``lim`` is
    the robot's own (resolved limits are kept per robot), so its names are kept with it.
    """
    hit = _PACKS.get(id(lim))
    if hit is not None and hit[0] is lim:
        return hit[1], hit[2], hit[3]
    pack: FloatArray | None = None
    rates = (lim.velocity, lim.acceleration, lim.jerk)
    finite = all(all_finite(x) for x in rates)
    if not mim.names and not has_soft_limits(lim):
        pack = np.stack([lim.lower, lim.upper, *rates])
        pack.setflags(write=False)
    if len(_PACKS) >= 64:
        _PACKS.clear()
    names = robot.joint_names
    _PACKS[id(lim)] = (lim, pack, finite, names)  # the entry holds lim: its id stays unused
    return pack, finite, names


def _rest_limits(robot, q_start, q_goal, v_max, a_max, j_max, speed_scale, soft_limits):
    """``(q0, q1, limits, pack, finite, names)`` for a rest-to-rest kernel, or None."""
    dof = robot.dof
    try:
        q0 = np.asarray(q_start, dtype=np.float64)
        q1 = np.asarray(q_goal, dtype=np.float64)
    except (TypeError, ValueError):
        return None  # not numbers: the general path reports it
    if q0.shape != (dof,) or q1.shape != (dof,):
        return None
    try:
        lim, mim = resolve_limits(robot, v_max=v_max, a_max=a_max, j_max=j_max,
                                  speed_scale=speed_scale, soft_limits=soft_limits)  # fmt: skip
    except InputError:
        return None  # the general path raises it, after its own checks
    pack, finite, names = _rest_pack(robot, lim, mim)
    if pack is None:
        return None
    return np.ascontiguousarray(q0), np.ascontiguousarray(q1), lim, pack, finite, names


def _jerk_rest_to_rest(
    robot, q_start, q_goal, v_max, a_max, j_max, speed_scale, soft_limits
) -> Trajectory | None:
    """A rest-to-rest ``"jerk"`` plan in one compiled call, or None for the general path.

    :func:`~armature.trajectory._kernels.jerk_rest_plan` plans ruckig's time-synchronised
    profile in closed form and checks it as :func:`plan_joint` checks every plan (every
    limit, the start and the goal state). Anything it does not cover or does not pass —
    bad input, a state outside the limits, infinite limits, a failed check — returns
    None, and the general path (ruckig) plans again and reports.
    """
    got = _rest_limits(robot, q_start, q_goal, v_max, a_max, j_max, speed_scale, soft_limits)
    if got is None or not got[4]:
        return None
    q0, q1, lim, pack, _, names = got
    K, breaks, coefs = jerk_rest(q0, q1, pack)
    if K <= 0:
        return None
    return assembled(breaks, coefs, names, lim, robot, "jerk")


def _quintic_rest_to_rest(
    robot, q_start, q_goal, duration, v_max, a_max, j_max, speed_scale, soft_limits
) -> Trajectory | None:
    """A rest-to-rest ``"quintic"`` plan in one compiled call, or None for the general path.

    :func:`~armature.trajectory._kernels.quintic_rest_plan` times, builds and checks the
    quintic as the general path does; what it does not cover or does not pass (bad input,
    a state outside the limits, a duration too short, no rate limit) returns None, and the
    general path plans again and reports.
    """
    T_req = 0.0
    if duration is not None:
        if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
            return None
        if not (isinstance(speed_scale, (int, float)) and speed_scale > 0):
            return None
        T_req = duration / speed_scale
    got = _rest_limits(robot, q_start, q_goal, v_max, a_max, j_max, speed_scale, soft_limits)
    if got is None:
        return None
    q0, q1, lim, pack, _, names = got
    out_b = np.empty(2)
    out_c = np.empty((1, 6, q0.size))
    T = quintic_rest_plan(q0, q1, pack, T_req, out_b, out_c)
    if T <= 0.0 or not _passes(out_b, out_c, q0, q1, lim, _NO_ATOL):
        return None
    return planned(out_b, out_c, names, lim, robot, "quintic")


_NO_ATOL = np.zeros(3)
_NO_ATOL.setflags(write=False)


def _passes(br, cf, q0, q1, lim: Limits, atol: FloatArray) -> bool:
    """Whether a rest-to-rest quintic passes :func:`check_trajectory`'s tests.

    The compiled tests :func:`check_trajectory` runs on a quintic plan (every limit,
    relative tolerance 1e-9; the start and goal at rest, :data:`STATE_RTOL` relative with
    the floors ``atol``), called here directly; False sends the plan to the general path,
    which checks again and reports what is broken.
    """
    dof = q0.size
    hi = np.empty((4, dof))
    lo = np.empty((4, dof))
    v, a, j = lim.velocity, lim.acceleration, lim.jerk
    if cf.shape[1] == 4:
        cubic_peaks(br, cf, hi, lo)
    else:
        poly_peaks(br, cf, 17, 4, hi, lo)
    if limit_violation(hi, lo, lim.lower, lim.upper, v, a, j, 1e-9):
        return False
    want = np.zeros((6, dof))
    want[0] = q0
    want[3] = q1
    return bool(boundary_violation(br, cf, hi, lo, want, lim.lower, lim.upper, v, a, j,
                                   STATE_RTOL, atol) < 0)  # fmt: skip


def _check_mimic_states(mim: MimicLimits, Q: FloatArray, names: tuple[str, ...]) -> None:
    from armature._errors import JointLimitError

    for k, n in enumerate(mim.names):
        s = int(mim.source[k])
        vals = mim.multiplier[k] * Q[:, s] + mim.offset[k]
        for v in vals:
            if v < mim.lower[k] - 1e-12 or v > mim.upper[k] + 1e-12:
                raise JointLimitError(
                    joint=n, value=float(v), lower=float(mim.lower[k]), upper=float(mim.upper[k])
                )


def _require(profile: str, lim: Limits, moving: NDArray[np.bool_], names: tuple[str, ...]):
    """Raise when a moving joint lacks a limit the profile needs to set a time."""
    need: list[tuple[str, FloatArray]]
    if profile == "jerk":
        need = [("velocity", lim.velocity)]
    elif profile == "trapezoid":
        need = [("velocity", lim.velocity), ("acceleration", lim.acceleration)]
    else:
        return
    for q, arr in need:
        for i in np.flatnonzero(moving & ~np.isfinite(arr)):
            raise LimitError(
                f"joint {names[i]!r} has no {q} limit (inf); profile {profile!r} needs one:"
                f" pass the {'v_max' if q == 'velocity' else 'a_max'} argument",
                joint=names[i],
                quantity=q,
                value=float(arr[i]),
                limit=None,
            )


def _segment(
    profile, q0, q1, v0, v1, a0, a1, lim: Limits, T_req, sync, names, *,
    at_rest: bool | None = None, from_rest: bool | None = None,
) -> Trajectory:  # fmt: skip
    dof = q0.size
    D = q1 - q0
    if at_rest is None:
        at_rest = not (v0.any() or v1.any() or a0.any() or a1.any())
    if from_rest is None:
        from_rest = not (v0.any() or a0.any())
    if at_rest and not any(D.tolist()):
        return _hold(q0, names, T_req or 0.0)
    if profile == "jerk":
        rt = ruckig_plan(q0, q1, v0, v1, a0, a1, lim.velocity, lim.acceleration, lim.jerk,
                         lower=lim.lower, upper=lim.upper, sync=sync, min_duration=T_req,
                         names=names, at_rest=at_rest)  # fmt: skip
        if T_req is not None and rt.duration > T_req * (1 + 1e-12):
            # ruckig takes the duration as a minimum and plans longer when it must
            # (the joint named: the slowest one from rest, the closed form's)
            Ti = min_time_jerk(D, lim.velocity, lim.acceleration, lim.jerk)
            _raise_duration(T_req, rt.duration, int(np.argmax(Ti)), names)
        if rt.duration <= 0.0:
            # a move below ruckig's time resolution: from rest to rest, the shortest
            # quintic (its peaks are far inside every limit at the 1 ns floor, and it starts
            # at q0 and ends at q1 exactly, which a hold at either cannot)
            if at_rest:
                Ti = min_time_quintic(D, lim.velocity, lim.acceleration, lim.jerk)
                T = _pick_duration(float(Ti.max()), T_req, Ti, names)
                return _poly("quintic", q0, q1, v0, v1, a0, a1, T, names).replace(profile="jerk")
            return _hold(q1, names, T_req or 0.0)
        br, cf = ruckig_pieces(rt, (q1, v1, a1), from_rest=from_rest)
        if at_rest:
            cf = _exact_rest_ends(br, cf, q0, q1, lim)
        return trusted(br, cf, names, profile="jerk")
    if profile == "trapezoid":
        Ti = min_time_trapezoid(D, lim.velocity, lim.acceleration)
        T_min = float(Ti.max())
        if T_min == 0.0:
            return _hold(q0, names, T_req or 0.0)
        T = _pick_duration(T_min, T_req, Ti, names)
        if sync == "phase":
            # one scalar LSPB s(t) in [0, 1] shared by all joints
            # a subnormal |D| overflows the ratio to inf: that joint sets no bound
            with np.errstate(divide="ignore", over="ignore"):
                vs = float(np.min(np.where(D != 0, lim.velocity / np.abs(D), np.inf)))
                as_ = float(np.min(np.where(D != 0, lim.acceleration / np.abs(D), np.inf)))
            Ts = float(min_time_trapezoid(1.0, vs, as_))
            if T_req is None:
                T = max(Ts, 1e-9)
            elif T < Ts:
                _raise_duration(T, Ts, int(np.argmax(Ti)), names)
            b, c = lspb_coefficients(0.0, 1.0, vs, as_, T)
            coefs = q0[None, None, :] * (np.arange(3) == 0)[None, :, None] + c[:, :, None] * D
            return Trajectory(b, coefs, names, profile="trapezoid")
        per = [lspb_coefficients(q0[i], q1[i], lim.velocity[i], lim.acceleration[i], T)
               for i in range(dof)]  # fmt: skip
        br, cf = merge_joints(per)
        return Trajectory(br, cf, names, profile="trapezoid")
    # cubic / quintic
    if at_rest:
        if profile == "cubic":
            Ti = min_time_cubic(D, lim.velocity, lim.acceleration)
        else:
            Ti = min_time_quintic(D, lim.velocity, lim.acceleration, lim.jerk)
        if np.all(D == 0):
            return _hold(q0, names, T_req or 0.0)
        free = (D != 0) & ~np.isfinite(lim.velocity) & ~np.isfinite(lim.acceleration)
        if profile == "quintic":
            free &= ~np.isfinite(lim.jerk)
        if T_req is None and np.any(free):
            _raise_no_rate_limit(names, int(np.flatnonzero(free)[0]))
        if T_req is not None and T_req < float(Ti.max()) * (1 - 1e-12):
            # too short: report the peak that breaks its limit (joint, quantity, value)
            check_trajectory(_poly(profile, q0, q1, v0, v1, a0, a1, T_req, names), lim,
                             None, check_jerk=profile == "quintic")  # fmt: skip
        T = _pick_duration(float(Ti.max()), T_req, Ti, names)
        return _poly(profile, q0, q1, v0, v1, a0, a1, T, names)
    if T_req is not None:
        return _poly(profile, q0, q1, v0, v1, a0, a1, T_req, names)
    T = _min_poly_time(profile, q0, q1, v0, v1, a0, a1, lim, names)
    return _poly(profile, q0, q1, v0, v1, a0, a1, T, names)


def _exact_rest_ends(
    br: FloatArray, cf: FloatArray, q0: FloatArray, q1: FloatArray, lim: Limits
) -> FloatArray:
    """A rest-to-rest ruckig profile made to end at ``q1`` to rounding.

    ruckig meets a target position to its own absolute precision (~1e-8): a time-synchronised
    joint of a move below ~1e-6 ends that far off, which is most of such a move. Scaling
    the joint's motion about ``q0`` by ``s = (q1 - q0) / (q(T) - q0)`` ends it exactly and
    keeps rest at both ends; its velocity, acceleration and jerk scale by ``|s|``, so a
    joint with ``|s| > 1`` is scaled only where its peaks stay within the limits.

    Args:
        br: Breakpoints, shape (K + 1,).
        cf: Ascending cubic coefficients, shape (K, 4, dof).
        q0: Start positions, shape (dof,).
        q1: Goal positions, shape (dof,).
        lim: The limits.

    Returns:
        ``cf``, or a corrected copy.
    """
    tau = float(br[-1] - br[-2])
    last = cf[-1]
    end = ((last[3] * tau + last[2]) * tau + last[1]) * tau + last[0]
    moved = end - q0
    D = q1 - q0
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(moved != 0.0, D / moved, 1.0)
    fix = (end != q1) & (moved != 0.0) & np.isfinite(s) & (s > 0)
    if not fix.any():
        return cf
    if np.any(fix & (s > 1.0)):
        traj = Trajectory(br, cf, tuple(f"j{i}" for i in range(q0.size)))
        hi, lo = all_peaks(traj, 4)
        pk = np.maximum(np.abs(hi), np.abs(lo))
        ok = (
            (s * pk[1] <= lim.velocity)
            & (s * pk[2] <= lim.acceleration)
            & (s * pk[3] <= lim.jerk)
            & (q0 + s * (hi[0] - q0) <= lim.upper)
            & (q0 + s * (lo[0] - q0) >= lim.lower)
        )
        fix &= (s <= 1.0) | ok
    out = cf.copy()
    i = np.flatnonzero(fix)
    out[:, 0, i] = q0[i] + s[i] * (cf[:, 0, i] - q0[i])
    out[:, 1:, i] *= s[i]
    return out


def _raise_no_rate_limit(names, i: int) -> None:
    raise LimitError(
        f"joint {names[i]!r} has neither a velocity nor an acceleration limit: pass"
        " v_max / a_max or a duration",
        joint=names[i], quantity="velocity", value=float("inf"), limit=None,
    )  # fmt: skip


def _poly(profile, q0, q1, v0, v1, a0, a1, T, names) -> Trajectory:
    if profile == "cubic":
        c = cubic_coefficients(q0, q1, v0, v1, T)
    else:
        c = quintic_coefficients(q0, q1, v0, v1, a0, a1, T)
    return Trajectory(np.array([0.0, T]), c[None], names, profile=profile)


def _hold(q0, names, T) -> Trajectory:
    T = max(float(T), 1e-9)
    return Trajectory(np.array([0.0, T]), q0[None, None, :], names, profile="hold")


def _pick_duration(T_min: float, T_req: float | None, Ti: FloatArray, names) -> float:
    # a floor of 1 ns keeps T³ (quintic/cubic coefficients) representable for moves of
    # subnormal size; for any real move the minimum is far above it
    T_min = max(T_min, 1e-9)
    if T_req is None:
        return T_min
    if T_req < T_min * (1 - 1e-12):
        _raise_duration(T_req, T_min, int(np.argmax(Ti)), names)
    return T_req


def _raise_duration(T: float, T_min: float, i: int, names) -> None:
    raise LimitError(
        f"duration {T:.6g} s is shorter than joint {names[i]!r} needs ({T_min:.6g} s) within"
        " its limits",
        joint=names[i],
        quantity="duration",
        value=float(T),
        limit=float(T_min),
    )


def _feasible(traj: Trajectory, lim: Limits, order: int) -> bool:
    # every order's extremes in one compiled call (the scan below calls this ~10³ times)
    hi, lo = all_peaks(traj, order + 1)
    for k, bound in ((1, lim.velocity), (2, lim.acceleration), (3, lim.jerk)):
        if k > order:
            break
        if np.any(np.maximum(np.abs(hi[k]), np.abs(lo[k])) > bound * (1 + 1e-10)):
            return False
    return bool(np.all(hi[0] <= lim.upper + 1e-12) and np.all(lo[0] >= lim.lower - 1e-12))


def _min_poly_time(profile, q0, q1, v0, v1, a0, a1, lim: Limits, names) -> float:
    """Smallest T whose polynomial meets the limits: geometric scan, then bisection."""
    order = 3 if profile == "quintic" else 2
    D = np.abs(q1 - q0)
    with np.errstate(divide="ignore", invalid="ignore"):
        lb = np.nan_to_num(
            np.concatenate([D / lim.velocity, np.abs(v1 - v0) / lim.acceleration]), nan=0.0
        )
    T = max(float(lb.max()), 1e-4)
    bad = T
    # With boundary velocities the feasible durations can be a narrow window (too short
    # breaks acceleration, too long overshoots the position range), so the scan is fine:
    # 2% steps, over 12 decades.
    for _ in range(1400):
        if _feasible(_poly(profile, q0, q1, v0, v1, a0, a1, T, names), lim, order):
            break
        bad = T
        T *= 1.02
    else:
        # nothing fits; report what the slowest timing tried still breaks (an overshoot of
        # the position range, typically): check_trajectory names joint, quantity and value
        check_trajectory(_poly(profile, q0, q1, v0, v1, a0, a1, bad, names), lim, None,
                         check_jerk=order == 3)  # fmt: skip
        raise LimitError(
            "no polynomial timing meets the limits with these boundary velocities",
            joint=names[int(np.argmax(np.abs(v0) + np.abs(v1)))], quantity="velocity",
        )  # fmt: skip
    good = T
    if bad < good:
        for _ in range(60):
            mid = 0.5 * (bad + good)
            if _feasible(_poly(profile, q0, q1, v0, v1, a0, a1, mid, names), lim, order):
                good = mid
            else:
                bad = mid
            if good - bad < 1e-12 * good:
                break
    return good


def _stretch_to(traj: Trajectory, T_req: float, names, lim: Limits) -> Trajectory:
    if T_req < traj.duration * (1 - 1e-12):
        hi, lo = peaks(traj, 1)
        i = int(np.argmax(np.maximum(np.abs(hi), np.abs(lo)) / lim.velocity))
        _raise_duration(T_req, traj.duration, i, names)
    return traj.scaled(T_req / traj.duration)


def _via_chain(profile: str, Q: FloatArray, lim: Limits, names) -> Trajectory:
    dQ = np.diff(Q, axis=0)
    if profile == "jerk":
        seg = np.array([min_time_jerk(d, lim.velocity, lim.acceleration, lim.jerk).max()
                        for d in dQ])  # fmt: skip
    elif profile == "cubic":
        seg = np.array([min_time_cubic(d, lim.velocity, lim.acceleration).max() for d in dQ])
    else:
        seg = np.array(
            [min_time_quintic(d, lim.velocity, lim.acceleration, lim.jerk).max() for d in dQ]
        )
    seg = np.maximum(np.nan_to_num(seg, posinf=1.0), 1e-6)
    V = via_velocities(Q, seg, lim.velocity)
    zero = np.zeros(Q.shape[1])
    last_error: LimitError | None = None
    for shrink in (1.0, 0.5, 0.25, 0.0):
        Vs = V * shrink
        try:
            parts = []
            for k in range(len(Q) - 1):
                if np.all(dQ[k] == 0) and not np.any(Vs[k]) and not np.any(Vs[k + 1]):
                    continue
                parts.append(_segment(profile, Q[k], Q[k + 1], Vs[k], Vs[k + 1], zero, zero,
                                      lim, None, "time", names))  # fmt: skip
            traj = concatenate(parts) if parts else _hold(Q[0], names, 0.0)
            check_trajectory(traj, lim, None, check_jerk=profile != "cubic")
            return traj
        except LimitError as exc:
            last_error = exc
    raise last_error  # type: ignore[misc]  # the loop ran at least once
