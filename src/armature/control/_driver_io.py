"""One arm's driver as the loop calls it: in the loop's thread, or in its own with a watchdog.

A driver that talks to hardware may block (a dead fieldbus, a lost socket). Its calls then
run in a thread of their own: the loop posts the cycle's command, goes on with the other
arms, and collects the reading before its deadline; a call that has not returned within
the driver's ``watchdog_timeout`` faults that arm alone and the driver is abandoned (its
own watchdog holds the robot, as the :class:`~armature.drivers.Driver` contract says).
In-process simulators that cannot block (``Driver.inline``) are called directly: a thread
handoff would cost more than their whole cycle.

Every exception a driver raises is caught here and handed to the arm, never to the loop.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from armature.drivers import Driver

__all__ = ["DriverPort"]

FloatArray = NDArray[np.float64]


class DriverPort:
    """The loop's handle on one driver: the cycle's exchange and the one-off calls.

    Attributes:
        q, qd: The last reading [rad | m, rad/s | m/s], shape (dof,).
        tau, wrench: The last measured torques and wrench, or ``None``.
        error: The exception of the last exchange, and ``stage`` the call that raised it.
        hung: True once a call overran the watchdog (the driver is never called again).
    """

    def __init__(self, driver: Driver, dof: int, name: str) -> None:
        self.driver = driver
        self.name = name
        self.threaded = not bool(getattr(driver, "inline", False))
        # the kinematic simulator's exchange in one call (its own class only: a subclass
        # may override write, advance or read)
        self._sim: Any = driver if _is_sim(driver) else None
        self.timeout = float(driver.watchdog_timeout)
        self.q = np.zeros(dof)
        self.qd = np.zeros(dof)
        self.tau: FloatArray | None = None
        self.wrench: FloatArray | None = None
        self.time = 0.0
        self.error: BaseException | None = None
        self.stage = ""
        self.hung = False
        self.pending = False
        self.pending_since = 0.0
        # the posted command (q, qd, qdd): views of one block, copied in one
        self._cblock = np.zeros(3 * dof)
        self._cq = self._cblock[:dof]
        self._cqd = self._cblock[dof : 2 * dof]
        self._cqdd = self._cblock[2 * dof :]
        self._dt = 0.0
        self._job: Callable[[], None] | None = None
        self._ready = threading.Event()
        self._done = threading.Event()
        self._thread: threading.Thread | None = None

    # ---------------------------------------------------------------- the worker
    def _start(self) -> None:
        if self.threaded and self._thread is None:
            self._thread = threading.Thread(
                target=self._work, name=f"armature-driver-{self.name}", daemon=True
            )
            self._thread.start()

    def _work(self) -> None:
        while True:
            self._ready.wait()
            self._ready.clear()
            job = self._job
            if job is None:
                return
            job()
            self._done.set()

    def _run(self, job: Callable[[], None], timeout: float) -> bool:
        """Run ``job`` (inline, or in the worker within ``timeout`` [s]); False if it hung."""
        if self.hung:
            return False
        if not self.threaded:
            job()
            return True
        self._start()
        self._done.clear()
        self._job = job
        self._ready.set()
        if self._done.wait(timeout):
            return True
        self.hung = True
        return False

    # ---------------------------------------------------------------- one-off calls
    def call(self, method: str, *args: Any, timeout: float | None = None) -> BaseException | None:
        """Call ``driver.method(*args)``; its exception (or a hang's TimeoutError), or None."""
        box: list[BaseException | None] = [None]

        def job() -> None:
            try:
                getattr(self.driver, method)(*args)
            except BaseException as exc:  # noqa: BLE001 - a driver's fault is data here
                box[0] = exc

        if self.hung:
            return TimeoutError(f"{self.name}: the driver hung earlier; {method}() not called")
        if not self._run(job, self.timeout if timeout is None else timeout):
            return TimeoutError(f"{method}() did not return within {self.timeout:g} s")
        return box[0]

    def read_now(self, timeout: float | None = None) -> BaseException | None:
        """A reading outside the cycle (after ``open``)."""

        def job() -> None:
            try:
                self._copy(self.driver.read())
            except BaseException as exc:  # noqa: BLE001
                self.error, self.stage = exc, "read"

        self.error = None
        if not self._run(job, self.timeout if timeout is None else timeout):
            return TimeoutError(f"read() did not return within {self.timeout:g} s")
        return self.error

    # ---------------------------------------------------------------- the cycle
    def post(
        self,
        q: FloatArray,
        qd: FloatArray,
        qdd: FloatArray,
        dt: float,
        block: FloatArray | None = None,
    ) -> None:
        """Send this cycle's command: write, advance, read (inline: done on return).

        ``block``: the same ``q, qd, qdd`` as one array (3·dof,), copied in one.
        """
        if self.hung:
            return
        sim = self._sim
        if sim is not None:
            self.error = None
            self.stage = "write"
            try:
                t = sim.exchange_into(q, qd, dt, self.q, self.qd)
                if t is not None:
                    self.time = float(t)
                    return
            except BaseException as exc:  # noqa: BLE001 - handed to the arm as a fault
                self.error = exc
                return
        if block is not None and block.shape == self._cblock.shape:
            self._cblock[:] = block
        else:
            self._cq[:] = q
            self._cqd[:] = qd
            self._cqdd[:] = qdd
        self._dt = dt
        self.error = None
        if not self.threaded:
            self._exchange()
            return
        self._start()
        self._done.clear()
        self._job = self._exchange
        self.pending = True
        self.pending_since = time.monotonic()
        self._ready.set()

    def collect(self, timeout: float) -> bool:
        """Wait up to ``timeout`` [s] for the posted exchange; True when it is in."""
        if not self.pending:
            return True
        if self._done.wait(max(0.0, timeout)):
            self.pending = False
            return True
        if time.monotonic() - self.pending_since > self.timeout:
            self.hung = True
        return False

    def _exchange(self) -> None:
        d = self.driver
        try:
            self.stage = "write"
            d.write(self._cq, self._cqd, self._cqdd)
            self.stage = "advance"
            d.advance(self._dt)
            self.stage = "read"
            self._copy(d.read())
        except BaseException as exc:  # noqa: BLE001 - handed to the arm as a fault
            self.error = exc

    def _copy(self, st: Any) -> None:
        self.q[:] = st.q
        self.qd[:] = st.qd
        tau, wrench = st.tau, st.wrench
        if tau is not None or self.tau is not None:
            self.tau = _refill(self.tau, tau)
        if wrench is not None or self.wrench is not None:
            self.wrench = _refill(self.wrench, wrench)
        self.time = float(st.time)

    def stop_worker(self) -> None:
        """End the worker thread (when it is not stuck in a call)."""
        if self._thread is not None and not self.hung:
            self._job = None
            self._ready.set()


def _is_sim(driver: Any) -> bool:
    from armature.drivers._sim import SimDriver

    return type(driver) is SimDriver


def _refill(buf: FloatArray | None, src: Any) -> FloatArray | None:
    if src is None:
        return None
    a = np.asarray(src, np.float64)
    if buf is None or buf.shape != a.shape:
        return a.copy()  # the first reading (or a new shape) only
    buf[:] = a
    return buf
