"""The control loop's per-cycle IK (``armature.ik._into.ik_into``) against ``robot.ik``."""

from __future__ import annotations

import numpy as np
import pytest

import armature as am
from armature.ik._into import ik_buffer, ik_into


@pytest.mark.parametrize("name", ["puma560", "ur5", "panda"])
def test_ik_into_answers_exactly_where_ik_succeeds_with_the_same_q(name):
    robot = am.models.get(name)
    rng = np.random.default_rng(42)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    buf = ik_buffer(robot)
    answered = 0
    for _ in range(300):
        q = rng.uniform(lo, hi)
        q0 = np.clip(q + rng.normal(scale=0.3, size=robot.dof), lo, hi)
        T = robot.fk(q)
        if rng.random() < 0.2:  # out of reach, or just off a pose the arm reaches
            T[:3, 3] *= rng.choice([1.0 + 1e-7, 3.0])
        r = robot.ik(T, q0=q0)
        got = ik_into(robot, T, q0, buf)
        if got:
            answered += 1
            assert r.success and r.solver == "closed-form", (q, q0)
            assert np.array_equal(buf[: robot.dof], r.q), (q, q0)
        else:
            # not answered: ik did not succeed by the closed form (the caller asks ik)
            assert not (r.success and r.solver == "closed-form"), (q, q0)
    if robot.dof == 6:
        assert answered > 100
    else:
        assert answered == 0  # no closed form: always ik's


def test_ik_into_declines_what_ik_validates():
    robot = am.models.puma560()
    buf = ik_buffer(robot)
    q = np.zeros(6)
    T = robot.fk(q)
    assert not ik_into(robot, T.astype(np.float32), q, buf)
    assert not ik_into(robot, T, np.zeros(5), buf)
    assert not ik_into(robot, T.tolist(), q, buf)  # type: ignore[arg-type]
    with pytest.raises(am.InputError):  # not a pose: ik raises, ik_into leaves it to ik
        bad = T.copy()
        bad[:3, :3] *= 2.0
        assert not ik_into(robot, bad, q, buf)
        robot.ik(bad, q0=q)
