"""The driver interface: one robot's hardware or simulator as the control loop sees it.

Adding a real robot means writing one :class:`Driver` subclass:

* the constructor runs in the user's process and keeps only picklable settings (host
  names, gains): the driver is sent to the loop's process with ``cloudpickle``;
* :meth:`Driver.open` runs in the loop's process before the first cycle: connect there;
* each cycle the loop calls :meth:`Driver.read`, then :meth:`Driver.write` with the command,
  then :meth:`Driver.advance` (a real robot's driver returns at once);
* the driver's own watchdog holds the robot when ``write`` stops coming for
  ``watchdog_timeout`` seconds (a dead loop must not leave a robot moving);
* :meth:`Driver.hold` holds the measured position (halt, emergency stop);
* :meth:`Driver.close` releases the hardware;
* optionally, :meth:`Driver.set_payload` takes the payload at the flange (a driver that
  does not override it refuses a payload with an ``InputError`` naming itself).

None of these may allocate per cycle on a hot path: ``read`` refills one preallocated
:class:`DriverState`.

Faults: a driver raises only armature errors, and never hands out a NaN silently::

    ArmatureError
    ├── InputError     a bad command (wrong shape, NaN or infinite entry): the driver
    │                  holds first, then raises; or a call on a driver that is not open
    └── DriverFault    the driver cannot go on: its simulation diverged, a measurement
                       is not finite (latched until the driver is opened again)

:meth:`Driver.hold` and :meth:`Driver.close` never raise because of the driver's state:
they may be called before :meth:`Driver.open`, after a failed call, after a fault, and
any number of times.
"""

from __future__ import annotations

import abc
import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import ArmatureError, InputError

if TYPE_CHECKING:
    from armature.model import Robot

__all__ = ["Driver", "DriverFault", "DriverState", "check_payload", "take_command"]

FloatArray = NDArray[np.float64]


class DriverFault(ArmatureError):
    """A driver cannot go on: its simulation diverged or it measured something not finite.

    The fault latches: every later :meth:`Driver.read`, :meth:`Driver.write` and
    :meth:`Driver.advance` raises it again until the driver is opened anew;
    :meth:`Driver.hold` and :meth:`Driver.close` stay safe.

    Attributes:
        driver: The backend's name (``"mujoco"``, ``"sim"``).
        reason: What went wrong, in words.
        time: Driver time of the fault [s].
    """

    def __init__(self, driver: str, reason: str, time: float) -> None:
        self.driver = driver
        self.reason = reason
        self.time = float(time)
        super().__init__(f"{driver} driver fault at t = {self.time:.6g} s: {reason}")

    def __reduce__(self) -> tuple[type[DriverFault], tuple[str, str, float]]:
        # rebuilt from its fields when it crosses a process boundary (pickle)
        return (DriverFault, (self.driver, self.reason, self.time))


def take_command(
    q: ArrayLike,
    qd: ArrayLike,
    qdd: ArrayLike,
    out: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
) -> InputError | None:
    """Copy a command into ``out`` (q, qd, qdd), or say why it is refused.

    The one rule of what a driver accepts: one finite value per joint, no broadcasting.
    No temporary arrays on the accepting path. A refused command may leave ``out``
    partly written: pass scratch buffers, not the driver's live command.

    Args:
        q: Commanded positions [rad | m], shape (dof,).
        qd: Velocity feed-forward [rad/s | m/s], shape (dof,).
        qdd: Acceleration feed-forward [rad/s² | m/s²], shape (dof,).
        out: Three float64 arrays of shape (dof,) to copy into.

    Returns:
        ``None`` when the command was taken, else the InputError (naming the argument
        and the joint) for the caller to raise after it has made the robot safe.
    """
    for name, src, dst in zip(("q", "qd", "qdd"), (q, qd, qdd), out, strict=True):
        if np.shape(src) != dst.shape:  # no broadcasting: one value per joint
            return InputError(name, f"expected shape {dst.shape}, got {np.shape(src)}")
        try:
            dst[:] = src
        except (TypeError, ValueError):
            return InputError(name, f"expected {dst.shape[0]} numbers, got {src!r}")
        # a sum is finite only if every entry is (no per-cycle temporary array)
        if not math.isfinite(float(np.add.reduce(dst))):
            bad = np.flatnonzero(~np.isfinite(dst))
            if bad.size:
                return InputError(
                    name,
                    f"NaN or infinite command at joint index {int(bad[0])} "
                    f"({dst[bad[0]]}); the driver holds where it is",
                )
    return None


def check_payload(mass: Any, com: Any, inertia: Any) -> tuple[float, FloatArray, FloatArray | None]:
    """A payload's ``(mass, com, inertia)`` checked, as read-only float64 arrays.

    The one rule of ``arm.set_payload`` and :meth:`Driver.set_payload`: mass [kg]
    finite and >= 0; com [m] shape (3,), finite; inertia [kg·m²] ``None`` (a point mass)
    or shape (3, 3), finite, symmetric, positive semi-definite, its principal moments
    within the triangle inequality.

    Raises:
        InputError: Naming the argument and the broken rule.
    """
    try:
        m = float(mass)
    except (TypeError, ValueError):
        raise InputError("mass", f"must be a mass >= 0 [kg], not {mass!r}") from None
    if not (math.isfinite(m) and m >= 0.0):
        raise InputError("mass", f"must be a finite mass >= 0 [kg], not {mass!r}")
    try:
        c = np.array(com, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("com", f"expected 3 numbers [m], got {com!r}") from None
    if c.shape != (3,):
        raise InputError("com", f"expected a centre of mass [m] of shape (3,), got {c.shape}")
    if not np.isfinite(c).all():
        raise InputError("com", "must be finite")
    c.setflags(write=False)
    if inertia is None:
        return m, c, None
    try:
        I_com = np.array(inertia, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("inertia", f"expected a (3, 3) tensor, got {inertia!r}") from None
    if I_com.shape != (3, 3):
        raise InputError("inertia", f"expected shape (3, 3), got {I_com.shape}")
    if not np.isfinite(I_com).all():
        raise InputError("inertia", "must be finite")
    scale = float(np.abs(I_com).max())
    tol = 1e-9 * max(scale, 1e-300)
    asym = float(np.abs(I_com - I_com.T).max())
    if asym > tol:
        raise InputError("inertia", f"must be symmetric (|I - I^T| = {asym:.3g} kg·m²)")
    I_com = 0.5 * (I_com + I_com.T)
    w = np.linalg.eigvalsh(I_com)
    if w[0] < -tol:
        raise InputError(
            "inertia", f"must be positive semi-definite (an eigenvalue is {w[0]:.3g} kg·m²)"
        )
    if w[0] + w[1] < w[2] - tol:
        raise InputError(
            "inertia",
            f"principal moments {w[0]:.3g}, {w[1]:.3g}, {w[2]:.3g} kg·m² break the triangle "
            "inequality I1 + I2 >= I3 that every rigid body's satisfy",
        )
    I_com.setflags(write=False)
    return m, c, I_com


class DriverState:
    """One reading of a robot's measured state, preallocated and refilled in place.

    Attributes:
        q: Measured joint positions [rad | m], shape (dof,).
        qd: Measured joint velocities [rad/s | m/s], shape (dof,).
        tau: Measured joint torques/forces [N·m | N], shape (dof,), or ``None`` when the
            driver does not measure them.
        wrench: External force/torque at the tool ``[f; m]`` [N; N·m] in base axes, shape
            (6,), or ``None`` when not measured.
        time: Driver time of the reading [s].
    """

    __slots__ = ("q", "qd", "tau", "time", "wrench")

    def __init__(self, dof: int, *, tau: bool = False, wrench: bool = False) -> None:
        self.q: NDArray[np.float64] = np.zeros(dof)
        self.qd: NDArray[np.float64] = np.zeros(dof)
        self.tau: NDArray[np.float64] | None = np.zeros(dof) if tau else None
        self.wrench: NDArray[np.float64] | None = np.zeros(6) if wrench else None
        self.time: float = 0.0


class Driver(abc.ABC):
    """One robot's hardware or simulator as the control loop sees it.

    Constructed in the user's process, then sent (cloudpickle) to the loop's process, where
    :meth:`open` is called: nothing unpicklable (a MuJoCo model, a socket) may be created
    before :meth:`open`.

    Attributes:
        name: Short name of the backend (``"sim"``, ``"mujoco"``, ...).
        settle_tolerance: Joint error [rad | m] under which a motion counts as arrived, or
            ``None`` for perfect tracking (the kinematic simulator).
        settle_timeout: Time [s] after the trajectory ends before ``wait()`` raises when the
            measured state has not settled.
        watchdog_timeout: Time [s] without :meth:`write` after which the driver holds the
            robot by itself; the loop also abandons a call that has not returned within it
            (a hung driver faults its arm alone).
        inline: True for in-process simulators whose calls cannot block: the loop calls
            them in its own thread. False (the default, for hardware) runs each call in a
            worker thread of the arm's own, watched by ``watchdog_timeout``.
    """

    name: str = "driver"
    settle_tolerance: float | None = None
    settle_timeout: float = 5.0
    watchdog_timeout: float = 0.1
    inline: bool = False

    @abc.abstractmethod
    def open(self, robot: Robot, q0: NDArray[np.float64], period: float) -> None:
        """Connect (in the loop's process, before the first cycle).

        Args:
            robot: The robot model.
            q0: Initial joint positions [rad | m], shape (dof,) (simulators start there).
            period: Control period [s].
        """

    @abc.abstractmethod
    def read(self) -> DriverState:
        """The measured state of this cycle (the same object every call, refilled)."""

    @abc.abstractmethod
    def write(
        self, q: NDArray[np.float64], qd: NDArray[np.float64], qdd: NDArray[np.float64]
    ) -> None:
        """Send this cycle's command.

        Args:
            q: Commanded positions [rad | m], shape (dof,).
            qd: Velocity feed-forward [rad/s | m/s], shape (dof,).
            qdd: Acceleration feed-forward [rad/s² | m/s²], shape (dof,).
        """

    @abc.abstractmethod
    def advance(self, dt: float) -> None:
        """Step a simulation by ``dt`` [s]; a real robot's driver returns at once.

        Called once per cycle after :meth:`write`, under both clocks.
        """

    @abc.abstractmethod
    def hold(self) -> None:
        """Hold the current measured position (watchdog, halt, emergency stop)."""

    @abc.abstractmethod
    def close(self) -> None:
        """Release the robot or simulator."""

    def set_payload(
        self, mass: float, com: NDArray[np.float64], inertia: NDArray[np.float64] | None
    ) -> None:
        """Take the payload at the flange now, mid-motion included (``arm.set_payload``).

        Called in the loop's process, between cycles, with values already checked. A
        hardware driver forwards it to the robot's own controller (its gravity model);
        a simulator changes its model. This default refuses: a driver that ignored a
        payload would leave the robot's controller holding the wrong load.

        Args:
            mass: Mass [kg], >= 0.
            com: Centre of mass [m] in the flange (tip link) frame, shape (3,).
            inertia: Inertia about the centre of mass [kg·m²] in the flange's axes,
                shape (3, 3), or ``None`` for a point mass.

        Raises:
            InputError: This driver does not take a payload.
        """
        raise InputError(
            "payload", f"the {type(self).__name__} driver ({self.name!r}) does not take a payload"
        )
