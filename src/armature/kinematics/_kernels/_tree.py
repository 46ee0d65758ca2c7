"""Tree FK: the world pose of every segment of a whole description (``fk_all``)."""

import numpy as np
from numba import float64, void

from armature.kinematics._kernels._frames import rodrigues
from armature.kinematics._kernels._sig import F1_T, F2_T, F3_T, I1_T, Q_T, lazy
from armature.kinematics._layout import JointCode

__all__ = ["tree_fk"]

_FIXED = int(JointCode.FIXED)
_REVOLUTE = int(JointCode.REVOLUTE)


@lazy(void(I1_T, F3_T, I1_T, F2_T, I1_T, F1_T, F1_T, Q_T, float64[:, :, ::1]))
def tree_fk(parent, T_fixed, code, axis, qidx, mult, offset, q, out):
    """World pose of every segment of a tree (topological order) into out (n, 4, 4).

    Segment i: ``T_world_i = T_world_parent @ T_fixed[i] @ motion(code[i], axis[i], v)`` with
    ``v = mult[i] * q[qidx[i]] + offset[i]`` (``qidx[i] < 0``: the joint is held at ``offset``).
    ``code`` is a tree code (:class:`JointCode` FIXED, REVOLUTE or PRISMATIC).
    ``parent[i] < 0`` means the root frame (identity).
    """
    for i in range(parent.shape[0]):
        p = parent[i]
        if p < 0:
            for a in range(4):
                for b in range(4):
                    out[i, a, b] = T_fixed[i, a, b]
        else:
            for a in range(3):
                for b in range(4):
                    acc = 0.0
                    for c in range(4):
                        acc += out[p, a, c] * T_fixed[i, c, b]
                    out[i, a, b] = acc
            out[i, 3, 0] = 0.0
            out[i, 3, 1] = 0.0
            out[i, 3, 2] = 0.0
            out[i, 3, 3] = 1.0
        cd = code[i]
        if cd == _FIXED:
            continue
        v = offset[i]
        if qidx[i] >= 0:
            v += mult[i] * q[qidx[i]]
        ux = axis[i, 0]
        uy = axis[i, 1]
        uz = axis[i, 2]
        if cd == _REVOLUTE:
            # libm here, not sincos: fk_all's results stay those it has always given
            m00, m01, m02, m10, m11, m12, m20, m21, m22 = rodrigues(
                ux, uy, uz, np.cos(v), np.sin(v)
            )
            for a in range(3):
                x0 = out[i, a, 0]
                x1 = out[i, a, 1]
                x2 = out[i, a, 2]
                out[i, a, 0] = x0 * m00 + x1 * m10 + x2 * m20
                out[i, a, 1] = x0 * m01 + x1 * m11 + x2 * m21
                out[i, a, 2] = x0 * m02 + x1 * m12 + x2 * m22
        else:
            for a in range(3):
                out[i, a, 3] += v * (out[i, a, 0] * ux + out[i, a, 1] * uy + out[i, a, 2] * uz)
