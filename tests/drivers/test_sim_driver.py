"""The kinematic simulator driver: perfect tracking and its watchdog."""

from __future__ import annotations

import cloudpickle
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armature as am
from armature.drivers import Driver, DriverState, SimDriver, make_driver

DT = 0.002


def _open(**kw):
    robot = am.models.ur5()
    d = SimDriver(**kw)
    d = cloudpickle.loads(cloudpickle.dumps(d))  # as the loop receives it
    d.open(robot, np.zeros(robot.dof), DT)
    return robot, d


def test_perfect_tracking():
    robot, d = _open()
    q = np.linspace(0.1, 0.6, robot.dof)
    d.write(q, np.full(robot.dof, 0.5), np.zeros(robot.dof))
    d.advance(DT)
    st = d.read()
    assert isinstance(st, DriverState)
    assert np.array_equal(st.q, q) and np.array_equal(st.qd, np.full(robot.dof, 0.5))
    assert st.tau is None and st.wrench is None
    assert st.time == pytest.approx(DT)


def test_watchdog_stops_a_starved_robot_within_timeout_plus_one_cycle():
    robot, d = _open(watchdog_timeout=0.1, brake_acceleration=5.0)
    v = np.full(robot.dof, 1.0)
    q = np.zeros(robot.dof)
    for _ in range(10):  # a moving robot: commands at 1 rad/s
        q = q + v * DT
        d.write(q, v, np.zeros(robot.dof))
        d.advance(DT)
    n_timeout = int(round(0.1 / DT))
    speeds = []
    for _ in range(n_timeout + 200):  # the command stream dies
        d.advance(DT)
        speeds.append(d.read().qd[0])
    speeds = np.array(speeds)
    # coasting at the commanded speed until the timeout, braking from the next cycle on
    assert np.all(speeds[: n_timeout - 1] == 1.0)
    assert speeds[n_timeout] < 1.0
    # a controlled stop: the deceleration never exceeds the brake's, and it ends still
    dv = -np.diff(speeds)
    assert dv.max() <= 5.0 * DT * (1 + 1e-12)
    assert speeds[-1] == 0.0 and d.watchdog_trips == 1


def test_one_late_cycle_does_not_trip_the_watchdog():
    robot, d = _open(watchdog_timeout=0.1)
    v = np.full(robot.dof, 1.0)
    d.write(np.zeros(robot.dof), v, np.zeros(robot.dof))
    d.advance(DT)
    d.advance(DT)  # one cycle without a command
    d.write(np.full(robot.dof, 3 * DT), v, np.zeros(robot.dof))
    d.advance(DT)
    assert d.watchdog_trips == 0 and np.all(d.read().qd == 1.0)


def test_hold_stops_at_the_measured_position():
    robot, d = _open()
    d.write(np.full(robot.dof, 0.2), np.ones(robot.dof), np.zeros(robot.dof))
    d.advance(DT)
    d.hold()
    for _ in range(100):
        d.advance(DT)
    assert np.all(d.read().q == 0.2) and np.all(d.read().qd == 0.0)


def test_wrench_model_is_measured():
    robot, d = _open(wrench=lambda q: np.array([q[0], 0, 0, 0, 0, 0]))
    d.write(np.full(robot.dof, 0.7), np.zeros(robot.dof), np.zeros(robot.dof))
    d.advance(DT)
    assert d.read().wrench[0] == pytest.approx(0.7)


def test_make_driver_and_bad_settings():
    assert isinstance(make_driver("sim"), SimDriver)
    d = SimDriver()
    assert make_driver(d) is d
    with pytest.raises(am.InputError, match="unknown driver"):
        make_driver("ros")
    with pytest.raises(am.InputError, match="watchdog_timeout"):
        SimDriver(watchdog_timeout=0.0)
    assert issubclass(SimDriver, Driver)


@given(
    steps=st.lists(
        st.tuples(
            st.booleans(),  # a command this cycle (else a missed one: the watchdog's case)
            st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6),
            st.lists(st.floats(-2.0, 2.0), min_size=6, max_size=6),
            st.sampled_from([0.001, 0.002, 0.004]),
        ),
        min_size=1,
        max_size=40,
    )
)
@settings(max_examples=40, deadline=None)
def test_exchange_into_is_write_advance_read(steps):
    """The loop's one-call exchange answers as write, advance and read, cycle by cycle,
    missed cycles (late keeping-on and the watchdog's brake) included."""
    _, a = _open(watchdog_timeout=0.005)
    _, b = _open(watchdog_timeout=0.005)
    out_q, out_qd = np.empty(6), np.empty(6)
    for sent, q, qd, dt in steps:
        q, qd = np.array(q), np.array(qd)
        if sent:
            t = a.exchange_into(q, qd, dt, out_q, out_qd)
            b.write(q, qd, np.zeros(6))
            b.advance(dt)
            sb = b.read()
            assert t == sb.time
            np.testing.assert_array_equal(out_q, sb.q)
            np.testing.assert_array_equal(out_qd, sb.qd)
        else:
            a.advance(dt)
            b.advance(dt)
        sa, sb = a.read(), b.read()
        np.testing.assert_array_equal(sa.q, sb.q)
        np.testing.assert_array_equal(sa.qd, sb.qd)
        assert sa.time == sb.time and a.watchdog_trips == b.watchdog_trips
