"""ik_all's compiled path against a Python reference of what it must return, bit for bit.

The compiled path verifies every candidate by one SIMD block FK, filters by the limits,
expands the 2π-equivalents and sorts, all inside the kernel, and builds its result lazily.
The reference here takes the same lanes (the family's block solver) and does
the rest one candidate at a time in Python: armature's public FK per candidate, the pose
error written out as plain float arithmetic, the equivalents and a stable sort. Solutions,
their order, labels, FK residuals and the counts behind ``status`` / ``reason`` must all
agree exactly, so a wrong fast path (a candidate skipped, a lane mixed up, a residual off
by an ulp, another order) fails here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

import armature as am
from armature.ik import IKStatus, ik_all
from armature.ik import _lanes as L
from armature.ik._closed import cached_solver
from armature.ik._layout import (
    CF_LO,
    KIND_SW_INTERSECT,
    KIND_SW_PARALLEL,
    KIND_THREE_PARALLEL,
)
from armature.kinematics import fk
from armature.kinematics._kernels import entry

TWO_PI = 2.0 * math.pi

# (model, locked joint or None): every family, reversed chains (locked 7R), big capacities
CASES = [
    ("puma560", None),
    ("puma560_corke", None),
    ("ur5", None),
    ("ur5_urdf", None),
    ("abb_irb2400", None),
    ("kuka_kr6", None),
    ("panda", 6),
    ("iiwa14", 0),
    ("ur5_general_axes", None),
]

_ROBOTS: dict[str, am.Robot] = {}


# a family's lanes of one target, from Python: each family's solver through a small
# kernel of its own (the solver kernels are compiled from one closure: their Python
# wrappers, which only tests call, are not used here)
@njit
def _lanes1(blob, Ts, Q0):  # type: ignore[no-untyped-def]
    return L.solve_kind(KIND_SW_PARALLEL, blob, Ts, Q0, 0, 8)


@njit
def _lanes2(blob, Ts, Q0):  # type: ignore[no-untyped-def]
    return L.solve_kind(KIND_SW_INTERSECT, blob, Ts, Q0, 0, 8)


@njit
def _lanes3(blob, Ts, Q0):  # type: ignore[no-untyped-def]
    return L.solve_kind(KIND_THREE_PARALLEL, blob, Ts, Q0, 0, 8)


_LANES = {KIND_SW_PARALLEL: _lanes1, KIND_SW_INTERSECT: _lanes2, KIND_THREE_PARALLEL: _lanes3}


def _robot(name: str) -> am.Robot:
    if name not in _ROBOTS:
        if name == "ur5_general_axes":  # axes not exactly principal: the scalar FK check
            text = am.models.get("ur5").to_urdf()
            general = text.replace('<axis xyz="0.0 0.0 1.0"/>', '<axis xyz="1e-17 0.0 1.0"/>', 2)
            assert general != text
            _ROBOTS[name] = am.Robot.from_urdf_string(general)
        elif name == "irb_cad":  # wrist axes missing by 1e-9 m: the lanes too, the polish path
            text = am.models.get("abb_irb2400").to_urdf()
            moved = text.replace('<origin xyz="0.497 0.0 0.0"', '<origin xyz="0.497 0.0 1e-09"')
            assert moved != text
            _ROBOTS[name] = am.Robot.from_urdf_string(moved, tip="tool0")
        else:
            _ROBOTS[name] = am.models.get(name)
    return _ROBOTS[name]


def _pose_err(Tt: np.ndarray, T: np.ndarray) -> tuple[float, float]:
    """armature.ik._cf_kernels._pose_err, operation for operation, in Python floats."""
    a = [[float(x) for x in row] for row in Tt]
    b = [[float(x) for x in row] for row in T]
    dx, dy, dz = a[0][3] - b[0][3], a[1][3] - b[1][3], a[2][3] - b[2][3]
    r = [[a[i][0] * b[j][0] + a[i][1] * b[j][1] + a[i][2] * b[j][2] for j in range(3)]
         for i in range(3)]  # fmt: skip
    vx, vy, vz = r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]
    s2 = math.sqrt(vx * vx + vy * vy + vz * vz)
    c = 0.5 * (r[0][0] + r[1][1] + r[2][2] - 1.0)
    if c > 0.0 and s2 < 1e-4:
        er = 0.5 * s2 * (1.0 + s2 * s2 * (1.0 / 24.0))
    else:
        er = math.atan2(0.5 * s2, c)
    return math.sqrt(dx * dx + dy * dy + dz * dz), er


def _code(sv, W: np.ndarray, lane: int) -> int:  # type: ignore[no-untyped-def]
    if int(sv.blob[1]) == 1:
        return int(W[L.R_CODE, lane])
    t5 = W[L.R_TH + 4, lane]
    wrapped = t5 - TWO_PI * math.floor((t5 + math.pi) * (1.0 / TWO_PI))
    return int(W[L.R_LAB, lane]) | (4 if wrapped >= 0.0 else 0)


def reference(robot, T, q0, equivalents, tol, locked=None, value=0.0):  # type: ignore[no-untyped-def]
    """(q rows, labels, ep, er, info) as ik_all must return them, candidate by candidate."""
    from armature.ik._cf_kernels import _polish_one

    sv = cached_solver(robot) if locked is None else cached_solver(robot, locked, value)
    dof = sv.dof
    blob = sv.blob
    lo = blob[CF_LO : CF_LO + dof]
    hi = blob[CF_LO + dof : CF_LO + 2 * dof]
    W = _LANES[sv.kind](blob, np.ascontiguousarray(T)[None], q0[None].copy())
    cap = sv.cap_all if equivalents else 8
    rows = []  # (d2, q, code, ep, er), in the kernel's order before its stable sort
    n = n_lim = n_fk = sing = nnear = polished = 0
    ill = 0.0
    Tt = np.array(T, dtype=float)
    Tt.setflags(write=False)
    polish = entry(_polish_one)
    for s in range(8):
        nnear += int(W[L.R_NEAR, s])
        ill = max(ill, W[L.R_ILL, s])
        sing |= W[L.R_SING, s] != 0.0
        if W[L.R_OK, s] == 0.0:
            continue
        n += 1
        if not W[L.R_DIST, s] < np.inf:
            n_lim += 1
            continue
        q = W[L.R_Q : L.R_Q + dof, s].copy()
        ep, er = _pose_err(Tt, fk(robot, q))
        if ep > 1e-13 or er > 1e-13:  # the polish itself is the kernels' (not re-derived)
            polished += 1
            okf, ep, er = polish(blob, Tt, q0, tol, q)
            ok = okf != 0.0
        else:
            ok = ep <= tol and er <= tol
        if not ok:
            n_fk += 1
            continue
        code = float(_code(sv, W, s))
        cands = []
        for i in range(dof):
            if not (np.isfinite(lo[i]) and np.isfinite(hi[i])) or not equivalents:
                cands.append([q[i]] if q[i] == q[i] else [])
            else:
                vs = [q[i] + TWO_PI * k for k in range(-3, 4)]
                cands.append([v for v in vs if lo[i] <= v <= hi[i]][:8])
        total = math.prod(len(c) for c in cands)
        if total == 0:
            n_lim += 1
            continue
        for c2 in range(total):
            if len(rows) >= cap:
                break
            r = c2
            v = []
            for i in range(dof):
                v.append(cands[i][r % len(cands[i])])
                r //= len(cands[i])
            d2 = 0.0
            for i in range(dof):
                d2 += (v[i] - q0[i]) * (v[i] - q0[i])
            rows.append((d2, v, code, ep, er))
    rows.sort(key=lambda t: t[0])  # stable, as the kernel's sorts
    info = (n, int(sing), n_fk, n_lim, nnear, ill, polished)
    return rows, sv, info


def assert_same(robot, T, q0, equivalents, tol, locked=None, value=0.0):  # type: ignore[no-untyped-def]
    kw = {} if locked is None else {"locked": locked, "locked_value": value}
    S = ik_all(robot, T, q0, equivalents=equivalents, tol=tol, **kw)
    rows, sv, info = reference(robot, T, q0, equivalents, tol, locked, value)
    assert len(S) == len(rows)
    Q = np.array([r[1] for r in rows]).reshape(len(rows), sv.dof)
    np.testing.assert_array_equal(S.q, Q)  # the same solutions, in the same order, bit for bit
    np.testing.assert_array_equal(S.position_error, [r[3] for r in rows])
    np.testing.assert_array_equal(S.rotation_error, [r[4] for r in rows])
    assert S.config == tuple(sv.words[r[2]] for r in rows)
    assert S.raw_count == info[0] and S.singular == bool(info[1])
    assert not S.q.flags.writeable and not S.position_error.flags.writeable
    if len(S):
        assert S.status is (IKStatus.SINGULAR if info[1] else IKStatus.SOLVED)
        assert S.reason == ""
        for k, item in enumerate(S):  # items: the same rows, every one FK-checked to tol
            assert item.config == S.config[k] and item.success
            E = fk(robot, item.q)
            assert np.abs(E[:3, 3] - T[:3, 3]).max() <= 10 * tol
    else:
        assert S.status in (IKStatus.UNREACHABLE, IKStatus.LIMITS, IKStatus.NO_PROOF)
        assert S.reason
    return S, info


def _q_in_limits(robot: am.Robot):  # type: ignore[no-untyped-def]
    lo = np.maximum(robot.lower, -math.pi)
    hi = np.minimum(robot.upper, math.pi)
    return st.tuples(*[st.floats(float(a), float(b)) for a, b in zip(lo, hi, strict=True)]).map(
        np.array
    )


@pytest.mark.parametrize(("name", "locked"), CASES)
@settings(max_examples=40, deadline=None, derandomize=True)
@given(data=st.data())
def test_ik_all_equals_the_reference(name, locked, data):
    robot = _robot(name)
    q = data.draw(_q_in_limits(robot), label="q")
    if data.draw(st.booleans(), label="singular wrist"):
        q[4] = 0.0 if locked != 0 else q[4]  # θ5 = 0: a one-parameter family
    value = float(q[locked]) if locked is not None else 0.0
    T = fk(robot, q)
    if data.draw(st.booleans(), label="moved"):  # a target off the FK image: unreachable
        T = T.copy()
        T[:3, 3] += data.draw(st.sampled_from([1e-7, 1e-3, 0.3, 5.0]), label="shift")
    q0 = data.draw(_q_in_limits(robot), label="q0") if data.draw(st.booleans()) else None
    eq = data.draw(st.booleans(), label="equivalents")
    tol = data.draw(st.sampled_from([1e-9, 1e-12, 1e-6]), label="tol")
    q0v = np.zeros(robot.dof) if q0 is None else q0
    S, _ = assert_same(robot, T, q0v, eq, tol, locked, value)
    if q0 is None:  # the default reference is zeros
        kw = {} if locked is None else {"locked": locked, "locked_value": value}
        S0 = ik_all(robot, T, equivalents=eq, tol=tol, **kw)
        np.testing.assert_array_equal(S0.q, S.q)


def test_polish_path_equals_the_reference():
    """A CAD model whose lanes miss by ~1e-9 m: the candidates go through the polish."""
    robot = _robot("irb_cad")
    polished = 0
    for q in robot.random_q(25, seed=4):
        T = fk(robot, q)
        S, info = assert_same(robot, T, np.zeros(6), False, 1e-9)
        assert len(S) >= 1
        polished += info[-1]
    assert polished >= 25


def test_both_fk_checks_are_met():
    """The SIMD block (principal axes) and the scalar fallback (general axes) both run."""
    from armature.ik._cf_kernels import _principal

    for name, want in (("ur5", True), ("ur5_general_axes", False), ("panda", True)):
        sv = cached_solver(_robot(name), 6, 0.0) if name == "panda" else cached_solver(_robot(name))
        assert _principal(sv.blob[int(sv.blob[3]) :]) is want, name


def test_lists_and_int_arrays_take_the_checked_path(models):
    robot = models("puma560")
    q = np.array([0.1, -0.5, 0.7, 0.2, 0.4, -0.3])
    T = fk(robot, q)
    S = ik_all(robot, T, equivalents=False)
    for T2, q0 in ((T.tolist(), None), (T, [0.0] * 6), (np.asfortranarray(T), np.zeros(6))):
        S2 = ik_all(robot, T2, q0, equivalents=False)
        np.testing.assert_array_equal(S2.q, S.q)
        assert S2.config == S.config


def test_equivalents_many_solutions_sorted(models):
    """UR5: thousands of 2π-equivalents (merge sort), nearest q0 first, stable."""
    robot = models("ur5")
    q = np.array([0.3, -1.0, 1.2, -0.4, 0.9, 0.2])
    T = fk(robot, q)
    S, _ = assert_same(robot, T, q + 0.5, True, 1e-9)
    assert len(S) > 16
    d = ((S.q - (q + 0.5)) ** 2).sum(1)
    assert (np.diff(d) >= 0).all()


def test_result_views_are_read_only_and_stable(models):
    robot = models("puma560")
    T = fk(robot, np.array([0.1, -0.5, 0.7, 0.2, 0.4, -0.3]))
    S = ik_all(robot, T)
    S2 = ik_all(robot, T)  # another call: its own block, S unchanged
    assert S.q is S.q and S.q.base is not S2.q.base
    with pytest.raises(ValueError, match="read-only"):
        S.q[0, 0] = 1.0
    np.testing.assert_array_equal(S.q, S2.q)
    assert "IKSolutions(n=8" in repr(S) and S.solver == S2.solver
