"""The IK entry point: closed form when the geometry allows, else damped least squares."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._checks import as_poses, check_pose
from armature._errors import InputError, UnreachableError
from armature.ik import _cf_kernels as CK
from armature.ik import _kernels as K
from armature.ik._closed import (
    ClosedFormSolver,
    closed_form,
    entry_of,
    input_error,
    solve_all,
)
from armature.ik._config import matches, parse_config
from armature.ik._layout import NEAREST_EXTRA
from armature.ik._result import (
    _REASON_LIMITS,
    _REASON_NEAR,
    _REASON_NONE,
    IKBatchResult,
    IKResult,
    IKStatus,
    _batch_result,
    _result,
)
from armature.kinematics._fk import BatchDispatch
from armature.kinematics._kernels import entry, ready
from armature.kinematics._layout import CODE, HEAD, MULT, N_RECORDS, QINDEX, REC, JointCode
from armature.model._robot import Robot

__all__ = ["ik"]

_REASONS = {
    K.REASON_OK: "converged",
    K.REASON_BUDGET: "did not converge within the iteration and restart budget",
    K.REASON_LIMITS: "did not converge: the best configuration presses against joint limits",
}

_STATUS = {
    K.REASON_OK: IKStatus.SOLVED,
    K.REASON_BUDGET: IKStatus.BUDGET,
    K.REASON_LIMITS: IKStatus.LIMITS,
}
_SOLVED = IKStatus.SOLVED
_SINGULAR = IKStatus.SINGULAR
_UNREACHABLE = IKStatus.UNREACHABLE
_LIMITS = IKStatus.LIMITS

# keep iterates this far inside the limits, so that every success is strictly inside
_MARGIN = 1e-9


_ndarray = np.ndarray
_F64 = np.dtype(np.float64)
_SHAPE_T = (4, 4)
# each closed-form family's compiled ``nearest`` entry point (index: KIND_*), on first use
_NEAREST: list = [None, None, None, None]  # type: ignore[type-arg]
_ONES = np.ones(6)
_ONES.setflags(write=False)
# defaults of the numeric solver's options (None in the signature: "not given")
_MAX_ITER = 50
_MAX_RESTARTS = 100
_SEED = 0
_NULLSPACE = 0.0
_MAX_STEP = 1.0
_SEED_BOUND = 2**53
_SOLVERS = {"auto": "auto", "closed": "closed", "closed-form": "closed", "numeric": "numeric"}


@dataclass(frozen=True, slots=True)
class NumericBounds:
    """What the numeric solver derives from a robot once (held by it: :meth:`Robot.derived`).

    Attributes:
        lower: Limits moved strictly inside by a margin [rad | m], shape (dof,), read-only.
        upper: As ``lower``.
        wrap: 1.0 for joints wrapped to [−π, π) (continuous, unbounded revolute), (dof,).
        mid: The default q0: the middle of each range, 0 for unbounded joints, (dof,).
        packed: ``lower``, ``upper``, ``wrap`` and each joint's period (the pose's, in
            rad; 0 where none is known) as the kernels' bounds block (``K.BOUND_ROWS``,
            dof) (rows ``K.BOUND_*``).
    """

    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    wrap: NDArray[np.float64]
    mid: NDArray[np.float64]
    packed: NDArray[np.float64]


def numeric_bounds(robot: Robot) -> NumericBounds:
    """The robot's :class:`NumericBounds`, built once."""
    return robot.derived("ik.numeric", _build_bounds)


def _build_bounds(robot: Robot) -> NumericBounds:
    lo_s, hi_s, wrap = _strict_bounds(robot)
    lo, hi = robot._lower, robot._upper
    fin = np.isfinite(lo) & np.isfinite(hi)
    mid = np.where(fin, 0.5 * (np.where(fin, lo, 0.0) + np.where(fin, hi, 0.0)), 0.0)
    packed = np.empty((K.BOUND_ROWS, robot.dof))
    packed[K.BOUND_LO], packed[K.BOUND_HI], packed[K.BOUND_WRAP] = lo_s, hi_s, wrap
    packed[K.BOUND_PERIOD] = _periods(robot)
    for a in (lo_s, hi_s, wrap, mid, packed):
        a.setflags(write=False)
    return NumericBounds(lo_s, hi_s, wrap, mid, packed)


_REVOLUTE_CODES = frozenset(
    float(c) for c in (JointCode.REVOLUTE, JointCode.REVOLUTE_X, JointCode.REVOLUTE_Y,
                       JointCode.REVOLUTE_Z)
)  # fmt: skip


def _periods(robot: Robot) -> NDArray[np.float64]:
    """The pose's period in each joint [rad], shape (dof,).

    2π / |mult| where the joint drives exactly one revolute record of the chain; 0 (none
    known) for prismatic joints, a joint that drives several records (mimic joints), and a
    tree without a tip.
    """
    period = np.zeros(robot.dof)
    chain = robot._chain
    if chain is None:
        return period
    count = np.zeros(robot.dof, dtype=np.int64)
    for k in range(int(chain[N_RECORDS])):
        rec = HEAD + REC * k
        i = int(chain[rec + QINDEX])
        m = float(chain[rec + MULT])
        count[i] += 1
        if chain[rec + CODE] in _REVOLUTE_CODES and m != 0.0:
            period[i] = 2.0 * np.pi / abs(m)
    period[count != 1] = 0.0
    return period


def _fast(robot: Robot) -> tuple[ClosedFormSolver | None, NDArray[np.float64]]:
    """(the 6R closed-form solver or None, the default q0): the single call's one lookup."""
    return robot.derived("ik.fast", _build_fast)


def _build_fast(robot: Robot) -> tuple[ClosedFormSolver | None, NDArray[np.float64]]:
    sv = closed_form(robot).solver if robot.dof == 6 else None
    return sv, numeric_bounds(robot).mid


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


def _as_mask(mask: ArrayLike | None) -> NDArray[np.float64] | None:
    """The mask's weights, or None for no mask (all ones is no mask)."""
    if mask is None:
        return None
    m = np.ascontiguousarray(mask, dtype=np.float64)
    if m.shape != (6,):
        raise InputError("mask", f"expected 6 weights [x, y, z, rx, ry, rz], got shape {m.shape}")
    if not np.isfinite(m).all() or (m < 0).any() or not m.any():
        raise InputError("mask", "weights must be finite, non-negative and not all zero")
    return None if (m == 1.0).all() else m


def ik(  # noqa: PLR0913, PLR0912, PLR0915
    robot: Robot,
    T_target: ArrayLike,
    q0: ArrayLike | None = None,
    *,
    config: str | tuple[str, ...] | None = None,
    tol_pos: float = 1e-6,
    tol_rot: float = 1e-6,
    mask: ArrayLike | None = None,
    max_iter: int | None = None,
    max_restarts: int | None = None,
    time_budget: float | None = None,
    seed: int | None = None,
    nullspace: float | None = None,
    nullspace_goal: str | None = None,
    solver: str = "auto",
    max_step: float | None = None,
) -> IKResult | IKBatchResult:
    """Solve inverse kinematics for one target (4, 4) or a batch (N, 4, 4).

    ``ik`` validates its inputs, then calls one solver. ``solver="closed"`` is the closed
    form (see :func:`analyze`): the solution nearest ``q0``, or the nearest one whose
    configuration labels match ``config`` (words such as ``"right,above,noflip"``, ``"*"``
    leaving a slot free, or the Robotics Toolbox's letters such as ``"run"``; see
    :func:`parse_config`). ``solver="numeric"`` is Levenberg–Marquardt / damped least
    squares with the damping scaled by the error, iterates kept strictly inside the joint
    limits, continuous joints wrapped to [−π, π), random restarts inside the limits until
    ``max_restarts`` or ``time_budget`` is spent, and for redundant arms an optional
    self-motion toward ``q0`` or away from the limits. ``solver="auto"`` (the default) is
    the closed form where the robot has one and no mask is given, else the numeric solver;
    where the closed form finds no solution without proving the pose out of reach (a
    subproblem missing by less than its proof margin, a singular family, an FK check
    failing) and no ``config`` is asked for, the numeric solver takes over from ``q0``, and
    the result's ``solver`` says so: ``"numeric (closed form: <why it gave up>)"``.

    An option the chosen solver does not use is an error, not ignored: ``config`` on the
    numeric path; ``max_iter``, ``max_restarts``, ``time_budget``, ``seed``, ``nullspace``,
    ``nullspace_goal`` and ``max_step`` on the closed-form path (``solver="closed"``, or
    ``config`` given). Results are deterministic for a given ``seed``; ``q0`` is never
    modified. Failure is a result (``status``, ``reason``), never an exception.

    Args:
        robot: A serial robot.
        T_target: Target pose of the tool in the world frame, ``T_world_tool`` (base and
            tool transforms applied, as :func:`armature.kinematics.fk` returns it), shape
            (4, 4) or (N, 4, 4).
        q0: Start / reference [rad | m], shape (dof,) or (N, dof); default the midpoint
            of the limits (0 for unbounded joints).
        config: Closed-form configuration to select (arm, elbow, wrist words or letters;
            see :func:`parse_config`); closed form only, no numeric fallback.
        tol_pos: Position tolerance [m].
        tol_rot: Rotation tolerance [rad].
        mask: Weights of the error rows [x, y, z, rx, ry, rz] (base axes), shape (6,);
            e.g. ``[1, 1, 1, 0, 0, 0]`` for position only, ``[1, 1, 1, 1, 1, 0]`` for a
            free yaw. Zero rows are not checked; all ones is the same as no mask. Any
            other mask needs the numeric solver.
        max_iter: Iterations per start (numeric; default 50).
        max_restarts: Random restarts after the first start (numeric; default 100).
        time_budget: Wall-clock budget [s] (numeric); when given, restarts continue until
            it is spent (at least one start is always made).
        seed: Seed of the restarts (numeric; default 0).
        nullspace: Redundancy resolution (numeric) for arms with more joints than the
            (masked) task has rows: after convergence, steps of this gain (0..1, e.g. 0.5)
            along the self-motion toward ``nullspace_goal``, each kept only if the pose
            stays within the tolerances (so it never costs a solution; it costs time).
            Default 0: off.
        nullspace_goal: ``"q0"`` (default: the solution nearest q0 on its self-motion) or
            ``"limits"`` (away from the joint limits, toward the middle of each range).
        solver: ``"auto"``, ``"closed"`` (``"closed-form"`` is the same) or ``"numeric"``.
        max_step: Largest change of one joint per iteration [rad | m] (numeric; default 1).

    Returns:
        :class:`IKResult` for one target, :class:`IKBatchResult` for (N, 4, 4).

    Raises:
        InputError: Bad shapes, a target that is not a pose (see
            :func:`armature._checks.as_pose`), non-finite q0, bad tolerances or mask, an
            unknown solver, or an option the chosen solver does not use.
        UnreachableError: ``solver="closed"`` on a robot without a closed form.
    """
    if (  # fast path: one float64 target, the numeric solver (checks in the kernel)
        solver == "numeric"
        and T_target.__class__ is _ndarray
        and mask is None
        and config is None
        and time_budget is None
        and T_target.dtype is _F64  # type: ignore[union-attr]
        and T_target.shape == _SHAPE_T  # type: ignore[union-attr]
    ):
        r = _lm_fast(robot, T_target, q0, _fast_options(tol_pos, tol_rot, max_iter,
                     max_restarts, seed, nullspace, nullspace_goal, max_step))  # fmt: skip
        if r is not None:
            return r
    elif (  # fast path: a few float64 targets, the numeric solver (checks in the kernel)
        solver == "numeric"
        and T_target.__class__ is _ndarray
        and mask is None
        and config is None
        and time_budget is None
        and T_target.dtype is _F64  # type: ignore[union-attr]
        and T_target.ndim == 3  # type: ignore[union-attr]
        and 0 < T_target.shape[0] <= _FEW_TARGETS  # type: ignore[union-attr]
        and T_target.shape[1:] == _SHAPE_T  # type: ignore[union-attr]
    ):
        B = _lm_few(robot, T_target, q0, _fast_options(tol_pos, tol_rot, max_iter,
                    max_restarts, seed, nullspace, nullspace_goal, max_step))  # fmt: skip
        if B is not None:
            return B
    elif (  # fast path: one float64 target, auto, no mask / config (checks in the kernel)
        T_target.__class__ is _ndarray
        and mask is None
        and config is None
        and solver == "auto"
        and T_target.dtype is _F64  # type: ignore[union-attr]
        and T_target.shape == _SHAPE_T  # type: ignore[union-attr]
        and tol_pos > 0
        and tol_rot > 0
        and (max_iter is None or max_iter >= 1)
        and (max_restarts is None or max_restarts >= 0)
        and (nullspace_goal is None or nullspace_goal == "q0")
    ):
        # the robot's own derived data, read directly: Robot.derived's call and try cost
        # ~0.1 µs of a ~5 µs call
        got = robot._derived.get("ik.fast")
        sv, mid = _fast(robot) if got is None else got
        if sv is not None:
            if q0 is None:
                q = mid
            elif q0.__class__ is _ndarray and q0.dtype is _F64 and q0.shape == robot._qshape:  # type: ignore[union-attr]
                q = q0  # type: ignore[assignment]
            else:
                q = None
            if q is not None:
                r = _cf_one(robot, sv, T_target, q, None, tol_pos, tol_rot)
                st = r.status
                if st is _SOLVED or st is _SINGULAR or st is _UNREACHABLE or st is _LIMITS:
                    return r
                # the closed form gave up without a proof: the numeric solver from q0
                opts = _numeric_options(tol_pos, tol_rot, max_iter, max_restarts, seed,
                                        nullspace, None, max_step)  # fmt: skip
                return _fallback(r, _lm_one(robot, numeric_bounds(robot), T_target, q, _ONES,
                                            opts, time_budget))  # fmt: skip
        elif time_budget is None:  # no closed form: the numeric solver's own fast path
            r = _lm_fast(robot, T_target, q0, _fast_options(tol_pos, tol_rot, max_iter,
                         max_restarts, seed, nullspace, nullspace_goal, max_step))  # fmt: skip
            if r is not None:
                return r
    elif (  # fast path: a few float64 targets, the same conditions (checks in the kernel)
        T_target.__class__ is _ndarray
        and mask is None
        and config is None
        and solver == "auto"
        and T_target.dtype is _F64  # type: ignore[union-attr]
        and T_target.ndim == 3  # type: ignore[union-attr]
        and 0 < T_target.shape[0] <= _FEW_TARGETS  # type: ignore[union-attr]
        and T_target.shape[1:] == _SHAPE_T  # type: ignore[union-attr]
        and tol_pos > 0
        and tol_rot > 0
        and (max_iter is None or max_iter >= 1)
        and (max_restarts is None or max_restarts >= 0)
        and (nullspace_goal is None or nullspace_goal == "q0")
    ):
        got = robot._derived.get("ik.fast")
        sv, mid = _fast(robot) if got is None else got
        if sv is not None:
            n = T_target.shape[0]  # type: ignore[union-attr]
            if q0 is None:
                B = _cf_few(robot, sv, T_target, mid, False, tol_pos, tol_rot)
            elif q0.__class__ is _ndarray and q0.dtype is _F64:  # type: ignore[union-attr]
                shape = q0.shape  # type: ignore[union-attr]
                rows = shape == (n, sv.dof)
                if rows or shape == robot._qshape:
                    B = _cf_few(robot, sv, T_target, q0, rows, tol_pos, tol_rot)
                else:
                    B = None
            else:
                B = None
            # None: bad input (raised below, by the checks of every call) or a target the
            # closed form gave up on without a proof (the numeric fallback below)
            if B is not None:
                return B
        elif time_budget is None:  # no closed form: the numeric solver's own fast path
            B = _lm_few(robot, T_target, q0, _fast_options(tol_pos, tol_rot, max_iter,
                        max_restarts, seed, nullspace, nullspace_goal, max_step))  # fmt: skip
            if B is not None:
                return B
    try:  # one conversion; the pose rule checks it without another copy
        Tt = np.asarray(T_target, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError("T_target", f"not an array of numbers ({exc})") from None
    batch = Tt.ndim == 3
    if batch:
        Tt = as_poses(Tt, "T_target")
    elif Tt.ndim == 2:
        check_pose(Tt, "T_target")
    else:
        raise InputError("T_target", f"expected shape (4, 4) or (N, 4, 4), got {Tt.shape}")
    if not (tol_pos > 0 and tol_rot > 0):
        raise InputError("tol_pos, tol_rot", "tolerances must be positive")
    if max_iter is not None and max_iter < 1:
        raise InputError("max_iter", f"need max_iter >= 1, got {max_iter}")
    if max_restarts is not None and max_restarts < 0:
        raise InputError("max_restarts", f"need max_restarts >= 0, got {max_restarts}")
    if nullspace_goal not in (None, "q0", "limits"):
        raise InputError("nullspace_goal", f"must be 'q0' or 'limits', not {nullspace_goal!r}")
    how = _SOLVERS.get(solver) if isinstance(solver, str) else None
    if how is None:
        raise InputError("solver", f"must be 'auto', 'closed' or 'numeric', not {solver!r}")
    m = _as_mask(mask)
    robot._require_chain()  # a tree without a tip raises here
    dof = robot.dof
    sv = None
    if how != "numeric" and m is None and dof == 6:
        cf = closed_form(robot)
        sv = cf.solver
        if how == "closed" and sv is None:
            raise UnreachableError(f"{robot.name}: no closed form ({cf.analysis.reason})")
    elif how == "closed":
        what = "a 6R arm" if dof != 6 else "no mask (or all ones)"
        raise UnreachableError(f"{robot.name}: the closed form needs {what}")
    if sv is None and config is not None:
        raise InputError("config", "the numeric solver has no configurations (closed form only)")
    numeric_given = [n for n, v in (("max_iter", max_iter), ("max_restarts", max_restarts),
                                    ("time_budget", time_budget), ("seed", seed),
                                    ("nullspace", nullspace), ("nullspace_goal", nullspace_goal),
                                    ("max_step", max_step)) if v is not None]  # fmt: skip
    if sv is not None and (how == "closed" or config is not None) and numeric_given:
        why = "solver='closed'" if how == "closed" else "config (no numeric fallback)"
        raise InputError(", ".join(numeric_given), f"numeric options, unused with {why}")
    bounds = numeric_bounds(robot)
    if q0 is None:
        if not batch:
            Q0 = bounds.mid
        elif Tt.shape[0] <= _FEW_TARGETS:  # a few rows: cheaper than a broadcast view
            Q0 = _empty((Tt.shape[0], dof))
            Q0[:] = bounds.mid
        else:
            Q0 = np.broadcast_to(bounds.mid, (Tt.shape[0], dof))
    else:
        Q0 = np.asarray(q0, dtype=np.float64)
        want = (Tt.shape[0], dof) if batch else (dof,)
        if Q0.shape == (dof,) and batch:
            Q0 = np.broadcast_to(Q0, want)
        if Q0.shape != want:
            raise InputError("q0", f"expected shape {want}, got {Q0.shape}")
        if not np.isfinite(Q0).all():
            raise InputError("q0", "non-finite entries")
    opts = _numeric_options(tol_pos, tol_rot, max_iter, max_restarts, seed, nullspace,
                            nullspace_goal, max_step)  # fmt: skip
    numeric = (_ONES if m is None else m, opts, time_budget)
    if sv is not None:
        if batch:
            B = _cf_batch(robot, sv, Tt, Q0, config, tol_pos, tol_rot)
            if how == "closed" or config is not None:
                return B
            return _batch_fallback(robot, bounds, B, Tt, Q0, numeric)
        r = _cf_one(robot, sv, Tt, Q0, config, tol_pos, tol_rot)
        if r.success or how == "closed" or config is not None or r.status in _CF_PROVEN:
            return r
        return _fallback(r, _lm_one(robot, bounds, Tt, Q0, *numeric))
    if not batch:
        return _lm_one(robot, bounds, Tt, Q0, *numeric)
    Q, infos = _lm_many(robot, bounds, Tt, Q0, np.arange(Tt.shape[0], dtype=np.int64), *numeric)
    return _numeric_batch(Q, infos)


def _numeric_batch(Q: NDArray[np.float64], infos: NDArray[np.float64]) -> IKBatchResult:
    """The batch result of the numeric solver's rows: Q (N, dof), infos (N, INFO_WIDTH)."""
    Q.setflags(write=False)
    cols = infos.T.copy()  # one copy and one conversion: each field a contiguous row
    ints = cols.astype(np.int64)
    codes = ints[K.INFO_REASON].tolist()
    return _batch_result(
        q=Q,
        success=cols[K.INFO_SUCCESS].astype(bool),  # nonzero; a scalar compare costs ~1 µs
        position_error=cols[K.INFO_POS],
        rotation_error=cols[K.INFO_ROT],
        iterations=ints[K.INFO_ITERS],
        solver="numeric",
        reason=tuple([_REASONS[c] for c in codes]),
        status=tuple([_STATUS[c] for c in codes]),
        attempts=ints[K.INFO_ATTEMPTS],
        solvers=None,
        configs=None,
    )


# no info row: lm_solve keeps its own and returns the fields (never written)
_NO_INFO = np.empty(0)
# the option records of default calls, by (tol_pos, tol_rot) (a few pairs in practice)
_OPTS: dict[tuple[float, float], NDArray[np.float64]] = {}
_INT = int


def _fast_options(  # noqa: PLR0913
    tol_pos: float,
    tol_rot: float,
    max_iter: int | None,
    max_restarts: int | None,
    seed: int | None,
    nullspace: float | None,
    nullspace_goal: str | None,
    max_step: float | None,
) -> NDArray[np.float64] | None:
    """The option record of the fast paths, or None where :func:`ik`'s checks must answer.

    The default record (no option given) is built once per pair of tolerances.
    """
    if not (tol_pos > 0 and tol_rot > 0):
        return None
    if (
        max_iter is None
        and max_restarts is None
        and seed is None
        and nullspace is None
        and nullspace_goal is None
        and max_step is None
    ):
        opts = _OPTS.get((tol_pos, tol_rot))
        if opts is None:
            if len(_OPTS) >= 16:
                _OPTS.clear()
            opts = _OPTS[(tol_pos, tol_rot)] = _numeric_options(
                tol_pos, tol_rot, None, None, None, None, None, None
            )
        return opts
    if (
        (max_iter is None or (max_iter.__class__ is _INT and max_iter >= 1))
        and (max_restarts is None or (max_restarts.__class__ is _INT and max_restarts >= 0))
        and (seed is None or (seed.__class__ is _INT and abs(seed) < _SEED_BOUND))
        and (nullspace_goal is None or nullspace_goal in ("q0", "limits"))
    ):
        return _numeric_options(tol_pos, tol_rot, max_iter, max_restarts, seed, nullspace,
                                nullspace_goal, max_step)  # fmt: skip
    return None


def _lm_fast(
    robot: Robot, T: NDArray[np.float64], q0: ArrayLike | None, opts: NDArray[np.float64] | None
) -> IKResult | None:
    """The numeric solver on one float64 (4, 4) target, its checks in the kernel.

    :func:`ik`'s general path spends ~10 µs in Python (the pose check, the option record,
    the result) on a solve of ~10 µs. Here the kernel checks the target and q0 (the same
    rule: :func:`armature.ik._kernels.pose_status`), the option record comes from
    :func:`_fast_options`, and the result is made from the kernel's outputs. None where
    the general path must answer: options or inputs it checks (and raises on), a tree
    without a tip. The result is the general path's, bit for bit (the same kernel, the
    same arguments).
    """
    if opts is None or robot._chain is None:
        return None
    got = robot._derived.get("ik.numeric")
    bounds = numeric_bounds(robot) if got is None else got
    if q0 is None:
        q = bounds.mid
    elif q0.__class__ is _ndarray and q0.dtype is _F64 and q0.shape == robot._qshape:  # type: ignore[union-attr]
        q = q0  # type: ignore[assignment]  # finiteness: checked by the kernel
    else:
        return None
    if opts[K.OPT_NULLSPACE] > 0.0:
        lm_solve = _lm_ns_entry or _load_lm_ns()
    else:
        lm_solve = _lm_entry or _load_lm()
    q_out = _empty(robot._qshape)
    st, ep, er, iters, attempts, code = lm_solve(robot._chain, bounds.packed, T, q, _ONES,
                                                 opts, q_out, _NO_INFO)  # fmt: skip
    if st != 0:
        return None  # a bad target or q0: the general path raises its error
    q_out.setflags(write=False)
    return _result(q_out, _STATUS[code], ep, er, iters, "numeric", _REASONS[code], None,
                   attempts)  # fmt: skip


def _lm_few(
    robot: Robot, Ts: NDArray[np.float64], q0: ArrayLike | None, opts: NDArray[np.float64] | None
) -> IKBatchResult | None:
    """The numeric solver on a few float64 (N, 4, 4) targets, checks in the kernel.

    As :func:`_lm_fast` for each target, each seeded as :func:`_lm_many` seeds it
    (seed + 7919 i), so the result is the general path's bit for bit; None where that path
    must answer (it raises on bad input).
    """
    if opts is None or robot._chain is None:
        return None
    n = Ts.shape[0]
    dof = robot._qshape[0]
    seed = _INT(opts[K.OPT_SEED])
    if seed + 7919 * n >= _SEED_BOUND:
        return None
    got = robot._derived.get("ik.numeric")
    bounds = numeric_bounds(robot) if got is None else got
    rows = False
    if q0 is None:
        q = bounds.mid
    elif q0.__class__ is _ndarray and q0.dtype is _F64:  # type: ignore[union-attr]
        shape = q0.shape  # type: ignore[union-attr]
        rows = shape == (n, dof)
        if not rows and shape != robot._qshape:
            return None
        q = q0  # type: ignore[assignment]
    else:
        return None
    if opts[K.OPT_NULLSPACE] > 0.0:
        lm_solve = _lm_ns_entry or _load_lm_ns()
    else:
        lm_solve = _lm_entry or _load_lm()
    Q = _zeros((n, dof))
    infos = _zeros((n, K.INFO_WIDTH))
    o = opts.copy()
    model = robot._chain
    packed = bounds.packed
    for i in range(n):
        o[K.OPT_SEED] = seed + 7919 * i
        if lm_solve(model, packed, Ts[i], q[i] if rows else q, _ONES, o, Q[i], infos[i])[0]:
            return None  # a bad target or q0: the general path raises its error
    return _numeric_batch(Q, infos)


def _numeric_options(  # noqa: PLR0913
    tol_pos: float,
    tol_rot: float,
    max_iter: int | None,
    max_restarts: int | None,
    seed: int | None,
    nullspace: float | None,
    nullspace_goal: str | None,
    max_step: float | None,
) -> NDArray[np.float64]:
    """The numeric kernels' option record (``K.OPT_*``), defaults filled in.

    Raises:
        InputError: A seed that is not an integer of magnitude below 2**53 (the record
            holds it exactly as a float64).
    """
    if seed is None:
        seed = _SEED
    elif not isinstance(seed, int | np.integer) or abs(int(seed)) >= _SEED_BOUND:
        raise InputError("seed", f"must be an integer of magnitude below 2**53, not {seed!r}")
    o = np.empty(K.OPT_WIDTH)
    o[K.OPT_TOL_POS] = tol_pos
    o[K.OPT_TOL_ROT] = tol_rot
    o[K.OPT_MAX_ITER] = _MAX_ITER if max_iter is None else max_iter
    o[K.OPT_FROM] = 0
    o[K.OPT_TO] = 1 + (_MAX_RESTARTS if max_restarts is None else max_restarts)
    o[K.OPT_SEED] = seed
    o[K.OPT_NULLSPACE] = _NULLSPACE if nullspace is None else nullspace
    o[K.OPT_NS_LIMITS] = 1.0 if nullspace_goal == "limits" else 0.0
    o[K.OPT_MAX_STEP] = _MAX_STEP if max_step is None else max_step
    o.setflags(write=False)
    return o


_lm_entry = None
_lm_ns_entry = None


def _load_lm():  # type: ignore[no-untyped-def]
    """The numeric solver's compiled entry point (compiled on the first numeric solve)."""
    global _lm_entry
    _lm_entry = entry(K.lm_solve)
    return _lm_entry


def _load_lm_ns():  # type: ignore[no-untyped-def]
    """The solver with the self-motion compiled in (the first solve with ``nullspace`` > 0)."""
    global _lm_ns_entry
    _lm_ns_entry = entry(K.lm_solve_ns)
    return _lm_ns_entry


def _solved(status: int, robot: Robot, T: NDArray[np.float64]) -> None:
    """A numeric kernel's status on inputs checked before: 0, else the kernel's InputError.

    Raises:
        InputError: The kernel refused the target or q0 (the checks above it let one by).
    """
    if status != 0:  # pragma: no cover - the checks above the kernel catch bad input first
        raise input_error(int(status), robot, T)


def _lm_one(  # noqa: PLR0913
    robot: Robot,
    bounds: NumericBounds,
    Tt: NDArray[np.float64],
    Q0: NDArray[np.float64],
    m: NDArray[np.float64],
    opts: NDArray[np.float64],
    time_budget: float | None,
) -> IKResult:
    """The numeric solver on one checked target (``opts``: the kernels' option record)."""
    dof = robot.dof
    model = robot._require_chain()
    buf = np.empty(dof + K.INFO_WIDTH)
    q_out = buf[:dof]
    info = buf[dof:]
    if opts[K.OPT_NULLSPACE] > 0.0:
        lm_solve = _lm_ns_entry or _load_lm_ns()
    else:
        lm_solve = _lm_entry or _load_lm()
    if time_budget is None:
        _solved(lm_solve(model, bounds.packed, Tt, Q0, m, opts, q_out, info)[0], robot, Tt)
    else:
        o = opts.copy()
        t_end = time.perf_counter() + time_budget
        start, iters = 0, 0
        chunk = 4
        while True:
            o[K.OPT_FROM], o[K.OPT_TO] = start, start + chunk
            _solved(lm_solve(model, bounds.packed, Tt, Q0, m, o, q_out, info)[0], robot, Tt)
            iters += int(info[K.INFO_ITERS])
            start += chunk
            if info[K.INFO_SUCCESS] or time.perf_counter() >= t_end:
                break
        info[K.INFO_ITERS] = iters
    buf.setflags(write=False)
    code = int(info[K.INFO_REASON])
    return _result(
        q_out,
        _STATUS[code],
        float(info[K.INFO_POS]),
        float(info[K.INFO_ROT]),
        int(info[K.INFO_ITERS]),
        "numeric",
        _REASONS[code],
        None,
        int(info[K.INFO_ATTEMPTS]),
    )


def _lm_many(  # noqa: PLR0913
    robot: Robot,
    bounds: NumericBounds,
    Ts: NDArray[np.float64],
    Q0c: NDArray[np.float64],
    todo: NDArray[np.int64],
    m: NDArray[np.float64],
    opts: NDArray[np.float64],
    time_budget: float | None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The numeric batch solver on the targets ``todo`` of Ts: (Q, infos), all N rows."""
    N = Ts.shape[0]
    dof = robot.dof
    model = robot._require_chain()
    Q = np.zeros((N, dof))
    infos = np.zeros((N, K.INFO_WIDTH))
    seed = int(opts[K.OPT_SEED])
    if time_budget is None and todo.shape[0] <= _FEW_TARGETS and seed + 7919 * N < 2**53:
        # a few targets: single calls on this thread, no wait for numba's thread pool
        # (it cost 10-180x one call), each seeded as lm_batch seeds it: the same results
        if opts[K.OPT_NULLSPACE] > 0.0:
            lm_solve = _lm_ns_entry or _load_lm_ns()
        else:
            lm_solve = _lm_entry or _load_lm()
        o = opts.copy()
        packed = bounds.packed
        for i in todo:
            o[K.OPT_SEED] = seed + 7919 * int(i)
            st = lm_solve(model, packed, Ts[i], Q0c[i], m, o, Q[i], infos[i])[0]
            _solved(st, robot, Ts[i])
        return Q, infos
    lm_batch = ready(K.lm_batch)
    if time_budget is None:
        packed = bounds.packed
        # one thread or the pool, whichever is faster now: a few targets price one thread
        # (the pool, waiting for a thread whose core runs another process, cost 2.5x one
        # thread on 20 targets); a target's result does not depend on the thread it ran on
        robot.derived("ik.lm_batch", _lm_dispatch).run(
            lambda mdl, tk: K.on_this_thread(lm_batch, mdl, packed, Ts, Q0c, tk, m, opts, Q,
                                             infos),
            lambda mdl, tk: lm_batch(mdl, packed, Ts, Q0c, tk, m, opts, Q, infos),
            model, todo,
        )  # fmt: skip
    else:
        o = opts.copy()
        t_end = time.perf_counter() + time_budget
        start, chunk = 0, 4
        total_it = np.zeros(N)
        while todo.size:
            o[K.OPT_FROM], o[K.OPT_TO] = start, start + chunk
            lm_batch(model, bounds.packed, Ts, Q0c, todo, m, o, Q, infos)
            total_it[todo] += infos[todo, K.INFO_ITERS]
            start += chunk
            todo = todo[infos[todo, K.INFO_SUCCESS] == 0]
            if time.perf_counter() >= t_end:
                break
        infos[:, K.INFO_ITERS] = total_it
    return Q, infos


def _fallback(cf: IKResult, r: IKResult) -> IKResult:
    """The numeric result ``r`` of a target the closed form gave up on (``cf``'s reason)."""
    why = cf.reason
    reason = r.reason if r.success else f"{r.reason} (closed form: {why})"
    return _result(r.q, r.status, r.position_error, r.rotation_error, r.iterations,
                   f"numeric (closed form: {why})", reason, None, r.attempts)  # fmt: skip


def _batch_fallback(robot, bounds, B, Ts, Q0, numeric):  # type: ignore[no-untyped-def]
    """B with every target the closed form gave up on (no proof) solved numerically."""
    gave_up = [not (st.solved or st in _CF_PROVEN) for st in B.status]
    todo = np.flatnonzero(np.array(gave_up, dtype=bool)).astype(np.int64)
    if todo.size == 0:
        return B
    Q0b = np.ascontiguousarray(np.broadcast_to(Q0, (Ts.shape[0], robot.dof)))
    Q, infos = _lm_many(robot, bounds, Ts, Q0b, todo, *numeric)
    q = np.array(B.q)
    succ = np.array(B.success)
    ep = np.array(B.position_error)
    er = np.array(B.rotation_error)
    it = np.array(B.iterations)
    att = np.array(B.attempts)
    reasons = list(B.reason)
    status = list(B.status)
    solvers = [B.solver] * len(B)
    configs = list(B.configs) if B.configs is not None else [None] * len(B)
    for i in todo.tolist():
        ok = bool(infos[i, K.INFO_SUCCESS])
        code = int(infos[i, K.INFO_REASON])
        nr = _REASONS[code]
        status[i] = _STATUS[code]
        why = reasons[i]
        q[i] = Q[i]
        succ[i] = ok
        ep[i] = infos[i, K.INFO_POS]
        er[i] = infos[i, K.INFO_ROT]
        it[i] = int(infos[i, K.INFO_ITERS])
        att[i] = int(infos[i, K.INFO_ATTEMPTS])
        reasons[i] = nr if ok else f"{nr} (closed form: {why})"
        solvers[i] = f"numeric (closed form: {why})"
        configs[i] = None  # as a single call's fallback: the numeric solver has no labels
    for a in (q, succ, ep, er, it, att):
        a.setflags(write=False)
    return IKBatchResult(q, succ, ep, er, it, "closed-form, numeric fallback", tuple(reasons),
                         tuple(status), att, tuple(solvers), tuple(configs))  # fmt: skip


# closed-form reasons, single and batch, and their statuses: converged, singular, above
# tolerance, no subproblem solution, none verified inside the limits, all outside the
# limits, a near miss
_CF_REASONS = (
    "closed form",
    "closed form (singular: one of a one-parameter family)",
    "closed form above tolerance",
    _REASON_NONE,
    "no FK-verified closed-form solution inside the joint limits",
    _REASON_LIMITS,
    _REASON_NEAR,
)
_CF_STATUS = (
    IKStatus.SOLVED,
    IKStatus.SINGULAR,
    IKStatus.TOLERANCE,
    IKStatus.UNREACHABLE,
    IKStatus.NO_PROOF,
    IKStatus.LIMITS,
    IKStatus.NO_PROOF,
)
_CF_REASON_OBJ = np.array(_CF_REASONS, dtype=object)
_CF_STATUS_OBJ = np.array(_CF_STATUS, dtype=object)
# the failures that prove the target out of reach (of the joint limits): no fallback
_CF_PROVEN = frozenset((IKStatus.UNREACHABLE, IKStatus.LIMITS))


def _cf_one(robot, sv, T, q0, config, tol_pos, tol_rot):  # type: ignore[no-untyped-def]
    if config is None:
        dof = sv.dof
        out = _empty(dof + NEAREST_EXTRA)
        # float64 arrays (checked by the caller)
        f = _NEAREST[sv.kind]  # a list by family: the cheapest lookup on this hot path
        if f is None:
            f = _NEAREST[sv.kind] = entry_of(sv.kind, "nearest")
        ep, er, code, found, nraw, sing, proof = f(sv.blob, T, q0, 1e-9, out)
        if found < 0:
            raise input_error(int(found), robot, T)
        out.setflags(write=False)
        q = out[:dof]
        if found:
            w = 2 if ep > tol_pos or er > tol_rot else 1 if sing else 0
            return _result(q, _CF_STATUS[w], ep, er, 0, "closed-form", _CF_REASONS[w],
                           sv.words[code], 1)  # fmt: skip
        w = _why_none(nraw, proof)
        return _cf_fail(robot, q, T, _CF_REASONS[w], _CF_STATUS[w])
    want = parse_config(config)
    S = solve_all(sv, T, q0, 1, 1e-9, robot)
    pick = -1
    for i in range(len(S)):
        if matches(S.config[i], want):
            pick = i
            break
    if pick < 0:
        reason = _no_config_reason(S, config)
        q = np.array(q0, dtype=np.float64)
        q.setflags(write=False)
        return _cf_fail(robot, q, T, reason, S.status if len(S) == 0 else IKStatus.CONFIG)
    q = np.array(S.q[pick])
    q.setflags(write=False)
    ok = S.position_error[pick] <= tol_pos and S.rotation_error[pick] <= tol_rot
    w = (1 if S.singular else 0) if ok else 2
    return _result(q, _CF_STATUS[w], float(S.position_error[pick]),
                   float(S.rotation_error[pick]), 0, "closed-form", _CF_REASONS[w],
                   S.config[pick], 1)  # fmt: skip


def _why_none(nraw: float, proof: float) -> int:
    """Index into _CF_REASONS of a closed form without a solution."""
    if nraw == 0:
        return 3 if proof else 6
    return 5 if proof else 4


def _no_config_reason(S, config):  # type: ignore[no-untyped-def]
    """Why no solution of S has the configuration asked for (and which ones there are)."""
    text = config if isinstance(config, str) else ",".join(config)
    reason = S.reason or f"no solution with configuration {text}"
    if S.reason == "" and len(S):
        have = sorted({",".join(c) for c in S.config})
        reason += f" (available: {'; '.join(have)})"
    return reason


_empty = np.empty


def _pose_errors(robot, Q, Ts):  # type: ignore[no-untyped-def]
    """(|p − p_t|, rotation angle) [m, rad] of FK(Q) against Ts, shapes (N,) or scalars."""
    from armature.kinematics import fk

    Tq = fk(robot, Q)
    ep = np.linalg.norm(Tq[..., :3, 3] - Ts[..., :3, 3], axis=-1)
    tr = np.einsum("...ij,...ij->...", Tq[..., :3, :3], Ts[..., :3, :3])
    return ep, np.arccos(np.clip(0.5 * (tr - 1.0), -1.0, 1.0))


def _batch_of(rs, dof):  # type: ignore[no-untyped-def]
    """The batch result of single closed-form results (the same fields, stacked)."""
    q = np.array([r.q for r in rs], dtype=np.float64).reshape(len(rs), dof)
    q.setflags(write=False)
    i64 = np.int64
    return IKBatchResult(
        q,
        np.array([r.success for r in rs], dtype=bool),
        np.array([r.position_error for r in rs], dtype=np.float64),
        np.array([r.rotation_error for r in rs], dtype=np.float64),
        np.array([r.iterations for r in rs], dtype=i64),
        "closed-form",
        tuple(r.reason for r in rs),
        tuple(r.status for r in rs),
        np.array([r.attempts for r in rs], dtype=i64),
        configs=tuple(r.config for r in rs),
    )


def _cf_fail(robot, q, T, reason, status):  # type: ignore[no-untyped-def]
    ep, er = _pose_errors(robot, q, T)
    return _result(q, status, float(ep), float(er), 0, "closed-form", reason, None, 1)


# Up to this many targets a batch (closed form or numeric) is single calls: the parallel
# kernel would wait for numba's thread pool (milliseconds on a busy machine) to solve them.
_FEW_TARGETS = 10
_zeros = np.zeros
_ones = np.ones
_I64 = np.dtype(np.int64)


def _cf_dispatch(robot: Robot) -> BatchDispatch:
    """The robot's closed-form batches: one thread or the pool, whichever is faster now.

    Held by the robot (:meth:`Robot.derived`): the times it compares are its own.
    """
    return BatchDispatch()


def _lm_dispatch(robot: Robot) -> BatchDispatch:
    """The robot's numeric batches likewise: from 16 targets, a head of 4 or more.

    A target costs ~30-100 µs, so a few price one thread.
    """
    return BatchDispatch(serial_below=16, min_head=4)


def _cf_few(robot, sv, Ts, q0, rows, tol_pos, tol_rot):  # type: ignore[no-untyped-def]
    """A few targets' closed-form batch: :func:`_cf_one` for each, without its objects.

    ``q0`` is one row for every target (``rows`` False) or (N, dof). Each target is the
    kernel call of a single :func:`ik` call, written into its row of one output block, so
    the result is that of single calls bit for bit. None where any target's inputs are bad
    (the caller's checks raise the error) or where the closed form gave up on a target
    without a proof (the numeric fallback's path takes the whole batch).
    """
    N = Ts.shape[0]
    dof = sv.dof
    f = _NEAREST[sv.kind]
    if f is None:
        f = _NEAREST[sv.kind] = entry_of(sv.kind, "nearest")
    blob = sv.blob
    words = sv.words
    out = _empty((N, dof + NEAREST_EXTRA))
    succ = []
    reasons = []
    status = []
    configs = []
    for i in range(N):
        o = out[i]
        T = Ts[i]
        ep, er, code, found, nraw, sing, proof = f(blob, T, q0[i] if rows else q0, 1e-9, o)
        if found > 0:
            w = 2 if ep > tol_pos or er > tol_rot else 1 if sing else 0
            if w == 2:  # above tolerance: single calls go to the numeric solver
                return None
            cfg = words[code]
        elif found < 0 or not proof:  # bad input, or no proof: no solution without it
            return None
        else:
            w = 3 if nraw == 0 else 5
            cfg = None
            # as a single call reports it: the errors of q0, returned as q
            e_p, e_r = _pose_errors(robot, o[:dof], T)
            o[dof], o[dof + 1] = e_p, e_r
        succ.append(w < 2)
        reasons.append(_CF_REASONS[w])
        status.append(_CF_STATUS[w])
        configs.append(cfg)
    out.setflags(write=False)
    return _batch_result(out[:, :dof], np.array(succ), out[:, dof], out[:, dof + 1],
                         _zeros(N, _I64), "closed-form", tuple(reasons), tuple(status),
                         _ones(N, _I64), None, tuple(configs))  # fmt: skip


def _cf_batch(robot, sv, Ts, Q0, config, tol_pos, tol_rot):  # type: ignore[no-untyped-def]
    N = Ts.shape[0]
    dof = robot.dof
    if N <= _FEW_TARGETS:
        rs = [_cf_one(robot, sv, Ts[i], Q0[i], config, tol_pos, tol_rot) for i in range(N)]
        return _batch_of(rs, dof)
    allowed = CK.ALL_CONFIGS
    if config is not None:  # the configurations whose words match, as a bit set
        want = parse_config(config)
        allowed = sum(1 << int(c) for c, w in sv.words.items() if matches(w, want))
    out = np.empty((N, dof + NEAREST_EXTRA))
    kernel = CK.kernels(sv.kind, "batch")
    threads = K.threads()
    # one thread below _SERIAL_BELOW targets, and for the head of a larger batch, which
    # prices one thread against the pool (see BatchDispatch); a chunk's size changes with
    # the thread count, a target's result does not (each is cf_nearest's, bit for bit)
    robot.derived("ik.cf_batch", _cf_dispatch).run(
        lambda b, T, Q, o: K.on_this_thread(kernel, b, T, Q, 1e-9, 1, allowed, o),
        lambda b, T, Q, o: kernel(b, T, Q, 1e-9, threads, allowed, o),
        sv.blob, Ts, Q0, out,
    )  # fmt: skip
    found = out[:, dof + 3] > 0
    within = (out[:, dof] <= tol_pos) & (out[:, dof + 1] <= tol_rot)
    succ = found & within
    # the reasons of single calls (see _cf_one), by index into _CF_REASONS
    proof = out[:, dof + 6] != 0
    why = np.where(out[:, dof + 4] == 0, np.where(proof, 3, 6), np.where(proof, 5, 4))
    why = np.where(found, np.where(within, np.where(out[:, dof + 5] != 0, 1, 0), 2), why)
    reasons = tuple(_CF_REASON_OBJ[why].tolist())  # object-array take: ~25 ns a target
    status = tuple(_CF_STATUS_OBJ[why].tolist())
    miss = np.flatnonzero(~found)
    if miss.size:  # as single calls report them: the errors of q0 (returned as q)
        out[miss, dof], out[miss, dof + 1] = _pose_errors(robot, out[miss, :dof], Ts[miss])
    if config is not None and miss.size:  # their reasons name the configurations there are
        rs, ss = list(reasons), list(status)
        for i in miss:
            S = solve_all(sv, Ts[i], Q0[i], 1, 1e-9, robot)
            rs[i] = _no_config_reason(S, config)
            ss[i] = S.status if len(S) == 0 else IKStatus.CONFIG
        reasons, status = tuple(rs), tuple(ss)
    # each solution's labels, as single calls give them (out[:, dof + 2]: its code)
    words = sv.words
    codes = out[:, dof + 2].tolist()
    configs = tuple(words[c] if f else None
                    for c, f in zip(codes, found.tolist(), strict=True))  # fmt: skip
    out.setflags(write=False)
    z = np.zeros(N, dtype=np.int64)
    return IKBatchResult(out[:, :dof], succ, out[:, dof], out[:, dof + 1], z, "closed-form",
                         reasons, status, z + 1, configs=configs)  # fmt: skip
