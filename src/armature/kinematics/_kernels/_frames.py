"""Frame algebra on scalars: a 3x4 pose as twelve locals, composed with joint motions.

Every helper takes and returns scalars (a pose is the 12-tuple ``r00, r01, r02, px, r10, …,
pz``, row-major): an array argument costs an atomic reference-count increment and decrement
at every call, even inlined, which is more than the arithmetic. All are inlined into the
kernels (by LLVM, see :data:`._sig.INLINE`; ``store``, which takes an array, by numba), so
the kernels compile to straight-line code on registers.
"""

from numba import njit

from armature.kinematics._kernels._sig import helper
from armature.kinematics._layout import JointCode

__all__ = [
    "PRISMATIC",
    "PRISMATIC_X",
    "PRISMATIC_Y",
    "PRISMATIC_Z",
    "REVOLUTE",
    "REVOLUTE_X",
    "REVOLUTE_Y",
    "REVOLUTE_Z",
    "apply_joint",
    "is_revolute",
    "mul_fixed",
    "rodrigues",
    "store",
    "world_axis",
]

# The packed chain stores codes as float64; float constants compare without a conversion
# (numba freezes module globals into the machine code).
REVOLUTE = float(JointCode.REVOLUTE)
PRISMATIC = float(JointCode.PRISMATIC)
REVOLUTE_X = float(JointCode.REVOLUTE_X)
REVOLUTE_Y = float(JointCode.REVOLUTE_Y)
REVOLUTE_Z = float(JointCode.REVOLUTE_Z)
PRISMATIC_X = float(JointCode.PRISMATIC_X)
PRISMATIC_Y = float(JointCode.PRISMATIC_Y)
PRISMATIC_Z = float(JointCode.PRISMATIC_Z)


@helper
def is_revolute(code):
    """Whether a chain code rotates."""
    return code == REVOLUTE or code == REVOLUTE_X or code == REVOLUTE_Y or code == REVOLUTE_Z


@helper
def rodrigues(ux, uy, uz, c, s):
    """Rotation by angle θ about the unit axis u (c = cos θ, s = sin θ), row-major 9-tuple.

    ``R = c·I + s·[u]× + (1 − c)·u uᵀ`` (Rodrigues' formula), the one copy every kernel uses.
    """
    t = 1.0 - c
    return (
        t * ux * ux + c, t * ux * uy - s * uz, t * ux * uz + s * uy,
        t * ux * uy + s * uz, t * uy * uy + c, t * uy * uz - s * ux,
        t * ux * uz - s * uy, t * uy * uz + s * ux, t * uz * uz + c,
    )  # fmt: skip


@helper
def mul_fixed(
    ident, a00, a01, a02, a03, a10, a11, a12, a13, a20, a21, a22, a23,
    r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz,
):  # fmt: skip
    """(R, p) @ A for a 3x4 transform A, with the identity-rotation shortcut (ident == 1)."""
    npx = r00 * a03 + r01 * a13 + r02 * a23 + px
    npy = r10 * a03 + r11 * a13 + r12 * a23 + py
    npz = r20 * a03 + r21 * a13 + r22 * a23 + pz
    if ident == 1.0:
        return r00, r01, r02, npx, r10, r11, r12, npy, r20, r21, r22, npz
    return (
        r00 * a00 + r01 * a10 + r02 * a20,
        r00 * a01 + r01 * a11 + r02 * a21,
        r00 * a02 + r01 * a12 + r02 * a22,
        npx,
        r10 * a00 + r11 * a10 + r12 * a20,
        r10 * a01 + r11 * a11 + r12 * a21,
        r10 * a02 + r11 * a12 + r12 * a22,
        npy,
        r20 * a00 + r21 * a10 + r22 * a20,
        r20 * a01 + r21 * a11 + r22 * a21,
        r20 * a02 + r21 * a12 + r22 * a22,
        npz,
    )


@helper
def apply_joint(
    code, ux, uy, uz, v, c, s, r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz
):  # fmt: skip
    """(R, p) @ the joint motion (code, axis u) with value v (cos c, sin s precomputed)."""
    if code == REVOLUTE_Z:  # only columns 0 and 1 change
        return (
            r00 * c + r01 * s, r01 * c - r00 * s, r02, px,
            r10 * c + r11 * s, r11 * c - r10 * s, r12, py,
            r20 * c + r21 * s, r21 * c - r20 * s, r22, pz,
        )  # fmt: skip
    if code == REVOLUTE_X:
        return (
            r00, r01 * c + r02 * s, r02 * c - r01 * s, px,
            r10, r11 * c + r12 * s, r12 * c - r11 * s, py,
            r20, r21 * c + r22 * s, r22 * c - r21 * s, pz,
        )  # fmt: skip
    if code == REVOLUTE_Y:
        return (
            r00 * c - r02 * s, r01, r00 * s + r02 * c, px,
            r10 * c - r12 * s, r11, r10 * s + r12 * c, py,
            r20 * c - r22 * s, r21, r20 * s + r22 * c, pz,
        )  # fmt: skip
    if code == REVOLUTE:
        c00, c01, c02, c10, c11, c12, c20, c21, c22 = rodrigues(ux, uy, uz, c, s)
        return (
            r00 * c00 + r01 * c10 + r02 * c20,
            r00 * c01 + r01 * c11 + r02 * c21,
            r00 * c02 + r01 * c12 + r02 * c22,
            px,
            r10 * c00 + r11 * c10 + r12 * c20,
            r10 * c01 + r11 * c11 + r12 * c21,
            r10 * c02 + r11 * c12 + r12 * c22,
            py,
            r20 * c00 + r21 * c10 + r22 * c20,
            r20 * c01 + r21 * c11 + r22 * c21,
            r20 * c02 + r21 * c12 + r22 * c22,
            pz,
        )
    # prismatic: translate along the axis expressed in the current frame
    if code == PRISMATIC_Z:
        return r00, r01, r02, px + v * r02, r10, r11, r12, py + v * r12, r20, r21, r22, pz + v * r22
    if code == PRISMATIC_X:
        return r00, r01, r02, px + v * r00, r10, r11, r12, py + v * r10, r20, r21, r22, pz + v * r20
    if code == PRISMATIC_Y:
        return r00, r01, r02, px + v * r01, r10, r11, r12, py + v * r11, r20, r21, r22, pz + v * r21
    return (
        r00, r01, r02, px + v * (r00 * ux + r01 * uy + r02 * uz),
        r10, r11, r12, py + v * (r10 * ux + r11 * uy + r12 * uz),
        r20, r21, r22, pz + v * (r20 * ux + r21 * uy + r22 * uz),
    )  # fmt: skip


@helper
def world_axis(code, ux, uy, uz, r00, r01, r02, r10, r11, r12, r20, r21, r22):
    """The joint axis u in world axes: R @ u."""
    if code == REVOLUTE_Z or code == PRISMATIC_Z:
        return r02, r12, r22
    if code == REVOLUTE_X or code == PRISMATIC_X:
        return r00, r10, r20
    if code == REVOLUTE_Y or code == PRISMATIC_Y:
        return r01, r11, r21
    return (
        r00 * ux + r01 * uy + r02 * uz,
        r10 * ux + r11 * uy + r12 * uz,
        r20 * ux + r21 * uy + r22 * uz,
    )


@njit(inline="always")
def store(out, r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz):  # noqa: PLR0913
    """Write the pose into out (4, 4), bottom row included."""
    out[0, 0] = r00
    out[0, 1] = r01
    out[0, 2] = r02
    out[0, 3] = px
    out[1, 0] = r10
    out[1, 1] = r11
    out[1, 2] = r12
    out[1, 3] = py
    out[2, 0] = r20
    out[2, 1] = r21
    out[2, 2] = r22
    out[2, 3] = pz
    out[3, 0] = 0.0
    out[3, 1] = 0.0
    out[3, 2] = 0.0
    out[3, 3] = 1.0
