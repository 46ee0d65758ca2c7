import numpy as np
import pytest

import armature as am
import armature.ik
from armature.ik import analyze


def test_public_names_resolve():
    assert all(hasattr(armature.ik, n) for n in armature.ik.__all__)


@pytest.mark.parametrize(
    ("name", "fragment"),
    [
        ("puma560", "spherical wrist"),
        ("puma560_corke", "spherical wrist"),
        ("abb_irb2400", "spherical wrist"),
        ("kuka_kr6", "spherical wrist"),
        ("ur5", "2 ∥ 3 ∥ 4"),
        ("ur5_urdf", "2 ∥ 3 ∥ 4"),
        ("planar3r", "planar"),
    ],
)
def test_solvers_found(name, fragment):
    a = analyze(am.models.get(name))
    assert a.solvable and fragment in a.solver
    assert a.tol_length > 0 and a.tol_angle > 0
    assert "tolerances" in str(a)


def test_puma_relations():
    a = analyze(am.models.puma560())
    rel = {(r.joints, r.relation) for r in a.relations}
    assert ((3, 4, 5), "intersect") in rel
    assert ((1, 2), "parallel") in rel
    wrist = next(r for r in a.relations if r.joints == (3, 4, 5))
    assert wrist.deviation < 1e-9 and wrist.point.shape == (3,)


def test_ur_relations():
    a = analyze(am.models.ur5())
    assert ((1, 2, 3), "parallel") in {(r.joints, r.relation) for r in a.relations}


def test_seven_dof_locks_a_joint():
    a = analyze(am.models.panda())
    assert a.solvable and "locked" in a.solver
    a = analyze(am.models.panda(), locked=6)
    assert a.solvable and "panda_joint7" in a.solver
    with pytest.raises(am.InputError):
        analyze(am.models.panda(), locked=9)


def test_prismatic_not_closed_form():
    a = analyze(am.models.stanford())
    assert not a.solvable and "revolute" in a.reason


def test_analysis_does_not_need_dh():
    # the same robot from URDF and DH gives the same verdict
    assert analyze(am.models.get("puma560_urdf")).solvable
    assert np.isfinite(analyze(am.models.get("kuka_kr6")).relations[0].deviation)
