"""Oriented boxes of a mesh tree's nodes: tight where spheres are loose, on flat patches.

A node's sphere holds a patch of surface whose thickness may be far below its radius: two
near-parallel surfaces a few millimetres apart (the UR5's forearm and wrist housings) have
every pair of facing nodes' spheres overlapping, down to the leaves, so a search of their
trees visits thousands of node pairs and tests every triangle pair there. A box along the
patch's principal axes is about as thin as the patch: the separating-axis test of two such
boxes parts the surfaces high in the trees (measured on the UR5's planned paths: the
forearm against the second wrist, node pairs a check 1,267 -> 107, triangle pairs 871 -> 3).

Each node's box: its corners' principal axes (the eigenvectors of their covariance, from
prefix sums over the tree's triangle order, every node at once), its extents the corners'
projections onto them, padded like the spheres (relative 1e-9, absolute 1e-12 m) so that
round-off never parts what touches. The axes need not be exact: the extents are measured
along whatever axes they are, so the box holds the corners, and with them the triangles.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["BOX_COLUMNS", "node_boxes"]

BOX_COLUMNS = 15  # centre (3), axes as rows (9), half extents (3)


def node_boxes(
    P: NDArray[np.float64], nodes: NDArray[np.int64], depth: NDArray[np.int64]
) -> NDArray[np.float64]:
    """Boxes (N, 15) holding each node's triangles: centre, axes (rows), half extents [m].

    ``P`` (F, 3, 3): the triangles in the tree's order; ``nodes`` (N, 3): the tree's rows
    ``(first triangle, count, right child)``, triangle numbers local to ``P``; ``depth``
    (N,): each node's depth (the nodes of one depth hold disjoint triangle ranges).
    """
    n_nodes = len(nodes)
    out = np.empty((n_nodes, BOX_COLUMNS))
    if n_nodes == 0:
        return out
    s1 = np.zeros((len(P) + 1, 3))
    np.cumsum(P.sum(axis=1), axis=0, out=s1[1:])
    s2 = np.zeros((len(P) + 1, 3, 3))
    np.cumsum(np.einsum("fki,fkj->fij", P, P), axis=0, out=s2[1:])
    lo = nodes[:, 0]
    hi = lo + nodes[:, 1]
    n = 3.0 * nodes[:, 1]
    mu = (s1[hi] - s1[lo]) / n[:, None]
    cov = (s2[hi] - s2[lo]) / n[:, None, None] - mu[:, :, None] * mu[:, None, :]
    _, vecs = np.linalg.eigh(cov)
    axes = np.ascontiguousarray(np.transpose(vecs, (0, 2, 1)))  # (N, 3, 3): rows the axes
    for d in range(int(depth.max()) + 1):
        ks = np.flatnonzero(depth == d)
        count = nodes[ks, 1]
        starts = np.concatenate([[0], np.cumsum(count)[:-1]])
        tri = np.repeat(lo[ks] - starts, count) + np.arange(int(count.sum()))
        U = axes[ks][np.repeat(np.arange(len(ks)), count)]  # each triangle's node's axes
        proj = np.einsum("tki,tai->tka", P[tri], U)  # (T, corner, axis)
        mn = np.minimum.reduceat(proj.min(axis=1), starts, axis=0)
        mx = np.maximum.reduceat(proj.max(axis=1), starts, axis=0)
        scale = np.abs(mn).max(axis=1) + np.abs(mx).max(axis=1)
        half = 0.5 * (mx - mn) * (1 + 1e-9) + (1e-9 * scale + 1e-12)[:, None]
        out[ks, 0:3] = np.einsum("na,nai->ni", 0.5 * (mn + mx), axes[ks])
        out[ks, 3:12] = axes[ks].reshape(-1, 9)
        out[ks, 12:15] = half
    return out
