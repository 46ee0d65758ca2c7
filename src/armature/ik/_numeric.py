"""The IK entry point: closed form when the geometry allows, else damped least squares."""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import InputError
from armature.ik import _kernels as K
from armature.ik._closed import _as_q0, _cf_call, cached_analysis
from armature.ik._result import IKBatchResult, IKResult
from armature.model._robot import Robot

__all__ = ["ik"]

_REASONS = {
    K.REASON_OK: "converged",
    K.REASON_BUDGET: "did not converge within the iteration and restart budget",
    K.REASON_LIMITS: "did not converge: the best configuration presses against joint limits",
}

# keep iterates this far inside the limits, so that every success is strictly inside
_MARGIN = 1e-9


def _strict_bounds(robot: Robot) -> tuple[NDArray, NDArray, NDArray]:
    lo = robot._lower
    hi = robot._upper
    span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    m = np.minimum(_MARGIN * np.maximum(span, 1.0), 0.25 * span)
    lo_s = np.ascontiguousarray(lo + m)
    hi_s = np.ascontiguousarray(hi - m)
    types = robot.joint_types
    wrap = np.array(
        [1.0 if (t == "continuous" or (t == "revolute" and not np.isfinite(lo[i]))) else 0.0
         for i, t in enumerate(types)]
    )  # fmt: skip
    return lo_s, hi_s, wrap


def _as_mask(mask: ArrayLike | None) -> NDArray[np.float64]:
    if mask is None:
        return np.ones(6)
    m = np.ascontiguousarray(mask, dtype=np.float64)
    if m.shape != (6,):
        raise InputError("mask", f"expected 6 weights [x, y, z, rx, ry, rz], got shape {m.shape}")
    if not np.isfinite(m).all() or (m < 0).any() or not m.any():
        raise InputError("mask", "weights must be finite, non-negative and not all zero")
    return m


def _parse_config(config: str | tuple[str, ...] | None) -> tuple[str, ...] | None:
    if config is None:
        return None
    words = config.split(",") if isinstance(config, str) else list(config)
    return tuple(w.strip().lower() for w in words)


_ALIASES = {
    "front": "front", "back": "back", "right": "right", "left": "left",
    "above": "above", "up": "above", "below": "below", "down": "below",
}  # fmt: skip


def _matches(label: tuple[str, ...], want: tuple[str, ...]) -> bool:
    for i, w in enumerate(want):
        if i >= len(label) or w in ("", "*", "any"):
            continue
        have = label[i]
        if i == 1:  # elbow: up/down are aliases of above/below
            w = _ALIASES.get(w, w)
        if have != w:
            return False
    return True


def ik(  # noqa: PLR0913
    robot: Robot,
    T_target: ArrayLike,
    q0: ArrayLike | None = None,
    *,
    config: str | tuple[str, ...] | None = None,
    tol_pos: float = 1e-6,
    tol_rot: float = 1e-6,
    mask: ArrayLike | None = None,
    max_iter: int = 50,
    max_restarts: int = 100,
    time_budget: float | None = None,
    seed: int = 0,
    nullspace: float = 0.1,
    solver: str = "auto",
    max_step: float = 1.0,
) -> IKResult | IKBatchResult:
    """Solve inverse kinematics for one target (4, 4) or a batch (N, 4, 4).

    With ``solver="auto"``, a robot with a closed form (see :func:`analyze`) gets the
    closed-form solution nearest ``q0``, or the nearest one whose configuration labels match
    ``config`` (e.g. ``"right,above,down"``; ``"*"`` leaves a slot free). Every other case
    (masks, 7-DOF arms, other geometries) uses the numeric solver: Levenberg–Marquardt /
    damped least squares with the damping scaled by the error, iterates kept strictly
    inside the joint limits, continuous joints wrapped to [−π, π), random restarts inside
    the limits until ``max_restarts`` or ``time_budget`` is spent, and for 7+ DOF a
    null-space motion toward ``q0``. Results are deterministic for a given ``seed``;
    ``q0`` is never modified. Failure is a result with a ``reason``, never an exception.

    Args:
        robot: A serial robot.
        T_target: Target ``T_world_tool``, shape (4, 4) or (N, 4, 4).
        q0: Start / reference [rad | m], shape (dof,) or (N, dof); default the midpoint
            of the limits (0 for unbounded joints).
        config: Closed-form configuration to select (arm, elbow, wrist words).
        tol_pos: Position tolerance [m].
        tol_rot: Rotation tolerance [rad].
        mask: Weights of the error rows [x, y, z, rx, ry, rz] (base axes), shape (6,);
            e.g. ``[1, 1, 1, 0, 0, 0]`` for position only, ``[1, 1, 1, 1, 1, 0]`` for a
            free yaw. Zero rows are not checked.
        max_iter: Iterations per start.
        max_restarts: Random restarts after the first start.
        time_budget: Wall-clock budget [s]; when given, restarts continue until it is
            spent (at least one start is always made).
        seed: Seed of the restarts.
        nullspace: Gain of the null-space motion toward q0 for 7+ DOF (0 disables).
        solver: ``"auto"``, ``"closed-form"`` or ``"numeric"``.
        max_step: Largest change of one joint per iteration [rad | m].

    Returns:
        :class:`IKResult` for one target, :class:`IKBatchResult` for (N, 4, 4).

    Raises:
        InputError: Bad shapes, non-finite inputs, bad tolerances or mask.
        UnreachableError: ``solver="closed-form"`` on a robot without one.
    """
    Tt = np.asarray(T_target, dtype=np.float64)
    batch = Tt.ndim == 3
    if Tt.shape[-2:] != (4, 4) or Tt.ndim not in (2, 3):
        raise InputError("T_target", f"expected shape (4, 4) or (N, 4, 4), got {Tt.shape}")
    if not np.isfinite(Tt).all():
        raise InputError("T_target", "non-finite entries")
    if not (tol_pos > 0 and tol_rot > 0):
        raise InputError("tol_pos, tol_rot", "tolerances must be positive")
    if max_iter < 1 or max_restarts < 0:
        raise InputError("max_iter, max_restarts", "need max_iter >= 1, max_restarts >= 0")
    if solver not in ("auto", "closed-form", "numeric"):
        raise InputError("solver", f"must be 'auto', 'closed-form' or 'numeric', not {solver!r}")
    m = _as_mask(mask)
    model = robot.require_chain()
    dof = robot.dof
    if q0 is None:
        lo, hi = robot._lower, robot._upper
        mid = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), 0.0)
        Q0 = np.broadcast_to(mid, (Tt.shape[0], dof) if batch else (dof,))
    else:
        Q0 = np.asarray(q0, dtype=np.float64)
        want = (Tt.shape[0], dof) if batch else (dof,)
        if Q0.shape == (dof,) and batch:
            Q0 = np.broadcast_to(Q0, want)
        if Q0.shape != want:
            raise InputError("q0", f"expected shape {want}, got {Q0.shape}")
        if not np.isfinite(Q0).all():
            raise InputError("q0", "non-finite entries")
    use_cf = False
    if solver != "numeric" and mask is None and dof == 6:
        a = cached_analysis(robot)
        use_cf = a.solvable and a._closed is not None
        if solver == "closed-form" and not use_cf:
            from armature._errors import UnreachableError

            raise UnreachableError(f"{robot.name}: no closed form ({a.reason})")
    elif solver == "closed-form":
        from armature._errors import UnreachableError

        raise UnreachableError(f"{robot.name}: closed form needs a 6R arm without a mask")
    if use_cf:
        if batch:
            return _cf_batch(robot, Tt, Q0, config, tol_pos, tol_rot)
        return _cf_one(robot, np.ascontiguousarray(Tt), _as_q0(robot, Q0), config, tol_pos,
                       tol_rot)  # fmt: skip
    lo_s, hi_s, wrap = _strict_bounds(robot)
    args = (model, lo_s, hi_s, wrap)
    if not batch:
        q_out = np.empty(dof)
        info = np.zeros(K.INFO_WIDTH)
        q0c = np.array(Q0, dtype=np.float64)  # a private copy: q0 is never modified
        Tc = np.ascontiguousarray(Tt)
        if time_budget is None:
            K.lm_solve(*args, Tc, q0c, m, tol_pos, tol_rot, max_iter, 0, 1 + max_restarts,
                       seed, nullspace, max_step, q_out, info)  # fmt: skip
        else:
            t_end = time.perf_counter() + time_budget
            start, iters = 0, 0
            chunk = 4
            while True:
                K.lm_solve(*args, Tc, q0c, m, tol_pos, tol_rot, max_iter, start,
                           start + chunk, seed, nullspace, max_step, q_out, info)  # fmt: skip
                iters += int(info[K.INFO_ITERS])
                start += chunk
                if info[K.INFO_SUCCESS] or time.perf_counter() >= t_end:
                    break
            info[K.INFO_ITERS] = iters
        q_out.setflags(write=False)
        return IKResult(
            q=q_out,
            success=bool(info[K.INFO_SUCCESS]),
            position_error=float(info[K.INFO_POS]),
            rotation_error=float(info[K.INFO_ROT]),
            iterations=int(info[K.INFO_ITERS]),
            solver="numeric",
            reason=_REASONS[int(info[K.INFO_REASON])],
            attempts=int(info[K.INFO_ATTEMPTS]),
        )
    N = Tt.shape[0]
    Ts = np.ascontiguousarray(Tt)
    Q0c = np.array(Q0, dtype=np.float64)  # contiguous, writable: one specialisation
    Q = np.zeros((N, dof))
    infos = np.zeros((N, K.INFO_WIDTH))
    todo = np.arange(N, dtype=np.int64)
    if time_budget is None:
        K.lm_batch(*args, Ts, Q0c, todo, m, tol_pos, tol_rot, max_iter, 0, 1 + max_restarts,
                   seed, nullspace, max_step, Q, infos)  # fmt: skip
    else:
        t_end = time.perf_counter() + time_budget
        start, chunk = 0, 4
        total_it = np.zeros(N)
        while todo.size:
            K.lm_batch(*args, Ts, Q0c, todo, m, tol_pos, tol_rot, max_iter, start,
                       start + chunk, seed, nullspace, max_step, Q, infos)  # fmt: skip
            total_it[todo] += infos[todo, K.INFO_ITERS]
            start += chunk
            todo = todo[infos[todo, K.INFO_SUCCESS] == 0]
            if time.perf_counter() >= t_end:
                break
        infos[:, K.INFO_ITERS] = total_it
    Q.setflags(write=False)
    return IKBatchResult(
        q=Q,
        success=infos[:, K.INFO_SUCCESS] != 0,
        position_error=infos[:, K.INFO_POS].copy(),
        rotation_error=infos[:, K.INFO_ROT].copy(),
        iterations=infos[:, K.INFO_ITERS].astype(np.int64),
        solver="numeric",
        reason=tuple(_REASONS[int(r)] for r in infos[:, K.INFO_REASON]),
        attempts=infos[:, K.INFO_ATTEMPTS].astype(np.int64),
    )


def _cf_one(robot, T, q0, config, tol_pos, tol_rot):  # type: ignore[no-untyped-def]
    a = cached_analysis(robot)
    cf = a._closed
    want = _parse_config(config)
    S = _cf_call(robot, a, T, q0, 2, 1e-9, float(q0[cf.qmap[3]]))
    pick = -1
    for i in range(len(S)):
        if want is None or _matches(S.config[i], want):
            pick = i
            break
    if pick < 0:
        reason = S.reason or f"no solution with configuration {','.join(want or ())}"
        if S.reason == "" and len(S):
            have = sorted({",".join(c) for c in S.config})
            reason += f" (available: {'; '.join(have)})"
        q = np.array(q0, dtype=np.float64)
        q.setflags(write=False)
        from armature.kinematics import fk

        Tq = fk(robot, q)
        ep = float(np.linalg.norm(Tq[:3, 3] - T[:3, 3]))
        c = float(np.clip(0.5 * (np.trace(Tq[:3, :3].T @ T[:3, :3]) - 1.0), -1.0, 1.0))
        return IKResult(q, False, ep, float(np.arccos(c)), 0, "closed-form", reason, None)
    q = np.array(S.q[pick])
    q.setflags(write=False)
    ok = S.position_error[pick] <= tol_pos and S.rotation_error[pick] <= tol_rot
    reason = "closed form" + (" (singular: one of a one-parameter family)" if S.singular else "")
    return IKResult(q, bool(ok), float(S.position_error[pick]), float(S.rotation_error[pick]), 0,
                    "closed-form", reason if ok else "closed form above tolerance",
                    S.config[pick])  # fmt: skip


def _cf_batch(robot, Ts, Q0, config, tol_pos, tol_rot):  # type: ignore[no-untyped-def]
    N = Ts.shape[0]
    dof = robot.dof
    if config is not None:  # configuration selection: one target at a time
        rs = [
            _cf_one(
                robot,
                np.ascontiguousarray(Ts[i]),
                np.ascontiguousarray(Q0[i]),
                config,
                tol_pos,
                tol_rot,
            )  # fmt: skip
            for i in range(N)
        ]
        Q = np.array([r.q for r in rs]).reshape(N, dof)
        Q.setflags(write=False)
        z = np.zeros(N, dtype=np.int64)
        return IKBatchResult(
            Q, np.array([r.success for r in rs], dtype=bool),
            np.array([r.position_error for r in rs]), np.array([r.rotation_error for r in rs]),
            z, "closed-form", tuple(r.reason for r in rs), z + 1,
        )  # fmt: skip
    a = cached_analysis(robot)
    cf = a._closed
    Q = np.empty((N, dof))
    err = np.empty((N, 2))
    n = np.empty(N, dtype=np.int64)
    code = np.empty(N, dtype=np.int64)
    K.cf_batch(
        cf.kind, cf.rev, cf.H, cf.P, cf.X, cf.Minv, cf.qmap, cf.mult, cf.off, robot._chain,
        robot._lower, robot._upper, np.ones(dof), cf.qtemplate, np.ascontiguousarray(Ts),
        np.array(Q0, dtype=np.float64), 1e-9, 8, Q, err, n, code,
    )  # fmt: skip
    succ = (n > 0) & (err[:, 0] <= tol_pos) & (err[:, 1] <= tol_rot)
    reasons = tuple(
        "closed form" if s else "no closed-form solution inside the workspace and limits"
        for s in succ
    )
    Q.setflags(write=False)
    z = np.zeros(N, dtype=np.int64)
    return IKBatchResult(Q, succ, err[:, 0], err[:, 1], z, "closed-form", reasons, z + 1)
