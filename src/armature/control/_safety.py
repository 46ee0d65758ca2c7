"""The last gate before a driver: every command is checked against the limits.

Whatever produced it — a joint or Cartesian tracker, a moving goal, a brake — a command
reaches the driver only if, joint by joint,

* its position is inside the joint limits and its velocity, acceleration inside theirs;
* its step from the last command is one the limits allow in one period
  (``|Δq| ≤ v·dt``, ``|Δq̇| ≤ a·dt``, ``|Δq̈| ≤ j·dt``: no jump hides between samples);
* a stop from it at the arm's full limits stays inside the position and velocity limits
  (checked exactly, with the brake's own profile in closed form (``_stopping``), when a
  cheap bound says it may not).

A command that fails is refused and the arm brakes from the last one that passed, which
by the same rule can stop inside the limits: by induction no command ever leaves them.
The per-joint checks are compiled (``_gate_kernel``); so is the exact stop check, needed
only near a limit (``_stop_kernel``, once numba's cache has it: Python floats until then).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from armature.control import _gate_kernel, _stop_kernel
from armature.control._gate_kernel import REL
from armature.control._stopping import plan_stop

FloatArray = NDArray[np.float64]

__all__ = ["Gate", "Verdict"]

# the stop kernel's codes, 1-3
_BRAKING = ("", "velocity while braking", "position while braking", "position while braking")
# the kernel's codes, 1-7
_QUANTITY = (
    "",
    "a finite value",
    "position",
    "velocity",
    "acceleration",
    "position step",
    "velocity step",
    "jerk",
)


@dataclass(frozen=True, slots=True)
class Verdict:
    """Why a command was refused: the joint, the quantity, its value and the bound."""

    joint: int
    quantity: str
    value: float
    limit: float


class Gate:
    """The limit checks of one arm.

    Args:
        lower, upper: Joint position limits [rad | m] (may be infinite), shape (dof,).
        velocity, acceleration, jerk: The arm's full limits (finite, positive), (dof,).
        period: Control period [s].
    """

    def __init__(
        self,
        lower: FloatArray,
        upper: FloatArray,
        velocity: FloatArray,
        acceleration: FloatArray,
        jerk: FloatArray,
        period: float,
    ) -> None:
        self.n = len(lower)
        self.lower = np.array(lower, np.float64)
        self.upper = np.array(upper, np.float64)
        self.set_limits(velocity, acceleration, jerk)
        self.dt = float(period)
        self._out = np.zeros(3)
        # the compiled check's entry point (compiled or loaded here, off the cycle)
        self._check_command = _gate_kernel.kernels()[0]
        # the exact stop check compiled where numba's cache has it (loaded here, off the
        # cycle), else plan_stop on Python floats: the same verdicts, bit for bit
        self._stop = _stop_kernel.kernel() if _stop_kernel.cached() else None
        self._work = np.empty(_stop_kernel.ROWS * self.n)

    def set_limits(self, velocity: FloatArray, acceleration: FloatArray, jerk: FloatArray) -> None:
        """New full limits (``set_limits`` of the user)."""
        self.v = np.array(velocity, np.float64)
        self.a = np.array(acceleration, np.float64)
        self.j = np.array(jerk, np.float64)
        self._lists = (self.v.tolist(), self.a.tolist(), self.j.tolist())

    def check(
        self,
        q: FloatArray,
        qd: FloatArray,
        qdd: FloatArray,
        q0: FloatArray,
        qd0: FloatArray,
        qdd0: FloatArray,
    ) -> Verdict | None:
        """``None`` when the command ``(q, qd, qdd)`` after ``(q0, qd0, qdd0)`` may go out.

        All arguments are float64 arrays of shape (dof,).
        """
        out = self._out
        code = self._check_command(
            q, qd, qdd, q0, qd0, qdd0, self.lower, self.upper, self.v, self.a, self.j, self.dt, out
        )
        if code == 0:
            return None
        if code < 8:
            return Verdict(int(out[0]), _QUANTITY[code], float(out[1]), float(out[2]))
        stop = self._stop
        if stop is not None:
            code = stop(q, qd, qdd, self.lower, self.upper, self.v, self.a, self.j,
                        self._work, out)  # fmt: skip
            if code == 0:
                return None
            return Verdict(int(out[0]), _BRAKING[code], float(out[1]), float(out[2]))
        return self._check_stop(q, qd, qdd)

    def _check_stop(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> Verdict | None:
        """The exact stop check on Python floats (where its kernel is not compiled yet)."""
        V, A, J = self._lists
        plan = plan_stop(q.tolist(), qd.tolist(), qdd.tolist(), V, A, J)
        lower, upper = self.lower, self.upper
        for i in range(self.n):
            lo, hi, span = float(lower[i]), float(upper[i]), 1.0 + abs(float(q[i]))
            if plan.v_peak[i] > V[i] * (1 + REL) + 1e-12:
                return Verdict(i, "velocity while braking", plan.v_peak[i], V[i])
            if plan.lo[i] < lo - REL * span:
                return Verdict(i, "position while braking", plan.lo[i], lo)
            if plan.hi[i] > hi + REL * span:
                return Verdict(i, "position while braking", plan.hi[i], hi)
        return None
