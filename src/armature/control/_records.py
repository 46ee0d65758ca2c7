"""What the controller reports: a manipulator's log and the loop's timing."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Log", "Payload", "Timing"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Log:
    """The retained cycles of one manipulator (the last ``log_seconds``), in time order.

    Attributes:
        t: Controller time of each sample [s], shape (N,): the end of its cycle, when the
            commanded state is due.
        q: Commanded joint positions [rad | m], shape (N, dof).
        qd: Commanded joint velocities, shape (N, dof).
        qdd: Commanded joint accelerations, shape (N, dof).
        q_measured: Measured joint positions at the start of the cycle (the reading the
            command was computed from; one period before ``t``), shape (N, dof).
        state: The arm's state in each cycle (an ``ArmState`` value: 0 idle, 1 moving,
            2 stopping, 3 faulted, 4 estopped), shape (N,).
        joint_names: The arm's joint names (for ``Trajectory.from_log``).
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    q_measured: FloatArray
    state: NDArray[np.int8]
    joint_names: tuple[str, ...] = ()

    @classmethod
    def from_rows(cls, rows: FloatArray, dof: int, joint_names: tuple[str, ...] = ()) -> Log:
        """Split the loop's rows ``[t, q, qd, qdd, q_measured, state]`` into read-only arrays."""
        parts = [
            rows[:, 0],
            rows[:, 1 : 1 + dof],
            rows[:, 1 + dof : 1 + 2 * dof],
            rows[:, 1 + 2 * dof : 1 + 3 * dof],
            rows[:, 1 + 3 * dof : 1 + 4 * dof],
        ]
        out = [np.ascontiguousarray(p) for p in parts]
        state = rows[:, 1 + 4 * dof].astype(np.int8)
        for a in out:
            a.setflags(write=False)
        state.setflags(write=False)
        return cls(out[0], out[1], out[2], out[3], out[4], state, tuple(joint_names))


@dataclass(frozen=True, slots=True)
class Payload:
    """What the arm carries beyond its flange (``arm.set_payload``), as UR's ``setPayload``.

    Attributes:
        mass: Mass [kg], >= 0.
        com: Its centre of mass [m] in the flange frame (the tip link's own frame, before
            any tool transform), shape (3,).
        inertia: Its inertia tensor about the centre of mass [kg·m²] in the flange's axes,
            shape (3, 3), symmetric positive semi-definite; ``None``: a point mass.
    """

    mass: float
    com: FloatArray
    inertia: FloatArray | None = None


@dataclass(frozen=True, slots=True)
class Timing:
    """The loop's timing (real clock; under the simulated clock every figure is nominal).

    Attributes:
        period: Nominal period [s].
        period_mean: Mean period between wake-ups [s].
        jitter_p50: Median |wake-up − deadline| [s].
        jitter_p99: 99th percentile of |wake-up − deadline| [s].
        jitter_max: Largest |wake-up − deadline| [s].
        late: Cycles that woke more than half a period late.
        missed: Cycles skipped after a stall (never run as a catch-up burst).
        cycles: Cycles run.
        cost_mean: Mean computation time of a cycle [s] (all arms).
        cost_p50: Median computation time of a cycle [s] (robust to preemption).
        cost_p99: 99th percentile of the cycle's computation time [s].
        realtime: What the OS granted: scheduler and CPU affinity.
        starts_prepared: Simulated clock: segment starts whose generator (planning, IK,
            a Cartesian pre-check) was built between cycles, not counted in ``cost_*``.
        start_prep_p50: Their median time [s].
        start_prep_max: Their longest [s].
    """

    period: float
    period_mean: float
    jitter_p50: float
    jitter_p99: float
    jitter_max: float
    late: int
    missed: int
    cycles: int
    cost_mean: float
    cost_p50: float
    cost_p99: float
    realtime: str
    starts_prepared: int = 0
    start_prep_p50: float = 0.0
    start_prep_max: float = 0.0
