"""Neighbour tables of hull vertices, so that GJK's support search climbs instead of scanning.

The farthest vertex of a convex polytope along a direction is found by climbing its edge
graph: a vertex that no neighbour beats is the farthest (a linear function has no local
maximum on a polytope's vertices that is not global). Started where the last GJK iteration
ended, a climb reads a few dozen vertices where a scan reads all of them (the Panda's
hulls have 102-152).

A table lives in the packed scene's vertex array (``verts``, after the vertices), as rows
of three floats, so that every kernel that already takes ``verts`` reaches it; the indices
it holds are integers below 2**53, exact as floats. For a hull of ``n`` vertices whose
table starts at row ``a``:

* rows ``a`` to ``a + 8``: 27 cells, cell ``9 (i + 1) + 3 (j + 1) + (k + 1)`` the vertex
  farthest along ``(i, j, k)`` in {-1, 0, 1}^3 (the climb starts from the one nearest its
  direction: within 23 degrees of it, about one step from the farthest);
* row ``a + 9``: the centre of the hull's bounding box, in its frame (GJK's first
  direction: a link's frame origin is often at one end of its geometry);
* rows ``a + 10 + j`` (``j < n``): ``(first row, rows, 0)`` of the hull's ``j``-th vertex's
  neighbours: vertex rows of ``verts``, three to a row, the last row padded with the vertex
  itself (which never beats itself, so a climb reads whole rows without a test).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from armature.collision._memo import Memo

__all__ = ["CENTRE", "HEAD", "MIN_VERTICES", "STARTS", "hull_table"]

# hulls with fewer vertices are scanned: a climb's bookkeeping costs more than it saves
MIN_VERTICES = 16
STARTS = 9  # rows of the 27 start vertices
CENTRE = 9  # the row of the centre
HEAD = 10  # rows before the per-vertex rows
_MADE: Memo[NDArray[np.float64] | None] = Memo()


def hull_table(hull: NDArray[np.float64], first: int, row: int) -> NDArray[np.float64] | None:
    """The rows of ``hull``'s table (see the module doc), or ``None`` to scan it instead.

    Args:
        hull: (n, 3) the hull's vertices (extreme points of their convex hull).
        first: Row of ``hull[0]`` in ``verts``.
        row: Row of ``verts`` the table will start at.
    """
    hull = np.ascontiguousarray(hull, dtype=np.float64)
    # a scene repacks on every edit: its hulls' tables are made once per process
    rel = _MADE.get((hull,), lambda: _table(hull))
    if rel is None:
        return None
    out = rel + first  # the vertex rows
    out[HEAD : HEAD + len(hull), 0] = rel[HEAD : HEAD + len(hull), 0] + row
    out[HEAD : HEAD + len(hull), 1] = rel[HEAD : HEAD + len(hull), 1]
    out[HEAD : HEAD + len(hull), 2] = 0.0
    out[CENTRE] = rel[CENTRE]
    return out


def _table(hull: NDArray[np.float64]) -> NDArray[np.float64] | None:
    # the table of a hull whose first vertex is row 0 and whose table starts at row 0
    from scipy.spatial import ConvexHull, QhullError

    n = len(hull)
    if n < MIN_VERTICES:
        return None
    try:
        faces = np.asarray(ConvexHull(hull).simplices, dtype=np.int64)
    except QhullError:
        return None  # flat: no solid to climb over
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    both = np.concatenate([edges, edges[:, ::-1]])
    both = both[np.lexsort((both[:, 1], both[:, 0]))]
    degree = np.bincount(both[:, 0], minlength=n)
    linked = degree > 0  # qhull may leave out a point within its tolerance of a face
    if linked.sum() < 4:
        return None
    head = HEAD + n
    rows = -(-degree // 3)  # each vertex's neighbours on whole rows
    first_row = head + np.concatenate([[0], np.cumsum(rows)[:-1]])
    out = np.zeros((head + int(rows.sum()), 3))
    grid = np.stack(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1], indexing="ij"), -1)
    along = np.where(linked[:, None], hull @ grid.reshape(27, 3).T, -np.inf)
    out[:STARTS].reshape(-1)[:] = np.argmax(along, axis=0)
    out[CENTRE] = 0.5 * (hull.min(axis=0) + hull.max(axis=0))
    out[HEAD:head, 0] = first_row
    out[HEAD:head, 1] = rows
    # the cells: each vertex's own row index (the padding), then its neighbours over it
    cells = np.repeat(np.arange(n), 3 * rows)
    offset = np.repeat(3 * first_row - 3 * head - np.concatenate([[0], np.cumsum(degree)[:-1]]),
                       degree)  # fmt: skip
    cells[np.arange(len(both)) + offset] = both[:, 1]
    out[head:] = cells.reshape(-1, 3)
    return out
