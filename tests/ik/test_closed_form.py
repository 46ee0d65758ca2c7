import math
import re

import numpy as np
import pytest

import armature as am
from armature.ik import IKStatus, analyze, config_letters, ik, ik_all, planar3r_ik, solve_trig
from armature.kinematics import fk

from .conftest import n_samples

SIX_R = ["puma560", "puma560_corke", "ur5", "ur5_urdf", "abb_irb2400", "kuka_kr6", "puma560_urdf"]


def _wrapdiff(a, b):
    return np.abs((a - b + np.pi) % (2 * np.pi) - np.pi)


def _away_from_singular(robot, Q):
    """Configurations whose Jacobian is well conditioned (away from singularities)."""
    from armature.kinematics import jacobian

    J = jacobian(robot, Q)
    s = np.linalg.svd(J, compute_uv=False)
    return Q[s[:, -1] > 1e-3]


@pytest.mark.parametrize("name", SIX_R)
def test_every_solution_fk_verified_and_original_found(models, name):
    robot = models(name)
    Q = _away_from_singular(robot, robot.random_q(n_samples(1000), seed=42))
    found = 0
    for q in Q:
        T = fk(robot, q)
        S = ik_all(robot, T, q)
        assert len(S) >= 1, (name, q.tolist())
        E = fk(robot, np.asarray(S.q))
        err = np.abs(E - T).max(axis=(1, 2))
        assert err.max() <= 1e-9, (name, q.tolist(), err.max())
        assert robot.within_limits(S.q).all()
        found += bool(_wrapdiff(np.asarray(S.q), q).max(1).min() < 1e-6)
        d = np.linalg.norm(np.asarray(S.q) - q, axis=1)
        assert np.all(np.diff(d) >= -1e-12)  # sorted by distance to q0
    rate = found / len(Q)
    assert rate >= 0.999, (name, rate)


def test_ur_two_pi_equivalents(models):
    ur = models("ur5")
    q = np.array([0.3, -1.0, 1.2, -0.4, 0.9, 0.2])
    S = ik_all(ur, fk(ur, q), q)
    # each base solution appears once per combination of in-limit 2π-equivalents (the
    # UR5's joints span 4π, its elbow 2π)
    assert np.allclose(S.q[0], q, atol=1e-9)
    S1 = ik_all(ur, fk(ur, q), q, equivalents=False)
    k = np.arange(-3, 4) * 2 * np.pi
    want = 0
    for s in S1.q:
        V = s[:, None] + k[None, :]
        want += int(np.prod(((V >= ur.lower[:, None]) & (V <= ur.upper[:, None])).sum(1)))
    assert len(S1) <= 8 and len(S) == want >= 32 * len(S1)


def test_tool_and_base_applied(models):
    ur = models("ur5")
    tool = am.spatial.transl(0.01, 0.02, 0.15) @ am.spatial.trotx(0.3)
    base = am.spatial.transl(1.0, -0.5, 0.2) @ am.spatial.trotz(0.7)
    r = ur.with_tool(tool).with_base(base)
    q = np.array([0.3, -1.0, 1.2, -0.4, 0.9, 0.2])
    T = fk(r, q)
    S = ik_all(r, T, q)
    assert np.allclose(S.q[0], q, atol=1e-9)
    assert np.abs(fk(r, np.asarray(S.q)) - T).max() < 1e-9


def _craig_position(p, a2, a3, d3, d4):
    """Craig (Introduction to Robotics, §4.7): θ1, θ2, θ3 of the PUMA 560 from the wrist."""
    px, py, pz = p
    out = []
    for s1 in (1, -1):
        t1 = math.atan2(py, px) - math.atan2(d3, s1 * math.sqrt(px * px + py * py - d3 * d3))
        K = (px * px + py * py + pz * pz - a2 * a2 - a3 * a3 - d3 * d3 - d4 * d4) / (2 * a2)
        for s3 in (1, -1):
            t3 = math.atan2(a3, d4) - math.atan2(K, s3 * math.sqrt(a3 * a3 + d4 * d4 - K * K))
            c1, sn1, c3, sn3 = math.cos(t1), math.sin(t1), math.cos(t3), math.sin(t3)
            u = c1 * px + sn1 * py
            s23 = (-a3 - a2 * c3) * pz + u * (a2 * sn3 - d4)
            c23 = (a2 * sn3 - d4) * pz + (a3 + a2 * c3) * u
            t23 = math.atan2(s23, c23)
            out.append((t1, t23 - t3, t3))
    return out


def _craig_wrist(R, t1, t2, t3):
    """Craig (§4.7, eqs. 4.80-4.88): θ4, θ5, θ6 of the PUMA 560 for a given arm, and the
    wrist flip (θ4 + π, −θ5, θ6 + π)."""
    (r11, _, r13), (r21, _, r23), (r31, _, r33) = R
    s1, c1 = math.sin(t1), math.cos(t1)
    s23, c23 = math.sin(t2 + t3), math.cos(t2 + t3)
    t4 = math.atan2(-r13 * s1 + r23 * c1, -r13 * c1 * c23 - r23 * s1 * c23 + r33 * s23)
    s4, c4 = math.sin(t4), math.cos(t4)
    s5 = -(r13 * (c1 * c23 * c4 + s1 * s4) + r23 * (s1 * c23 * c4 - c1 * s4) - r33 * s23 * c4)
    c5 = -r13 * c1 * s23 - r23 * s1 * s23 - r33 * c23
    t5 = math.atan2(s5, c5)
    s6 = -r11 * (c1 * c23 * s4 - s1 * c4) - r21 * (s1 * c23 * s4 + c1 * c4) + r31 * s23 * s4
    c6 = (r11 * ((c1 * c23 * c4 + s1 * s4) * c5 - c1 * s23 * s5)
          + r21 * ((s1 * c23 * c4 - c1 * s4) * c5 - s1 * s23 * s5)
          - r31 * (s23 * c4 * c5 + c23 * s5))  # fmt: skip
    t6 = math.atan2(s6, c6)
    return [(t4, t5, t6), (t4 + math.pi, -t5, t6 + math.pi)]


def test_puma_craig_lecture_formulas(models):
    """Every solution of the PUMA 560 with Craig's parameters is one of the lecture's
    formulas: θ1..θ3 from the wrist position, θ4..θ6 (and the flip) from the rotation."""
    robot = models("puma560")
    dh = am.models.puma560_dh("craig")
    a2, a3 = dh.rows[2].a, dh.rows[3].a
    d3, d4 = dh.rows[2].d, dh.rows[3].d
    rng = np.random.default_rng(7)
    checked = 0
    for q in _away_from_singular(robot, robot.random_q(200, seed=3)):
        T = fk(robot, q)
        S = ik_all(robot, T, q)
        craig = _craig_position(T[:3, 3], a2, a3, d3, d4)
        # the set from the formulas contains the original, and every closed-form
        # solution's (θ1, θ2, θ3) is one of the formulas' four
        assert any(_wrapdiff(np.array(c), q[:3]).max() < 1e-8 for c in craig)
        for s in S.q:
            assert any(_wrapdiff(np.array(c), s[:3]).max() < 1e-8 for c in craig)
            # and its wrist is one of the two that Craig's formulas give for that arm
            wrists = _craig_wrist(T[:3, :3], *s[:3])
            assert any(_wrapdiff(np.array(w), s[3:]).max() < 1e-7 for w in wrists), s
        checked += 1
    assert checked > 150
    del rng


def test_puma_labels_and_config_selection(models):
    robot = models("puma560")
    q = np.array([0.2, 0.5, -0.9, 0.4, 0.6, -0.3])
    T = fk(robot, q)
    S = ik_all(robot, T, q, equivalents=False)  # joint 6 spans > 2π: no duplicates
    assert all(len(c) == 3 for c in S.config)
    assert len(set(S.config)) == len(S.config)  # one solution per configuration
    for cfg, qs in zip(S.config, S.q, strict=True):
        r = ik(robot, T, q, config=",".join(cfg))
        assert r.success and r.config == cfg
        assert np.allclose(r.q, qs)
    words = {w for c in S.config for w in c}
    assert words <= {"right", "left", "above", "below", "noflip", "flip"}
    # the same selections by the Robotics Toolbox's letters
    for cfg, qs in zip(S.config, S.q, strict=True):
        r = ik(robot, T, q, config=config_letters(cfg))
        assert r.success and r.config == cfg and np.allclose(r.q, qs)


def test_puma_wrist_flip(models):
    robot = models("puma560")
    q = np.array([0.2, 0.5, -0.9, -1.0, 0.6, -0.3])  # the flip θ4 + π is inside the limits
    flip = q + [0, 0, 0, np.pi, 0, np.pi]
    flip[4] = -q[4]
    assert np.abs(fk(robot, flip) - fk(robot, q)).max() < 1e-12
    S = ik_all(robot, fk(robot, q), q)
    assert _wrapdiff(np.asarray(S.q), flip).max(1).min() < 1e-9
    # the two differ only in the wrist label
    i0 = int(np.argmin(_wrapdiff(np.asarray(S.q), q).max(1)))
    i1 = int(np.argmin(_wrapdiff(np.asarray(S.q), flip).max(1)))
    assert S.config[i0][:2] == S.config[i1][:2] and S.config[i0][2] != S.config[i1][2]


def test_puma_wrist_singularity_family(models):
    robot = models("puma560")
    q = np.array([0.2, 0.5, -0.9, 0.4, 0.0, -0.3])
    T = fk(robot, q)
    S = ik_all(robot, T, q)
    assert S.singular and len(S) >= 1
    assert np.abs(fk(robot, np.asarray(S.q)) - T).max() < 1e-9
    r = ik(robot, T, q)
    assert r.success and r.status is IKStatus.SINGULAR


def test_planar3r_lecture_both_methods():
    rng = np.random.default_rng(0)
    l1, l2, l3 = 1.0, 0.8, 0.3
    robot = am.models.planar3r(l1, l2, l3)
    for _ in range(300):
        q = rng.uniform(-np.pi, np.pi, 3)
        T = fk(robot, q)
        x, y = T[0, 3], T[1, 3]
        phi = math.atan2(T[1, 0], T[0, 0])
        A = planar3r_ik(x, y, phi, l1, l2, l3)
        G = planar3r_ik(x, y, phi, l1, l2, l3, method="geometric")
        assert np.allclose(A, G, atol=1e-9)
        assert _wrapdiff(A, q).max(1).min() < 1e-8
        assert np.abs(fk(robot, A) - T).max() < 1e-9
        assert A[0, 1] * A[1, 1] <= 1e-12  # the two elbows
        S = ik_all(robot, T, q)
        assert len(S) == 2 and np.abs(fk(robot, np.asarray(S.q)) - T).max() < 1e-9


def test_planar3r_unreachable():
    with pytest.raises(am.UnreachableError, match="too far"):
        planar3r_ik(3.0, 0.0, 0.0, 1.0, 0.8, 0.3)
    with pytest.raises(am.UnreachableError, match="too close"):
        planar3r_ik(0.3 + 0.1, 0.0, 0.0, 1.0, 0.8, 0.3)
    robot = am.models.planar3r(1.0, 0.8, 0.3)
    T = np.eye(4)
    T[0, 3] = 3.0
    S = ik_all(robot, T)
    assert len(S) == 0 and S.status is IKStatus.UNREACHABLE and "too far" in S.reason


@pytest.mark.parametrize(
    ("a", "b", "c", "n"),
    [
        (1.0, 0.0, 0.5, 2),
        (1.0, 1.0, 2.0, 0),  # |c| > sqrt(a²+b²)
        (1.0, 1.0, math.sqrt(2.0), 1),  # tangent
        (1.0, 2.0, -1.0, 2),  # a + c = 0: linear, θ = π is a root
        (0.0, 0.0, 1.0, 0),  # a = b = 0, c ≠ 0
        (0.0, 1.0, 0.3, 2),
        (2.0, 0.0, -2.0, 1),  # a + c = 0 and b = 0: only θ = π
    ],
)
def test_half_angle(a, b, c, n):
    roots = solve_trig(a, b, c)
    assert len(roots) == n
    for t in roots:
        assert abs(a * math.cos(t) + b * math.sin(t) - c) < 1e-9


def test_half_angle_identity_raises():
    with pytest.raises(am.InputError):
        solve_trig(0.0, 0.0, 0.0)


def test_half_angle_random():
    rng = np.random.default_rng(1)
    for a, b, c in rng.normal(size=(2000, 3)):
        roots = solve_trig(a, b, c)
        assert len(roots) == (2 if c * c < a * a + b * b else 0)
        for t in roots:
            assert abs(a * math.cos(t) + b * math.sin(t) - c) < 1e-9


def test_iiwa_urdf_offset_reported(models):
    # the ros-industrial iiwa URDF puts joint a2 0.4 mm off axis 1: no exact closed form
    a = analyze(models("iiwa14_urdf"), locked=2, locked_value=0.5)
    assert not a.solvable and "1, 2 do not meet" in a.reason


@pytest.mark.parametrize(("name", "locked"), [("panda", 6), ("panda_urdf", 6), ("iiwa14", 2)])
def test_seven_dof_locked_joint(models, name, locked):
    robot = models(name)
    found = 0
    Q = _away_from_singular(robot, robot.random_q(n_samples(200), seed=5))
    for q in Q:
        T = fk(robot, q)
        S = ik_all(robot, T, q, locked=locked, locked_value=float(q[locked]))
        if len(S):
            assert np.abs(fk(robot, np.asarray(S.q)) - T).max() < 1e-9
            assert np.allclose(np.asarray(S.q)[:, locked], q[locked])
        found += len(S) > 0 and _wrapdiff(np.asarray(S.q), q).max(1).min() < 1e-6
    assert found / len(Q) >= 0.99


def test_seven_dof_grid_sweep(models):
    """A grid of locked values in one call: each value's solutions, merged and sorted."""
    robot = models("panda")
    q = np.array([0.1, 0.3, -0.2, -1.8, 0.4, 1.9, 0.6])
    T = fk(robot, q)
    grid = np.linspace(-2.8, 2.8, 29)
    S = ik_all(robot, T, q, locked=6, locked_value=grid)
    one = [ik_all(robot, T, q, locked=6, locked_value=float(v)) for v in grid]
    assert len(S) == sum(len(s) for s in one) > 10 and len(S.config) == len(S)
    assert np.abs(fk(robot, np.asarray(S.q)) - T).max() < 1e-9
    assert set(np.round(np.asarray(S.q)[:, 6], 12)) <= set(np.round(grid, 12))
    d = np.linalg.norm(np.asarray(S.q) - q, axis=1)
    assert np.all(np.diff(d) >= 0)
    near = ik_all(robot, T, q, locked=6, locked_value=np.array([0.6, 2.0]))
    assert np.allclose(near.q[0], q, atol=1e-9)  # the original, at q7 = 0.6, comes first
    with pytest.raises(am.InputError):
        ik_all(robot, T, q, locked=6, locked_value=np.array([]))


def test_no_closed_form_says_why(models):
    with pytest.raises(am.UnreachableError, match="no closed form"):
        ik_all(models("stanford"), np.eye(4))
    a = analyze(models("stanford"))
    assert not a.solvable and a.reason


def test_cad_rounded_urdf(models):
    """rpy written as 1.570796325 (CAD export) still gets the closed form, exact by FK."""
    text = models("ur5").to_urdf()
    rounded = re.sub(r"1\.5707963267948\d*", "1.570796325", text)
    assert rounded != text
    r = am.Robot.from_urdf_string(rounded)
    a = analyze(r)
    assert a.solvable, str(a)
    q = np.array([0.3, -1.0, 1.2, -0.4, 0.9, 0.2])
    T = fk(r, q)
    S = ik_all(r, T, q)
    assert np.abs(fk(r, np.asarray(S.q)) - T).max() < 1e-9
    assert _wrapdiff(np.asarray(S.q), q).max(1).min() < 1e-8


def test_cad_axes_missing_by_a_nanometre(models):
    """Wrist axes that miss each other by 1e-9 m (a CAD export) still get the closed form:
    the analysis says which deviation and tolerance it used, and every solution is exact by
    FK (the closed form's 1e-9 m error is polished away) with the original among them."""
    text = models("abb_irb2400").to_urdf()
    moved = text.replace('<origin xyz="0.497 0.0 0.0"', '<origin xyz="0.497 0.0 1e-09"')
    assert moved != text
    r = am.Robot.from_urdf_string(moved, tip="tool0")
    a = analyze(r)
    assert a.solvable, str(a)
    report = str(a)
    devs = [float(x) for x in re.findall(r"deviation ([0-9.e+-]+)", report)]
    assert 5e-10 <= max(devs) <= 2e-9 and "tolerances: 1e-06 m" in report
    for q in r.random_q(50, seed=5):
        T = fk(r, q)
        S = ik_all(r, T, q)
        assert len(S) >= 1
        assert np.abs(fk(r, np.asarray(S.q)) - T).max() < 1e-9
        assert _wrapdiff(np.asarray(S.q), q).max(1).min() < 1e-6


def test_inline_atan2_matches_libm():
    """The closed forms' inlined arctan2 (fdlibm's atan) agrees with libm to a few ulp."""
    from armature.ik._lanes import _atan2

    rng = np.random.default_rng(11)
    pts = [(0.0, 0.0), (0.0, -1.0), (0.0, 1.0), (1.0, 0.0), (-1.0, 0.0), (-1.0, -1.0)]
    pts += [tuple(v) for v in rng.normal(size=(500, 2)) * rng.choice([1e-8, 1.0, 1e8], (500, 1))]
    for y, x in pts:
        ref = math.atan2(y, x)
        assert abs(_atan2(y, x) - ref) <= 5e-16 * max(1.0, abs(ref)), (y, x)


def test_six_r_unreachable_result(models):
    robot = models("puma560")
    T = np.eye(4)
    T[0, 3] = 5.0
    S = ik_all(robot, T)
    assert len(S) == 0 and S.raw_count == 0 and not S.singular
    assert S.status is IKStatus.UNREACHABLE
    assert S.q.shape == (0, 6) and S.position_error.shape == (0,) and S.config == ()
    with pytest.raises(AttributeError):
        S.q = np.zeros((0, 6))  # read-only
    q = np.array([0.2, 0.5, -0.9, 0.4, 0.6, -0.3])
    S = ik_all(robot, fk(robot, q), q, equivalents=False)
    assert S.raw_count == 8 and len(S.config) == len(S) == S.rotation_error.shape[0]
    assert "IKSolutions(n=" in repr(S)


@pytest.mark.parametrize("name", ["puma560", "ur5_urdf", "abb_irb2400"])
def test_closed_form_batch_equals_single_calls(models, name):
    """A batch (SIMD blocks of 8 targets, in parallel) gives each target exactly what a
    single call gives: same q, errors, labels and reasons, unreachable targets included."""
    robot = models(name)
    N = 203  # not a multiple of the 8-target block
    Q = robot.random_q(N, seed=21)
    Q[3::29, 4] = 0.0  # wrist singular
    Ts = np.array(fk(robot, Q))
    Ts[::17, :3, 3] *= 40.0  # far outside the workspace
    # not quite a rotation: the lanes' FK is off by more than 1e-13, so the batch takes
    # its scalar path (polish, next candidates)
    Ts[5::23, 0, 1] += 1e-10
    Q0 = robot.random_q(N, seed=22)
    B = ik(robot, Ts, Q0)
    for i in range(N):
        r = ik(robot, Ts[i], Q0[i])
        assert r.success == B.success[i] and r.reason == B.reason[i], i
        assert r.status is B.status[i] and B[i].status is r.status, i
        np.testing.assert_array_equal(r.q, B.q[i])
        if r.success:
            assert r.position_error == B.position_error[i]
        else:  # failures: the errors of q0, as single calls give them
            assert np.isclose(r.position_error, B.position_error[i], rtol=1e-12, atol=1e-15)
            assert np.isclose(r.rotation_error, B.rotation_error[i], rtol=1e-12, atol=1e-15)
    assert not B.success[::17].any() and B.success.sum() >= N - N // 17 - 1


@pytest.mark.parametrize("name", ["puma560", "ur5_urdf", "abb_irb2400"])
def test_closed_form_unreachable_is_a_result(models, name):
    """1,000 targets beyond reach: every one a failure with a reason, no NaN, q0 kept."""
    robot = models(name)
    N = n_samples(1000)
    Ts = np.array(fk(robot, robot.random_q(N, seed=51)))
    p = Ts[:, :3, 3]
    Ts[:, :3, 3] = 3.0 * p / np.linalg.norm(p, axis=1, keepdims=True)
    Q0 = robot.random_q(N, seed=52)
    keep = Q0.copy()
    B = ik(robot, Ts, Q0)
    assert B.solver == "closed-form" and not B.success.any()
    assert np.isfinite(B.q).all() and np.isfinite(B.position_error).all()
    assert np.isfinite(B.rotation_error).all()
    assert all(r and r != "converged" for r in B.reason)
    assert all(st in (IKStatus.UNREACHABLE, IKStatus.LIMITS) for st in B.status)
    assert np.array_equal(Q0, keep) and np.array_equal(B.q, Q0)  # failures report q0
    for i in range(0, N, 97):
        S = ik_all(robot, Ts[i], Q0[i])
        assert len(S) == 0 and S.reason and S.status in (IKStatus.UNREACHABLE, IKStatus.LIMITS)


@pytest.mark.parametrize(("dh", "urdf"), [("ur5", "ur5_urdf")])
def test_labels_do_not_depend_on_the_model_source(models, dh, urdf):
    """The same arm from a DH table and from a URDF (other frames, a base turned by π)
    gives each configuration the same arm / elbow / wrist words. (The bundled PUMA URDF
    has other joint zeros than Craig's table: the same q is another posture there.)"""
    a, b = models(dh), models(urdf)
    lo, hi = np.maximum(a.lower, b.lower), np.minimum(a.upper, b.upper)
    rng = np.random.default_rng(61)
    for _ in range(n_samples(200)):
        q = lo + rng.random(6) * (hi - lo)
        Sa = ik_all(a, fk(a, q), q, equivalents=False)
        Sb = ik_all(b, fk(b, q), q, equivalents=False)
        ia = int(np.argmin(np.abs(np.asarray(Sa.q) - q).max(1)))
        ib = int(np.argmin(np.abs(np.asarray(Sb.q) - q).max(1)))
        assert np.abs(Sa.q[ia] - q).max() < 1e-6 and np.abs(Sb.q[ib] - q).max() < 1e-6
        assert Sa.config[ia] == Sb.config[ib], q.tolist()


@pytest.mark.parametrize("name", ["puma560", "ur5_urdf", "abb_irb2400"])
def test_config_batch_equals_single_calls(models, name):
    """A batch with ``config`` (one compiled call) picks for each target what a single
    call with that config picks, and fails with the same reason where none matches."""
    robot = models(name)
    N = 61
    Ts = np.array(fk(robot, robot.random_q(N, seed=71)))
    Ts[::13, :3, 3] *= 40.0  # unreachable
    Q0 = robot.random_q(N, seed=72)
    words = ik_all(robot, Ts[1], Q0[1]).config[0]
    for config in (",".join(words), f"{words[0]},*,{words[2]}"):
        B = ik(robot, Ts, Q0, config=config)
        assert B.solver == "closed-form"
        for i in range(N):
            r = ik(robot, Ts[i], Q0[i], config=config)
            assert r.success == B.success[i] and r.reason == B.reason[i], (config, i)
            assert r.status is B.status[i], (config, i)
            assert B[i].config == r.config, (config, i)
            np.testing.assert_array_equal(r.q, B.q[i])
        assert B.success.sum() > N // 4 and not B.success[::13].any()


@pytest.mark.parametrize("n", [3, 40])  # the single-call path (<= 8 targets) and the kernel
def test_batch_items_carry_their_configuration(models, n):
    """Issue 18: items of a batch came back with config=None, also under config="run"."""
    robot = models("puma560")
    Ts = np.array(fk(robot, robot.random_q(n, seed=5)))
    Ts[0, :3, 3] *= 40.0  # unreachable: no configuration
    for config in (None, "run"):
        B = ik(robot, Ts, config=config)
        assert B[0].config is None and not B.success[0]
        for i in range(1, n):
            r = ik(robot, Ts[i], config=config)
            assert B[i].config == r.config, (config, i)
            if B.success[i]:
                assert len(B[i].config) == 3
                if config == "run":
                    assert B[i].config == ("right", "above", "noflip")
        if config is None:  # FK of random q: every reachable target is solved, labelled
            assert B.success[1:].all()
