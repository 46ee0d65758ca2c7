"""Bad input raises InputError (never ValueError or assert); batch calls equal loops."""

from __future__ import annotations

import numpy as np
import pytest

import armature.spatial as sp
from armature._errors import ArmatureError, InputError

R = sp.rpy_to_rotation([0.1, -0.2, 0.3])
T = sp.transform(R, [1.0, 2.0, 3.0])
NAN_R = R.copy()
NAN_R[1, 2] = np.nan
NAN_T = T.copy()
NAN_T[0, 3] = np.inf
SCALED_R = 1.01 * R
SCALED_T = T.copy()
SCALED_T[:3, :3] *= 1.01
BOTTOM_T = T.copy()
BOTTOM_T[3, 0] = 0.5
REFLECTION = np.diag([1.0, 1.0, -1.0])

# (callable, args, argument name expected in the error)
BAD = [
    (sp.rotx, ("a",), "angle"),
    (sp.rotx, (np.nan,), "angle"),
    (sp.transl, (1.0, 2.0), None),  # TypeError from Python itself is fine: not a value error
    (sp.transl, ([1.0, 2.0], [1.0, 2.0, 3.0], 0.0), "x, y, z"),
    (sp.transform, (np.eye(4), [0, 0, 0]), "R"),
    (sp.transform, (R, [0, 0]), "p"),
    (sp.transform, (SCALED_R, [0, 0, 0]), "R"),
    (sp.transform, (np.stack([R, R]), np.zeros((3, 3))), "R, p"),
    (sp.inv, (R,), "T"),
    (sp.inv, (NAN_T,), "T"),
    (sp.inv, (SCALED_T,), "T"),
    (sp.inv, (BOTTOM_T,), "T"),
    (sp.is_rotation, (np.eye(4),), "R"),
    (sp.is_rotation, (R, -1.0), "tol"),
    (sp.normalize_rotation, (NAN_R,), "R"),
    (sp.rpy_to_rotation, ([0.1, 0.2],), "rpy"),
    (sp.rotation_to_rpy, (SCALED_R,), "R"),
    (sp.rotation_to_rpy, (REFLECTION,), "R"),
    (sp.rotation_to_rpy_all, (NAN_R,), "R"),
    (sp.rotation_to_zyz, (np.zeros((2, 3, 3)),), "R"),
    (sp.rpy_is_degenerate, (R, np.nan), "tol"),
    (sp.quat_to_rotation, ([1.0, 0.0, 0.0],), "q"),
    (sp.quat_to_rotation, ([2.0, 0.0, 0.0, 0.0],), "q"),
    (sp.rotation_to_quat, (SCALED_R,), "R"),
    (sp.quat_multiply, (np.ones((2, 4)), np.ones((3, 4))), "q1, q2"),
    (sp.quat_slerp, ([1.0, 0, 0, 0], [1.0, 0, 0, 0], np.nan), "s"),
    (sp.quat_slerp, ([1.0, 0, 0, 0], [0.5, 0, 0, 0], 0.5), "q1"),
    (sp.axis_angle_to_rotation, ([0.0, 0.0, 0.0], 1.0), "axis"),
    (sp.axis_angle_to_rotation, (np.eye(3)[:2], [1.0, 2.0, 3.0]), "axis, angle"),
    (sp.rotation_to_axis_angle, (REFLECTION,), "R"),
    (sp.hat, ([1.0, 2.0],), "w"),
    (sp.vee, (np.eye(4),), "W"),
    (sp.so3_exp, ([np.nan, 0.0, 0.0],), "w"),
    (sp.so3_log, (SCALED_R,), "R"),
    (sp.se3_exp, (np.zeros(3),), "xi"),
    (sp.se3_log, (BOTTOM_T,), "T"),
    (sp.adjoint, (R,), "T"),
    (sp.adjoint_inv, (SCALED_T,), "T"),
    (sp.delta_matrix, ([0, 0, 0], [0, 0]), "delta"),
    (sp.delta_in_frame, (SCALED_T, [0, 0, 0], [0, 0, 0]), "T"),
    (sp.delta_from_transforms, (T, NAN_T), "T1"),
    (sp.tool_delta_from_transforms, (np.stack([T, T]), np.stack([T, T, T])), "T0, T1"),
    (sp.jacobian_frame_change, (np.zeros((6, 3)), SCALED_R), "R_new_old"),
    (sp.jacobian_frame_change, (np.zeros((6, 3)), R, [0, 0]), "shift"),
    (sp.jacobian_frame_change, (np.zeros((5, 3)), R), "J"),
]


@pytest.mark.parametrize(
    ("fn", "args", "name"), BAD, ids=[f"{b[0].__name__}-{i}" for i, b in enumerate(BAD)]
)
def test_bad_input_raises_input_error(fn, args, name):
    if name is None and fn is sp.transl:
        with pytest.raises(TypeError):
            fn(*args)
        return
    with pytest.raises(InputError) as info:
        fn(*args)
    assert isinstance(info.value, ArmatureError)
    assert not isinstance(info.value, ValueError)
    if name is not None:
        assert info.value.argument == name


def test_error_names_batch_index_and_bound():
    batch = np.stack([R, R, SCALED_R])
    with pytest.raises(InputError, match=r"batch index \(2,\).*> 1e-06"):
        sp.so3_log(batch)
    with pytest.raises(InputError, match=r"non-finite value at index \(1, 2\)"):
        sp.so3_log(NAN_R)


def test_float32_and_lists_are_accepted():
    R32 = R.astype(np.float32)
    np.testing.assert_allclose(sp.so3_exp(sp.so3_log(R32)), R, atol=1e-6)
    assert sp.rotation_to_quat(R32).dtype == np.float64
    np.testing.assert_array_equal(sp.hat([1, 2, 3]), sp.hat(np.array([1.0, 2.0, 3.0])))


rng = np.random.default_rng(42)
QS = sp.quat_normalize(rng.standard_normal((3, 2, 4)))
RS = sp.quat_to_rotation(QS)
TS = sp.transform(RS, rng.standard_normal((3, 2, 3)))
XIS = rng.standard_normal((3, 2, 6))
VS = rng.standard_normal((3, 2, 3))

LOOPED = [
    (sp.rotation_to_rpy, (RS,)),
    (sp.rotation_to_rpy_all, (RS,)),
    (sp.rotation_to_zyz_all, (RS,)),
    (sp.rpy_to_rotation, (VS,)),
    (sp.zyz_to_rotation, (VS,)),
    (sp.rotation_to_quat, (RS,)),
    (sp.quat_to_rotation, (QS,)),
    (sp.quat_slerp, (QS, QS[::-1], np.full((3, 2), 0.3))),
    (sp.so3_exp, (VS,)),
    (sp.so3_log, (RS,)),
    (sp.se3_exp, (XIS,)),
    (sp.se3_log, (TS,)),
    (sp.adjoint, (TS,)),
    (sp.adjoint_inv, (TS,)),
    (sp.inv, (TS,)),
    (sp.so3_left_jacobian, (VS,)),
    (sp.delta_in_frame, (TS, VS, VS[::-1])),
    (sp.delta_from_transforms, (TS, TS[::-1])),
    (sp.rotation_to_axis_angle, (RS,)),
]


@pytest.mark.parametrize(("fn", "args"), LOOPED, ids=[f[0].__name__ for f in LOOPED])
def test_batch_equals_loop(fn, args):
    out = fn(*args)
    outs = out if isinstance(out, tuple) else (out,)
    for idx in np.ndindex(3, 2):
        single = fn(*(a[idx] for a in args))
        singles = single if isinstance(single, tuple) else (single,)
        for o, s in zip(outs, singles, strict=True):
            np.testing.assert_allclose(o[idx], s, atol=1e-15, rtol=0)
