"""Reachability maps: per voxel, the fraction of tool orientations that IK reaches.

* :func:`reachability` — build a map with the batch IK, in this process or mapped over a
  Dask cluster (the ``dask`` extra: ``pip install 'armature[dask]'``), resumable from a
  work folder, deterministic for a seed whatever the number of workers.
* :class:`ReachabilityMap` — scores, :meth:`~ReachabilityMap.score` of points, the
  dexterous set, slices and 3D plots, base placement, ``save`` / ``load`` (``.npz``).

Modules: ``_grid`` (voxel grid, orientation sets), ``_chunks`` (chunks and the solve of
one), ``_parts`` (the resumable work folder), ``_run`` (this process or Dask), ``_map``
(the map and its queries), ``_api`` (:func:`reachability`), ``_errors``.
"""

from __future__ import annotations

from armature.reach._api import reachability
from armature.reach._errors import ClusterError, MapFileError
from armature.reach._grid import Grid, so3_orientations
from armature.reach._map import BasePlacement, MapSlice, ReachabilityMap

__all__ = [
    "BasePlacement",
    "ClusterError",
    "Grid",
    "MapFileError",
    "MapSlice",
    "ReachabilityMap",
    "reachability",
    "so3_orientations",
]
