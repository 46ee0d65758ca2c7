"""The gate's compiled stop check against ``plan_stop``, bit for bit, and the gate's verdicts.

``_stop_kernel.stop_violation`` must give exactly the numbers of the brake's own plan
(``_stopping.plan_stop``): every joint's lowest and highest position and peak speed, on the
joint line or joint by joint, and so the same verdict. States are drawn on a line (a joint
motion), off it, near the limits and past them, with the scaled stop breaking another
joint's limits or not.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from armature.control import _stop_kernel
from armature.control._safety import Gate
from armature.control._stop_kernel import ROWS, stop_violation
from armature.control._stopping import plan_stop

_SET = settings(max_examples=400, deadline=None, derandomize=True)


@st.composite
def _case(draw):
    n = draw(st.integers(1, 7))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    V = rng.uniform(0.2, 4.0, n)
    A = rng.uniform(0.5, 30.0, n)
    J = rng.uniform(5.0, 8000.0, n)
    kind = draw(st.sampled_from(["line", "line-acc", "free", "rest-acc", "zeros"]))
    d = rng.normal(size=n) * (rng.random(n) < 0.8)
    if kind == "line":  # a joint motion: velocity and acceleration on one line
        qd = d * draw(st.floats(0.0, 1.5))
        qdd = d * draw(st.floats(-5.0, 5.0))
    elif kind == "line-acc":  # on a line through the acceleration only
        qd = np.zeros(n)
        qdd = d * draw(st.floats(-5.0, 5.0))
    elif kind == "free":
        qd = rng.normal(size=n) * 0.8
        qdd = rng.normal(size=n) * 3.0
    elif kind == "rest-acc":
        qd = rng.normal(size=n) * 1e-3
        qdd = rng.normal(size=n) * 1e-2
    else:
        qd = np.zeros(n)
        qdd = np.zeros(n)
    qd = np.clip(qd, -V, V)
    qdd = np.clip(qdd, -A, A)
    span = rng.uniform(0.05, 3.0, n)
    q = rng.uniform(-1.0, 1.0, n)
    # limits near the state (the check's own case) or away from it
    near = draw(st.sampled_from([0.0, 1e-3, 0.05, 0.5]))
    lower = q - near - span * rng.random(n) * (near > 0)
    upper = q + near + span * rng.random(n) * (near > 0)
    return q, qd, qdd, lower, upper, V, A, J


def _python_verdict(q, qd, qdd, lower, upper, V, A, J):
    gate = Gate(lower, upper, V, A, J, 0.002)
    return gate._check_stop(q, qd, qdd)


@_SET
@given(_case())
def test_stop_kernel_is_plan_stop_bit_for_bit(case):
    q, qd, qdd, lower, upper, V, A, J = case
    n = len(q)
    plan = plan_stop(q.tolist(), qd.tolist(), qdd.tolist(), V.tolist(), A.tolist(), J.tolist())
    work = np.empty(ROWS * n)
    out = np.zeros(3)
    code = stop_violation(q, qd, qdd, lower, upper, V, A, J, work, out)
    assert work[6 * n : 7 * n].tolist() == plan.lo
    assert work[7 * n : 8 * n].tolist() == plan.hi
    assert work[8 * n :].tolist() == plan.v_peak
    assert work[:n].tolist() == [s.duration for s in plan._stops]
    ref = _python_verdict(q, qd, qdd, lower, upper, V, A, J)
    if ref is None:
        assert code == 0
    else:
        quantity = {1: "velocity while braking", 2: "position while braking",
                    3: "position while braking"}[code]  # fmt: skip
        assert (int(out[0]), quantity, float(out[1]), float(out[2])) == (
            ref.joint, ref.quantity, ref.value, ref.limit)  # fmt: skip


def test_a_stop_past_a_limit_is_refused_and_one_inside_passes():
    """The check's goal, not only its agreement: a joint 1 cm from its limit at 1 rad/s
    cannot stop in time (its stop needs > 0.1 rad); far from it, it can."""
    V, A, J = np.full(2, 2.0), np.full(2, 5.0), np.full(2, 100.0)
    qd, qdd = np.array([1.0, 0.0]), np.zeros(2)
    work, out = np.empty(ROWS * 2), np.zeros(3)
    q = np.array([0.99, 0.0])
    lo, hi = np.full(2, -1.0), np.full(2, 1.0)
    assert stop_violation(q, qd, qdd, lo, hi, V, A, J, work, out) == 3
    assert out[0] == 0 and out[1] > 1.0 and out[2] == 1.0
    q = np.array([0.0, 0.0])
    assert stop_violation(q, qd, qdd, lo, hi, V, A, J, work, out) == 0
    # the stop is the brake's: it ends where plan_stop's does
    plan = plan_stop(q.tolist(), qd.tolist(), qdd.tolist(), [2.0] * 2, [5.0] * 2, [100.0] * 2)
    assert work[7 * 2] == plan.hi[0] and 0.1 < plan.hi[0] < 1.0


def test_gate_uses_the_kernel_and_gives_the_python_verdicts():
    rng = np.random.default_rng(5)
    n = 6
    V, A, J = np.full(n, 2.0), np.full(n, 8.0), np.full(n, 400.0)
    lower, upper = np.full(n, -1.0), np.full(n, 1.0)
    gate = Gate(lower, upper, V, A, J, 0.002)
    gate._stop = _stop_kernel.kernel()  # compiled, or loaded (a cold cache: compiled here)
    refused = 0
    for _ in range(300):
        q = rng.uniform(-0.99, 0.99, n)
        qd = rng.uniform(-1.5, 1.5, n)
        qdd = rng.uniform(-6.0, 6.0, n)
        got = gate.check(q, qd, qdd, q - qd * 0.002, qd - qdd * 0.002, qdd)
        kernel = gate._stop
        gate._stop = None
        ref = gate.check(q, qd, qdd, q - qd * 0.002, qd - qdd * 0.002, qdd)
        gate._stop = kernel
        assert got == ref
        refused += got is not None
    assert 0 < refused < 300  # both verdicts were exercised
