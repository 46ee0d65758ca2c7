"""A kinematic simulator whose faults a test schedules across the process boundary.

The driver is cloudpickled into the control loop's process, so the test cannot reach it
there. Both sides map one small file instead (:class:`FaultPlan`, ``np.memmap``: a path
pickles, and the mapping is shared): the test arms a fault — "raise in ``write`` after k
cycles", "read NaN", "jump 1 rad", "stop following", "hang in ``advance``" — and the
driver records what it was sent (every command, ``hold`` and ``close``), which the test
reads even after the controller is gone.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from armature.drivers import SimDriver
from armature.drivers._base import DriverState

__all__ = ["KINDS", "FaultPlan", "FaultyDriver"]

# the fault kinds, by code; 0 is healthy
KINDS = {"raise": 1, "nan": 2, "jump": 3, "lag": 4, "hang": 5}
_HDR = 16  # header slots: see FaultPlan
_MODE, _COUNTDOWN, _FIRED, _HOLDS, _CLOSES, _WRITES, _RATE, _HANG = range(8)
RING = 8192  # commands recorded (the last ones)


class FaultPlan:
    """The shared control block of one :class:`FaultyDriver` (the test's side).

    Layout (float64): a header of ``_HDR`` slots — mode, countdown (cycles before the
    fault fires), fired (cycles it fired in), hold and close calls, writes, the catch-up
    rate of a lagging servo (a fraction of the velocity limit), hang seconds — then a
    ring of the last ``RING`` commands ``[q, qd, qdd]``.
    """

    def __init__(self, path: Path, dof: int) -> None:
        self.path = str(path)
        self.dof = dof
        size = _HDR + RING * 3 * dof
        np.zeros(size).tofile(self.path)
        self.block = np.memmap(self.path, np.float64, "r+", shape=(size,))

    def arm(self, kind: str, after: int, *, hang: float = 0.4) -> None:
        """Fire ``kind`` after ``after`` more cycles (a lag: stop following from then on)."""
        b = self.block
        b[_FIRED] = 0.0
        b[_RATE] = 0.0
        b[_HANG] = hang
        b[_COUNTDOWN] = float(after)
        b[_MODE] = float(KINDS[kind])

    def recover(self, rate: float = 0.5) -> None:
        """Disarm; a lagging servo catches up at ``rate`` x its velocity limit."""
        self.block[_RATE] = rate
        if self.block[_MODE] != KINDS["lag"]:
            self.block[_MODE] = 0.0

    @property
    def mode(self) -> int:
        return int(self.block[_MODE])

    @property
    def fired(self) -> int:
        return int(self.block[_FIRED])

    @property
    def holds(self) -> int:
        return int(self.block[_HOLDS])

    @property
    def closes(self) -> int:
        return int(self.block[_CLOSES])

    @property
    def writes(self) -> int:
        return int(self.block[_WRITES])

    def commands(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The recorded commands ``(q, qd, qdd)``, oldest first (the last ``RING``)."""
        n, d = self.writes, self.dof
        ring = np.array(self.block[_HDR:]).reshape(RING, 3 * d)
        if n > RING:
            i = n % RING
            ring = np.concatenate([ring[i:], ring[:i]])
        else:
            ring = ring[:n]
        return ring[:, :d], ring[:, d : 2 * d], ring[:, 2 * d :]


class FaultyDriver(SimDriver):
    """:class:`SimDriver` with the faults of a :class:`FaultPlan` (the loop's side).

    Args:
        plan: Path of the plan's file.
        inline: False: the loop calls it in a worker thread under ``watchdog_timeout``.
        watchdog_timeout: As for :class:`SimDriver`.
    """

    def __init__(self, plan: str, *, inline: bool = True, watchdog_timeout: float = 0.1) -> None:
        super().__init__(watchdog_timeout=watchdog_timeout)
        self.inline = inline
        self._plan = plan

    def open(self, robot, q0, period):
        super().open(robot, q0, period)
        self._b = np.memmap(self._plan, np.float64, "r+")
        self._d = robot.dof
        self._vmax = np.asarray(robot.velocity_limits, np.float64)
        self._vmax = np.where(np.isfinite(self._vmax), self._vmax, 1.0)
        self._period = period
        self._bad = DriverState(self._d)
        self._bad_next = False
        self._lag_q: np.ndarray | None = None

    def _due(self) -> int:
        """The armed mode when its countdown ran out this cycle (counted in write), or 0."""
        b = self._b
        m = int(b[_MODE])
        return m if m and b[_COUNTDOWN] <= 0 else 0

    def write(self, q, qd, qdd):
        b = self._b
        n = int(b[_WRITES])
        d = self._d
        row = b[_HDR + (n % RING) * 3 * d : _HDR + (n % RING + 1) * 3 * d]
        row[:d], row[d : 2 * d], row[2 * d :] = q, qd, qdd
        b[_WRITES] = n + 1
        if b[_MODE]:
            b[_COUNTDOWN] -= 1
        m = self._due()
        if m == KINDS["raise"]:
            b[_MODE] = 0.0
            b[_FIRED] += 1
            raise RuntimeError("injected fault in write()")
        super().write(q, qd, qdd)

    def advance(self, dt):
        b = self._b
        m = self._due()
        if m == KINDS["hang"]:
            b[_MODE] = 0.0
            b[_FIRED] += 1
            time.sleep(float(b[_HANG]))
        lagging = m == KINDS["lag"] or self._lag_q is not None
        if lagging and self._lag_q is None:
            b[_FIRED] += 1
            self._lag_q = self._state.q.copy()  # the servo stops following here
        super().advance(dt)
        if lagging:
            # the measured position moves toward the command at `rate` x the velocity limit
            step = float(b[_RATE]) * self._vmax * dt
            lq = self._lag_q
            lq += np.clip(self._state.q - lq, -step, step)
            caught = np.array_equal(lq, self._state.q)
            self._state.q[:] = lq
            self._state.qd[:] = 0.0
            if caught and b[_RATE] > 0:
                self._lag_q = None
                b[_MODE] = 0.0
        elif m in (KINDS["nan"], KINDS["jump"]):
            b[_MODE] = 0.0
            b[_FIRED] += 1
            bad = self._bad
            bad.q[:] = self._state.q
            bad.qd[:] = self._state.qd
            bad.time = self._state.time
            if m == KINDS["nan"]:
                bad.q[0] = np.nan
            else:
                bad.q[-1] += 1.0
            self._bad_next = True

    def read(self):
        if self._bad_next:  # one impossible reading, then the true state again
            self._bad_next = False
            return self._bad
        return super().read()

    def hold(self):
        if hasattr(self, "_b"):
            self._b[_HOLDS] += 1
        super().hold()
        if getattr(self, "_lag_q", None) is not None:
            # a lagging servo holds where it really is
            self._cmd_q[:] = self._lag_q

    def close(self):
        if hasattr(self, "_b"):
            self._b[_CLOSES] += 1
        super().close()


def stalled_stream(ctl, arm, q0, q1, n: int, every: float, *, wait: bool = True) -> None:
    """Stream ``n`` servo targets from ``q0`` toward ``q1``, one each ``every`` [s], then stall.

    The stream stops arriving: the arm's deadman (``servo_timeout``, 0.1 s) must stop it
    under control; ``wait`` waits for that (a fault raised meanwhile propagates).
    """
    q0, q1 = np.asarray(q0, np.float64), np.asarray(q1, np.float64)
    for k in range(1, n + 1):
        arm.servo(q=q0 + (q1 - q0) * (k / n))
        ctl.sleep(every)
    if wait:
        arm.wait()
