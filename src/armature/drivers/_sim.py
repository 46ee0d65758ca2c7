"""The kinematic simulator: perfect tracking, the default driver and the test double."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from armature._errors import InputError
from armature.drivers._base import Driver, DriverState, check_payload

if TYPE_CHECKING:
    from armature.model import Robot

__all__ = ["SimDriver"]

FloatArray = NDArray[np.float64]


class SimDriver(Driver):
    """A kinematic simulator: after :meth:`advance` the measured state is the command.

    It records the payload it is given (:attr:`payload`, and :attr:`payloads` with the
    driver time of each) and moves as if it carried nothing: its tracking is perfect.

    Its watchdog is a controlled stop, not a freeze: when :meth:`write` has not come for
    ``watchdog_timeout`` seconds of driver time, every joint decelerates at
    ``brake_acceleration`` until it is still, then holds (IEC 60204-1 stop category 1).

    Args:
        watchdog_timeout: Time [s] without a command before the watchdog stops the robot.
        brake_acceleration: Deceleration of the watchdog's stop [rad/s² | m/s²], a scalar or
            shape (dof,); default the robot's acceleration limits (4 where they are
            infinite).
        wrench: Optional contact model ``f(q) -> (6,)``: the external wrench ``[f; m]``
            [N; N·m] at the tool in base axes for the measured q (guarded-motion tests);
            ``None``: no wrench is measured.
    """

    name = "sim"
    inline = True  # in-process and never blocks: no worker thread
    settle_tolerance = None

    def __init__(
        self,
        *,
        watchdog_timeout: float = 0.1,
        brake_acceleration: float | FloatArray | None = None,
        wrench: Callable[[FloatArray], FloatArray] | None = None,
    ) -> None:
        if not (np.isfinite(watchdog_timeout) and watchdog_timeout > 0):
            raise InputError(
                "watchdog_timeout", f"must be a positive time [s], not {watchdog_timeout}"
            )
        self.watchdog_timeout = float(watchdog_timeout)
        self._brake_arg = brake_acceleration
        self._wrench_fn = wrench
        self.watchdog_trips = 0
        #: The payload in effect: ``(mass [kg], com [m] shape (3,), inertia (3, 3) or None)``.
        self.payload: tuple[float, FloatArray, FloatArray | None] = (0.0, np.zeros(3), None)
        #: Every payload taken, with the driver time it took effect: ``(time, payload)``.
        self.payloads: list[tuple[float, tuple[float, FloatArray, FloatArray | None]]] = []

    def open(self, robot: Robot, q0: FloatArray, period: float) -> None:
        """Start at ``q0``, still."""
        dof = robot.dof
        self._state = DriverState(dof, wrench=self._wrench_fn is not None)
        self._state.q[:] = q0
        self._cmd_q = np.array(q0, dtype=np.float64)
        self._cmd_qd = np.zeros(dof)
        if self._brake_arg is None:
            acc = robot.acceleration_limits
            self._brake = np.where(np.isfinite(acc), acc, 4.0)
        else:
            self._brake = np.broadcast_to(np.asarray(self._brake_arg, np.float64), (dof,)).copy()
        self._since_write = 0.0
        self._written = False
        self._stopping = False

    def read(self) -> DriverState:
        """The state after the last :meth:`advance` (the same object every call)."""
        return self._state

    def write(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> None:
        """Take this cycle's command (perfect tracking: it becomes the measured state)."""
        self._cmd_q[:] = q
        self._cmd_qd[:] = qd
        self._written = True
        self._since_write = 0.0
        self._stopping = False

    def advance(self, dt: float) -> None:
        """Move to the command; without one for ``watchdog_timeout`` s, brake to a stop."""
        st = self._state
        if self._written:
            st.q[:] = self._cmd_q
            st.qd[:] = self._cmd_qd
            self._written = False
        else:
            self._since_write += dt
            if self._since_write > self.watchdog_timeout + 1e-12:
                if not self._stopping and np.any(st.qd != 0.0):
                    self.watchdog_trips += 1
                self._stopping = True
            if self._stopping:
                self._brake_step(dt)
            else:  # one late cycle: keep going at the last commanded velocity
                st.q += st.qd * dt
        st.time += dt
        if self._wrench_fn is not None and st.wrench is not None:
            st.wrench[:] = self._wrench_fn(st.q)

    def exchange_into(
        self, q: FloatArray, qd: FloatArray, dt: float, out_q: FloatArray, out_qd: FloatArray
    ) -> float | None:
        """:meth:`write`, :meth:`advance` and :meth:`read` in one, the reading copied out.

        The control loop's per-cycle exchange with this class itself (a subclass may
        override the three, so the loop uses this only where ``type(driver) is
        SimDriver``): the measured state becomes ``(q, qd)`` as those three calls make it
        (four copies instead of eight). Returns the reading's time [s]; None, with nothing
        done, where a wrench model is set (the three calls then).
        """
        if self._wrench_fn is not None:
            return None
        st = self._state
        st.q[:] = q
        st.qd[:] = qd
        self._written = False  # write() then advance(): taken, the clock restarts
        self._since_write = 0.0
        self._stopping = False
        st.time += dt
        out_q[:] = st.q
        out_qd[:] = st.qd
        return st.time

    def _brake_step(self, dt: float) -> None:
        st = self._state
        v = st.qd
        dv = np.minimum(np.abs(v), self._brake * dt)
        v_new = v - np.sign(v) * dv
        st.q += 0.5 * (v + v_new) * dt
        st.qd[:] = v_new

    def hold(self) -> None:
        """Stop where the robot is (a kinematic robot stops at once)."""
        self._state.qd[:] = 0.0
        self._cmd_q[:] = self._state.q
        self._cmd_qd[:] = 0.0

    def set_payload(self, mass: float, com: FloatArray, inertia: FloatArray | None) -> None:
        """Record the payload (a kinematic robot tracks perfectly whatever it carries)."""
        p = check_payload(mass, com, inertia)
        self.payload = p
        t = self._state.time if hasattr(self, "_state") else 0.0
        # (a subclass that skipped __init__ has no history yet)
        self.__dict__.setdefault("payloads", []).append((float(t), p))

    def close(self) -> None:
        """Nothing to release."""
