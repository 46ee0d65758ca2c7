"""Stress corpus of random jerk-limited motions (ruckig test_target.cpp style).

``ARMATURE_STRESS_N`` sets the number of cases, split evenly over 1, 3 and 7 DOF and over
``CHUNKS`` tests per DOF so that pytest-xdist spreads them (default 10000 in CI, ~10 s of
CPU; e.g. 100000 on demand). Seeded (42, dof, chunk); a failing case is printed with its
full input.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from armature.trajectory import min_time_jerk, plan_joint

N = int(os.environ.get("ARMATURE_STRESS_N", "10000"))
CHUNKS = 4
HZ = 1000.0


def _case(rng: np.random.Generator, dof: int):
    q0 = rng.uniform(-2.4, 2.4, dof)
    q1 = rng.uniform(-2.4, 2.4, dof)
    # some joints do not move, some move very little
    q1 = np.where(rng.random(dof) < 0.1, q0, q1)
    q1 = np.where(rng.random(dof) < 0.05, q0 + rng.normal(0, 1e-4, dof), q1)
    q1 = np.clip(q1, -2.5, 2.5)
    v = rng.uniform(0.2, 4.0, dof)
    a = rng.uniform(0.5, 20.0, dof)
    j = 10 ** rng.uniform(0.5, 3.5, dof)
    return q0, q1, v, a, j


@pytest.mark.parametrize("chunk", range(CHUNKS))
@pytest.mark.parametrize("dof", [1, 3, 7])
def test_random_jerk_limited(dof: int, chunk: int, make_chain) -> None:
    rng = np.random.default_rng([42, dof, chunk])
    robot = make_chain(dof)
    per_dof = max(N // 3, 1)
    n = per_dof // CHUNKS + (1 if chunk < per_dof % CHUNKS else 0)
    for case in range(n):
        q0, q1, v, a, j = _case(rng, dof)
        info = (
            f"dof {dof} chunk {chunk} case {case}: q0={q0.tolist()} q1={q1.tolist()}"
            f" v={v.tolist()} a={a.tolist()} j={j.tolist()}"
        )
        tr = plan_joint(robot, q0, q1, "jerk", v_max=v, a_max=a, j_max=j)
        t, q, qd, qdd = tr.at_rate(HZ)
        jk = tr.jerk(0.5 * (tr.breaks[1:] + tr.breaks[:-1]))
        assert np.all(np.isfinite(q)), info
        rel = 1e-9
        assert np.all(np.abs(qd) <= v * (1 + rel) + 1e-12), info
        assert np.all(np.abs(qdd) <= a * (1 + rel) + 1e-12), info
        assert np.all(np.abs(jk) <= j * (1 + rel) + 1e-12), info
        assert np.abs(q[-1] - q1).max() <= 1e-8, info
        assert np.abs(qd[-1]).max() <= 1e-8 and np.abs(qdd[-1]).max() <= 1e-8, info
        assert np.abs(q[0] - q0).max() <= 1e-12, info
        # every joint finishes within one control period of the others
        moving = np.abs(q - q1) > 1e-10
        last = np.array([t[np.flatnonzero(moving[:, i])[-1]] if moving[:, i].any() else 0.0
                         for i in range(dof)])  # fmt: skip
        active = np.abs(q1 - q0) > 1e-6
        if active.sum() > 1:
            assert np.ptp(last[active]) <= 1.0 / HZ + 1e-12, info
        # rest to rest: the duration is the closed-form optimum of the slowest joint
        T_opt = float(min_time_jerk(q1 - q0, v, a, j).max())
        assert abs(tr.duration - T_opt) <= 1e-4, info
