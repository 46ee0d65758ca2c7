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
The checks run on Python floats: six or seven numbers, where NumPy's dispatch costs more
than the arithmetic (see ``_scalar``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from armature.control._stopping import plan_stop

__all__ = ["Gate", "Verdict"]

_QUANTITY = ("position", "velocity", "acceleration", "position step", "velocity step", "jerk")
_REL = 1e-9  # relative slack of a bound: rounding of a profile evaluated in float64
_STEP_REL = 1e-6  # the step checks compare differences of nearly equal numbers


@dataclass(frozen=True, slots=True)
class Verdict:
    """Why a command was refused: the joint, the quantity, its value and the bound."""

    joint: int
    quantity: str
    value: float
    limit: float


class Gate:
    """The limit checks of one arm (its limits as lists, and a brake planner for the exact check).

    Args:
        lower, upper: Joint position limits [rad | m] (may be infinite).
        velocity, acceleration, jerk: The arm's full limits (finite, positive).
        period: Control period [s].
    """

    def __init__(
        self,
        lower: list[float],
        upper: list[float],
        velocity: list[float],
        acceleration: list[float],
        jerk: list[float],
        period: float,
    ) -> None:
        self.n = len(lower)
        self.lower, self.upper = lower, upper
        self.set_limits(velocity, acceleration, jerk)
        self.dt = period
        self.exact_checks = 0  # how often the cheap bound was not enough (a figure)

    def set_limits(
        self, velocity: list[float], acceleration: list[float], jerk: list[float]
    ) -> None:
        """New full limits (``set_limits`` of the user)."""
        self.v, self.a, self.j = velocity, acceleration, jerk

    def check(
        self,
        q: list[float],
        qd: list[float],
        qdd: list[float],
        q0: list[float],
        qd0: list[float],
        qdd0: list[float],
    ) -> Verdict | None:
        """``None`` when the command ``(q, qd, qdd)`` after ``(q0, qd0, qdd0)`` may go out."""
        dt = self.dt
        isfinite = math.isfinite
        moving = fast = False
        t_rest = 0.0
        for i in range(self.n):
            x, v, a = q[i], qd[i], qdd[i]
            if not (isfinite(x) and isfinite(v) and isfinite(a)):
                return Verdict(i, "a finite value", math.nan, math.nan)
            lo, hi = self.lower[i], self.upper[i]
            span = 1.0 + abs(x)
            if x < lo - _REL * span or x > hi + _REL * span:
                return Verdict(i, "position", x, lo if x < lo else hi)
            vm, am, jm = self.v[i], self.a[i], self.j[i]
            if abs(v) > vm * (1 + _REL) + 1e-12:
                return Verdict(i, "velocity", v, vm)
            if abs(a) > am * (1 + _REL) + 1e-12:
                return Verdict(i, "acceleration", a, am)
            if abs(x - q0[i]) > vm * dt * (1 + _STEP_REL) + 1e-12 * span:
                return Verdict(i, "position step", (x - q0[i]) / dt, vm)
            if abs(v - qd0[i]) > am * dt * (1 + _STEP_REL) + 1e-9:
                return Verdict(i, "velocity step", (v - qd0[i]) / dt, am)
            if abs(a - qdd0[i]) > jm * dt * (1 + _STEP_REL) + 1e-6:
                return Verdict(i, "jerk", (a - qdd0[i]) / dt, jm)
            if v != 0.0 or a != 0.0:
                # the peak speed (after the acceleration is ramped out) and a bound on
                # the time to rest from it
                vp = max(abs(v), abs(v + a * abs(a) / (2.0 * jm)))
                moving = True
                fast = fast or vp > vm
                t_rest = max(t_rest, abs(a) / jm + vp / am + am / jm)
        if not moving:
            return None
        if not fast:
            # a stop moves each joint at most its velocity limit for t_rest (both kinds of
            # stop respect it); only a state that may reach a limit needs the exact plan
            for i in range(self.n):
                reach = self.v[i] * t_rest * (1.0 + 1e-6) + 1e-9
                if q[i] + reach > self.upper[i] or q[i] - reach < self.lower[i]:
                    break
            else:
                return None
        self.exact_checks += 1
        plan = plan_stop(q, qd, qdd, self.v, self.a, self.j)
        for i in range(self.n):
            lo, hi, span = self.lower[i], self.upper[i], 1.0 + abs(q[i])
            if plan.v_peak[i] > self.v[i] * (1 + _REL) + 1e-12:
                return Verdict(i, "velocity while braking", plan.v_peak[i], self.v[i])
            if plan.lo[i] < lo - _REL * span:
                return Verdict(i, "position while braking", plan.lo[i], lo)
            if plan.hi[i] > hi + _REL * span:
                return Verdict(i, "position while braking", plan.hi[i], hi)
        return None
