"""Result types of the IK solvers: failure is a result, not an exception."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from armature._errors import UnreachableError

__all__ = ["IKBatchResult", "IKResult", "IKSolutions"]


def _ro(a: NDArray) -> NDArray:
    a = np.array(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, slots=True)
class IKResult:
    """The outcome of one IK solve.

    Attributes:
        q: Joint positions [rad | m], shape (dof,) (read-only). On failure, the best
            configuration found (inside the limits, never NaN).
        success: Whether FK(q) matches the target within the tolerances.
        position_error: |p_target − p(q)| [m] (masked components only).
        rotation_error: Rotation angle [rad] between target and FK(q) (masked components).
        iterations: Iterations spent (0 for a closed form).
        solver: ``"closed-form"`` or ``"numeric"``.
        reason: ``"converged"``, ``"closed form"`` or why it failed.
        config: The configuration labels (closed form), e.g. ``("right", "above", "down")``.
        attempts: Starts tried by the numeric solver (1 + restarts).
    """

    q: NDArray[np.float64]
    success: bool
    position_error: float
    rotation_error: float
    iterations: int
    solver: str
    reason: str
    config: tuple[str, ...] | None = None
    attempts: int = 1

    def raise_if_failed(self) -> IKResult:
        """Return self, or raise :class:`UnreachableError` carrying this result.

        Raises:
            UnreachableError: ``success`` is false.
        """
        if not self.success:
            raise UnreachableError(self.reason, result=self)
        return self

    def __bool__(self) -> bool:
        return self.success


@dataclass(frozen=True, slots=True)
class IKBatchResult:
    """The outcome of solving N targets at once (arrays, read-only).

    Attributes:
        q: Shape (N, dof).
        success: Shape (N,), bool.
        position_error: Shape (N,) [m].
        rotation_error: Shape (N,) [rad].
        iterations: Shape (N,).
        solver: ``"closed-form"`` or ``"numeric"``.
        reason: One string per target.
        attempts: Shape (N,).
    """

    q: NDArray[np.float64]
    success: NDArray[np.bool_]
    position_error: NDArray[np.float64]
    rotation_error: NDArray[np.float64]
    iterations: NDArray[np.int64]
    solver: str
    reason: tuple[str, ...]
    attempts: NDArray[np.int64]

    def __len__(self) -> int:
        return int(self.q.shape[0])

    def __getitem__(self, i: int) -> IKResult:
        return IKResult(
            q=_ro(self.q[i]),
            success=bool(self.success[i]),
            position_error=float(self.position_error[i]),
            rotation_error=float(self.rotation_error[i]),
            iterations=int(self.iterations[i]),
            solver=self.solver,
            reason=self.reason[i],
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


@dataclass(frozen=True, slots=True)
class IKSolutions:
    """Every closed-form solution of one target, nearest to q0 first.

    Attributes:
        q: Shape (K, dof), read-only; K may be 0.
        config: One label tuple per solution, e.g. ``("right", "above", "down")``.
        position_error: Shape (K,) [m], FK-verified.
        rotation_error: Shape (K,) [rad], FK-verified.
        singular: A one-parameter family was met (wrist or shoulder singularity); each
            solution of it is a representative.
        raw_count: Solutions of the geometry before the limit and FK checks.
        solver: The closed form used.
        reason: Empty, or why there are no solutions (outside the workspace, limits).
    """

    q: NDArray[np.float64]
    config: tuple[tuple[str, ...], ...]
    position_error: NDArray[np.float64]
    rotation_error: NDArray[np.float64]
    singular: bool
    raw_count: int
    solver: str
    reason: str = ""

    def __len__(self) -> int:
        return int(self.q.shape[0])

    def __iter__(self):  # type: ignore[no-untyped-def]
        return iter(self.q)

    def __getitem__(self, i: int) -> NDArray[np.float64]:
        return self.q[i]
