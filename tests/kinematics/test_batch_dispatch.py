"""One thread or the pool for a batch (issue 18: on a busy 2-core machine the pool made a
10,000-pose FK 14x slower than it needed to be). The dispatch is tested on fake kernels and
a fake clock, so what is checked is the rule, not this machine's load."""

from __future__ import annotations

import numpy as np
import pytest

import armature as am
from armature.kinematics import _fk
from armature.kinematics._fk import BatchDispatch


class _Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def perf_counter(self) -> float:
        return self.t


class _Kernels:
    """A serial and a pool kernel that write each row's index and advance the clock:
    ``serial_s`` per row on one thread; ``pool_s`` per row plus ``pool_wait`` per call."""

    def __init__(self, clock: _Clock, serial_s: float, pool_s: float, pool_wait: float):
        self.clock, self.serial_s, self.pool_s, self.pool_wait = clock, serial_s, pool_s, pool_wait
        self.calls: list[tuple[str, int]] = []
        self.preempt_next = 0.0  # extra seconds the next serial call takes

    def serial(self, model, Q, out) -> None:  # noqa: ANN001
        out[:] = Q[:, :1, None]
        self.clock.t += self.serial_s * Q.shape[0] + self.preempt_next
        self.preempt_next = 0.0
        self.calls.append(("serial", Q.shape[0]))

    def pool(self, model, Q, out) -> None:  # noqa: ANN001
        out[:] = Q[:, :1, None]
        self.clock.t += self.pool_wait + self.pool_s * Q.shape[0]
        self.calls.append(("pool", Q.shape[0]))


@pytest.fixture
def clock(monkeypatch):
    c = _Clock()
    monkeypatch.setattr(_fk, "time", c)
    monkeypatch.setattr(_fk, "_cores", lambda: 2)
    return c


def _batch(n: int) -> tuple[np.ndarray, np.ndarray]:
    Q = np.repeat(np.arange(n, dtype=float)[:, None], 3, axis=1)
    return Q, np.full((n, 4, 1), np.nan)


def _total(d: BatchDispatch, k: _Kernels, n: int, calls: int) -> float:
    Q, out = _batch(n)
    t0 = k.clock.t
    for _ in range(calls):
        out[:] = np.nan
        d.run(k.serial, k.pool, None, Q, out)
        np.testing.assert_array_equal(out[:, 0, 0], Q[:, 0])  # every row, exactly its own
    return k.clock.t - t0


def test_an_idle_machine_keeps_the_pool(clock):
    k = _Kernels(clock, serial_s=60e-9, pool_s=30e-9, pool_wait=20e-6)
    d = BatchDispatch()
    _total(d, k, 10_000, 50)
    assert d.pooled and d.strikes == 0
    assert [c for c in k.calls if c[0] == "pool"] == [("pool", 10_000 - 312)] * 50
    assert all(c == ("serial", 312) for c in k.calls if c[0] == "serial")  # the 1/32 head


def test_a_busy_machine_is_never_much_slower_than_one_thread(clock):
    """The pool waits 16 ms a call (what 10,000 UR5 poses took here with the other core
    busy, against 0.5 ms on one thread): over many calls the dispatch costs at most a tenth
    more than one thread, and each slow probe in a row is made rarer."""
    k = _Kernels(clock, serial_s=50e-9, pool_s=25e-9, pool_wait=16e-3)
    d = BatchDispatch()
    calls, n = 3000, 10_000
    spent = _total(d, k, n, calls)
    one_thread = calls * n * 50e-9
    assert spent <= 1.1 * one_thread, spent / one_thread
    probes = sum(c[0] == "pool" for c in k.calls)
    assert 1 <= probes <= 6 and d.strikes == probes
    gaps = np.diff([i for i, c in enumerate(k.calls) if c[0] == "pool"])
    assert (np.diff(gaps) > 0).all()  # backing off


def test_a_machine_that_becomes_idle_gets_its_pool_back(clock):
    k = _Kernels(clock, serial_s=50e-9, pool_s=25e-9, pool_wait=16e-3)
    d = BatchDispatch()
    _total(d, k, 10_000, 100)
    assert not d.pooled
    k.pool_wait = 20e-6  # the other core is free again
    _total(d, k, 10_000, 2000)
    assert d.pooled and d.strikes == 0


def test_a_preempted_head_does_not_make_the_pool_look_fast(clock):
    k = _Kernels(clock, serial_s=50e-9, pool_s=25e-9, pool_wait=16e-3)
    d = BatchDispatch()
    _total(d, k, 10_000, 3)
    before = sum(c[0] == "pool" for c in k.calls)
    k.preempt_next = 5e-3  # the next head loses a 5 ms time slice: 16 µs a row "serial"
    _total(d, k, 10_000, 1)
    assert sum(c[0] == "pool" for c in k.calls) == before  # the pool was not probed for it
    assert d.serial_s == pytest.approx(1.1 * 50e-9)  # the last price, grown 10 %


def test_small_batches_and_one_core_stay_on_the_calling_thread(clock, monkeypatch):
    k = _Kernels(clock, serial_s=50e-9, pool_s=25e-9, pool_wait=0.0)
    d = BatchDispatch()
    _total(d, k, _fk._SERIAL_BELOW - 1, 3)
    monkeypatch.setattr(_fk, "_cores", lambda: 1)
    _total(d, k, 100_000, 3)
    assert {c[0] for c in k.calls} == {"serial"} and len(k.calls) == 6


def test_public_batches_equal_single_calls_whatever_the_path():
    robot = am.models.get("ur5_urdf")
    Q = robot.random_q(3000, seed=4)
    T = robot.fk(Q)
    J = robot.jacobian(Q)
    for i in (0, 255, 256, 2999):  # the head (256 rows) and the rest
        np.testing.assert_array_equal(T[i], robot.fk(Q[i]))
        np.testing.assert_array_equal(J[i], robot.jacobian(Q[i]))
