"""One configuration per call: the packed scene behind a handle, q checked in the kernel.

A call that passes the packed scene (a tuple of ~40 arrays, see :mod:`._scene`) pays numba
for unboxing every array: ~3.5 µs a call on the Panda's scene, most of a single check.
:func:`handle` boxes the tuple once into a numba structref (one object, unboxed by a
pointer), with the work arrays a check needs, so :func:`check_one` and :func:`distance_one`
pose the robot and check it in one call that unboxes three small arguments. They also
validate q (its length, finiteness) themselves, so the Python layer can hand a float64
array straight through and raise its named error only when the kernel says ``BAD_Q``.

A handle shares the pack's work arrays (poses, covers) and owns its own scratch: like the
pack, one check at a time (``Scene`` holds its lock; a controller's checker is its loop's).
"""

import math

import numpy as np
from numba import njit, types
from numba.core.extending import overload
from numba.experimental import structref

from armature.collision._kernels._mesh import mesh_work
from armature.collision._kernels._scene import (
    _LATER,
    _OPTS,
    FREE,
    _convex_all,
    _triangle_stage,
    min_distance,
    pose_robot,
)

__all__ = [
    "BAD_Q",
    "NEEDS_TRIANGLES",
    "NO_HIT",
    "check_convex",
    "check_one",
    "distance_one",
    "handle",
    "pose_one",
]

NO_HIT = -1  # check_one: nothing within the margin
BAD_Q = -2  # q has the wrong length or a non-finite entry (the caller names the error)
NEEDS_TRIANGLES = -3  # check_convex: a pair is left to non-convex meshes' triangles


@structref.register
class _HandleType(types.StructRef):
    def preprocess_fields(self, fields):  # noqa: D102 - numba's hook
        return tuple((n, types.unliteral(t)) for n, t in fields)


class Handle(structref.StructRefProxy):
    """A packed scene boxed once, with its scratch (see the module docstring)."""


structref.define_boxing(_HandleType, Handle)


def _new(S):  # pragma: no cover - typed by the overload below
    """A :class:`Handle` for the packed scene ``S``, from compiled code only.

    numba's ``@overload`` pattern: this Python body never runs in a kernel (the overload
    below types and lowers the call); called from Python it says so.
    """
    raise NotImplementedError("_single._new is callable from numba-compiled code only")


@overload(_new)
def _new_impl(S):
    # the handle's type follows the tuple's (one per kind of pack, as the other kernels)
    ty = _HandleType(
        [
            ("S", S),
            ("W", types.float64[:, ::1]),
            ("lam", types.float64[::1]),
            ("wit", types.float64[::1]),
            ("hit", types.int64[::1]),
            ("later", types.int64[:, ::1]),
            ("row", types.int64[::1]),
        ]
    )

    def impl(S):
        h = structref.new(ty)
        h.S = S
        h.W = np.empty((12, 9))
        h.lam = np.empty(10)
        h.wit = np.empty(6)
        h.hit = np.empty(3, dtype=np.int64)
        h.later = np.empty((_LATER, 3), dtype=np.int64)
        h.row = np.empty(3, dtype=np.int64)
        return h

    return impl


@njit(**_OPTS)
def handle(S):
    """The packed scene tuple ``S`` boxed as one :class:`Handle`."""
    return _new(S)


@njit(**_OPTS)
def _bad(q, dof):
    if q.shape[0] != dof:
        return True
    for i in range(dof):
        if not math.isfinite(q[i]):
            return True
    return False


@njit(**_OPTS)
def pose_one(h, q, dof):
    """Pose the robot at q (dof,) [rad | m]; ``False`` (nothing posed) when q is bad."""
    if _bad(q, dof):
        return False
    pose_robot(h.S, q)
    return True


@njit(**_OPTS)
def check_one(h, q, dof, margin):
    """The first checked pair within ``margin`` [m] at q (dof,), as :func:`._scene.check`.

    Returns the pair's index, ``NO_HIT``, or ``BAD_Q`` (nothing checked); ``h.hit`` holds
    (pair, shape a, shape b) of the contact.
    """
    got, n = _convex_first(h, q, dof, margin)
    if got != NEEDS_TRIANGLES:
        return got
    if _triangle_stage(h.S, margin, h.hit, h.W, h.lam, h.wit, h.later, n, mesh_work()) == FREE:
        return NO_HIT
    return h.hit[0]


@njit(**_OPTS)
def check_convex(h, q, dof, margin):
    """:func:`check_one` without the triangle stage, or ``NEEDS_TRIANGLES``.

    For scenes with no non-convex mesh checked by its triangles (the Panda's meshes are
    convex): there no pair is ever left to triangles, and this kernel, which does not
    reference the triangle code, compiles in about half the time of :func:`check_one` on
    an empty cache (the triangle stage is ~23 s of it). Should a pair be left to the
    triangles all the same, it says so (nothing is answered) and the caller asks
    :func:`check_one`.
    """
    return _convex_first(h, q, dof, margin)[0]


@njit(inline="always", boundscheck=False, error_model="numpy")
def _convex_first(h, q, dof, margin):
    # both single checks up to the triangles: (the answer, or NEEDS_TRIANGLES with the
    # number of pairs left to them in h.later)
    if _bad(q, dof):
        return BAD_Q, 0
    S = h.S
    hit = h.hit
    pose_robot(S, q)
    n, later = _convex_all(S, margin, hit, h.W, h.lam, h.wit, h.later)
    h.later = later  # grown when a check deferred more pairs than it held
    if n == 0:
        return NO_HIT, 0
    if n > later.shape[0]:
        return hit[0], 0
    return NEEDS_TRIANGLES, n


@njit(**_OPTS)
def distance_one(h, q, dof):
    """(ok, minimum distance [m]) at q (dof,), as :func:`._scene.min_distance`.

    ``ok`` is ``False`` (and nothing computed) when q is bad.
    """
    if _bad(q, dof):
        return False, np.nan
    pose_robot(h.S, q)
    return True, min_distance(h.S, h.row, h.wit)
