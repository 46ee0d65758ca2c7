"""The closed-form stop against Ruckig's velocity interface, and the arm's stop plan."""

from __future__ import annotations

import numpy as np
import ruckig
from hypothesis import given, settings
from hypothesis import strategies as st

from armature.control._stopping import Stop1D, plan_stop

_SETTINGS = settings(max_examples=300, deadline=None, derandomize=True)


@st.composite
def _state(draw):
    """A joint's limits and a state the gate can accept (peak speed within the limit)."""
    A = draw(st.floats(0.5, 30.0))
    J = draw(st.floats(5.0, 8000.0))
    V = draw(st.floats(0.2, 4.0))
    a0 = draw(st.one_of(st.just(0.0), st.floats(-A, A)))
    v0 = draw(st.one_of(st.just(0.0), st.floats(-V, V)))
    return v0, a0, V, A, J


def _ruckig_stop(v0, a0, V, A, J):
    inp = ruckig.InputParameter(1)
    inp.control_interface = ruckig.ControlInterface.Velocity
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.3], [v0], [a0]
    inp.target_velocity, inp.target_acceleration = [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [V], [A], [J]
    traj = ruckig.Trajectory(1)
    assert ruckig.Ruckig(1).calculate(inp, traj) in (ruckig.Result.Working, ruckig.Result.Finished)
    return traj


@_SETTINGS
@given(_state())
def test_one_joint_stop_is_ruckigs_time_optimal_profile(s):
    v0, a0, V, A, J = s
    stop = Stop1D(0.3, v0, a0, A, J)
    traj = _ruckig_stop(v0, a0, V, A, J)
    T = traj.duration
    # the scale of the motion: what the tolerances are relative to
    dscale = abs(v0) * T + A * T * T + 1e-12
    assert abs(stop.duration - T) <= 1e-9 * (T + A / J) + 1e-12
    ts = np.linspace(0.0, T, 801)
    ref = np.array([[x[0] for x in traj.at_time(t)] for t in ts])
    ours = np.array([stop.at(t) for t in ts])
    assert np.abs(ours[:, 0] - ref[:, 0]).max() <= 1e-8 * dscale
    assert np.abs(ours[:, 1] - ref[:, 1]).max() <= 1e-8 * (abs(v0) + A * T + 1e-12)
    # the extremes bound every sample, and are reached (the sampled ones, to the grid)
    grid = (abs(v0) + A * T) * (T / 800) + 1e-12
    assert stop.lo <= ref[:, 0].min() + 1e-9 * dscale
    assert stop.hi >= ref[:, 0].max() - 1e-9 * dscale
    assert stop.lo >= ref[:, 0].min() - grid and stop.hi <= ref[:, 0].max() + grid
    assert stop.v_peak >= np.abs(ref[:, 1]).max() * (1 - 1e-9)
    assert stop.at(T + 1.0) == (stop.p_end, 0.0, 0.0)


@st.composite
def _arm_state(draw):
    n = draw(st.integers(1, 7))
    V = draw(st.lists(st.floats(0.5, 3.0), min_size=n, max_size=n))
    A = draw(st.lists(st.floats(2.0, 20.0), min_size=n, max_size=n))
    J = draw(st.lists(st.floats(50.0, 5000.0), min_size=n, max_size=n))
    line = draw(st.booleans())
    if line:  # a joint-space line: velocity and acceleration along one direction
        d = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n)))
        if not np.any(d):
            d[0] = 1.0
        d /= np.abs(d / np.array(V)).max()
        sv = draw(st.floats(0.0, 1.0))
        sa = draw(st.floats(-1.0, 1.0)) * float(np.min(np.array(A) / (np.abs(d) + 1e-300)))
        qd, qdd = (sv * d).tolist(), (sa * d * 0.5).tolist()
    else:
        qd = [draw(st.floats(-v, v)) for v in V]
        qdd = [draw(st.floats(-a, a)) * 0.5 for a in A]
    q = draw(st.lists(st.floats(-2.0, 2.0), min_size=n, max_size=n))
    return q, qd, qdd, V, A, J, line


@_SETTINGS
@given(_arm_state())
def test_arm_stop_plan_reaches_rest_within_limits_and_keeps_a_joint_line(s):
    q, qd, qdd, V, A, J, line = s
    plan = plan_stop(q, qd, qdd, V, A, J)
    dt = 0.002
    ts = np.arange(0.0, plan.duration + 2 * dt, dt)
    P = np.array([plan.at(t)[0] for t in ts])
    Vs = np.array([plan.at(t)[1] for t in ts])
    As = np.array([plan.at(t)[2] for t in ts])
    Vl, Al, Jl = (np.array(x) for x in (V, A, J))
    # rest at the end, exactly
    assert np.all(Vs[-1] == 0.0) and np.all(As[-1] == 0.0)
    # within the reported extremes and the acceleration and jerk limits (the speed may
    # exceed V only where the state itself pushes on: the gate refuses such states)
    assert np.all(P >= np.array(plan.lo) - 1e-9) and np.all(P <= np.array(plan.hi) + 1e-9)
    assert np.all(np.abs(As) <= Al * (1 + 1e-9) + 1e-12)
    assert np.all(np.abs(np.diff(As, axis=0)) <= Jl * dt * (1 + 1e-6) + 1e-9)
    assert np.all(np.abs(Vs).max(axis=0) <= np.array(plan.v_peak) * (1 + 1e-9) + 1e-12)
    # no joint stops later than its own time-optimal stop needs ... but the slowest
    own = max(Stop1D(q[i], qd[i], qdd[i], A[i], J[i]).duration for i in range(len(q)))
    assert plan.duration <= own * (1 + 1e-12) + 1e-15
    if plan.line:
        # the path is kept: every sample on the line through q along qd (or qdd)
        d = np.array(qd) if np.any(qd) else np.array(qdd)
        d = d / np.abs(d).max()  # (no underflow of a denormal's square)
        d = d / np.linalg.norm(d)
        off = (P - q) - np.outer((P - q) @ d, d)
        assert np.abs(off).max() <= 1e-9 * (1 + np.abs(P - q).max())
    elif line and len(q) > 1:
        # a line state leaves the line only when the scaled stop would break a limit
        k = int(
            np.argmax([Stop1D(q[i], qd[i], qdd[i], A[i], J[i]).duration for i in range(len(q))])
        )
        sk = Stop1D(q[k], qd[k], qdd[k], A[k], J[k])
        ref = qd if qd[k] != 0 else qdd
        if ref[k] != 0:
            r = np.abs(np.array(ref) / ref[k])
            assert np.any(
                (r * sk.v_peak > Vl * (1 + 1e-12))
                | (r * sk.a_peak > Al * (1 + 1e-12))
                | (r * J[k] > Jl * (1 + 1e-12))
            )


def test_a_stop_at_full_limits_does_not_depend_on_how_fast_the_motion_was_planned():
    # the old brake used the segment's limits scaled by speed² and speed³: slower motions
    # stopped later. At full limits the time to rest from a speed v shrinks with v.
    A, J = 10.0, 1000.0
    times = [Stop1D(0.0, v, 0.0, A, J).duration for v in (2.0, 1.0, 0.5, 0.2, 0.1)]
    assert all(a > b for a, b in zip(times, times[1:], strict=False))
    assert times[-1] < 0.1 / A + A / J + 1e-12
