"""How fast a checked pair's geometry can move per joint: the rates of certified edges.

For a straight joint-space edge with steps ``dq``, no point of pair p's objects moves
relative to the other object by more than ``sum_j C[p, j] |dq_j|`` (the kernels'
:func:`~armature.collision._kernels._advance.advance` relies on it). Over one segment of the
tree a revolute joint turns its subtree about an axis through its frame's origin: a point
``rho`` from that origin moves at most ``rho`` per radian, and ``rho`` is bounded for every
configuration by the lengths of the fixed offsets (and prismatic travels) down to the
object plus the object's reach from its own frame (its bounding sphere). A prismatic joint
moves its subtree by its axis' length per unit. A joint drives a segment through its mimic
multiplier. Segments above both objects of a self pair move the two rigidly together,
which leaves their distance as it is: only the segments above one of them count. Scene
objects and the root link do not move.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from armature.collision._pack import Pack
    from armature.model import Robot

__all__ = ["no_terms", "rates", "terms"]


def _chain(parent: NDArray[np.int64], seg: int) -> list[int]:
    # the segment and its ancestors, from the segment up
    out = []
    while seg >= 0:
        out.append(seg)
        seg = int(parent[seg])
    return out


def rates(P: Pack, robot: Robot) -> NDArray[np.float64]:
    """Pair p's bound of relative point speed per unit of joint j, (pairs, dof) [m / rad | -].

    Cached on the pack. Rows are all zero for a pair of fixed objects. Empty (0, dof) when
    some bound is infinite (a prismatic joint without limits): edges are then sampled.
    """
    if P._C is not None:
        return P._C
    parent, T_fixed, code, axis, qidx, mult, offset = P.tree[:7]
    n_seg = len(parent)
    lo, hi = robot.lower, robot.upper
    # how far a segment's frame origin can be from its parent's joint origin
    ext = np.zeros(n_seg)
    for m in range(n_seg):
        e = float(np.linalg.norm(T_fixed[m, :3, 3]))
        if code[m] == 2:
            j = int(qidx[m])
            v = abs(float(offset[m]))
            if j >= 0:
                v = max(abs(offset[m] + mult[m] * lo[j]), abs(offset[m] + mult[m] * hi[j]))
            e += float(v) * float(np.linalg.norm(axis[m]))
        ext[m] = e
    # per robot object: {segment: point speed per unit of that segment's joint value}
    speed: list[dict[int, float]] = []
    for o in range(P.n_robot):
        seg = int(P.ob_i[o, 0])
        reach = float(np.linalg.norm(P.ob_b[o, :3]) + P.ob_b[o, 3])
        sp: dict[int, float] = {}
        for i in _chain(parent, seg):
            if code[i] == 1:
                sp[i] = reach
            elif code[i] == 2:
                sp[i] = float(np.linalg.norm(axis[i]))
            reach += ext[i]
        speed.append(sp)
    C = np.zeros((len(P.pairs), robot.dof))
    # the terms of the configuration-dependent bound (see terms())
    rows: list[tuple[int, int, int, int, float, float]] = []
    grow: list[NDArray[np.float64]] = []
    for p, (a, b) in enumerate(P.pairs):
        sa = speed[a] if a < P.n_robot else {}
        sb = speed[b] if b < P.n_robot else {}
        for k, mine, other in ((a, sa, sb), (b, sb, sa)):
            chain = _chain(parent, int(P.ob_i[k, 0])) if mine else []
            for i, v in mine.items():
                if i in other or qidx[i] < 0:
                    continue  # moves both rigidly together, or no joint drives it
                w = abs(float(mult[i]))
                C[p, int(qidx[i])] += w * v
                # how fast object k's distance from joint i's origin can grow: the joints
                # between them moving k
                g = np.zeros(robot.dof)
                for m in chain[: chain.index(i)]:
                    if m in mine and qidx[m] >= 0:
                        g[int(qidx[m])] += abs(float(mult[m])) * mine[m]
                rows.append((p, k, i, int(qidx[i]), w, v if code[i] == 1 else -v))
                grow.append(g)
    P._terms = _pack_terms(len(P.pairs), robot.dof, rows, grow)
    if not np.all(np.isfinite(C)) or not np.all(np.isfinite(P._terms[2])):
        C = np.zeros((0, robot.dof))
        P._terms = no_terms(robot.dof)
    P._C = np.ascontiguousarray(C)
    return P._C


def no_terms(dof: int) -> tuple[NDArray[Any], ...]:
    """The rate terms of no pair, typed as :func:`terms`': the kernels sample edges instead."""
    return _pack_terms(-1, dof, [], [])


def _pack_terms(n_pairs: int, dof: int, rows: list[tuple[int, int, int, int, float, float]],
                grow: list[NDArray[np.float64]]) -> tuple[NDArray[Any], ...]:  # fmt: skip
    # rows sorted by pair (they are built in pair order): (pair, object, segment, joint,
    # slot) int, (multiplier, static rate: negative for a prismatic joint, whose rate is its
    # own) float, growth (E, dof), each pair's (first, count). The slot numbers the distinct
    # (object, segment): an object's reach from a joint is computed once for all its pairs
    E = len(rows)
    slots: dict[tuple[int, int], int] = {}
    ti = np.array([(*r[:4], slots.setdefault((r[1], r[2]), len(slots))) for r in rows],
                  dtype=np.int64).reshape(E, 5)  # fmt: skip
    tf = np.array([r[4:] for r in rows], dtype=np.float64).reshape(E, 2)
    tg = np.array(grow, dtype=np.float64).reshape(E, dof)
    # no rows at all (n_pairs -1): some rate is unbounded, the edges are sampled
    pe = np.zeros((max(n_pairs, 1) if n_pairs >= 0 else 0, 2), dtype=np.int64)
    for e, r in enumerate(rows):
        if pe[r[0], 1] == 0:
            pe[r[0], 0] = e
        pe[r[0], 1] += 1
    return ti, tf, np.ascontiguousarray(tg), pe


def terms(P: Pack, robot: Robot) -> tuple[NDArray[Any], ...]:
    """The configuration-dependent form of :func:`rates`, for the kernels.

    At a configuration, a revolute joint's rate for an object is at most the object's
    bounding sphere's distance from the joint's origin plus its radius (no larger than the
    static rate); over a step ``h`` of the edge that distance grows by at most ``h`` times
    the rates of the joints between them. Per term: (pair, object, segment, joint, slot of
    the (object, segment)), its multiplier and static rate, its growth per joint, and each
    pair's range of terms
    (no rows when some rate is unbounded: edges are then sampled).
    """
    rates(P, robot)
    assert P._terms is not None
    return P._terms
