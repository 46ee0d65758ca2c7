"""What the viewer draws: every link's geometry as triangle meshes in the link's frame.

:func:`robot_parts` turns a robot's URDF ``<visual>`` or ``<collision>`` elements into
:class:`Part` objects (vertices already in the link frame: the element's origin and the
mesh scale applied), and synthesises a stick model (a cylinder per link segment, one along
each joint axis) for robots that carry no geometry, such as DH models. :func:`link_poses`
gives the world pose of every link that carries parts, from ``robot.fk_all``; a part's
world vertices are ``T_world_link @ vertices``.

Meshes (STL, OBJ, DAE, PLY ...) are read with trimesh. A mesh that cannot be used (not
found, outside the robot's roots, too large, unreadable) gives a :class:`GeometryWarning`
naming the URDF file, the link and the URI; that element is left out (for visuals, the
link's collision primitives stand in), and a link left with nothing at all gets the
synthesised stick segments, so the robot is always drawn whole.
"""

from __future__ import annotations

import logging
import os
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import GeometryWarning, InputError, URDFError
from armature._extras import require
from armature.model._description import (
    Box,
    Capsule,
    Cylinder,
    Geometry,
    Material,
    Mesh,
    Sphere,
)

if TYPE_CHECKING:
    from armature.model._robot import Robot

__all__ = [
    "DEFAULT_COLLISION_RGBA",
    "DEFAULT_RGBA",
    "MAX_MESH_BYTES",
    "GeometryWarning",
    "Part",
    "link_poses",
    "robot_parts",
]

#: Colour of a visual without a usable material (RGBA in [0, 1]).
DEFAULT_RGBA = (0.72, 0.74, 0.78, 1.0)
#: Colour of collision geometry (half transparent, so it reads as an overlay).
DEFAULT_COLLISION_RGBA = (0.95, 0.55, 0.15, 0.55)
#: Colours of the synthesised stick model: link segments and joint cylinders.
SEGMENT_RGBA = (0.80, 0.82, 0.86, 1.0)
JOINT_RGBA = (0.95, 0.55, 0.12, 1.0)
BASE_RGBA = (0.35, 0.37, 0.42, 1.0)
#: Largest mesh file read [bytes]; a bigger one is refused with a GeometryWarning.
MAX_MESH_BYTES = 256 * 1024 * 1024

_KINDS = ("visual", "collision")
# modest tessellation: a 7-DOF arm of primitives stays a few thousand triangles
_CYL_SECTIONS = 24
_SPHERE_SUBDIV = 2
_CAPSULE_COUNT = (16, 8)


@dataclass(frozen=True, eq=False)
class Part:
    """One drawable piece rigidly attached to a link.

    Attributes:
        link: The link it moves with (a name ``robot.fk_all`` reports).
        kind: ``"visual"``, ``"collision"`` or ``"frame-model"`` (synthesised).
        vertices: Vertex positions [m] in the link frame, shape (V, 3), float32, read-only.
        faces: Triangles as vertex indices, shape (F, 3), uint32, read-only.
        rgba: Colour, components in [0, 1].
        source: ``"box"``, ``"cylinder"``, ``"sphere"``, ``"capsule"``,
            ``"mesh:<resolved path>"``, ``"dh-link"`` or ``"dh-joint"``.
        normals: Vertex normals in the link frame, shape (V, 3), float32, or ``None``.
    """

    link: str
    kind: str
    vertices: NDArray[np.float32]
    faces: NDArray[np.uint32]
    rgba: tuple[float, float, float, float]
    source: str
    normals: NDArray[np.float32] | None = None

    def world_vertices(self, T_world_link: ArrayLike) -> NDArray[np.float64]:
        """The vertices in the world frame [m], shape (V, 3), for the link pose (4, 4)."""
        T = np.asarray(T_world_link, dtype=np.float64)
        return self.vertices.astype(np.float64) @ T[:3, :3].T + T[:3, 3]


def _trimesh() -> Any:
    return require("trimesh", "viz", "drawing robot geometry")


# ---------------------------------------------------------------------- public API
def robot_parts(
    robot: Robot, kind: str = "visual", *, package_roots: Sequence[str | Path] = ()
) -> list[Part]:
    """Every drawable part of ``robot``.

    ``"visual"`` and ``"collision"`` read the URDF's geometry. A robot with no geometry of
    that kind at all (a DH model, a kinematics-only URDF) gets the synthesised stick
    model instead: a cylinder per link segment (parent frame origin to child frame origin)
    and one along each movable joint's axis, sized from the robot's reach (radius 3.5% of
    the sum of segment lengths, at least 5 mm), on a base plate under the root frame. A
    link whose geometry all failed to load gets the segments that leave it, so the arm is
    still drawn whole.

    The result is kept with the robot (``robot.derived``), so warnings come on the first
    call for each ``(kind, package_roots)`` only.

    Args:
        robot: The robot.
        kind: ``"visual"`` or ``"collision"``.
        package_roots: Folders holding ROS packages (or package folders), for
            ``package://`` mesh URIs (as given to ``Robot.from_urdf``).

    Returns:
        The parts, in link order (root first); shared, do not modify.

    Raises:
        InputError: ``kind`` is neither ``"visual"`` nor ``"collision"``.
        ArmatureError: trimesh is not installed (names the extra to install).

    Warns:
        GeometryWarning: Per mesh that cannot be drawn (names URDF file, link and URI).
    """
    if kind not in _KINDS:
        raise InputError("kind", f"expected 'visual' or 'collision', got {kind!r}")
    roots = tuple(str(Path(r)) for r in package_roots)
    key = f"viz.parts.{kind}." + os.pathsep.join(roots)
    return robot.derived(key, lambda r: _build_parts(r, kind, roots))


def link_poses(
    robot: Robot, q: ArrayLike, *, links: Sequence[str] | None = None
) -> dict[str, NDArray[np.float64]]:
    """World (base-frame) pose of the links that carry parts, for joint vector q.

    One ``robot.fk_all`` call (compiled): this is what the viewer calls every frame. A
    part's world vertices are ``T_world_link @ vertices`` (:meth:`Part.world_vertices`).

    Args:
        robot: The robot.
        q: Joint positions [rad | m], shape (dof,).
        links: The links wanted (e.g. ``{p.link for p in parts}``); default every link,
            since either kind of parts, or the stick model standing in for geometry that
            failed to load, may sit on any of them.

    Returns:
        Link name -> ``T_world_link``, shape (4, 4), root first.

    Raises:
        InputError: q has the wrong shape or a non-finite entry.
        FrameError: A name in ``links`` is not a link of the robot.
    """
    from armature._errors import FrameError

    poses = robot.fk_all(q)
    if links is None:
        return poses
    for name in links:
        if name not in poses:
            raise FrameError(name, poses, argument="links")
    return {name: poses[name] for name in links}


# ---------------------------------------------------------------------- building
def _build_parts(robot: Robot, kind: str, roots: tuple[str, ...]) -> list[Part]:
    desc = robot.description
    order = {name: i for i, name in enumerate(robot.links)}
    links = sorted(desc.links, key=lambda lk: order.get(lk.name, len(order)))
    has_any = any(lk.visuals if kind == "visual" else lk.collisions for lk in links)
    if not has_any:
        return _stick_model(robot, set(robot.links))
    loader = _MeshLoader(desc.source, roots)
    materials = {m.name: m for m in desc.materials if m.name}
    parts: list[Part] = []
    bare: set[str] = set()
    for lk in links:
        got: list[Part] = []
        elements = lk.visuals if kind == "visual" else lk.collisions
        failed = False
        for el in elements:
            rgba = (
                _rgba(getattr(el, "material", None), materials)
                if kind == "visual"
                else DEFAULT_COLLISION_RGBA
            )  # None: the URDF gives no colour (the mesh file's own, else the default)
            part = _element_part(lk.name, kind, el.geometry, el.origin, rgba, loader)
            if part is None:
                failed = True
            else:
                got.append(part)
        if failed and not got and kind == "visual":
            # the collision primitives stand in for visuals that could not be loaded
            for col in lk.collisions:
                if not isinstance(col.geometry, Mesh):
                    part = _element_part(
                        lk.name, kind, col.geometry, col.origin, DEFAULT_RGBA, loader
                    )
                    if part is not None:
                        got.append(part)
        if failed and not got:
            bare.add(lk.name)
        parts += got
    if bare:
        parts += _stick_model(robot, bare)
    return parts


def _rgba(
    material: Material | None, registry: dict[str, Material]
) -> tuple[float, float, float, float] | None:
    """The material's colour, its robot-level namesake's, or None."""
    if material is None:
        return None
    if material.color is not None:
        return tuple(float(c) for c in material.color)  # type: ignore[return-value]
    named = registry.get(material.name or "")
    if named is not None and named.color is not None:
        return tuple(float(c) for c in named.color)  # type: ignore[return-value]
    return None


def _element_part(
    link: str,
    kind: str,
    geom: Geometry,
    origin: NDArray[np.float64],
    rgba: tuple[float, float, float, float] | None,
    loader: _MeshLoader,
) -> Part | None:
    tm = _trimesh()
    if isinstance(geom, Mesh):
        got = loader.load(link, geom)
        if got is None:
            return None
        mesh, path, mesh_rgba = got
        if rgba is None:
            rgba = mesh_rgba
        source = f"mesh:{path}"
    elif isinstance(geom, Box):
        mesh = tm.creation.box(extents=geom.size)
        source = "box"
    elif isinstance(geom, Cylinder):
        mesh = tm.creation.cylinder(radius=geom.radius, height=geom.length, sections=_CYL_SECTIONS)
        source = "cylinder"
    elif isinstance(geom, Sphere):
        mesh = tm.creation.icosphere(subdivisions=_SPHERE_SUBDIV, radius=geom.radius)
        source = "sphere"
    elif isinstance(geom, Capsule):
        mesh = tm.creation.capsule(
            height=geom.length, radius=geom.radius, count=list(_CAPSULE_COUNT)
        )
        source = "capsule"
    else:  # the parser yields only the five geometry types
        return None
    colour = DEFAULT_RGBA if rgba is None else rgba
    return _part(link, kind, mesh.vertices, mesh.faces, origin, colour, source)


def _part(
    link: str,
    kind: str,
    vertices: ArrayLike,
    faces: ArrayLike,
    T_link_geom: NDArray[np.float64],
    rgba: tuple[float, float, float, float],
    source: str,
) -> Part:
    tm = _trimesh()
    v = np.asarray(vertices, dtype=np.float64) @ T_link_geom[:3, :3].T + T_link_geom[:3, 3]
    f = np.asarray(faces, dtype=np.int64)
    # normals follow the face winding; a mirroring mesh scale was applied with trimesh's
    # apply_transform, which reverses the winding, so faces still wind outwards here
    mesh = tm.Trimesh(vertices=v, faces=f, process=False)
    normals = np.asarray(mesh.vertex_normals, dtype=np.float32)
    v32 = np.ascontiguousarray(v, dtype=np.float32)
    f32 = np.ascontiguousarray(f, dtype=np.uint32)
    for a in (v32, f32, normals):
        a.setflags(write=False)
    return Part(link=link, kind=kind, vertices=v32, faces=f32, rgba=rgba, source=source,
                normals=normals)  # fmt: skip


# ---------------------------------------------------------------------- meshes
@contextmanager
def _quiet_trimesh() -> Iterator[None]:
    # trimesh logs a traceback for every texture a DAE names and the folder lacks; the
    # textures are not drawn, so that is noise here
    log = logging.getLogger("trimesh")
    old = log.level
    log.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        log.setLevel(old)


class _MeshLoader:
    """Resolves and reads the meshes of one robot, each file once."""

    def __init__(self, urdf_path: str | None, roots: tuple[str, ...]) -> None:
        self.urdf_path = urdf_path
        self.roots = roots
        self.cache: dict[str, tuple[Any, tuple[float, float, float, float] | None] | None] = {}

    def warn(self, link: str, uri: str, reason: str) -> None:
        warnings.warn(
            GeometryWarning(reason, file=self.urdf_path, link=link, uri=uri),
            stacklevel=8,  # the caller of robot_parts
        )

    def load(
        self, link: str, geom: Mesh
    ) -> tuple[Any, Path, tuple[float, float, float, float] | None] | None:
        """(scaled trimesh, resolved path, the mesh's own colour) or None after a warning."""
        from armature.model._resolve import resolve_uri

        try:
            path = resolve_uri(geom.filename, urdf_path=self.urdf_path, package_roots=self.roots)
        except URDFError as e:
            self.warn(link, geom.filename, e.reason)
            return None
        key = str(path)
        if key not in self.cache:
            self.cache[key] = self._read(path, link, geom.filename)
        got = self.cache[key]
        if got is None:
            return None
        mesh, colour = got
        mesh = mesh.copy()
        scale = np.asarray(geom.scale, dtype=np.float64)
        if not np.all(scale == 1.0):
            mesh.apply_transform(np.diag([*scale, 1.0]))
        return mesh, path, colour

    def _read(
        self, path: Path, link: str, uri: str
    ) -> tuple[Any, tuple[float, float, float, float] | None] | None:
        tm = _trimesh()
        try:
            size = path.stat().st_size
        except OSError as e:
            self.warn(link, uri, f"cannot read mesh {str(path)!r}: {e.strerror or e}")
            return None
        if size > MAX_MESH_BYTES:
            self.warn(link, uri, f"mesh {str(path)!r} is {size} bytes > {MAX_MESH_BYTES}")
            return None
        try:
            with _quiet_trimesh():
                loaded = tm.load(str(path), force="mesh")
        except Exception as e:  # trimesh raises anything from a bad file: keep the robot
            self.warn(link, uri, f"cannot read mesh {str(path)!r}: {type(e).__name__}: {e}")
            return None
        if not isinstance(loaded, tm.Trimesh) or len(loaded.faces) == 0:
            self.warn(link, uri, f"mesh {str(path)!r} holds no triangles")
            return None
        unit = _unit_scale(loaded.metadata.get("units"))
        if unit != 1.0:
            loaded.apply_scale(unit)
        return loaded, _mesh_colour(loaded)


def _unit_scale(units: object) -> float:
    """Metres per file unit from trimesh's ``units`` metadata (``"0.0254 * meters"``)."""
    if not isinstance(units, str):
        return 1.0
    text = units.strip().lower()
    if text in ("meters", "meter", "m"):
        return 1.0
    factors = {"millimeters": 1e-3, "mm": 1e-3, "centimeters": 1e-2, "cm": 1e-2,
               "inches": 0.0254, "inch": 0.0254}  # fmt: skip
    if text in factors:
        return factors[text]
    number, _, rest = text.partition("*")
    if rest.strip() in ("meters", "meter"):
        try:
            value = float(number)
        except ValueError:
            return 1.0
        return value if np.isfinite(value) and value > 0 else 1.0
    return 1.0


def _mesh_colour(mesh: Any) -> tuple[float, float, float, float] | None:
    """The mesh file's own main colour (a DAE/OBJ material), or None when it has none."""
    try:
        visual = mesh.visual
        if visual.kind == "texture":
            c = getattr(visual.material, "main_color", None)
        elif visual.kind in ("face", "vertex"):
            c = visual.main_color
        else:
            return None
        if c is None:
            return None
        arr = np.asarray(c, dtype=np.float64).ravel()[:4] / 255.0
        if arr.shape != (4,) or not np.all(np.isfinite(arr)):
            return None
        return tuple(float(x) for x in np.clip(arr, 0.0, 1.0))  # type: ignore[return-value]
    except Exception:  # a colour is a nicety; never let it cost the mesh
        return None


# ---------------------------------------------------------------------- stick model
def _stick_model(robot: Robot, links: set[str]) -> list[Part]:
    """Segment cylinders from each link in ``links`` to its children, joint cylinders."""
    tm = _trimesh()
    joints = [j for j in robot.description.joints if j.parent in robot.links]
    lengths = [float(np.linalg.norm(j.origin[:3, 3])) for j in joints]
    reach = sum(lengths)
    r = max(0.035 * reach, 0.005)
    parts: list[Part] = []
    ball = tm.creation.icosphere(subdivisions=1, radius=r)
    for j, length in zip(joints, lengths, strict=True):
        if j.parent not in links:
            continue
        if length > 1e-9:
            # a cylinder along z of the right length, turned onto the segment direction, with
            # a ball at the far end that rounds off the elbow to the next segment
            cyl = tm.creation.cylinder(radius=r, height=length, sections=16)
            V = np.concatenate([cyl.vertices, ball.vertices + [0.0, 0.0, 0.5 * length]])
            F = np.concatenate([cyl.faces, ball.faces + len(cyl.vertices)])
            T = _z_onto(j.origin[:3, 3] / length)
            T[:3, 3] = 0.5 * j.origin[:3, 3]
            parts.append(_part(j.parent, "frame-model", V, F, T, SEGMENT_RGBA, "dh-link"))
    root = robot.links[0] if robot.links else None
    if root in links:
        # a flat plate under the root frame says where the robot stands
        plate = tm.creation.cylinder(radius=3.0 * r, height=0.8 * r, sections=32)
        T = np.eye(4)
        T[2, 3] = -0.4 * r
        parts.append(_part(root, "frame-model", plate.vertices, plate.faces, T, BASE_RGBA,
                           "dh-link"))  # fmt: skip
    for j in robot.description.joints:
        if j.child not in links or j.type in ("fixed", "floating", "planar"):
            continue
        axis = np.asarray(j.axis, dtype=np.float64)
        n = float(np.linalg.norm(axis))
        if n < 1e-12:
            continue
        joint_cyl = tm.creation.cylinder(radius=1.3 * r, height=3.2 * r, sections=24)
        T = _z_onto(axis / n)
        parts.append(_part(j.child, "frame-model", joint_cyl.vertices, joint_cyl.faces, T,
                           JOINT_RGBA, "dh-joint"))  # fmt: skip
    return parts


def _z_onto(d: NDArray[np.float64]) -> NDArray[np.float64]:
    """A (4, 4) rotation taking +z onto the unit vector d."""
    z = np.array([0.0, 0.0, 1.0])
    T = np.eye(4)
    c = float(np.dot(z, d))
    if c > 1.0 - 1e-12:
        return T
    if c < -1.0 + 1e-12:
        T[:3, :3] = np.diag([1.0, -1.0, -1.0])
        return T
    v = np.cross(z, d)
    s = float(np.linalg.norm(v))
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]]) / s
    T[:3, :3] = np.eye(3) + s * K + (1.0 - c) * (K @ K)
    return T
