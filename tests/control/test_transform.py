"""Transforms and position equations: validation in the user's process (no loop needed)."""

from __future__ import annotations

import pickle

import cloudpickle
import numpy as np
import pytest

import armature as am
from armature.control._transform import _t6, check_pose
from armature.spatial import transl, trotz


def test_const_is_read_only_copy():
    T = transl(0.1, 0.2, 0.3)
    tr = am.Transform.const("T", T)
    T[0, 3] = 5.0
    assert tr.value[0, 3] == 0.1
    v = tr.value
    v[0, 3] = 9.0
    assert tr.value[0, 3] == 0.1


@pytest.mark.parametrize(
    "bad, why",
    [
        (np.eye(3), r"\(4, 4\)"),
        (np.full((4, 4), np.nan), "non-finite"),
        (np.diag([1.0, 1.0, 1.0, 2.0]), "last row"),
        (np.diag([2.0, 1.0, 1.0, 1.0]), "orthonormal"),
        (np.diag([-1.0, 1.0, 1.0, 1.0]), "orthonormal"),
        ("pose", "pose"),
    ],
)
def test_const_refuses_non_poses(bad, why):
    with pytest.raises(am.InputError, match=why) as e:
        am.Transform.const("P", bad)
    assert "Transform.const('P')" in str(e.value)


def test_var_set_checks_and_updates():
    tr = am.Transform.var("V", np.eye(4))
    tr.set(trotz(0.3))
    assert np.allclose(tr.value, trotz(0.3))
    with pytest.raises(am.InputError, match="V"):
        tr.set(np.zeros((4, 4)))
    with pytest.raises(am.InputError, match="not var"):
        am.Transform.const("C", np.eye(4)).set(np.eye(4))


def test_func_needs_a_callable():
    with pytest.raises(am.InputError, match="callable"):
        am.Transform.func("F", 3.0)
    f = am.Transform.func("F", lambda t: transl(t, 0, 0))
    with pytest.raises(am.InputError, match="evaluated in the loop"):
        _ = f.value


def test_position_needs_t6_once():
    P = am.Transform.const("P", np.eye(4))
    t6 = _t6("arm.T6", 0)
    with pytest.raises(am.InputError, match="no T6"):
        am.Position("p", lhs=[P], rhs=[P])
    with pytest.raises(am.InputError, match="2 times"):
        am.Position("p", lhs=[t6, t6], rhs=[P])
    with pytest.raises(am.InputError, match=r"lhs\[1\]"):
        am.Position("p", lhs=[t6, "x"], rhs=[P])


def test_position_sides_and_t6_on_the_right():
    Z = am.Transform.const("Z", transl(1, 0, 0))
    E = am.Transform.const("E", transl(0, 0, 0.1))
    P = am.Transform.const("P", np.eye(4))
    t6 = _t6("arm.T6", 3)
    pos = am.Position("p", lhs=[Z, t6, E], rhs=[P])
    assert pos.pre == (Z,) and pos.post == (E,) and pos.robot == 3
    flipped = am.Position("q", lhs=[P], rhs=[t6])  # T6 written on the right: same equation
    assert flipped.lhs == (t6,) and flipped.rhs == (P,)
    assert "arm.T6 = P" in repr(flipped)


def test_transforms_travel_to_the_loop_by_value():
    k = 0.05
    f = am.Transform.func("conveyor", lambda t: transl(k * t, 0, 0))  # a closure
    g = cloudpickle.loads(cloudpickle.dumps(f))
    assert np.allclose(g._f(2.0), transl(0.1, 0, 0))
    v = am.Transform.var("V", trotz(0.1))
    v._view = np.zeros(17)
    w = pickle.loads(pickle.dumps(v))
    assert w._view is None and np.allclose(w.value, trotz(0.1))


def test_check_pose_tolerance_is_the_orthonormality_bound():
    R = trotz(0.4)
    R[0, 0] += 1e-8  # well inside 1e-6: products of poses drift this much
    check_pose(R, "T")
    R[0, 0] += 1e-4
    with pytest.raises(am.InputError):
        check_pose(R, "T")
