"""Sine and cosine together: one range reduction, no libm call, vectorisable.

fdlibm's Cody-Waite split of π/2 (33 + 33 + 53 bits) and its kernel polynomials: one range
reduction gives both sine and cosine, with no libm call and no branch that stops the
compiler from vectorising a batch loop. Accurate to ~1 ulp for |x| < 2^19·π/2, plus an
absolute |x|·5.4e-32 from the 99 bits of π/2 (visible only next to a zero of sin or cos).
"""

import numpy as np

from armature.kinematics._kernels._sig import helper

__all__ = ["SINCOS_MAX", "sincos", "sincos_in_range"]

_INVPIO2 = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
SINCOS_MAX = 8.0e5  # |x| from which the three-part reduction loses bits: libm takes over

_ROUND = 6755399441055744.0  # 1.5·2^52: adding and subtracting it rounds to nearest


@helper
def _reduced(x):
    """(n, cos r, sin r) with x = n·π/2 + r, |r| <= π/4: the polynomial part, shared."""
    n = (x * _INVPIO2 + _ROUND) - _ROUND
    r = ((x - n * _PIO2_1) - n * _PIO2_2) - n * _PIO2_3
    z = r * r
    z2 = z * z
    # Estrin's scheme: shorter dependency chains than Horner, the same coefficients
    sp = (_S1 + z * _S2) + z2 * (_S3 + z * _S4) + z2 * z2 * (_S5 + z * _S6)
    cp = (_C1 + z * _C2) + z2 * (_C3 + z * _C4) + z2 * z2 * (_C5 + z * _C6)
    sr = r + r * z * sp
    hz = 0.5 * z
    w = 1.0 - hz
    cr = w + (((1.0 - w) - hz) + z2 * cp)
    return n, cr, sr


@helper
def sincos_in_range(x):
    """(cos x, sin x) for |x| < SINCOS_MAX: branch-free, so batch loops vectorise."""
    n, cr, sr = _reduced(x)
    quad = np.int64(n) & 3
    odd = (quad & 1) == 1
    c = sr if odd else cr
    s = cr if odd else sr
    return (-c if (quad == 1 or quad == 2) else c), (-s if quad >= 2 else s)


@helper
def sincos(x):
    """(cos x, sin x) for any x: libm when huge or non-finite.

    The quadrant is fixed with branches rather than :func:`sincos_in_range`'s selects: in
    scalar code (the chain kernels) that measured about 1% faster; the bits are the same.
    """
    if not (abs(x) < SINCOS_MAX):
        return np.cos(x), np.sin(x)
    n, cr, sr = _reduced(x)
    quad = int(n) & 3
    c = sr if quad & 1 else cr
    s = cr if quad & 1 else sr
    if quad == 1 or quad == 2:
        c = -c
    if quad >= 2:
        s = -s
    return c, s
