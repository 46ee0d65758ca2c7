"""The reference the collision tests compare against: Pinocchio + coal on the same URDF.

:class:`PinReference` builds Pinocchio's model and collision ``GeometryModel`` from the
same URDF and mesh folder as an :class:`armature.Scene`, adds the same obstacles
(independently: from their sizes, not from our shapes) and the same checked pairs, and
answers per configuration: the pairs coal finds in contact, and each pair's distance.

Also here: the geometric facts the tolerances are derived from (how far a mesh's convex
hull reaches beyond the mesh, :func:`hull_excess`) and an independent containment test
(the generalised winding number, :func:`winding_number`), since coal's triangle checks
see surfaces only and miss one mesh wholly inside another.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from tests._shared import ROBOTS

PACKAGES = ROBOTS / "packages"
ERD = PACKAGES / "example-robot-data" / "robots"
PANDA = ROBOTS / "franka_panda.urdf"
PANDA_SRDF = ERD / "panda_description" / "srdf" / "panda.srdf"
UR5 = ROBOTS / "ur5.urdf"
UR5_SRDF = ERD / "ur_description" / "srdf" / "ur5.srdf"
IIWA = ROBOTS / "kuka_lbr_iiwa_14_r820.urdf"
UR5_UPPERARM = ERD / "ur_description" / "meshes" / "ur5" / "collision" / "upperarm.stl"

# [m] agreement of two exact distance routines: our GJK stops when its bounds are 1e-9 m
# apart, coal's is set to 1e-10 m absolute here (its default, 1e-6 *relative* to the
# squared distance, leaves errors of ~1e-6 m at a metre, 1e-5 relative, measured)
NUMERIC = 1e-8
COAL_GJK_TOLERANCE = 1e-10


def pose(xyz: Any, rpy: Any = (0.0, 0.0, 0.0)) -> np.ndarray:
    """A (4, 4) pose from a translation and roll-pitch-yaw (as URDF)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    T = np.eye(4)
    T[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    T[:3, 3] = xyz
    return T


@dataclass(frozen=True)
class Obstacle:
    """One scene object, described once for both sides."""

    name: str
    kind: str  # "box" | "sphere" | "cylinder" | "capsule" | "mesh"
    dims: tuple[float, ...]  # size (3) | radius | radius, length | radius, length | scale
    T: np.ndarray
    path: str = ""

    def add_to(self, scene: Any) -> None:
        """Add this obstacle to an armature Scene."""
        if self.kind == "box":
            scene.add_box(self.name, size=self.dims, pose=self.T)
        elif self.kind == "sphere":
            scene.add_sphere(self.name, radius=self.dims[0], pose=self.T)
        elif self.kind == "cylinder":
            scene.add_cylinder(self.name, radius=self.dims[0], length=self.dims[1], pose=self.T)
        elif self.kind == "capsule":
            scene.add_capsule(self.name, radius=self.dims[0], length=self.dims[1], pose=self.T)
        else:
            scene.add_mesh(self.name, self.path, pose=self.T, scale=self.dims[0])

    def coal_geometry(self) -> Any:
        """The same obstacle as a coal geometry (a mesh as coal's own loader reads it)."""
        import coal

        if self.kind == "box":
            return coal.Box(*self.dims)
        if self.kind == "sphere":
            return coal.Sphere(self.dims[0])
        if self.kind == "cylinder":
            return coal.Cylinder(self.dims[0], self.dims[1])
        if self.kind == "capsule":
            return coal.Capsule(self.dims[0], self.dims[1])
        return coal.MeshLoader().load(self.path, np.full(3, self.dims[0]))


def tabletop(reach: float) -> list[Obstacle]:
    """Five primitives around an arm of ``reach`` [m]: a table, a ball, a post, a shelf, a pipe.

    Placed so that a random configuration within limits hits one of them often, but not
    always (the comparison needs both answers).
    """
    s = reach
    return [
        Obstacle("table", "box", (1.2 * s, 1.2 * s, 0.04), pose((0.55 * s, 0, -0.03))),
        Obstacle("ball", "sphere", (0.08 * s,), pose((0.45 * s, 0.35 * s, 0.55 * s))),
        Obstacle("post", "cylinder", (0.05 * s, 0.9 * s), pose((-0.4 * s, 0.35 * s, 0.45 * s))),
        Obstacle(
            "shelf",
            "box",
            (0.3 * s, 0.5 * s, 0.03),
            pose((0.5 * s, -0.4 * s, 0.7 * s), (0.3, 0, 0.4)),
        ),
        Obstacle(
            "pipe", "capsule", (0.04 * s, 0.6 * s), pose((0.0, -0.45 * s, 0.3 * s), (1.2, 0.3, 0))
        ),
    ]


def tabletop_scene(urdf: Path, srdf: Path, base: str, meshes: str = "exact") -> Any:
    """A fresh scene of the robot of ``urdf`` among :func:`tabletop`'s five primitives.

    The robot's base link (``base``) may rest on the table.
    """
    import armature as am

    scene = am.Scene(robot(urdf, srdf), meshes=meshes)
    for ob in tabletop(0.85):
        ob.add_to(scene)
    scene.allow(base, "table")
    return scene


@cache
def robot(path: Path, srdf: Path | None = None) -> Any:
    """The armature robot of a URDF (cached: read once per session)."""
    import armature as am

    return am.Robot.from_urdf(path, srdf=srdf, package_roots=[PACKAGES])


class PinReference:
    """Pinocchio + coal on the URDF's collision geometry, with the scene's pairs."""

    def __init__(self, urdf: Path, scene: Any, obstacles: list[Obstacle]) -> None:
        import pinocchio as pin

        self.pin = pin
        self.model = pin.buildModelFromUrdf(str(urdf))
        self.gmodel = pin.buildGeomFromUrdf(
            self.model, str(urdf), pin.COLLISION, package_dirs=[str(PACKAGES)]
        )
        # the owner (link or object name) of each geometry object
        self.owner: list[str] = [
            self.model.frames[g.parentFrame].name for g in self.gmodel.geometryObjects
        ]
        for ob in obstacles:
            g = pin.GeometryObject(ob.name, 0, 0, pin.SE3(ob.T), ob.coal_geometry())
            self.gmodel.addGeometryObject(g)
            self.owner.append(ob.name)
        by_owner: dict[str, list[int]] = {}
        for i, n in enumerate(self.owner):
            by_owner.setdefault(n, []).append(i)
        self.pair_names: list[tuple[str, str]] = []
        for a, b in scene.pairs:
            for i in by_owner.get(a, []):
                for j in by_owner.get(b, []):
                    self.gmodel.addCollisionPair(pin.CollisionPair(i, j))
                    self.pair_names.append((a, b))
        self.finish()
        # our q -> Pinocchio's: by joint name, mimic joints from their source
        r = scene.robot
        self.qmap = np.zeros((self.model.nq, r.dof))
        self.qoff = np.zeros(self.model.nq)
        mimic = {m.name: m for m in r.mimic_joints}
        for jid in range(1, self.model.njoints):
            name = self.model.names[jid]
            k = self.model.joints[jid].idx_q
            assert self.model.joints[jid].nq == 1, name
            if name in r.joint_names:
                self.qmap[k, r.joint_names.index(name)] = 1.0
            else:
                m = mimic[name]
                self.qmap[k, m.source] = m.multiplier
                self.qoff[k] = m.offset

    def finish(self) -> None:
        """Pinocchio's data for the geometry model, coal's distances made tight."""
        import coal

        self.data = self.model.createData()
        self.gdata = self.pin.GeometryData(self.gmodel)
        for req in self.gdata.distanceRequests:
            req.gjk_tolerance = COAL_GJK_TOLERANCE
            req.gjk_convergence_criterion_type = coal.GJKConvergenceCriterionType.Absolute

    def q(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio's configuration for ours."""
        return self.qmap @ q + self.qoff

    def collisions(self, q: np.ndarray) -> set[tuple[str, str]]:
        """The pairs (by name) coal finds in contact at q."""
        pin = self.pin
        pin.computeCollisions(self.model, self.data, self.gmodel, self.gdata, self.q(q), False)
        return {
            self.pair_names[k]
            for k, res in enumerate(self.gdata.collisionResults)
            if res.isCollision()
        }

    def distances(self, q: np.ndarray) -> dict[tuple[str, str], float]:
        """Each named pair's distance [m] at q (the minimum over its geometry pairs)."""
        pin = self.pin
        pin.computeDistances(self.model, self.data, self.gmodel, self.gdata, self.q(q))
        out: dict[tuple[str, str], float] = {}
        for k, res in enumerate(self.gdata.distanceResults):
            n = self.pair_names[k]
            out[n] = min(out.get(n, np.inf), float(res.min_distance))
        return out

    def placements(self) -> dict[str, list[np.ndarray]]:
        """World poses (4, 4) of each owner's geometry objects, after the last query."""
        out: dict[str, list[np.ndarray]] = {}
        for i, n in enumerate(self.owner):
            out.setdefault(n, []).append(self.gdata.oMg[i].homogeneous.copy())
        return out


def hull_excess(shape: Any, samples: int = 4000) -> float:
    """How far [m] the convex hull standing in for a mesh reaches beyond the mesh's surface.

    The largest distance from the hull's surface to the mesh, over the hull's vertices,
    face centres and ``samples`` points spread over its faces (coal's point-mesh distance).
    Zero for a primitive. A hull's distance to anything is at most this much below the
    mesh's, so it bounds the distance error and a contact coal does not confirm.
    """
    import coal
    import trimesh

    if shape.hull is None:
        return 0.0
    path = shape.source.removeprefix("mesh:")
    m = trimesh.load(path, force="mesh")
    g = coal.BVHModelOBBRSS()
    g.beginModel(len(m.faces), len(m.vertices))
    g.addVertices(np.asarray(m.vertices, dtype=np.float64))
    g.addTriangles(np.asarray(m.faces, dtype=np.int64))
    g.endModel()
    h = trimesh.convex.convex_hull(shape.hull)
    pts, _ = trimesh.sample.sample_surface(h, samples, seed=0)
    pts = np.vstack([pts, h.vertices, h.triangles_center])
    probe, eye = coal.Sphere(1e-12), coal.Transform3s()
    worst = 0.0
    for p in pts:
        req, res = coal.DistanceRequest(), coal.DistanceResult()
        worst = max(worst, coal.distance(g, eye, probe, coal.Transform3s(np.eye(3), p), req, res))
    return float(worst)


def winding_number(p: np.ndarray, v: np.ndarray, f: np.ndarray) -> float:
    """The generalised winding number of a closed mesh (v, f) at p: ~1 inside, ~0 outside.

    Van Oosterom-Strackee's solid angle per triangle, summed over 4 pi: independent of the
    ray parity the scene uses.
    """
    a, b, c = v[f[:, 0]] - p, v[f[:, 1]] - p, v[f[:, 2]] - p
    la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
    num = np.einsum("ij,ij->i", a, np.cross(b, c))
    den = (
        la * lb * lc
        + np.einsum("ij,ij->i", a, b) * lc
        + np.einsum("ij,ij->i", b, c) * la
        + np.einsum("ij,ij->i", c, a) * lb
    )
    return float(np.sum(2 * np.arctan2(num, den)) / (4 * np.pi))
