"""The recorder's per-cycle capture, in the control loop's process (no ROS dependency).

Each cycle, after every arm has committed its command, :meth:`Tap.capture` copies one row
per recorded arm into that arm's shared-memory ring: what the arm just logged (controller
time, commanded ``q, qd, qdd``, measured ``q``, the state) plus what the log keeps no room
for (measured ``qd``, the driver's efforts) and the serial number of the running segment.
Transitions the user's process cannot see in those rows (a stop's reason, a fault's text,
a segment's label, a tool that comes into use) go to a small ring of event records. Both
rings are drained by the recorder's thread in the user's process
(:mod:`armature.ros._recorder`).

The capture never waits under the real clock: a row that finds its ring full is dropped
and counted (the ring holds seconds, the recorder drains it every 50 ms). Under the
simulated clock, where controller time does not follow the wall clock, the loop waits for
the recorder instead (bounded), so that a simulated run is recorded whole however fast it
runs.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from multiprocessing import shared_memory
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "EV_FAULT",
    "EV_LOST",
    "EV_SEGMENT",
    "EV_STOP",
    "EV_TOOL",
    "HEADER",
    "SLOT",
    "Tap",
    "TapCommand",
    "row_width",
]

FloatArray = NDArray[np.float64]
HEADER = 8  # float64 header of a ring: written, read, lost, capacity, width, failed
H_WRITTEN, H_READ, H_LOST, H_CAP, H_WIDTH, H_FAILED = 0, 1, 2, 3, 4, 5
SLOT = 64  # float64 per event: t, rid, kind, nbytes, then the UTF-8 text
_TEXT = (SLOT - 4) * 8
EV_SEGMENT, EV_STOP, EV_FAULT, EV_LOST, EV_STATE, EV_TOOL = 1, 2, 3, 4, 5, 6
_SIM_WAIT = 30.0  # [s, wall] the simulated loop waits for a stalled recorder, at most


def row_width(dof: int) -> int:
    """Columns of a ring row: ``t, q, qd, qdd, q_meas, qd_meas, tau, state, segment``."""
    return 3 + 6 * dof


@dataclass(frozen=True)
class TapCommand:
    """A command to the loop: install the tap (``rid < 0``) or one arm's ring."""

    rid: int
    shm: str
    capacity: int
    dof: int = 0

    def apply(self, loop: Any) -> None:
        """Run in the loop's process (its handler table calls this)."""
        if self.rid < 0:
            if loop.tap is None:
                loop.tap = Tap(self.shm, self.capacity, loop.clock == "sim", loop)
            return
        loop.tap.add(self.rid, self.shm, self.capacity, self.dof)


class _ArmRing:
    __slots__ = (
        "E",
        "brake",
        "cap",
        "dof",
        "error",
        "hdr",
        "rows",
        "seg",
        "serial",
        "shm",
        "state",
    )

    def __init__(self, shm_name: str, capacity: int, dof: int) -> None:
        self.shm = shared_memory.SharedMemory(name=shm_name)
        w = row_width(dof)
        buf = np.ndarray((HEADER + capacity * w,), np.float64, buffer=self.shm.buf)
        self.hdr = buf[:HEADER]
        self.rows = buf[HEADER:].reshape(capacity, w)
        self.cap = capacity
        self.dof = dof
        self.seg: Any = None
        self.serial = 0
        self.brake: Any = None
        self.error: Any = None
        self.state = -1
        self.E: Any = None


class Tap:
    """The loop-side half of a recording: one ring per arm and one of events."""

    def __init__(self, events_shm: str, slots: int, sim: bool, loop: Any) -> None:
        self.loop = loop
        self.sim = sim
        self._shm = shared_memory.SharedMemory(name=events_shm)
        buf = np.ndarray((HEADER + slots * SLOT,), np.float64, buffer=self._shm.buf)
        self.ev_hdr = buf[:HEADER]
        self.ev = buf[HEADER:].reshape(slots, SLOT)
        self.ev_bytes = self.ev.reshape(-1).view(np.uint8)
        self.slots = slots
        self.rings: dict[int, _ArmRing] = {}

    def add(self, rid: int, shm_name: str, capacity: int, dof: int) -> None:
        old = self.rings.pop(rid, None)
        if old is not None:
            old.rows = old.hdr = None  # type: ignore[assignment]
            old.shm.close()
        self.rings[rid] = _ArmRing(shm_name, capacity, dof)

    def _wait_for_room(self, hdr: FloatArray, need: float) -> bool:
        """Simulated clock: let the recorder drain (bounded); False if it never does."""
        until = time.monotonic() + _SIM_WAIT
        while hdr[H_WRITTEN] - hdr[H_READ] >= need:
            if time.monotonic() > until:
                return False
            self.loop._beat()
            time.sleep(0.001)
        return True

    def event(self, t: float, rid: int, kind: int, text: str) -> None:
        """One event record (dropped and counted when the event ring is full)."""
        h = self.ev_hdr
        n = h[H_WRITTEN]
        if n - h[H_READ] >= self.slots and not (self.sim and self._wait_for_room(h, self.slots)):
            h[H_LOST] += 1
            return
        k = int(n) % self.slots
        raw = text.encode("utf-8", "replace")[:_TEXT]
        slot = self.ev[k]
        slot[0] = t
        slot[1] = rid
        slot[2] = kind
        slot[3] = len(raw)
        b = self.ev_bytes[k * SLOT * 8 + 32 : k * SLOT * 8 + 32 + len(raw)]
        b[:] = np.frombuffer(raw, np.uint8)
        h[H_WRITTEN] = n + 1  # published after the record is complete

    def capture(self, arms: list[Any]) -> None:
        """One row per recorded arm: the state its log just took, and what it lacks.

        A failure here never reaches the loop: the tap removes itself (the recorder then
        sees no more rows, and says so when it closes).
        """
        try:
            self._capture(arms)
        except Exception:  # noqa: BLE001 - recording must not stop the robots
            self.loop.tap = None
            for r in self.rings.values():
                if r.hdr is not None:
                    r.hdr[H_FAILED] = 1.0

    def _capture(self, arms: list[Any]) -> None:
        for arm in arms:
            r = self.rings.get(arm.rid)
            if r is None:
                continue
            t = self.loop.t
            cur = arm.current
            if cur is not r.seg:
                if r.seg is not None:
                    self.event(t, arm.rid, EV_SEGMENT, f"end {r.serial}")
                r.seg = cur
                if cur is not None:
                    r.serial += 1
                    label = cur.label or ""
                    self.event(t, arm.rid, EV_SEGMENT, f"start {r.serial} {cur.kind} {label}")
            brake = arm.brake
            if brake is not r.brake:
                r.brake = brake
                if brake is not None:
                    self.event(t, arm.rid, EV_STOP, str(brake.reason))
            err = arm.error if arm.error is not None else arm.latched
            if err is not r.error:
                r.error = err
                if err is not None:
                    self.event(t, arm.rid, EV_FAULT, f"{type(err).__name__}: {err}")
            E = arm.E
            if E is not r.E:  # a tool in use from now (set_tool): its exact bytes, as hex
                r.E = E
                self.event(t, arm.rid, EV_TOOL, np.ascontiguousarray(E, "<f8").tobytes().hex())
            st = int(arm.state)
            if st != r.state:
                r.state = st
                self.event(t, arm.rid, EV_STATE, str(st))
            h = r.hdr
            n = h[H_WRITTEN]
            if n - h[H_READ] >= r.cap and not (self.sim and self._wait_for_room(h, r.cap)):
                h[H_LOST] += 1
                continue
            row = r.rows[int(n) % r.cap]
            d = r.dof
            row[0] = t + arm.period
            row[1 : 1 + 3 * d] = arm._cmd
            row[1 + 3 * d : 1 + 4 * d] = arm.q_meas
            row[1 + 4 * d : 1 + 5 * d] = arm.qd_meas
            tau = arm.port.tau
            if tau is None:
                row[1 + 5 * d : 1 + 6 * d] = np.nan
            else:
                row[1 + 5 * d : 1 + 6 * d] = tau
            row[1 + 6 * d] = st
            row[2 + 6 * d] = r.serial if cur is not None else 0
            h[H_WRITTEN] = n + 1
