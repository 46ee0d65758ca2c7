"""Where the numeric solver's random restarts start: one period of each wide joint."""

import numpy as np
import pytest

import armature as am
from armature.ik import _kernels as K
from armature.ik._numeric import _periods, numeric_bounds
from armature.kinematics import fk


def test_periods_of_revolute_and_prismatic_joints(models):
    ur5 = models("ur5")
    assert np.array_equal(_periods(ur5), np.full(6, 2 * np.pi))
    st = models("stanford")
    prismatic = [i for i, t in enumerate(st.joint_types) if t == "prismatic"]
    assert prismatic and (_periods(st)[prismatic] == 0).all()
    revolute = [i for i, t in enumerate(st.joint_types) if t != "prismatic"]
    assert np.allclose(_periods(st)[revolute], 2 * np.pi)
    b = numeric_bounds(ur5).packed
    assert b.shape == (K.BOUND_ROWS, 6) and not b.flags.writeable
    assert np.array_equal(b[K.BOUND_PERIOD], _periods(ur5))


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_restarts_start_in_one_period_inside_the_limits(models, name):
    """Every start after the first (max_iter=1: the answer is one step from it) lies inside
    the limits, and for a joint wider than a period within the period centred in it."""
    robot = models(name)
    T = fk(robot, robot.random_q(seed=5))
    T[:3, 3] += 5.0  # out of reach: every start is tried
    lo, hi = robot.lower, robot.upper
    mid = 0.5 * (lo + hi)
    per = _periods(robot)
    wide = (hi - lo) > per
    drawn = 0
    for seed in range(20):
        r = am.ik.ik(robot, T, solver="numeric", max_iter=1, max_restarts=1, seed=seed,
                     max_step=1e-9)  # fmt: skip
        # the best of the two one-step attempts; with a step of 1e-9 rad it is a start
        assert ((r.q > lo) & (r.q < hi)).all()
        if r.attempts == 2 and not np.allclose(r.q, np.clip(mid, lo, hi), atol=1e-6):
            drawn += 1
            assert (np.abs(r.q - mid)[wide] <= 0.5 * per[wide] + 1e-6).all()
    assert drawn >= 3  # the random start was the better one often enough to be checked
