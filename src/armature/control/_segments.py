"""What the user's process sends the loop: motion segments and guard conditions.

Segments are validated in the user's process (bad input never reaches the loop) and sent
with cloudpickle; guard conditions run in the loop each cycle on the measured state.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from armature._errors import InputError

if TYPE_CHECKING:
    from armature.control._transform import Position, Transform

__all__ = [
    "Condition",
    "Measured",
    "Segment",
    "until_distance",
    "until_force",
    "until_predicate",
    "until_torque",
]

FloatArray = NDArray[np.float64]


@dataclass(slots=True)
class Segment:
    """One queued command of a manipulator (built by Manipulator, run by the loop)."""

    kind: str  # "movej" | "move" | "stop" | "play" | "servo" | "jog"
    mode: str = "joint"  # "joint" | "cartesian" (how a "move" interpolates)
    q: FloatArray | None = None  # fixed joint goal
    position: Position | None = None  # a position equation goal
    config: str | None = None  # closed-form IK configuration of the goal
    speed: float = 1.0
    duration: float = 0.0  # stop(d) [s]
    until: Condition | None = None
    sync: tuple[int, int] | None = None  # (group id, number of arms)
    label: str = ""
    avoid: bool = False  # movej(avoid=True): planned around the scene at the start
    timeout: float = 1.0  # [s, wall] the planner's budget (avoid=True)
    blend: float = 0.0  # pass within this of the goal into a queued motion [rad | m]
    samples: tuple[FloatArray, FloatArray, FloatArray] | None = None  # play(): at the period
    tool: FloatArray | None = None  # the tool E it was queued under (set by the loop)


class Measured:
    """The measured state a guard condition sees (one object per arm, refilled each cycle).

    Attributes:
        t: Controller time [s].
        q: Measured joint positions [rad | m], shape (dof,).
        qd: Measured joint velocities, shape (dof,).
        tau: Measured joint torques [N·m | N], shape (dof,), or ``None``.
        wrench: External wrench ``[f; m]`` at the tool in base axes, shape (6,), or ``None``.
        pose: Measured tool pose in the world, shape (4, 4).
    """

    __slots__ = ("_eval", "pose", "q", "qd", "t", "tau", "wrench")

    def __init__(self) -> None:
        self.t = 0.0
        self.q: FloatArray = np.zeros(0)
        self.qd: FloatArray = np.zeros(0)
        self.tau: FloatArray | None = None
        self.wrench: FloatArray | None = None
        self.pose: FloatArray = np.eye(4)
        self._eval: Callable[[Transform], FloatArray] | None = None

    def frame(self, transform: Transform) -> FloatArray:
        """The world pose of a transform this cycle, shape (4, 4)."""
        if self._eval is None:  # pragma: no cover - the loop always sets it
            raise InputError("transform", "no evaluator outside the loop")
        return self._eval(transform)


class Condition:
    """A guard of ``move(..., until=condition)``: true stops the segment.

    Build one with :func:`until_force`, :func:`until_torque`, :func:`until_distance` or
    :func:`until_predicate`.
    """

    def __init__(self, description: str, check: Callable[[Measured], bool]) -> None:
        self.description = description
        self._check = check

    def __call__(self, m: Measured) -> bool:
        """True when the segment must stop."""
        return bool(self._check(m))

    def __repr__(self) -> str:
        return f"Condition({self.description})"


def _positive(value: float, argument: str) -> float:
    v = float(value)
    if not (np.isfinite(v) and v > 0):
        raise InputError(argument, f"must be a positive finite number, not {value!r}")
    return v


def until_force(threshold: float) -> Condition:
    """Stop when the measured external force at the tool exceeds ``threshold`` [N].

    Raises:
        InputError: ``threshold`` is not positive.
    """
    f = _positive(threshold, "threshold")

    def check(m: Measured) -> bool:
        w = m.wrench
        return w is not None and float(np.sqrt(w[0] ** 2 + w[1] ** 2 + w[2] ** 2)) > f

    return Condition(f"|force| > {f:g} N", check)


def until_torque(joint: int, threshold: float) -> Condition:
    """Stop when joint ``joint``'s measured |torque| exceeds ``threshold`` [N·m | N].

    Raises:
        InputError: ``joint`` is negative or ``threshold`` is not positive.
    """
    if int(joint) < 0:
        raise InputError("joint", f"must be a joint index >= 0, not {joint}")
    j, f = int(joint), _positive(threshold, "threshold")

    def check(m: Measured) -> bool:
        return m.tau is not None and j < m.tau.size and abs(float(m.tau[j])) > f

    return Condition(f"|tau[{j}]| > {f:g}", check)


def until_distance(frame: Transform, distance: float) -> Condition:
    """Stop when the tool origin comes within ``distance`` [m] of ``frame``'s origin.

    Raises:
        InputError: ``distance`` is not positive.
    """
    d = _positive(distance, "distance")

    def check(m: Measured) -> bool:
        p = m.frame(frame)[:3, 3]
        return float(np.linalg.norm(m.pose[:3, 3] - p)) < d

    return Condition(f"distance to {frame.name!r} < {d:g} m", check)


def until_predicate(f: Callable[[Measured], Any], description: str = "predicate") -> Condition:
    """Stop when ``f(measured)`` is true (runs in the loop's process every cycle).

    Raises:
        InputError: ``f`` is not callable.
    """
    if not callable(f):
        raise InputError("f", "must be callable f(measured) -> bool")
    return Condition(description, f)
