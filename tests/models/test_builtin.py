"""Each built-in DH model against an independent source: the bundled URDF of the same robot
(up to constant base/tip frames and joint directions). The PUMA 560 and Stanford variants
are checked against their own sources in test_puma560.py and test_stanford.py."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import armature as am
from tests._shared import ROBOTS


def _match_base_and_tool(a: am.Robot, b: am.Robot, s: np.ndarray) -> float:
    """Residual of fk_b(s·q) = A · fk_a(q) · B with the best constant A, B."""
    rng = np.random.default_rng(1)
    Q = rng.uniform(-1.5, 1.5, (300, a.dof))
    # B from the relative motion between two configurations is not unique in general; use
    # three samples: A = Tb(q) B⁻¹ Ta(q)⁻¹ must be constant. Solve B by least squares on
    # Tb(q1)⁻¹ Tb(q2) = B⁻¹ Ta(q1)⁻¹ Ta(q2) B (AX = XB), here via q = 0 and a search over
    # the 24 axis-aligned rotations, which covers the frame conventions of DH vs URDF.
    from armature.spatial import rotx, roty, rotz

    rots = []
    for ax in itertools.product(range(4), repeat=3):
        R = rotz(ax[0] * np.pi / 2) @ roty(ax[1] * np.pi / 2) @ rotx(ax[2] * np.pi / 2)
        if not any(np.allclose(R, r) for r in rots):
            rots.append(np.round(R))
    Ta, Tb = a.fk(Q), b.fk(Q * s)
    best = np.inf
    for Rb in rots:
        # B = [Rb, pb]: A = Tb(0) B⁻¹ Ta(0)⁻¹; choose pb by least squares over samples
        # Tb(q) = A Ta(q) B  => linear in pb once Rb fixed (A depends on pb too): iterate
        B = np.eye(4)
        B[:3, :3] = Rb
        for _ in range(3):
            A = Tb[0] @ np.linalg.inv(Ta[0] @ B)
            # position: Tb_p = A_R (Ta_R pb + Ta_p) + A_p  -> (A_R Ta_R) pb = Tb_p - A_R Ta_p - A_p
            M = (A[:3, :3] @ Ta[:, :3, :3]).reshape(-1, 3)
            rhs = (Tb[:, :3, 3] - (A[:3, :3] @ Ta[:, :3, 3].T).T - A[:3, 3]).reshape(-1)
            B[:3, 3] = np.linalg.lstsq(M, rhs, rcond=None)[0]
        A = Tb[0] @ np.linalg.inv(Ta[0] @ B)
        err = np.abs(A @ Ta @ B - Tb).max()
        best = min(best, err)
    return best


@pytest.mark.parametrize(
    ("dh_name", "urdf", "tip", "signs", "tol"),
    [
        ("ur5", "ur5.urdf", "tool0", [1, 1, 1, 1, 1, 1], 1e-9),
        # the ros-industrial iiwa URDF carries a 0.436 mm CAD offset at joints 2 and 4
        # that KUKA's DH table does not have
        ("iiwa14", "kuka_lbr_iiwa_14_r820.urdf", "tool0", [1] * 7, 2e-3),
        ("panda", "franka_panda.urdf", "panda_link8", [1] * 7, 1e-9),
    ],
)
def test_dh_model_equals_urdf_up_to_constant_frames(robots_dir, dh_name, urdf, tip, signs, tol):
    dh = am.models.get(dh_name)
    ur = am.Robot.from_urdf(ROBOTS / urdf, tip=tip)
    candidates = [np.array(signs, float)] if signs else [
        np.array(s) for s in itertools.product((1.0, -1.0), repeat=dh.dof)
    ]  # fmt: skip
    best = np.inf
    for s in candidates:
        best = min(best, _match_base_and_tool(dh, ur, s))
        if best < tol:
            break
    assert best < tol, best


def test_planar3r_closed_form():
    r = am.models.planar3r(1.0, 0.8, 0.3)
    q = np.array([0.3, -0.7, 1.1])
    T = r.fk(q)
    c = np.cumsum(q)
    x = 1.0 * np.cos(c[0]) + 0.8 * np.cos(c[1]) + 0.3 * np.cos(c[2])
    y = 1.0 * np.sin(c[0]) + 0.8 * np.sin(c[1]) + 0.3 * np.sin(c[2])
    np.testing.assert_allclose(T[:3, 3], [x, y, 0], atol=1e-15)
    np.testing.assert_allclose(np.arctan2(T[1, 0], T[0, 0]), c[2], atol=1e-15)


def test_every_builtin_loads():
    for name in am.models.names():
        r = am.models.get(name)
        assert r.dof >= 3
        r.fk(r.random_q(seed=0))
    with pytest.raises(am.InputError, match="puma560"):
        am.models.get("nope")


def test_variant_names_are_the_variants():
    np.testing.assert_array_equal(
        am.models.get("puma560_corke").fk(np.full(6, 0.3)),
        am.models.puma560("rtb-matlab").fk(np.full(6, 0.3)),
    )
    np.testing.assert_array_equal(
        am.models.get("puma560_rtb").fk(np.full(6, 0.3)),
        am.models.puma560("rtb-python").fk(np.full(6, 0.3)),
    )
    np.testing.assert_array_equal(
        am.models.get("stanford_matlab").fk(np.full(6, 0.5)),
        am.models.stanford("rtb-matlab").fk(np.full(6, 0.5)),
    )
    assert {"puma560", "puma560_corke", "puma560_rtb", "stanford", "stanford_matlab"} <= set(
        am.models.names()
    )


def _limits(robot):
    joints = [robot.active_joint(i) for i in range(robot.dof)]
    return (
        robot.lower,
        robot.upper,
        robot.velocity_limits,
        np.array([j.effort for j in joints]),
    )


@pytest.mark.parametrize(
    ("dh_name", "urdf", "tip", "tol", "effort"),
    [
        # ur5(): the URDF's limits by construction, to the last digit
        ("ur5", "ur5.urdf", "tool0", 0.0, True),
        # KUKA's degrees against the URDF's radians, which sit up to 0.015° inside them
        # (2.9668 for 170° = 2.96706, 1.4834 rad/s for 85°/s = 1.48353)
        ("iiwa14", "kuka_lbr_iiwa_14_r820.urdf", "tool0", 3e-4, False),
        # Franka's 4-decimal figures in both
        ("panda", "franka_panda.urdf", "panda_link8", 0.0, True),
    ],
)
def test_dh_model_limits_equal_the_urdf(robots_dir, dh_name, urdf, tip, tol, effort):
    dh = am.models.get(dh_name)
    ur = am.Robot.from_urdf(ROBOTS / urdf, tip=tip)
    assert dh.dof == ur.dof
    for a, b, what in zip(
        _limits(dh), _limits(ur), ("lower", "upper", "velocity", "effort"), strict=True
    ):
        if what == "effort" and not effort:
            continue  # the iiwa URDF writes effort="0" (unknown); KUKA gives no torques here
        np.testing.assert_allclose(a, b, rtol=0, atol=tol, err_msg=f"{dh_name} {what}")


def test_panda_ready_is_libfranka_start_pose():
    q = am.models.panda().named_positions["ready"]
    np.testing.assert_array_equal(q, [0, -np.pi / 4, 0, -3 * np.pi / 4, 0, np.pi / 2, np.pi / 4])


_VARIANTS = {  # get() names that are a source of a multi-variant function
    "puma560_corke": ("puma560", "rtb-matlab"),
    "puma560_rtb": ("puma560", "rtb-python"),
    "stanford_matlab": ("stanford", "rtb-matlab"),
}


@pytest.mark.parametrize("name", am.models.names())
def test_every_model_name_is_a_function_giving_the_same_robot(name):
    """One name per model: get(name) and am.models.<name>() (issue 18: the docs used
    names that existed as one and not the other)."""
    fn, args = _VARIANTS.get(name, (name, ()))
    args = (args,) if isinstance(args, str) else args
    assert fn in am.models.__all__
    a, b = am.models.get(name), getattr(am.models, fn)(*args)
    assert (a.name, a.joint_names) == (b.name, b.joint_names)
    q = a.random_q(seed=0)
    np.testing.assert_array_equal(a.fk(q), b.fk(q))


@pytest.mark.parametrize(("alias", "name"), [("kuka_iiwa14", "iiwa14"), ("kuka_lwr4", "lwr4")])
def test_older_spellings_are_the_same_models(alias, name):
    assert getattr(am.models, alias) is getattr(am.models, name)
    assert am.models.get(alias).joint_names == am.models.get(name).joint_names
    assert alias not in am.models.names()
