"""TOPP-RA (Pham & Pham, 2018) over a grid, under joint velocity and acceleration limits.

The path ``q(s)`` is given by its derivatives at the grid points ``s_0 < … < s_N``; the
unknowns are ``x_i = ṡ(s_i)²`` and ``u_i = s̈`` on ``[s_i, s_{i+1}]``, with ``x_{i+1} = x_i +
2 Δ_i u_i``. Stage i's constraints are toppra's with its default discretisation
(*interpolation*) of the acceleration limit — ``|q'(s) u + q''(s) x| ≤ a`` at ``s_i`` and,
with ``x + 2 Δ_i u`` for x, at ``s_{i+1}`` — and the velocity limit as a bound on x at
``s_i`` (``x ≤ min_j (v_j / |q'_j(s_i)|)²``).

Each stage's set is a polygon in ``(u, x)``. Its extent in x is found exactly by
eliminating u (Fourier–Motzkin: every lower bound on u against every upper bound gives a
bound on x; no iterative LP solver, no tolerance), which is the controllable-set step
(backward, from ``K_N = {0}``). The forward pass takes the largest u at each stage that
keeps the next state controllable. toppra solves the same linear programs with Seidel's
algorithm and shaves ``x_{i+1}`` by 0.01 % at every step against rounding; here nothing is
shaved (the caller checks the composed motion at every instant and slows it where needed).
"""

from __future__ import annotations

import math

import numpy as np
from numba import float64, int64

from armature.trajectory._kernels import _F1, _F2, _W1, _kernel

__all__ = ["topp_ra"]

# constraint rows of one stage: alpha u + beta x <= gamma
_ROWS_PER_JOINT = 4  # acceleration at s_i (two sides) and at s_{i+1} (two sides)


@_kernel(int64(_F2, _F2, float64, _F1, int64, float64, float64, _W1, _W1, _W1))
def _stage(dp, ddp, d, acc, i, nlo, nhi, al, be, ga):  # pragma: no cover - compiled
    """Stage i's rows ``al u + be x <= ga``: acceleration at s_i and s_{i+1}, next state."""
    dof = dp.shape[1]
    r = 0
    for j in range(dof):
        a0 = dp[i, j]
        b0 = ddp[i, j]
        # at s_{i+1}: q'' = q' u + q'' (x + 2 d u)
        a1 = dp[i + 1, j] + 2.0 * d * ddp[i + 1, j]
        b1 = ddp[i + 1, j]
        A = acc[j]
        al[r] = a0
        be[r] = b0
        ga[r] = A
        al[r + 1] = -a0
        be[r + 1] = -b0
        ga[r + 1] = A
        al[r + 2] = a1
        be[r + 2] = b1
        ga[r + 2] = A
        al[r + 3] = -a1
        be[r + 3] = -b1
        ga[r + 3] = A
        r += 4
    # nlo <= x + 2 d u <= nhi
    al[r] = 2.0 * d
    be[r] = 1.0
    ga[r] = nhi
    al[r + 1] = -2.0 * d
    be[r + 1] = -1.0
    ga[r + 1] = -nlo
    return r + 2


@_kernel(int64(_F2, _F2, _F1, _F1, _F1, _W1), calls=(_stage,))
def topp_ra(dp, ddp, ds, vel, acc, x):  # pragma: no cover - compiled
    """Squared path velocities of the time-optimal parameterisation from rest to rest.

    Args:
        dp: ``q'(s_i)``, shape (N + 1, dof).
        ddp: ``q''(s_i)``, shape (N + 1, dof).
        ds: Grid steps ``s_{i+1} - s_i > 0``, shape (N,).
        vel: Velocity limits (finite, > 0), shape (dof,).
        acc: Acceleration limits (finite, > 0), shape (dof,).
        x: Output ``ṡ(s_i)²``, shape (N + 1,).

    Returns:
        0 on success; -1 bad shapes; ``-(2 + i)`` when stage i's controllable set is empty
        (the path is not feasible under the limits from rest to rest); ``-(2 + N + 1 + i)``
        when the forward pass finds no admissible step at stage i.
    """
    n1, dof = dp.shape
    N = n1 - 1
    if ddp.shape[0] != n1 or ddp.shape[1] != dof or ds.shape[0] != N or x.shape[0] != n1:
        return -1
    if vel.shape[0] != dof or acc.shape[0] != dof or N < 1:
        return -1
    # the velocity bound on x at every grid point
    xb = np.empty(n1)
    for i in range(n1):
        b = math.inf
        for j in range(dof):
            d = abs(dp[i, j])
            if d > 0.0:
                r = vel[j] / d
                b = min(b, r * r)
        xb[i] = b
    m = _ROWS_PER_JOINT * dof + 2
    al = np.empty(m)
    be = np.empty(m)
    ga = np.empty(m)
    klo = np.empty(n1)
    khi = np.empty(n1)
    klo[N] = 0.0
    khi[N] = 0.0
    for i in range(N - 1, -1, -1):
        _stage(dp, ddp, ds[i], acc, i, klo[i + 1], khi[i + 1], al, be, ga)
        # x's extent: the rows without u, then each lower bound on u against each upper
        lo = 0.0
        hi = xb[i]
        for k in range(m):
            if al[k] == 0.0:
                if be[k] > 0.0:
                    hi = min(hi, ga[k] / be[k])
                elif be[k] < 0.0:
                    lo = max(lo, ga[k] / be[k])
                elif ga[k] < 0.0:
                    hi = -1.0  # 0 <= gamma < 0: infeasible
        for k in range(m):
            if al[k] >= 0.0:
                continue  # k: a lower bound on u
            for h in range(m):
                if al[h] <= 0.0:
                    continue  # h: an upper bound on u
                c = be[k] * al[h] - al[k] * be[h]
                g = ga[k] * al[h] - al[k] * ga[h]
                if c > 0.0:
                    hi = min(hi, g / c)
                elif c < 0.0:
                    lo = max(lo, g / c)
                elif g < 0.0:
                    hi = -1.0
        if not (hi >= lo):  # nan included
            return -(2 + i)
        klo[i] = lo
        khi[i] = hi
    # forward: from rest, the largest u that keeps the next state controllable
    x[0] = 0.0
    if not (klo[0] <= 0.0):
        return -2
    for i in range(N):
        _stage(dp, ddp, ds[i], acc, i, klo[i + 1], khi[i + 1], al, be, ga)
        xi = x[i]
        ulo = -math.inf
        uhi = math.inf
        for k in range(m):
            a = al[k]
            r = ga[k] - be[k] * xi
            if a > 0.0:
                uhi = min(uhi, r / a)
            elif a < 0.0:
                ulo = max(ulo, r / a)
        if not (uhi >= ulo):
            # x_i is controllable, so the interval is empty by rounding only: its width
            # relative to the bounds' size says which (a real gap fails)
            if not (ulo - uhi <= 1e-9 * max(abs(ulo), abs(uhi), 1.0)):
                return -(2 + N + 1 + i)
            uhi = ulo
        if not (uhi < math.inf):
            return -(2 + N + 1 + i)
        xn = xi + 2.0 * ds[i] * uhi
        x[i + 1] = min(khi[i + 1], max(klo[i + 1], xn))
    return 0
