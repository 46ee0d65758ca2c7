"""A robot's collision shapes from its URDF ``<collision>`` elements, and its adjacent links.

Primitives become exact shapes; meshes are read (STL, OBJ, DAE; scaled) with the viewer's
loader, so a mesh that cannot be found or read warns the same way (a ``GeometryWarning``
naming the URDF, link and URI). A link left without geometry that way — or every link of a
robot that has no collision geometry at all, a DH model — gets capsules along the segments
to its children, sized as the viewer's stick model, so the arm is still checked whole.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from armature._errors import GeometryWarning
from armature.collision._shapes import Shape, box, capsule, cylinder, mesh_shape, sphere
from armature.model._description import Box, Capsule, Cylinder, Mesh, Sphere

if TYPE_CHECKING:
    from armature.model import Robot

__all__ = ["adjacent_pairs", "robot_shapes"]


def robot_shapes(robot: Robot, package_roots: Sequence[str]) -> dict[str, list[Shape]]:
    """Link name -> its shapes (in the link frame), for the links of the robot's tree.

    Warns:
        GeometryWarning: Per mesh that cannot be read (the link keeps its other geometry,
            or gets stick capsules when it has none left).
    """
    desc = robot.description
    roots = tuple(dict.fromkeys([*desc_roots(robot), *package_roots]))
    out: dict[str, list[Shape]] = {}
    bare: set[str] = set()
    loader = None
    has_any = any(lk.collisions for lk in desc.links)
    for lk in desc.links:
        if lk.name not in robot.links:
            continue
        shapes: list[Shape] = []
        failed = False
        for col in lk.collisions:
            g, T = col.geometry, np.asarray(col.origin, dtype=np.float64)
            if isinstance(g, Box):
                shapes.append(box(g.size, T))
            elif isinstance(g, Sphere):
                shapes.append(sphere(g.radius, T))
            elif isinstance(g, Cylinder):
                shapes.append(cylinder(g.radius, g.length, T))
            elif isinstance(g, Capsule):
                shapes.append(capsule(g.radius, g.length, T))
            elif isinstance(g, Mesh):
                if loader is None:
                    from armature._extras import require
                    from armature.viz._geometry import _MeshLoader

                    require("trimesh", "collision", "reading the URDF's collision meshes")
                    loader = _MeshLoader(desc.source, roots)
                got = loader.load(lk.name, g)
                if got is None:
                    failed = True
                    continue
                mesh, path, _ = got
                shapes.append(mesh_shape(mesh.vertices, mesh.faces, T, source=f"mesh:{path}"))
        if failed and not shapes:
            bare.add(lk.name)
        if shapes:
            out[lk.name] = shapes
    if not has_any:
        bare = set(robot.links)
    for name, shapes in _sticks(robot, bare).items():
        out.setdefault(name, []).extend(shapes)
    return out


def desc_roots(robot: Robot) -> tuple[str, ...]:
    """The package folders the robot's URDF was read with (``from_urdf(package_roots=)``)."""
    return tuple(getattr(robot.description, "package_roots", ()) or ())


def _sticks(robot: Robot, links: set[str]) -> dict[str, list[Shape]]:
    # capsules from each link's frame to its children's, radius as the viewer's stick model
    from armature.viz._geometry import _z_onto

    joints = [j for j in robot.description.joints if j.parent in robot.links]
    reach = sum(float(np.linalg.norm(j.origin[:3, 3])) for j in joints)
    r = max(0.035 * reach, 0.005)
    out: dict[str, list[Shape]] = {}
    for j in joints:
        if j.parent not in links:
            continue
        d = np.asarray(j.origin[:3, 3], dtype=np.float64)
        length = float(np.linalg.norm(d))
        if length <= 1e-9:
            continue
        T = _z_onto(d / length)
        T[:3, 3] = 0.5 * d
        s = capsule(r, length, T)
        out.setdefault(j.parent, []).append(
            Shape(s.kind, s.radius, s.params, s.T, source="stick capsule")
        )
    if links and not out and robot.links:
        # a robot whose links all sit at one point: a ball at the root says where it is
        out[robot.links[0]] = [sphere(r)]
    if links:
        warnings.warn(
            GeometryWarning(
                "no collision geometry",
                file=robot.description.source,
                link=", ".join(sorted(links)),
                consequence="checked as capsules along its segments (the viewer's stick model)",
            ),
            stacklevel=4,
        )
    return out


def adjacent_pairs(robot: Robot, with_geometry: set[str]) -> set[frozenset[str]]:
    """Pairs of links one joint apart, counting through links without geometry (as MoveIt).

    Two links with geometry are adjacent when a path of joints joins them whose inner links
    all lack geometry: the links a geometry-less link joins are all adjacent to each other.
    """
    nbr: dict[str, set[str]] = {}
    for j in robot.description.joints:
        nbr.setdefault(j.parent, set()).add(j.child)
        nbr.setdefault(j.child, set()).add(j.parent)
    pairs: set[frozenset[str]] = set()
    for a in with_geometry:
        seen = {a}
        stack = list(nbr.get(a, ()))
        while stack:
            b = stack.pop()
            if b in seen:
                continue
            seen.add(b)
            if b in with_geometry:
                pairs.add(frozenset((a, b)))
            else:
                stack.extend(nbr.get(b, ()))
    return pairs
