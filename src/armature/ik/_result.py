"""Result types of the IK solvers: failure is a result, not an exception.

One result type, :class:`IKResult`, for a single call, an item of a batch
(:class:`IKBatchResult`) and an item of :func:`armature.ik.ik_all` (:class:`IKSolutions`);
its :class:`IKStatus` says what happened, ``reason`` says it in words.
"""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from armature._errors import InputError, UnreachableError

__all__ = ["IKBatchResult", "IKResult", "IKSolutions", "IKStatus"]


def _ro(a: NDArray) -> NDArray:
    a = np.array(a)
    a.setflags(write=False)
    return a


_new = object.__new__


class IKStatus(enum.Enum):
    """What an IK solve ended with (``IKResult.status``).

    Attributes:
        SOLVED: FK(q) matches the target within the tolerances.
        SINGULAR: Solved, at a singularity: q is one of a one-parameter family.
        UNREACHABLE: Proven out of reach: every subproblem of the closed form misses by
            more than its proof margin.
        LIMITS: The solutions are outside the joint limits (closed form: every one, proven;
            numeric: the best configuration presses against a limit).
        BUDGET: The numeric solver spent its iterations, restarts or time budget.
        TOLERANCE: The closed form's nearest solution misses the tolerances.
        NO_PROOF: The closed form found no solution without proving there is none (a
            near miss, a singular family at the limits, or the FK check failing).
        CONFIG: No closed-form solution has the configuration asked for.
    """

    SOLVED = "solved"
    SINGULAR = "singular"
    UNREACHABLE = "unreachable"
    LIMITS = "limits"
    BUDGET = "budget"
    TOLERANCE = "tolerance"
    NO_PROOF = "no proof"
    CONFIG = "config"

    @property
    def solved(self) -> bool:
        """Whether this status is a solution (SOLVED or SINGULAR)."""
        return self is IKStatus.SOLVED or self is IKStatus.SINGULAR


_SOLVED = IKStatus.SOLVED
_SINGULAR = IKStatus.SINGULAR


@dataclass(frozen=True, slots=True, eq=False)
class IKResult:
    """The outcome of one IK solve (immutable).

    Attributes:
        q: Joint positions [rad | m], shape (dof,) (read-only). On failure, the best
            configuration found (inside the limits, never NaN).
        status: What happened (:class:`IKStatus`).
        position_error: |p_target − p(q)| [m] (masked components only).
        rotation_error: Rotation angle [rad] between target and FK(q) (masked components).
        iterations: Iterations spent (0 for a closed form).
        solver: The solver that produced q: ``"closed-form"``, ``"numeric"``, or
            ``"numeric (closed form: <why>)"`` when the closed form gave up on the target
            without proving it out of reach and the numeric solver took over.
        reason: The status in words: ``"converged"``, ``"closed form"`` or why it failed.
        config: The configuration labels (closed form), e.g.
            ``("right", "above", "noflip")``; letter codes in :func:`config_letters`.
        attempts: Starts tried by the numeric solver (1 + restarts).

    Equality is identity (q is an array). ``bool(result)`` raises: ask ``success``.
    """

    q: NDArray[np.float64]
    status: IKStatus
    position_error: float
    rotation_error: float
    iterations: int
    solver: str
    reason: str
    config: tuple[str, ...] | None = None
    attempts: int = 1

    @property
    def success(self) -> bool:
        """Whether FK(q) matches the target within the tolerances (``status.solved``)."""
        st = self.status
        return st is _SOLVED or st is _SINGULAR

    def _replace(self, **changes: object) -> IKResult:
        """A copy with some fields replaced (:func:`dataclasses.replace`).

        Raises:
            InputError: A name that is not a field.
        """
        bad = set(changes) - set(_FIELDS)
        if bad:
            raise InputError(", ".join(sorted(bad)), f"not IKResult fields {_FIELDS}")
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]

    def raise_if_failed(self) -> IKResult:
        """Return self, or raise :class:`UnreachableError` carrying this result.

        Raises:
            UnreachableError: ``success`` is false.
        """
        if not self.success:
            raise UnreachableError(self.reason, result=self)
        return self

    def __bool__(self) -> bool:
        # an earlier IKResult was truthy on success; a dataclass would be always truthy,
        # which would silently turn ``if robot.ik(T):`` into ``if True:``
        raise TypeError("the truth value of an IKResult is ambiguous: use result.success")


_FIELDS = tuple(f.name for f in dataclasses.fields(IKResult))


class _Unfrozen:
    """IKResult's slot layout without the frozen ``__setattr__``.

    :func:`_result` fills one with plain attribute stores, then makes it an IKResult
    (``__class__`` assignment is allowed between classes of the same slots). The frozen
    ``__init__`` (one ``object.__setattr__`` call per field) costs ~2x as much on the
    single-call hot path.
    """

    __slots__ = _FIELDS
    q: NDArray[np.float64]
    status: IKStatus
    position_error: float
    rotation_error: float
    iterations: int
    solver: str
    reason: str
    config: tuple[str, ...] | None
    attempts: int


def _result(  # noqa: PLR0913
    q: NDArray[np.float64],
    status: IKStatus,
    position_error: float,
    rotation_error: float,
    iterations: int,
    solver: str,
    reason: str,
    config: tuple[str, ...] | None,
    attempts: int,
) -> IKResult:
    """An :class:`IKResult` from every field, positionally (the solvers' hot path)."""
    r = _new(_Unfrozen)
    r.q = q
    r.status = status
    r.position_error = position_error
    r.rotation_error = rotation_error
    r.iterations = iterations
    r.solver = solver
    r.reason = reason
    r.config = config
    r.attempts = attempts
    r.__class__ = IKResult  # type: ignore[assignment]
    return r  # type: ignore[return-value]


@dataclass(frozen=True, slots=True)
class IKBatchResult:
    """The outcome of solving N targets at once (arrays, read-only).

    Attributes:
        q: Shape (N, dof).
        success: Shape (N,), bool.
        position_error: Shape (N,) [m].
        rotation_error: Shape (N,) [rad].
        iterations: Shape (N,).
        solver: ``"closed-form"``, ``"numeric"``, or ``"closed-form, numeric fallback"``
            when the numeric solver took over some targets (``solvers`` says which).
        reason: One string per target.
        status: One :class:`IKStatus` per target.
        attempts: Shape (N,).
        solvers: One solver string per target (as :attr:`IKResult.solver`), or None when
            all are ``solver``.
        configs: One configuration label tuple per target (as :attr:`IKResult.config`:
            the closed form's solution, ``None`` for a target it did not solve), or None
            when no target has one (the numeric solver).
    """

    q: NDArray[np.float64]
    success: NDArray[np.bool_]
    position_error: NDArray[np.float64]
    rotation_error: NDArray[np.float64]
    iterations: NDArray[np.int64]
    solver: str
    reason: tuple[str, ...]
    status: tuple[IKStatus, ...]
    attempts: NDArray[np.int64]
    solvers: tuple[str, ...] | None = None
    configs: tuple[tuple[str, ...] | None, ...] | None = None

    def __len__(self) -> int:
        return int(self.q.shape[0])

    def __getitem__(self, i: int) -> IKResult:
        return IKResult(
            q=_ro(self.q[i]),
            status=self.status[i],
            position_error=float(self.position_error[i]),
            rotation_error=float(self.rotation_error[i]),
            iterations=int(self.iterations[i]),
            solver=self.solver if self.solvers is None else self.solvers[i],
            reason=self.reason[i],
            config=None if self.configs is None else self.configs[i],
            attempts=int(self.attempts[i]),
        )

    @property
    def success_rate(self) -> float:
        """Fraction of targets solved."""
        return float(np.mean(self.success)) if len(self) else 0.0

    def raise_if_failed(self) -> IKBatchResult:
        """Return self, or raise :class:`UnreachableError` for the first failed target.

        Raises:
            UnreachableError: Some target failed (``result`` is its :class:`IKResult`).
        """
        bad = np.flatnonzero(~self.success)
        if bad.size:
            i = int(bad[0])
            raise UnreachableError(f"target {i}: {self.reason[i]}", result=self[i])
        return self


_BATCH_FIELDS = tuple(f.name for f in dataclasses.fields(IKBatchResult))


class _UnfrozenBatch:
    """IKBatchResult's slot layout without the frozen ``__setattr__`` (see :class:`_Unfrozen`)."""

    __slots__ = _BATCH_FIELDS
    q: NDArray[np.float64]
    success: NDArray[np.bool_]
    position_error: NDArray[np.float64]
    rotation_error: NDArray[np.float64]
    iterations: NDArray[np.int64]
    solver: str
    reason: tuple[str, ...]
    status: tuple[IKStatus, ...]
    attempts: NDArray[np.int64]
    solvers: tuple[str, ...] | None
    configs: tuple[tuple[str, ...] | None, ...] | None


def _batch_result(  # noqa: PLR0913
    q: NDArray[np.float64],
    success: NDArray[np.bool_],
    position_error: NDArray[np.float64],
    rotation_error: NDArray[np.float64],
    iterations: NDArray[np.int64],
    solver: str,
    reason: tuple[str, ...],
    status: tuple[IKStatus, ...],
    attempts: NDArray[np.int64],
    solvers: tuple[str, ...] | None,
    configs: tuple[tuple[str, ...] | None, ...] | None,
) -> IKBatchResult:
    """An :class:`IKBatchResult` from every field, positionally (small batches' hot path)."""
    r = _new(_UnfrozenBatch)
    r.q = q
    r.success = success
    r.position_error = position_error
    r.rotation_error = rotation_error
    r.iterations = iterations
    r.solver = solver
    r.reason = reason
    r.status = status
    r.attempts = attempts
    r.solvers = solvers
    r.configs = configs
    r.__class__ = IKBatchResult  # type: ignore[assignment]
    return r  # type: ignore[return-value]


_ITEM_REASONS = ("closed form", "closed form (singular: one of a one-parameter family)")
_REASON_NONE = "outside the workspace: the subproblems have no solution"
_REASON_NEAR = "no exact closed-form solution (a subproblem misses by less than its proof margin)"
_REASON_LIMITS = "every closed-form solution is outside the joint limits"


class IKSolutions:
    """Every closed-form solution of one target, nearest to q0 first (read-only).

    Attributes:
        q: Shape (K, dof), read-only; K may be 0.
        config: One label tuple per solution, e.g. ``("right", "above", "noflip")``.
        position_error: Shape (K,) [m], FK-verified.
        rotation_error: Shape (K,) [rad], FK-verified.
        singular: A one-parameter family was met (wrist or shoulder singularity); each
            solution of it is a representative.
        raw_count: Solutions of the geometry before the limit and FK checks.
        solver: The closed form used.
        reason: Empty, or why there are no solutions: outside the workspace (proven: every
            subproblem misses by more than its margin), a near miss (not a proof: the
            numeric solver may reach it), the joint limits, or the FK check.
        status: SOLVED (SINGULAR) when there are solutions, else why not, as
            :class:`IKStatus`: UNREACHABLE, LIMITS (proven) or NO_PROOF.

    Item ``i`` (and iteration) gives solution i as an :class:`IKResult`, the type of
    :func:`armature.ik.ik`'s result; ``q`` holds every solution as one array.

    A result of the compiled solver keeps the kernel's one output block: ``q`` and the
    errors are views of it, made (and the block made read-only) on first access, and the
    labels are decoded on first access.
    """

    __slots__ = ("_buf", "_config", "_ep", "_er", "_meta", "_n", "_q", "_reason",
                 "_singular", "_raw", "_status")  # fmt: skip
    _buf: NDArray[np.float64] | None
    _config: tuple[tuple[str, ...], ...] | None
    _ep: NDArray[np.float64] | None
    _er: NDArray[np.float64]
    _meta: tuple[int, int, dict[float, tuple[str, ...]] | None, str]
    _n: int
    _q: NDArray[np.float64] | None
    _reason: str | None
    _singular: bool
    _raw: int
    _status: IKStatus | None

    def __init__(  # noqa: PLR0913
        self,
        q: NDArray[np.float64],
        config: tuple[tuple[str, ...], ...],
        position_error: NDArray[np.float64],
        rotation_error: NDArray[np.float64],
        singular: bool,
        raw_count: int,
        solver: str,
        reason: str = "",
        status: IKStatus | None = None,
    ) -> None:
        self._buf = None
        self._status = status
        self._q = q
        self._n = int(q.shape[0])
        self._meta = (0, int(q.shape[1]) if q.ndim == 2 else 0, None, solver)
        self._config = config
        self._ep = position_error
        self._er = rotation_error
        self._singular = singular
        self._raw = raw_count
        self._reason = reason

    @property
    def q(self) -> NDArray[np.float64]:
        q = self._q
        if q is None:
            buf = self._buf
            assert buf is not None
            buf.setflags(write=False)  # no view of it has been handed out before
            dof = self._meta[1]
            q = self._q = buf[: self._n * dof].reshape(self._n, dof)
        return q

    @property
    def config(self) -> tuple[tuple[str, ...], ...]:
        c = self._config
        if c is None:
            cap, dof, words, _ = self._meta
            o = cap * dof
            buf = self._buf
            assert buf is not None and words is not None
            c = tuple(map(words.__getitem__, buf[o : o + self._n].tolist()))
            self._config = c
        return c

    def _errors(self) -> None:
        n, buf = self._n, self._buf
        cap, dof = self._meta[0], self._meta[1]
        assert buf is not None
        buf.setflags(write=False)
        o = cap * dof + cap
        self._ep = buf[o : o + n]
        self._er = buf[o + cap : o + cap + n]

    @property
    def position_error(self) -> NDArray[np.float64]:
        if self._ep is None:
            self._errors()
        return self._ep  # type: ignore[return-value]

    @property
    def rotation_error(self) -> NDArray[np.float64]:
        if self._ep is None:
            self._errors()
        return self._er

    @property
    def singular(self) -> bool:
        if self._buf is not None:
            return bool(self._buf[-5])
        return bool(self._singular)

    @property
    def raw_count(self) -> int:
        if self._buf is not None:
            return int(self._buf[-6])
        return int(self._raw)

    @property
    def solver(self) -> str:
        return self._meta[3]

    @property
    def reason(self) -> str:
        r = self._reason
        if r is None:
            r = ""
            if self._n == 0:
                info = self._buf[-6:]  # type: ignore[index]
                if info[0] == 0:
                    r = _REASON_NEAR if info[4] > 0 or info[5] > 0 else _REASON_NONE
                elif info[2] == 0:
                    r = f"all {int(info[0])} solutions are outside the joint limits"
                    if info[5] > 0:
                        r += " (near a singular family: not a proof)"
                else:
                    r = f"{int(info[2])} of {int(info[0])} solutions failed the FK check"
            self._reason = r
        return r

    def __len__(self) -> int:
        return self._n

    @property
    def status(self) -> IKStatus:
        if self._n:
            return _SINGULAR if self.singular else _SOLVED
        if self._buf is None:  # planar 3R and swept grids: as their solver said
            return IKStatus.NO_PROOF if self._status is None else self._status
        info = self._buf[-6:]
        if info[0] == 0:
            return IKStatus.NO_PROOF if info[4] > 0 or info[5] > 0 else IKStatus.UNREACHABLE
        if info[2] == 0:
            return IKStatus.NO_PROOF if info[5] > 0 else IKStatus.LIMITS
        return IKStatus.NO_PROOF

    def __iter__(self) -> Iterator[IKResult]:
        return (self[i] for i in range(len(self)))

    def __getitem__(self, i: int) -> IKResult:
        n = len(self)
        if not -n <= i < n:
            raise IndexError(f"solution {i} of {n}")
        sing = self.singular
        return _result(self.q[i], _SINGULAR if sing else _SOLVED,
                       float(self.position_error[i]), float(self.rotation_error[i]), 0,
                       "closed-form", _ITEM_REASONS[sing], self.config[i], 1)  # fmt: skip

    def __repr__(self) -> str:
        return (f"IKSolutions(n={len(self)}, solver={self.solver!r}, singular={self.singular},"
                f" raw_count={self.raw_count}, reason={self.reason!r})")  # fmt: skip


def packed_solutions(
    buf: NDArray[np.float64],
    n: int,
    meta: tuple[int, int, dict[float, tuple[str, ...]] | None, str],
) -> IKSolutions:
    """An :class:`IKSolutions` of ``cf_solve``'s output block (its slots set directly).

    The block: q (cap, dof), codes, ep, er (cap each), info (6). ``meta`` is (cap, dof,
    code -> label words, solver name), one tuple per solver and capacity. Nothing is
    sliced here: the views are made on first access.
    """
    self = _new(IKSolutions)
    self._buf = buf
    self._n = n
    self._meta = meta
    self._q = None
    self._config = None
    self._ep = None
    self._reason = None
    return self
