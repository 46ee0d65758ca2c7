"""One rule for what a pose is: every public pose-taking function applies it alike."""

from __future__ import annotations

import numpy as np
import pytest

import armature as am
from armature._checks import LAST_ROW_TOL, ORTHONORMAL_TOL, as_pose, as_poses, pose_problem
from armature.control._scalar import pose_problem as control_pose_problem
from armature.ik import ik, ik_all
from armature.ik._cf_kernels import pose_status
from armature.trajectory import plan_arc, plan_cartesian, plan_cartesian_waypoints

PUMA = am.models.puma560()
UR5 = am.models.ur5()
PANDA = am.models.panda()
Q_PUMA = np.array([0.2, 0.5, -0.9, 0.4, 0.6, -0.3])


def _scaled(T):
    T = T.copy()
    T[:3, :3] *= 1.01  # issue 9: accepted by ik before, rejected by plan_cartesian
    return T


def _nan(T):
    T = T.copy()
    T[1, 3] = np.nan
    return T


def _reflected(T):
    T = T.copy()
    T[:3, 2] *= -1.0
    return T


def _last_row(T):
    T = T.copy()
    T[3] = [0.0, 0.0, 1e-3, 1.0]
    return T


def _shape(T):
    return T[:3]


BAD = {"scaled rotation": _scaled, "NaN": _nan, "reflection": _reflected,
       "last row": _last_row, "shape": _shape}  # fmt: skip


def _good(robot, q):
    return robot.fk(q)


# (name, argument the error must name, call with the bad pose)
def _calls():
    Tp = _good(PUMA, Q_PUMA)
    Tu = _good(UR5, np.array([0.3, -1.2, 1.4, -1.5, -1.4, 0.2]))
    qu = np.array([0.3, -1.2, 1.4, -1.5, -1.4, 0.2])
    qa = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
    Ta = _good(PANDA, qa)
    return [
        ("ik closed form", "T_target", lambda B: ik(PUMA, B(Tp), Q_PUMA)),
        ("ik closed form, q0 None", "T_target", lambda B: ik(PUMA, B(Tp))),
        ("ik with config", "T_target", lambda B: ik(PUMA, B(Tp), Q_PUMA, config="run")),
        ("ik numeric 6R", "T_target", lambda B: ik(PUMA, B(Tp), Q_PUMA, solver="numeric")),
        ("ik numeric 7R", "T_target", lambda B: ik(PANDA, B(Ta), qa)),
        ("ik list input", "T_target", lambda B: ik(PUMA, B(Tp).tolist(), Q_PUMA)),
        ("ik batch", "T_target", lambda B: ik(PUMA, np.stack([Tp, B(Tp)]), Q_PUMA)),
        ("ik_all", "T_target", lambda B: ik_all(PUMA, B(Tp), Q_PUMA)),
        ("ik_all locked", "T_target", lambda B: ik_all(PANDA, B(Ta), qa, locked=6,
                                                        locked_value=0.8)),
        ("Robot.ik", "T_target", lambda B: PUMA.ik(B(Tp), Q_PUMA)),
        ("Robot.ik_all", "T_target", lambda B: PUMA.ik_all(B(Tp), Q_PUMA)),
        ("with_tool", "tool", lambda B: PUMA.with_tool(B(np.eye(4)))),
        ("with_base", "base_transform", lambda B: PUMA.with_base(B(np.eye(4)))),
        ("plan_cartesian start", "T_start", lambda B: plan_cartesian(UR5, B(Tu), Tu, qu)),
        ("plan_cartesian goal", "T_goal", lambda B: plan_cartesian(UR5, Tu, B(Tu), qu)),
        ("plan_arc goal", "T_goal",
         lambda B: plan_arc(UR5, Tu, Tu[:3, 3] + [0.01, 0.01, 0], B(Tu), qu)),
        ("waypoints", "poses[1]", lambda B: plan_cartesian_waypoints(UR5, [Tu, B(Tu)], qu)),
        ("Transform.const", "Transform.const('T').T", lambda B: am.Transform.const("T", B(Tp))),
        ("Transform.var", "Transform.var('V').T", lambda B: am.Transform.var("V", B(Tp))),
        ("Transform.set", "Transform 'W'.set(T)",
         lambda B: am.Transform.var("W", Tp).set(B(Tp))),
    ]  # fmt: skip


CALLS = _calls()


# every call with every bad pose, but a wrong-shape pose inside a batch: a (3, 4) row
# cannot be stacked with (4, 4) ones, so that case has no batch to pass
CASES = [
    pytest.param(name, argument, call, bad, id=f"{name}-{bad}")
    for name, argument, call in CALLS
    for bad in BAD
    if not (bad == "shape" and name == "ik batch")
]


@pytest.mark.parametrize(("name", "argument", "call", "bad"), CASES)
def test_every_pose_taking_function_rejects_bad_poses(name, argument, call, bad):
    with pytest.raises(am.InputError) as info:
        call(BAD[bad])
    err = info.value
    if bad == "shape" and name == "waypoints":  # a ragged list: the whole argument
        argument = "poses"
    assert err.argument == argument, (name, bad, err)


@pytest.mark.parametrize(("name", "argument", "call"), CALLS, ids=[c[0] for c in CALLS])
def test_float32_round_trip_is_a_pose(name, argument, call):
    """A pose stored as float32 (errors ~6e-8) passes everywhere: the tolerance 1e-6 is
    loose enough for it and tight enough for a 1 % scale."""

    def f32(T):
        return np.asarray(T, dtype=np.float32).astype(np.float64)

    try:
        call(f32)
    except am.InputError as exc:  # pragma: no cover - the assertion reports it
        pytest.fail(f"{name}: {exc}")
    except am.ArmatureError:
        pass  # planning may fail for other reasons (the pose itself was accepted)


def test_compiled_twin_agrees_with_as_pose():
    """The closed-form kernel's pose check and as_pose give the same verdict, also on
    matrices just inside and just outside each tolerance."""
    rng = np.random.default_rng(0)
    R = am.spatial.so3_exp(rng.normal(size=(400, 3)))
    cases = []
    for k, Rk in enumerate(R):
        T = np.eye(4)
        T[:3, :3] = Rk
        T[:3, 3] = rng.normal(size=3)
        f = [0.3, 0.9, 1.1, 3.0][k % 4]  # just in, in, just out, out (times the tolerance)
        kind = k % 5
        if kind == 0:  # symmetric stretch: RᵀR − I ≈ 2 e
            T[:3, :3] = Rk @ np.diag([1.0 + 0.5 * f * ORTHONORMAL_TOL, 1.0, 1.0])
        elif kind == 1:  # shear
            S = np.eye(3)
            S[0, 1] = f * ORTHONORMAL_TOL
            T[:3, :3] = Rk @ S
        elif kind == 2:
            T[3, k % 3] = f * LAST_ROW_TOL
        elif kind == 3:
            T[3, 3] = 1.0 - f * LAST_ROW_TOL
        else:
            T[:3, :3] = -Rk if f > 1 else Rk  # reflection (det −1)
        cases.append(T)
    verdicts = set()
    for T in cases:
        try:
            as_pose(T, "T")
            py = True
        except am.InputError:
            py = False
        assert (pose_status(T) == 0) == py, T
        verdicts.add(py)
    assert verdicts == {True, False}
    for bad in (np.nan, np.inf, -np.inf):
        for i, j in ((0, 0), (1, 3), (3, 3), (3, 1)):
            T = np.eye(4)
            T[i, j] = bad
            assert pose_status(T) != 0
            with pytest.raises(am.InputError, match="non-finite"):
                as_pose(T, "T")


def test_as_poses_names_the_index():
    Ts = np.repeat(np.eye(4)[None], 5, 0)
    Ts[3, :3, :3] *= 1.01
    with pytest.raises(am.InputError, match="index 3") as info:
        as_poses(Ts, "Ts")
    assert info.value.argument == "Ts"
    with pytest.raises(am.InputError, match=r"\(N, 4, 4\)"):
        as_poses(np.eye(4), "Ts")
    assert as_poses(np.zeros((0, 4, 4)), "Ts").shape == (0, 4, 4)
    with pytest.raises(am.InputError, match="not an array of numbers"):
        as_pose([[1, 2], [3]], "T")


def _edge_cases():
    """Poses just inside and just outside each tolerance, reflections, NaN, shapes."""
    rng = np.random.default_rng(1)
    out = []
    for k, Rk in enumerate(am.spatial.so3_exp(rng.normal(size=(60, 3)))):
        T = np.eye(4)
        T[:3, :3] = Rk
        T[:3, 3] = rng.normal(size=3)
        f = [0.5, 0.99, 1.01, 2.0][k % 4]
        kind = k % 5
        if kind == 0:
            T[:3, :3] = Rk @ np.diag([1.0 + 0.5 * f * ORTHONORMAL_TOL, 1.0, 1.0])
        elif kind == 1:
            T[3, k % 3] = f * LAST_ROW_TOL
        elif kind == 2:
            T[3, 3] = 1.0 + f * LAST_ROW_TOL
        elif kind == 3:
            T[:3, :3] = -Rk
        else:
            T[k % 4, (k + 1) % 4] = np.nan if f > 1 else T[k % 4, (k + 1) % 4]
        out.append(T)
    return [*out, np.eye(4)[:3], np.eye(3)]


def test_one_rule_one_verdict_and_one_reason_everywhere():
    """_checks.pose_problem, as_pose, the control layer's pose_problem and the viewer's
    check give the same verdict and the same reason on every edge case (issue 18: a last
    row off by 5e-7 passed robot.ik and was refused by Transform.const)."""
    verdicts = set()
    for T in _edge_cases():
        why = pose_problem(T)
        assert control_pose_problem(T) == why
        try:
            as_pose(T, "T")
        except am.InputError as exc:
            assert why is not None and exc.reason == why
        else:
            assert why is None
        verdicts.add(why is None)
    assert verdicts == {True, False}
    T = PUMA.fk(Q_PUMA)
    T[3, 3] = 1.0 + 5e-7
    assert PUMA.ik(T, Q_PUMA).success
    am.Transform.const("T", T)  # accepted too


def test_reasons_name_the_broken_part_and_the_remedy():
    T = np.eye(4)
    assert pose_problem(T) is None
    assert "normalize_rotation" in pose_problem(np.diag([1.0, 1.0, 1.01, 1.0]))
    assert "reflection" in pose_problem(np.diag([1.0, 1.0, -1.0, 1.0]))
    assert "last row" in pose_problem(np.diag([1.0, 1.0, 1.0, 1.1]))
    assert "non-finite" in pose_problem(np.full((4, 4), np.nan))
    assert "(4, 4)" in pose_problem(np.eye(3))
    assert pose_problem(np.eye(4).tolist()) is None  # array-like, as a user callable returns
    assert "not an array of numbers" in pose_problem([[1, 2], [3]])
    assert "not an array of numbers" in pose_problem(np.full((4, 4), "x"))
    assert "(4, 4)" in pose_problem(None)


def test_six_decimal_rounding_is_told_how_to_repair():
    """The documented trade-off: 7 decimals always pass, 6 may not, and
    normalize_rotation repairs a refused one."""
    rng = np.random.default_rng(3)
    refused = 0
    for R in am.spatial.so3_exp(rng.normal(size=(200, 3))):
        T = np.eye(4)
        T[:3, :3] = R
        assert pose_problem(np.round(T, 7)) is None
        T6 = np.round(T, 6)
        if pose_problem(T6) is not None:
            refused += 1
            T6[:3, :3] = am.spatial.normalize_rotation(T6[:3, :3])
            assert pose_problem(T6) is None
    assert refused > 0  # the bound is really this tight (see armature._checks)


@pytest.fixture(scope="module")
def viewer():
    pytest.importorskip("viser")
    from armature.viz import Viewer

    v = Viewer(port=0)
    yield v
    v.close()


@pytest.mark.parametrize("bad", list(BAD))
def test_viewer_applies_the_rule(viewer, bad):
    T = PUMA.fk(Q_PUMA)
    with pytest.raises(am.InputError) as info:
        viewer.add_robot(PUMA, name=f"p_{bad.replace(' ', '_')}", base=BAD[bad](np.eye(4)))
    assert info.value.argument == "base"
    if "ok" not in viewer.robots:
        viewer.add_robot(PUMA, name="ok")
    with pytest.raises(am.InputError) as info:
        viewer.solve_ik(BAD[bad](T), robot="ok")
    assert info.value.argument == "T_target"
