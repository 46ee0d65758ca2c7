"""Closed-form IK: the half-angle solver, the planar 3R arm, and every solution of 6R arms."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._checks import as_pose
from armature._errors import InputError, UnreachableError
from armature.ik import _cf_kernels as CK
from armature.ik import _layout as L
from armature.ik._analysis import Analysis, analyze, chain_geometry
from armature.ik._result import IKSolutions, IKStatus, packed_solutions
from armature.model._robot import Robot
from armature.spatial import so3_exp

__all__ = ["ClosedForm", "ClosedFormSolver", "closed_form", "ik_all", "planar3r_ik", "solve_trig"]

_ndarray = np.ndarray
_empty = np.empty
_F64 = np.dtype(np.float64)
_packed = packed_solutions
_new = object.__new__


@dataclass(frozen=True, slots=True)
class ClosedFormSolver:
    """A robot's closed-form solver, packed for the kernels (see :mod:`armature.ik._layout`).

    Built once per robot (and locked joint value) by :func:`closed_form` and held by the
    robot (:meth:`Robot.derived`); the kernels accept only its ``blob``.

    Attributes:
        blob: The packed solver, read-only float64, layout in :mod:`armature.ik._layout`.
        kind: Its closed-form family (``blob[0]``, ``armature.ik._layout.KIND_*``): which
            family's compiled kernels solve it.
        dof: Joints of the robot.
        cap_all: Most solutions of one target, 2π-equivalents included.
        name: The closed form's name (``analyze``'s ``solver``).
        words: Configuration code -> label words.
        zeros: Read-only zeros (dof,), the default reference of :func:`ik_all`.
        sizes: Length of ``cf_solve``'s output block without / with 2π-equivalents.
        metas: :meth:`IKSolutions._packed`'s (capacity, dof, words, name), without / with.
    """

    blob: NDArray[np.float64]
    kind: int
    dof: int
    cap_all: int
    name: str
    words: dict[float, tuple[str, ...]]
    zeros: NDArray[np.float64]
    sizes: tuple[int, int]
    metas: tuple[tuple[int, int, dict[float, tuple[str, ...]], str], ...]

    @classmethod
    def build(cls, robot: Robot, a: Analysis) -> ClosedFormSolver:
        """Pack the closed form that ``a`` (the robot's analysis) found.

        Raises:
            UnreachableError: ``a`` found no 6R closed form.
        """
        cf = a._closed
        if cf is None:
            raise UnreachableError(f"{robot.name}: no closed form ({a.reason})")
        dof = robot.dof
        head = np.zeros(L.CF_LO)
        model = robot._require_chain()
        head[0] = cf.kind
        head[1] = cf.rev
        head[2] = dof
        head[3] = L.CF_LO + 3 * dof
        head[L.CF_H : L.CF_H + 18] = cf.H.ravel()
        head[L.CF_P : L.CF_P + 18] = cf.P.ravel()
        head[L.CF_X : L.CF_X + 6] = cf.X
        head[L.CF_MINV : L.CF_MINV + 16] = cf.Minv.ravel()
        head[L.CF_QMAP : L.CF_QMAP + 6] = cf.qmap
        head[L.CF_MULT : L.CF_MULT + 6] = cf.mult
        head[L.CF_OFF : L.CF_OFF + 6] = cf.off
        blob = np.concatenate([head, robot._lower, robot._upper, cf.qtemplate, model])
        blob.setflags(write=False)
        zeros = np.zeros(dof)
        zeros.setflags(write=False)
        words = {float(c): w for c, w in enumerate(_words(cf.vocabulary))}
        name = a.solver or ""
        caps = (8, cf.max_solutions)  # without, with the 2π-equivalents
        sizes = (caps[0] * (dof + 3) + 6, caps[1] * (dof + 3) + 6)
        metas = tuple((c, dof, words, name) for c in caps)
        return cls(blob, int(cf.kind), dof, cf.max_solutions, name, words, zeros, sizes, metas)


@dataclass(frozen=True, slots=True)
class ClosedForm:
    """A robot's closed-form analysis and its packed solver (None without a 6R one)."""

    analysis: Analysis
    solver: ClosedFormSolver | None


def closed_form(robot: Robot, locked: int | None = None, value: float = 0.0) -> ClosedForm:
    """The robot's :class:`ClosedForm` (with joint ``locked`` held at ``value``), built once.

    Held by the robot (:meth:`Robot.derived`), so it lives exactly as long as the robot.
    """
    key = "ik.closed" if locked is None else f"ik.closed[{locked}={value!r}]"
    return robot.derived(key, lambda r: _build(r, locked, value))


def _build(robot: Robot, locked: int | None, value: float) -> ClosedForm:
    a = analyze(robot, locked=locked, locked_value=value)
    return ClosedForm(a, ClosedFormSolver.build(robot, a) if a._closed is not None else None)


def cached_analysis(robot: Robot, locked: int | None = None, value: float = 0.0) -> Analysis:
    """:func:`analyze`, built once per robot (robots are immutable)."""
    return closed_form(robot, locked, value).analysis


def cached_solver(
    robot: Robot, locked: int | None = None, value: float = 0.0
) -> ClosedFormSolver | None:
    """The packed closed-form solver of a robot (built once), or None."""
    return closed_form(robot, locked, value).solver


def solve_trig(a: float, b: float, c: float, *, tol: float = 1e-12) -> tuple[float, ...]:
    """Solutions θ ∈ (−π, π] of ``a·cos θ + b·sin θ = c`` by the half-angle substitution.

    With u = tan(θ/2), cos θ = (1 − u²)/(1 + u²) and sin θ = 2u/(1 + u²), the equation
    becomes (a + c)·u² − 2b·u + (c − a) = 0. Degenerate cases: a + c = 0 makes it linear
    (θ = π is then a root, u → ∞); a = b = 0 has no solution unless c = 0.

    Args:
        a: Coefficient of cos θ.
        b: Coefficient of sin θ.
        c: Right-hand side.
        tol: Absolute tolerance for the degenerate cases and the discriminant.

    Returns:
        0, 1 or 2 angles [rad], sorted.

    Raises:
        InputError: a = b = c = 0 (every θ is a solution), or a non-finite coefficient.
    """
    if not all(math.isfinite(v) for v in (a, b, c)):
        raise InputError("a, b, c", "coefficients must be finite")
    if abs(a) <= tol and abs(b) <= tol:
        if abs(c) <= tol:
            raise InputError("a, b, c", "a = b = c = 0: every angle is a solution")
        return ()
    A, B, C = a + c, -2.0 * b, c - a
    roots: list[float] = []
    if abs(A) <= tol * max(1.0, abs(a), abs(b), abs(c)):
        roots.append(math.pi)  # u → ∞
        if abs(B) > tol:
            roots.append(2.0 * math.atan(-C / B))
    else:
        disc = B * B - 4.0 * A * C
        scale = max(B * B, abs(4.0 * A * C), 1.0)
        if disc < -tol * scale:
            return ()
        sq = math.sqrt(max(disc, 0.0))
        if sq <= math.sqrt(tol * scale) * 1e-3 or disc <= 0.0:
            roots.append(2.0 * math.atan(-B / (2.0 * A)))
        else:
            # numerically stable quadratic roots
            qq = -0.5 * (B + math.copysign(sq, B))
            u1 = qq / A
            u2 = C / qq if qq != 0.0 else -B / A - u1
            roots.extend((2.0 * math.atan(u1), 2.0 * math.atan(u2)))
    out = sorted({round(r, 15) for r in roots})
    return tuple(float(r) for r in out)


def planar3r_ik(
    x: float,
    y: float,
    phi: float,
    l1: float,
    l2: float,
    l3: float,
    *,
    method: str = "algebraic",
) -> NDArray[np.float64]:
    """Both elbow solutions of a planar 3R arm, as derived in the lecture.

    Algebraic: C₂ = (x_w² + y_w² − l₁² − l₂²) / (2 l₁ l₂), S₂ = ±√(1 − C₂²),
    θ₂ = atan2(S₂, C₂), θ₁ = atan2(y_w, x_w) − atan2(k₂, k₁) with k₁ = l₁ + l₂C₂, k₂ = l₂S₂,
    θ₃ = φ − θ₁ − θ₂. Geometric: the law of cosines in the shoulder–elbow–wrist triangle.
    (x_w, y_w) is the wrist, l₃ back from the tip along φ.

    Args:
        x: Tip position x [m].
        y: Tip position y [m].
        phi: Tip orientation [rad] (θ₁ + θ₂ + θ₃).
        l1: Length of link 1 [m], > 0.
        l2: Length of link 2 [m], > 0.
        l3: Length of link 3 [m], ≥ 0.
        method: ``"algebraic"`` or ``"geometric"``.

    Returns:
        Shape (2, 3): row 0 elbow below the shoulder–wrist line (S₂ ≥ 0, "elbow down"),
        row 1 elbow above ("elbow up") [rad]; :func:`ik_all` labels them ``("below",)`` and
        ``("above",)``, the elbow words of every solver (:mod:`armature.ik._config`).

    Raises:
        UnreachableError: The wrist is too far (> l₁ + l₂) or too close (< |l₁ − l₂|).
        InputError: Bad lengths or method.
    """
    if not (l1 > 0 and l2 > 0 and l3 >= 0):
        raise InputError("l1, l2, l3", "need l1 > 0, l2 > 0, l3 >= 0")
    if method not in ("algebraic", "geometric"):
        raise InputError("method", f"must be 'algebraic' or 'geometric', not {method!r}")
    xw = x - l3 * math.cos(phi)
    yw = y - l3 * math.sin(phi)
    r2 = xw * xw + yw * yw
    c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    eps = 1e-12
    if c2 > 1.0 + eps:
        raise UnreachableError(
            f"too far: wrist at {math.sqrt(r2):.6g} m > l1 + l2 = {l1 + l2:.6g} m"
        )
    if c2 < -1.0 - eps:
        raise UnreachableError(
            f"too close: wrist at {math.sqrt(r2):.6g} m < |l1 - l2| = {abs(l1 - l2):.6g} m"
        )
    c2 = min(1.0, max(-1.0, c2))
    out = np.empty((2, 3))
    for row, sign in enumerate((1.0, -1.0)):
        if method == "algebraic":
            s2 = sign * math.sqrt(1.0 - c2 * c2)
            t2 = math.atan2(s2, c2)
            k1 = l1 + l2 * c2
            k2 = l2 * s2
            t1 = math.atan2(yw, xw) - math.atan2(k2, k1)
        else:
            r = math.sqrt(r2)
            beta = math.acos(min(1.0, max(-1.0, (l1 * l1 + l2 * l2 - r2) / (2 * l1 * l2))))
            t2 = sign * (math.pi - beta)
            psi = (
                0.0
                if r == 0
                else math.acos(min(1.0, max(-1.0, (r2 + l1 * l1 - l2 * l2) / (2 * l1 * r))))
            )
            t1 = math.atan2(yw, xw) - sign * psi
        t3 = phi - t1 - t2
        out[row] = [_wrap(t1), _wrap(t2), _wrap(t3)]
    return out


def _wrap(a: float) -> float:
    return a - 2 * math.pi * math.floor((a + math.pi) / (2 * math.pi))


def _is_f64_vector(q: object) -> bool:
    return q.__class__ is _ndarray and q.dtype is _F64 and q.ndim == 1  # type: ignore[attr-defined]


def _check_target(T_target: ArrayLike) -> NDArray[np.float64]:
    return as_pose(T_target, "T_target")


def _as_q0(robot: Robot, q0: ArrayLike | None) -> NDArray[np.float64]:
    if q0 is None:
        return np.zeros(robot.dof)
    q = np.ascontiguousarray(q0, dtype=np.float64)
    if q.shape != (robot.dof,):
        raise InputError("q0", f"expected shape ({robot.dof},), got {q.shape}")
    if not np.isfinite(q).all():
        raise InputError("q0", "non-finite entries")
    return q


def ik_all(
    robot: Robot,
    T_target: ArrayLike,
    q0: ArrayLike | None = None,
    *,
    equivalents: bool = True,
    locked: int | None = None,
    locked_value: float | ArrayLike = 0.0,
    tol: float = 1e-9,
) -> IKSolutions:
    """Every closed-form solution of a target, inside the joint limits, nearest q0 first.

    Each solution is verified by FK (position and rotation within ``tol``) before it is
    returned; joints whose range exceeds 2π contribute every 2π-equivalent inside their
    limits. The robot's base and tool transforms are part of the chain, so ``T_target`` is
    the tool pose in the world frame, ``T_world_tool`` (``T_world_base @ T_base_tip @
    T_tip_tool``), as :func:`armature.kinematics.fk` returns it.

    Args:
        robot: A robot for which :func:`analyze` finds a closed form.
        T_target: Target pose ``T_world_tool``, shape (4, 4).
        q0: Reference configuration for the sort [rad], shape (dof,); default zeros.
        equivalents: Include the 2π-equivalents (False: one value per joint, the one
            inside the limits nearest q0).
        locked: For a 7-DOF arm: the joint held fixed (0-based), e.g. 6 for the Panda's q7.
        locked_value: Its value [rad], or a 1-D grid of values swept: the solutions of
            every value together, nearest q0 first.
        tol: FK verification tolerance [m and rad].

    Returns:
        An :class:`IKSolutions` (possibly empty, with ``reason`` saying why).

    Raises:
        UnreachableError: The robot has no closed form (the message gives analyze's reason).
        InputError: Bad target or q0 shape.
    """
    if locked is None:  # the robot's own derived data, read directly (the common call)
        cf = robot._derived.get("ik.closed") or closed_form(robot)
        sv = cf.solver
        # the hot path, inline: float64 arrays straight to the compiled kernel, which
        # checks the values (solve_all does the same for every other input)
        if (
            sv is not None
            and T_target.__class__ is _ndarray
            and T_target.dtype is _F64  # type: ignore[union-attr]
            and T_target.ndim == 2  # type: ignore[union-attr]
            and tol.__class__ is float
            and (q0 is None or _is_f64_vector(q0))
        ):
            eq = 1 if (equivalents is True or equivalents == 1) else 0
            buf = _empty(sv.sizes[eq])
            f = _SOLVE[sv.kind]
            if f is None:
                f = _SOLVE[sv.kind] = entry_of(sv.kind, "solve")
            n = f(sv.blob, T_target, sv.zeros if q0 is None else q0, tol, eq, buf)
            if n < 0:
                raise input_error(n, robot, T_target)
            # packed_solutions, inline (a call less)
            S = _new(IKSolutions)
            S._buf = buf
            S._n = n
            S._meta = sv.metas[eq]
            S._q = None
            S._config = None
            S._ep = None
            S._reason = None
            return S
    elif np.ndim(locked_value) > 0:
        return _swept(robot, T_target, q0, equivalents, locked, locked_value, tol)
    else:
        cf = closed_form(robot, locked, float(locked_value))  # type: ignore[arg-type]  # grids went above
    sv = cf.solver
    if sv is None:
        a = cf.analysis
        if not a.solvable:
            raise UnreachableError(f"{robot.name}: no closed form ({a.reason})")
        return _planar_all(robot, _check_target(T_target), _as_q0(robot, q0), tol)
    return solve_all(sv, T_target, sv.zeros if q0 is None else q0, equivalents, tol, robot)


def _swept(  # noqa: PLR0913
    robot: Robot,
    T: ArrayLike,
    q0: ArrayLike | None,
    equivalents: bool,
    locked: int,
    values: ArrayLike,
    tol: float,
) -> IKSolutions:
    """:func:`ik_all` over a grid of locked values, merged and sorted by |q − q0|."""
    grid = np.asarray(values, dtype=np.float64)
    if grid.ndim != 1 or grid.size == 0 or not np.isfinite(grid).all():
        raise InputError("locked_value", "a grid must be a non-empty 1-D array of finite values")
    parts = [ik_all(robot, T, q0, equivalents=equivalents, locked=locked,
                    locked_value=float(v), tol=tol) for v in grid]  # fmt: skip
    dof = robot.dof
    q = np.concatenate([np.asarray(p.q).reshape(-1, dof) for p in parts])
    ref = np.zeros(dof) if q0 is None else np.asarray(q0, dtype=np.float64)
    order = np.argsort(np.linalg.norm(q - ref, axis=1), kind="stable")
    config = tuple(c for p in parts for c in p.config)
    ep = np.concatenate([p.position_error for p in parts])[order]
    er = np.concatenate([p.rotation_error for p in parts])[order]
    q = q[order]
    for a in (q, ep, er):
        a.setflags(write=False)
    why = "" if len(q) else f"no solution at any of the {grid.size} locked values"
    return IKSolutions(q, tuple(config[i] for i in order), ep, er,
                       any(p.singular for p in parts), sum(p.raw_count for p in parts),
                       parts[0].solver, why)  # fmt: skip


_INPUT_ERRORS = {
    L.CF_BAD_T: ("T_target", "expected shape (4, 4)"),
    L.CF_NONFINITE_T: ("T_target", "non-finite entries"),
    L.CF_BAD_Q0: ("q0", "expected shape (dof,)"),
    L.CF_NONFINITE_Q0: ("q0", "non-finite entries"),
    L.CF_NOT_RIGID: ("T_target", "rotation part is not orthonormal with det +1"),
    L.CF_BAD_LAST_ROW: ("T_target", "last row must be [0, 0, 0, 1]"),
}


def input_error(status: int, robot: Robot, T: ArrayLike | None = None) -> InputError:
    """The InputError of a negative kernel status (pose statuses: as_pose's own, from T)."""
    if status in (L.CF_NOT_RIGID, L.CF_BAD_LAST_ROW, L.CF_NONFINITE_T):
        try:
            as_pose(T, "T_target")  # type: ignore[arg-type]
        except InputError as exc:
            return exc
    what, why = _INPUT_ERRORS[status]
    if status == L.CF_BAD_Q0:
        why = f"expected shape ({robot.dof},)"
    return InputError(what, why)


def solve_all(  # noqa: PLR0913
    sv: ClosedFormSolver,
    T: ArrayLike,
    q0: ArrayLike,
    equivalents: bool | int,
    tol: float,
    robot: Robot,
) -> IKSolutions:
    """The kernel call behind :func:`ik_all` (inputs are checked by the kernel).

    One output block per call (the result's arrays are views of it, made on first
    access); float64 arrays go straight to the compiled entry point, anything else is
    converted first. :func:`ik_all` inlines the float64 case.
    """
    eq = 1 if (equivalents is True or equivalents == 1) else 0
    buf = _empty(sv.sizes[eq])
    if (
        T.__class__ is _ndarray
        and q0.__class__ is _ndarray
        and T.dtype is _F64  # type: ignore[union-attr]
        and q0.dtype is _F64  # type: ignore[union-attr]
        and T.ndim == 2  # type: ignore[union-attr]
        and q0.ndim == 1  # type: ignore[union-attr]
        and tol.__class__ is float
    ):
        f = _SOLVE[sv.kind]  # a list by family: the cheapest lookup on this hot path
        if f is None:
            f = _SOLVE[sv.kind] = entry_of(sv.kind, "solve")
        n = f(sv.blob, T, q0, tol, eq, buf)
    else:  # lists, integer arrays, ...: convert once
        n = CK.kernels(sv.kind, "solve")(
            sv.blob, _check_target(T), _as_q0(robot, q0), float(tol), eq, buf
        )
    if n < 0:
        raise input_error(n, robot, T)
    return _packed(buf, n, sv.metas[eq])


# each closed-form family's compiled ``solve`` entry point (index: KIND_*), on first use
_SOLVE: list = [None, None, None, None]  # type: ignore[type-arg]
# compiled entry points by (family, Family field), filled on first use
_ENTRIES: dict[tuple[int, str], object] = {}


def entry_of(kind: int, which: str):  # type: ignore[no-untyped-def]
    """The compiled entry point ``which`` of closed-form family ``kind`` (compiled once)."""
    got = _ENTRIES.get((kind, which))
    if got is None:
        cold = which == "nearest" and not CK.is_cached(kind, which)
        if cold:
            # a cold cache: the FK verification this kernel calls compiles beside it, then
            # ik_all's kernel
            from armature.ik._warmup import background

            background(["cf-verify", f"cf:{kind}:solve"])
        got = _ENTRIES[(kind, which)] = CK.entry_point(kind, which)
        if cold:
            # what such a program asks for next, once this ik no longer waits: a third
            # process compiling beside the two took a third of the 2 cores from them (the
            # first closed-form ik took 19-20 s instead of ~10 s)
            background(["numeric", "fk-batch"])
    return got


_WORDS: dict[tuple, tuple[tuple[str, ...], ...]] = {}


def _words(vocab):  # type: ignore[no-untyped-def]
    got = _WORDS.get(vocab)
    if got is None:
        got = tuple(
            (vocab[0][0 if c & 1 else 1], vocab[1][0 if c & 2 else 1], vocab[2][0 if c & 4 else 1])
            for c in range(8)
        )
        _WORDS[vocab] = got
    return got


def _perp(k, v):  # type: ignore[no-untyped-def]
    return v - np.dot(k, v) * k


def _sp1(k, p, q):  # type: ignore[no-untyped-def]
    pp, qp = _perp(k, p), _perp(k, q)
    return math.atan2(float(np.dot(k, np.cross(pp, qp))), float(np.dot(pp, qp)))


def _planar_all(robot: Robot, T, q0, tol):  # type: ignore[no-untyped-def]
    """Planar 3R by subproblems on the POE geometry: SP1 (total angle), SP3, SP1."""
    from armature.kinematics import fk

    g = chain_geometry(robot)
    H, P, M = g.H, g.P, g.M
    h = H[0]
    s = np.array([float(np.dot(h, hi)) for hi in H])
    G = T @ np.linalg.inv(M)
    # the target's rotation must be about h
    u = np.cross(h, [1.0, 0, 0] if abs(h[0]) < 0.9 else [0, 1.0, 0])
    tot = _sp1(h, u, G[:3, :3] @ u)
    w = G[:3, :3] @ P[2] + G[:3, 3]
    a = _perp(h, P[2] - P[1])
    b = _perp(h, P[0] - P[1])
    dist = float(np.linalg.norm(_perp(h, w - P[0])))
    r1, r2 = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    name = robot.name
    if dist > r1 + r2 + 1e-12:
        return IKSolutions(np.empty((0, 3)), (), np.empty(0), np.empty(0), False, 0,
                           "planar 3R", f"too far: {dist:.6g} m > {r1 + r2:.6g} m",
                           IKStatus.UNREACHABLE)  # fmt: skip
    if dist < abs(r1 - r2) - 1e-12:
        why = f"too close: {dist:.6g} m < {abs(r1 - r2):.6g} m"
        return IKSolutions(np.empty((0, 3)), (), np.empty(0), np.empty(0), False, 0,
                           "planar 3R", why, IKStatus.UNREACHABLE)  # fmt: skip
    c = 0.5 * (r1 * r1 + r2 * r2 - dist * dist)
    roots = CK.trig_solve(float(np.dot(b, a)), float(np.dot(b, np.cross(h, a))), c, 1e-9)
    t2s = [roots[1]] if roots[0] == 1 else [roots[1], roots[2]][: roots[0]]
    sols, labels, errs = [], [], []
    for t2 in t2s:
        Rz = so3_exp(h * t2)
        z = P[1] + Rz @ (P[2] - P[1])
        t1 = _sp1(h, z - P[0], w - P[0])
        t3 = tot - t1 - t2
        theta = np.array([t1, t2, t3]) * s  # rotations about h_i = s_i h
        q = np.empty(3)
        q[g.qidx] = (theta - g.off) / g.mult
        q = np.where(np.isfinite(robot._lower), q, (q + np.pi) % (2 * np.pi) - np.pi)
        Tq = fk(robot, q)
        ep = float(np.linalg.norm(Tq[:3, 3] - T[:3, 3]))
        er = float(np.linalg.norm(Tq[:3, :3] - T[:3, :3]))
        if ep <= tol and er <= tol and robot.within_limits(q):
            sols.append(q)
            # the elbow word of the 6R solvers (config's vocabulary): S₂ ≥ 0 puts the
            # elbow below the shoulder–wrist line; sin, as the roots are not wrapped
            labels.append(("below",) if math.sin(t2) * s[1] >= 0 else ("above",))
            errs.append((ep, er))
    if not sols:
        why = "target rotation not about the arm's axis, or outside the limits"
        return IKSolutions(np.empty((0, 3)), (), np.empty(0), np.empty(0), False, len(t2s),
                           "planar 3R", why)  # fmt: skip
    Q = np.array(sols)
    order = np.argsort(((Q - q0) ** 2).sum(1), kind="stable")
    E = np.array(errs)[order]
    Q = Q[order]
    Q.setflags(write=False)
    del name
    return IKSolutions(Q, tuple(labels[i] for i in order), E[:, 0], E[:, 1], False, len(t2s),
                       "planar 3R")  # fmt: skip
