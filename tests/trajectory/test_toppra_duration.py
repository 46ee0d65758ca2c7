"""plan_path against toppra itself: the same parameterisation, slowed only by its own excess.

toppra enforces the limits at its grid points; between them its trajectory exceeds them.
plan_path solves the same stage problems (armature's compiled TOPP-RA, exact per stage),
composes the parameterisation exactly and then slows it uniformly by the smallest factor
that meets every limit at every instant, so its duration is toppra's times that factor,
which is toppra's own worst excess (velocity here) — up to toppra's guard against
rounding, which shaves every ``x = ṡ²`` it steps to by 0.01 % (``0.9999 x``): toppra's
path velocities are at most 0.01 % below the exact ones, so its durations at most about
0.01 % longer, never shorter.
"""

from __future__ import annotations

import numpy as np
import pytest
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint

import armature as am
from armature.trajectory import check_trajectory, plan_path

PANDA = am.models.panda()


def _toppra(way, v, a):
    chord = np.linalg.norm(np.diff(way, axis=0), axis=1)
    ss = np.concatenate([[0.0], np.cumsum(chord)]) / chord.sum()
    ss[-1] = 1.0
    n = max(300, 15 * len(way))
    gp = np.unique(np.concatenate([np.linspace(0.0, 1.0, n), ss]))
    gp = gp[np.concatenate([[True], np.diff(gp) > 1e-12])]
    gp[-1] = 1.0
    path = ta.SplineInterpolator(ss, way, bc_type="clamped")
    inst = algo.TOPPRA(
        [constraint.JointVelocityConstraint(np.column_stack([-v, v])),
         constraint.JointAccelerationConstraint(np.column_stack([-a, a]))],
        path, gridpoints=gp, parametrizer="ParametrizeConstAccel",
    )  # fmt: skip
    return inst.compute_trajectory(0, 0)


@pytest.mark.parametrize("seed", [3, 7])
def test_duration_is_toppras_times_its_own_excess(seed):
    way = np.random.default_rng(seed).uniform(PANDA.lower + 0.3, PANDA.upper - 0.3, (8, 7))
    v, a = PANDA.velocity_limits, PANDA.acceleration_limits
    ref = _toppra(way, v, a)
    ours = plan_path(PANDA, way)
    check_trajectory(ours, ours.limits, check_jerk=False)
    # toppra's worst excess between grid points, on a grid dense enough that the peak's
    # sampling error (quadratic in the step) is far below the tolerance below
    t = np.linspace(0.0, ref.duration, 400_001)
    excess = max(
        float((np.abs(ref(t, 1)) / v).max()),
        float(np.sqrt((np.abs(ref(t, 2)) / a).max())),
        1.0,
    )
    want = ref.duration * excess
    assert want * (1 - 1e-4) <= ours.duration <= want * (1 + 1e-9)


def _grid(way):
    chord = np.linalg.norm(np.diff(way, axis=0), axis=1)
    ss = np.concatenate([[0.0], np.cumsum(chord)]) / chord.sum()
    ss[-1] = 1.0
    gp = np.unique(np.concatenate([np.linspace(0.0, 1.0, max(300, 15 * len(way))), ss]))
    gp = gp[np.concatenate([[True], np.diff(gp) > 1e-12])]
    gp[-1] = 1.0
    return ss, gp


def _kernel_sd(way, v, a):
    from scipy.interpolate import CubicSpline

    from armature.trajectory._topp_kernel import topp_ra

    ss, gp = _grid(way)
    cs = CubicSpline(ss, way, bc_type="clamped")
    dp, ddp, ds = cs(gp, 1), cs(gp, 2), np.diff(gp)
    x = np.empty(len(gp))
    assert topp_ra(dp, ddp, ds, v, a, x) == 0
    return ss, gp, dp, ddp, ds, x


@pytest.mark.parametrize("seed", [1, 5, 9])
def test_kernel_is_toppras_parameterisation(seed):
    """The compiled kernel's ṡ at the grid points against toppra's, and its constraints.

    toppra's Seidel solver works to absolute tolerances: its ṡ moves by ~2e-6 relative at
    the Panda's limits (and 25× that at a fifth of the speed, where the kernel's answer
    scales exactly: the next test); 1e-5 here. At every grid point the kernel's answer is
    within toppra's stage constraints (velocity; acceleration at both ends of each step),
    and it starts and ends at rest. A kernel that dropped a constraint would run above
    toppra's, one that lost time optimality below.
    """
    way = np.random.default_rng(seed).uniform(PANDA.lower + 0.3, PANDA.upper - 0.3, (12, 7))
    v, a = PANDA.velocity_limits, PANDA.acceleration_limits
    ss, gp, dp, ddp, ds, x = _kernel_sd(way, v, a)
    path = ta.SplineInterpolator(ss, way, bc_type="clamped")
    inst = algo.TOPPRA(
        [constraint.JointVelocityConstraint(np.column_stack([-v, v])),
         constraint.JointAccelerationConstraint(np.column_stack([-a, a]))],
        path, gridpoints=gp, parametrizer="ParametrizeConstAccel",
    )  # fmt: skip
    _, sd_ref, _ = inst.compute_parameterization(0.0, 0.0)
    sd = np.sqrt(x)
    assert sd[0] == 0.0 and sd[-1] == 0.0
    np.testing.assert_allclose(sd[1:-1], sd_ref[1:-1], rtol=1e-5, atol=0)
    u = np.diff(x) / (2.0 * ds)
    assert np.all(np.abs(dp) * sd[:, None] <= v * (1 + 1e-9))
    # rounding of q' u + q'' x, relative to its terms' size
    rel = 1e-9 * (1 + np.abs(ddp).max() * x.max() / a.min())
    assert np.all(np.abs(dp[:-1] * u[:, None] + ddp[:-1] * x[:-1, None]) <= a * (1 + rel))
    assert np.all(np.abs(dp[1:] * u[:, None] + ddp[1:] * x[1:, None]) <= a * (1 + rel))


@pytest.mark.parametrize("scale", [0.2, 3.0])
def test_kernel_scales_exactly_with_the_limits(scale):
    """Limits v·k, a·k² are the same motion k times faster: ṡ·k at every grid point."""
    way = np.random.default_rng(4).uniform(PANDA.lower + 0.3, PANDA.upper - 0.3, (10, 7))
    v, a = PANDA.velocity_limits, PANDA.acceleration_limits
    x1 = _kernel_sd(way, v, a)[-1]
    xk = _kernel_sd(way, v * scale, a * scale**2)[-1]
    np.testing.assert_allclose(np.sqrt(xk), scale * np.sqrt(x1), rtol=1e-12, atol=0)


def test_kernel_reports_an_infeasible_path_and_bad_shapes():
    from armature.trajectory._topp_kernel import topp_ra

    n = 11
    dp = np.ones((n, 2))
    ddp = np.zeros((n, 2))
    ds = np.full(n - 1, 0.1)
    x = np.empty(n)
    assert topp_ra(dp, ddp, ds, np.ones(2), np.ones(2), x) == 0
    assert topp_ra(dp, ddp, ds[:-1], np.ones(2), np.ones(2), x) == -1
    # a curvature no acceleration limit can follow at any speed but rest: ṡ stays 0, and
    # a path whose second derivative needs more than the limit at rest is infeasible
    ddp_bad = np.zeros((n, 2))
    ddp_bad[:, 0] = 1.0
    dp_flat = np.zeros((n, 2))
    dp_flat[:, 1] = 1.0
    x[:] = np.nan
    rc = topp_ra(dp_flat, ddp_bad, ds, np.ones(2), np.full(2, 1e-3), x)
    assert rc == 0 and np.all(x >= 0.0) and x.max() <= 1e-3 + 1e-15
