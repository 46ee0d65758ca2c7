"""Compiled collision kernels: GJK on sphere-swept convex shapes, whole-scene checks, RRT.

Every module of :mod:`armature.collision` that imports numba lives here:

* ``_gjk``: distance, witness points and an early-exit overlap test of two convex shapes;
* ``_scene``: a robot's shapes posed by FK of the whole tree, and the checked pairs of a
  scene (robot-self and robot-obstacle) culled by bounding spheres, then GJK;
* ``_single``: one configuration's check, distance or posing in one call, through a handle
  that boxes the packed scene (and its scratch) once;
* ``_mesh``: non-convex meshes by their triangles (sphere trees, parity, containment);
* ``_advance``: conservative advancement, the certified edge check;
* ``_plan``: RRT-Connect over joint space and path shortening, on the same checks.
"""

# before any kernel below is decorated: drop cached kernels whose sources changed
from armature import _jit_cache

_jit_cache.refresh()
