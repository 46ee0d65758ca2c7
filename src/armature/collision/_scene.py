"""``Scene``: a robot's collision geometry, the obstacles around it, and the exact checks."""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import functools
import math
import os
import threading
import warnings
import weakref
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import FrameError, GeometryWarning, InputError
from armature._frozen_attrs import StrictAttributes
from armature.collision._compile import first_call
from armature.collision._pack import Pack, pack
from armature.collision._result import Contact, PathHit
from armature.collision._robot_shapes import adjacent_pairs, robot_shapes
from armature.collision._shapes import Shape, box, capsule, cylinder, mesh_shape, sphere

if TYPE_CHECKING:
    from armature.model import Robot

__all__ = ["Scene"]

_F = TypeVar("_F", bound=Callable[..., Any])


def _locked(fn: _F) -> _F:
    @functools.wraps(fn)
    def run(self: Scene, *args: Any, **kw: Any) -> Any:
        with self._lock:
            return fn(self, *args, **kw)

    return run  # type: ignore[return-value]


def _edit(fn: _F) -> _F:
    """An edit: made under the scene's lock, its watchers told after the lock is released.

    Under the lock, so that a check packing the scene in another thread (a viewer's, a
    planner's) never keeps a pack from before the edit. The watchers outside it: a viewer
    redraws under its own lock, which its thread may hold while it waits for a check.
    """

    @functools.wraps(fn)
    def run(self: Scene, *args: Any, **kw: Any) -> Any:
        with self._lock:
            before = self._version
            out = fn(self, *args, **kw)
            changed = self._version != before and not self._deferred
            watchers = list(self._watchers) if changed else []
        _tell(self, watchers)
        return out

    return run  # type: ignore[return-value]


def _tell(scene: Scene, watchers: list[Any]) -> None:
    # every watcher is told, even after one fails (a controller whose loop died): the
    # first failure is raised afterwards, the edit made
    failed: BaseException | None = None
    for w in watchers:
        try:
            w._scene_changed(scene)
        except Exception as exc:  # noqa: BLE001 - raised once the others are told
            failed = failed or exc
    if failed is not None:
        raise failed


def _kernels() -> Any:
    from armature.collision._kernels import _scene

    return _scene


_SINGLE: Any = None


def _single() -> Any:
    # the single-configuration kernels, imported once (a per-call import costs ~0.3 µs)
    global _SINGLE
    if _SINGLE is None:
        from armature.collision._kernels import _single as mod

        _SINGLE = mod
    return _SINGLE


_ndarray = np.ndarray
_F64 = np.dtype(np.float64)
_INF = float("inf")
_BAD_Q = -2  # _kernels._single.BAD_Q (not imported here: it would load numba at import)


class Scene(StrictAttributes, seal_after_init=True):
    """A robot's URDF collision geometry and the obstacles of its cell; exact checks.

    The world frame is the frame ``robot.fk`` reports poses in (the robot's base frame,
    base transform applied). Every link's ``<collision>`` elements are checked: boxes,
    cylinders, spheres and capsules exactly; meshes (STL, OBJ, DAE, scaled) as their
    convex hull when the mesh is convex, else by their triangles (the hull first, as a
    conservative cull; all compiled). Skipped pairs: links one joint apart (through links without
    geometry), the robot's SRDF ``disable_collisions`` pairs, and :meth:`allow`-ed ones.

    Args:
        robot: The robot (``Robot.from_urdf(..., srdf=...)`` brings the SRDF's pairs).
        srdf: An SRDF file whose ``disable_collisions`` pairs to skip as well.
        package_roots: Folders for ``package://`` mesh URIs, besides those the URDF was
            read with.
        self_collision: Check the robot's links against each other.
        meshes: ``"exact"`` (default): a non-convex mesh is checked by its triangles where
            its hull is within reach. ``"hull"``: every mesh counts as its convex hull, a
            conservative approximation (never misses a contact; may report one up to the
            hull's excess away) that checks much faster — an explicit choice, e.g. for
            planning with the UR5's meshes.

    Raises:
        URDFError: The SRDF is malformed or names a link the robot lacks.

    Warns:
        GeometryWarning: Per mesh that cannot be read (as the viewer), and once when no
            SRDF names a pair and some non-adjacent links touch at the zero configuration
            (those pairs are skipped, as MoveIt's setup assistant would).
    """

    def __init__(
        self,
        robot: Robot,
        *,
        srdf: str | os.PathLike[str] | None = None,
        package_roots: Sequence[str | os.PathLike[str]] = (),
        self_collision: bool = True,
        meshes: str = "exact",
    ) -> None:
        from armature.model import Robot

        if not isinstance(robot, Robot):
            raise InputError("robot", f"expected an armature Robot, got {type(robot).__name__}")
        if srdf is not None:
            robot = robot.with_srdf(Path(srdf))
        if meshes not in ("exact", "hull"):
            raise InputError("meshes", f"expected 'exact' or 'hull', got {meshes!r}")
        self._meshes = meshes
        self._robot = robot
        self._links = {
            name: [self._as_configured(s) for s in shapes]
            for name, shapes in robot_shapes(
                robot, tuple(str(Path(p)) for p in package_roots)
            ).items()
        }
        self._objects: dict[str, list[Shape]] = {}
        # objects the robot holds (attach): name -> (link, shapes in the link's frame, the
        # links it may touch: the holding link and the given touch links)
        self._held: dict[str, tuple[str, list[Shape], frozenset[str]]] = {}
        self._allowed: set[frozenset[str]] = set()
        self._self = bool(self_collision)
        self._adjacent = adjacent_pairs(robot, set(self._links))
        self._disabled = {frozenset(p) for p in robot.disabled_collisions}
        self._pack: Pack | None = None
        # (pack, its kernel handle, the single check's kernel for it): single-configuration
        # checks in one compiled call
        self._handle: tuple[Pack, Any, Any] | None = None
        # the queries pose the scene into shared work arrays: one at a time (a viewer's
        # thread and the user's program may ask together)
        self._lock = threading.RLock()
        # the arms this scene is attached to (``arm.scene``): told of every change, so a
        # controller never checks against an outdated copy (its loop holds its own)
        self._watchers: weakref.WeakSet[Any] = weakref.WeakSet()
        self._version = 0  # changes made since construction (a recorder's cue to rewrite)
        self._deferred = 0  # open editing() blocks: the watchers are told when the last ends
        if not self._disabled and self._self:
            self._skip_touching_at_zero()

    # ------------------------------------------------------------------ contents
    @property
    def robot(self) -> Robot:
        """The robot whose links are checked."""
        return self._robot

    @property
    def links(self) -> tuple[str, ...]:
        """Links that carry collision geometry, root first."""
        return tuple(self._links)

    @property
    def objects(self) -> tuple[str, ...]:
        """Names of the scene's obstacles in the world, in the order they were added."""
        return tuple(self._objects)

    @property
    def held(self) -> dict[str, str]:
        """The objects the robot holds (:meth:`attach`): name -> the link holding it."""
        return {n: h[0] for n, h in self._held.items()}

    @property
    def allowed(self) -> tuple[tuple[str, str], ...]:
        """Pairs skipped by :meth:`allow` (not counting adjacent or SRDF pairs)."""
        return tuple(tuple(sorted(p)) for p in self._allowed)  # type: ignore[misc]

    @property
    def pairs(self) -> tuple[tuple[str, str], ...]:
        """Every pair checked: link-link (self) and link-object, in check order."""
        P = self._packed()
        return tuple(P.pair_names(p) for p in range(len(P.pairs)))

    def shapes(self, name: str) -> tuple[Shape, ...]:
        """The shapes of a link or a held object (its link's frame), or an object (world)."""
        if name in self._links:
            return tuple(self._links[name])
        if name in self._objects:
            return tuple(self._objects[name])
        if name in self._held:
            return tuple(self._held[name][1])
        raise FrameError(name, [*self._links, *self._objects, *self._held], argument="name",
                         what="link or object")  # fmt: skip

    @property
    def meshes(self) -> str:
        """``"exact"`` or ``"hull"``: how non-convex meshes are checked (see the class)."""
        return self._meshes

    def _as_configured(self, s: Shape) -> Shape:
        if self._meshes == "hull" and s.mesh is not None:
            return dataclasses.replace(s, mesh=None, source=s.source + " (hull)")
        return s

    @_edit
    def _add(self, name: str, shapes: list[Shape]) -> None:
        if not isinstance(name, str) or not name:
            raise InputError("name", f"expected a non-empty string, got {name!r}")
        if name in self._links or name in self._objects or name in self._held:
            raise InputError("name", f"{name!r} is already a link or object of the scene")
        self._objects[name] = [self._as_configured(s) for s in shapes]
        self._changed()

    def add_box(self, name: str, size: ArrayLike, pose: ArrayLike | None = None) -> None:
        """Add a box of edge lengths ``size`` (x, y, z) [m], centred on ``pose`` (4, 4)."""
        self._add(name, [box(size, pose)])

    def add_sphere(self, name: str, radius: float, pose: ArrayLike | None = None) -> None:
        """Add a sphere of ``radius`` [m] centred on ``pose``'s origin."""
        self._add(name, [sphere(radius, pose)])

    def add_cylinder(
        self, name: str, radius: float, length: float, pose: ArrayLike | None = None
    ) -> None:
        """Add a cylinder [m] along ``pose``'s z axis, centred on it (as URDF)."""
        self._add(name, [cylinder(radius, length, pose)])

    def add_capsule(
        self, name: str, radius: float, length: float, pose: ArrayLike | None = None
    ) -> None:
        """Add a capsule: a ``length`` [m] segment along ``pose``'s z, swept by ``radius``."""
        self._add(name, [capsule(radius, length, pose)])

    def add_mesh(
        self,
        name: str,
        path: str | os.PathLike[str],
        pose: ArrayLike | None = None,
        scale: float | ArrayLike = 1.0,
    ) -> None:
        """Add a mesh file (STL, OBJ, DAE, PLY) posed at ``pose``, scaled per axis.

        Raises:
            InputError: The file cannot be read or holds no triangles (names the file).
        """
        from armature._extras import require

        tm = require("trimesh", "collision", "reading mesh files")
        s = np.broadcast_to(np.asarray(scale, dtype=np.float64), (3,))
        if not np.all(np.isfinite(s)) or np.any(s == 0):
            raise InputError("scale", f"expected finite non-zero scales, got {scale!r}")
        try:
            mesh = tm.load(str(path), force="mesh")
        except Exception as e:  # trimesh raises anything from a bad file
            raise InputError("path", f"cannot read mesh {str(path)!r}: {e}") from None
        if not isinstance(mesh, tm.Trimesh) or len(mesh.faces) == 0:
            raise InputError("path", f"mesh {str(path)!r} holds no triangles")
        v = np.asarray(mesh.vertices, dtype=np.float64) * s
        f = np.asarray(mesh.faces, dtype=np.int64)
        if np.prod(np.sign(s)) < 0:
            f = f[:, ::-1]  # a mirroring scale turns the faces inside out
        self._add(name, [mesh_shape(v, f, pose, source=f"mesh:{path}")])

    def add_points(self, name: str, xyz: ArrayLike, radius: float = 0.005) -> None:
        """Add a point cloud (N, 3) [m], each point a sphere of ``radius`` [m]."""
        try:
            p = np.asarray(xyz, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError("xyz", "expected points of shape (N, 3)") from None
        if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0 or not np.all(np.isfinite(p)):
            raise InputError("xyz", f"expected finite points of shape (N, 3), got {p.shape}")
        base = sphere(radius)
        shapes = []
        for x in p:
            T = np.eye(4)
            T[:3, 3] = x
            shapes.append(base.moved(T))
        self._add(name, shapes)

    def add_shapes(self, name: str, shapes: Iterable[Shape]) -> None:
        """Add an object made of several :class:`Shape` (world frame)."""
        got = list(shapes)
        if not got or not all(isinstance(s, Shape) for s in got):
            raise InputError("shapes", "expected one or more armature.collision.Shape")
        self._add(name, got)

    @contextlib.contextmanager
    def editing(self) -> Iterator[Scene]:
        """Make several edits that attached arms and viewers are sent once, at the end.

        Each edit of an attached scene sends the whole scene to the controller's loop
        before it returns (tens of ms for a Panda with its meshes); in a ``with
        scene.editing():`` block they are sent together when the block ends (even by an
        exception), and the loop checks the scene as it was before the block until then.
        Checks of the scene itself see every edit at once, as always.
        """
        with self._lock:
            self._deferred += 1
            before = self._version
        try:
            yield self
        finally:
            with self._lock:
                self._deferred -= 1
                changed = self._version != before and not self._deferred
                watchers = list(self._watchers) if changed else []
            _tell(self, watchers)

    @_edit
    def set_pose(self, name: str, pose: ArrayLike) -> None:
        """Move object ``name``: its shapes keep their offsets to the object's first pose."""
        if name in self._held:
            raise InputError("name", f"{name!r} is held by {self._held[name][0]}: detach it first")
        if name not in self._objects:
            raise FrameError(name, self._objects, argument="name", what="object")
        from armature._checks import as_pose

        T = as_pose(pose, "pose")
        shapes = self._objects[name]
        T0 = shapes[0].T
        rel = T @ np.linalg.inv(T0)
        self._objects[name] = [s.moved(rel) for s in shapes]
        self._changed()

    @_edit
    def remove(self, name: str) -> None:
        """Remove object ``name``, held or not (and the allowed pairs that name it)."""
        if name in self._held:
            del self._held[name]
        elif name in self._objects:
            del self._objects[name]
        else:
            raise FrameError(name, [*self._objects, *self._held], argument="name", what="object")
        self._allowed = {p for p in self._allowed if name not in p}
        self._changed()

    @_edit
    def allow(self, a: str, b: str) -> None:
        """Skip the pair (a, b): two links, or a link and an object (an allowed contact)."""
        self._allowed.add(self._pair(a, b))
        self._changed()

    @_edit
    def disallow(self, a: str, b: str) -> None:
        """Check the pair (a, b) again after :meth:`allow` (adjacent and SRDF pairs too).

        A held object and one of the links it may touch (its holding link, its
        ``touch_links``): that link is no longer one it may touch.
        """
        p = self._pair(a, b)
        self._allowed.discard(p)
        self._adjacent.discard(p)
        self._disabled.discard(p)
        for held, other in ((a, b), (b, a)):
            if held in self._held:
                link, shapes, touch = self._held[held]
                self._held[held] = (link, shapes, touch - {other})
        self._changed()

    @_edit
    def attach(
        self, name: str, link: str, q: ArrayLike, *, touch_links: Iterable[str] = ()
    ) -> None:
        """Let ``link`` hold object ``name`` (a grasped part) as it is placed at ``q``.

        As MoveIt's attached objects: from now on the object moves with the link, and it is
        checked against the scene's objects and, with self-collision on, the robot's links,
        except the holding link and ``touch_links`` (the fingers that grasp it). Its
        allowed pairs stay allowed. An attached arm, the planner and the viewer see it.

        Args:
            name: An object of the scene.
            link: Any link of the robot (with collision geometry or not).
            q: The configuration (dof,) [rad | m] the object is taken at: it keeps its pose
                relative to ``link`` there.
            touch_links: Links that may touch it.

        Raises:
            FrameError: Not an object of the scene, or not a link of the robot.
            InputError: q is not the robot's dof of finite values.
        """
        if name not in self._objects:
            raise FrameError(name, [*self._objects], argument="name", what="object")
        if isinstance(touch_links, str):  # else each of its letters is taken for a link
            raise InputError("touch_links", f"expected a list of link names, got {touch_links!r}")
        links = self._robot.links
        touch = {link, *touch_links}
        for n, arg in ((link, "link"), *((t, "touch_links") for t in touch - {link})):
            if n not in links:
                raise FrameError(n, links, argument=arg)
        T = self._robot.fk_all(self._q(q))[link]
        inv = np.asarray(np.linalg.inv(T), dtype=np.float64)
        self._held[name] = (link, [s.moved(inv) for s in self._objects.pop(name)], frozenset(touch))
        self._changed()

    @_edit
    def detach(self, name: str, q: ArrayLike) -> None:
        """Put held object ``name`` back into the world where its link holds it at ``q``.

        Raises:
            FrameError: Not a held object.
            InputError: q is not the robot's dof of finite values.
        """
        if name not in self._held:
            raise FrameError(name, [*self._held], argument="name", what="held object")
        T = self._robot.fk_all(self._q(q))[self._held[name][0]]
        link, shapes, _ = self._held.pop(name)
        self._objects[name] = [s.moved(T) for s in shapes]
        self._changed()

    def _watch(self, w: Any) -> None:
        """Tell ``w._scene_changed(self)`` of every edit from now on (an arm, a viewer)."""
        with self._lock:  # an edit in another thread lists the watchers under it
            self._watchers.add(w)

    def _unwatch(self, w: Any) -> None:
        with self._lock:
            self._watchers.discard(w)

    def _changed(self) -> None:
        # every edit (@_edit) ends here: the packed copy is stale, and so are the
        # controller loops' copies of this scene (each watcher is told once it returns)
        self._pack = None
        self._version += 1

    def _pair(self, a: str, b: str) -> frozenset[str]:
        names = [*self._robot.links, *self._objects, *self._held]
        for n, arg in ((a, "a"), (b, "b")):
            if n not in names:
                raise FrameError(n, names, argument=arg, what="link or object")
        if a == b:
            raise InputError("b", f"a pair needs two names, got {a!r} twice")
        # objects meet objects only when one is held and the other is not
        for group, what in ((self._objects, "objects"), (self._held, "held objects")):
            if a in group and b in group:
                raise InputError("b", f"{a!r} and {b!r} are both {what}: they are never checked")
        return frozenset((a, b))

    def __getstate__(self) -> dict[str, Any]:
        with self._lock:  # a snapshot: an edit in another thread waits (or comes first)
            state = dict(self.__dict__)
            for k in ("_objects", "_held", "_allowed", "_adjacent", "_disabled"):
                state[k] = copy.copy(state[k])
        state["_lock"] = None
        state["_pack"] = None  # rebuilt on first use: the work arrays are not shared
        state["_handle"] = None
        state["_watchers"] = None  # the arms watch this scene, not its copies
        state["_deferred"] = 0
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.__dict__["_lock"] = threading.RLock()
        self.__dict__["_watchers"] = weakref.WeakSet()

    def __deepcopy__(self, memo: dict[int, Any]) -> Scene:
        # the robot is immutable: shared, not copied. A copy's arrays are writable, another
        # type to numba: every compiled check would compile again for the copy (seconds)
        memo[id(self._robot)] = self._robot
        new = self.__class__.__new__(self.__class__)
        memo[id(self)] = new
        new.__setstate__(copy.deepcopy(self.__getstate__(), memo))
        return new

    # ------------------------------------------------------------------ packing
    def _checked(self) -> list[tuple[str, str]]:
        links = list(self._links)
        skip = self._allowed | self._adjacent | self._disabled
        out = []
        if self._self:
            for i, a in enumerate(links):
                for b in links[i + 1 :]:
                    if frozenset((a, b)) not in skip:
                        out.append((a, b))
            for h, (_, _, touch) in self._held.items():
                out += [(a, h) for a in links if a not in touch and frozenset((a, h)) not in skip]
        for o in self._objects:
            for a in [*links, *self._held]:
                if frozenset((a, o)) not in skip:
                    out.append((a, o))
        return out

    def _bodies(self) -> dict[str, list[Shape]]:
        """What moves with the robot: its links' shapes, then the held objects' (link frames)."""
        return {**self._links, **{n: h[1] for n, h in self._held.items()}}

    def _owners(self) -> dict[str, str]:
        """The link whose frame each held object's shapes are in."""
        return {n: h[0] for n, h in self._held.items()}

    def _packed(self) -> Pack:
        if self._pack is None:
            self._pack = pack(self._robot, self._bodies(), self._objects, self._checked(),
                              owners=self._owners())  # fmt: skip
        return self._pack

    def _skip_touching_at_zero(self) -> None:
        # no SRDF: pairs that touch at the reference configuration are part of the design
        # (a wrist whose links share a joint), not collisions; MoveIt's assistant skips them
        q0 = np.clip(np.zeros(self._robot.dof), self._robot.lower, self._robot.upper)
        touching = sorted(
            tuple(sorted((c.a, c.b)))
            for c in self.contacts(q0)
            if c.a in self._links and c.b in self._links
        )
        if touching:
            self._disabled |= {frozenset(p) for p in touching}
            self._pack = None
            names = ", ".join(f"{a}-{b}" for a, b in touching)
            warnings.warn(
                GeometryWarning(
                    f"links touch at the zero configuration and no SRDF says whether they may: "
                    f"{names}",
                    file=self._robot.description.source,
                    link=touching[0][0],
                    consequence="those pairs are not checked (give an SRDF to decide)",
                ),
                stacklevel=3,
            )

    # ------------------------------------------------------------------ queries
    def _q(self, q: ArrayLike, argument: str = "q") -> NDArray[np.float64]:
        from armature.kinematics._fk import as_q

        return as_q(self._robot, q, argument)

    def _handled(self) -> tuple[Pack, Any, Any]:
        """The pack, its handle for :mod:`._kernels._single`, and its single check's kernel.

        Rebuilt with the pack. The kernel is ``check_convex`` where no pair can reach
        triangles: a first check of such a scene does not compile the triangle code.
        """
        P = self._packed()
        h = self._handle
        if h is None or h[0] is not P:
            K = _single()
            check = K.check_one if P.any_inexact else K.check_convex
            h = self._handle = (P, first_call(K.handle, P.kernel_args()), check)
        return h

    def _one(self, q: Any) -> NDArray[np.float64] | None:
        """The argument itself when the kernels take it as it is (float64 (dof,) C, writable)."""
        if q.__class__ is _ndarray and q.dtype is _F64 and q.ndim == 1:
            f = q.flags
            if f.c_contiguous and f.writeable:
                return q  # type: ignore[no-any-return]
        return None

    def _pose(self, P: Pack, q: NDArray[np.float64]) -> None:
        # writable: a read-only q is another numba type (every kernel compiled twice)
        first_call(_kernels().pose_robot, P.kernel_args(), np.require(q, np.float64, ("C", "W")))

    def _distance_rows(
        self, P: Pack, cutoff: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        K = _kernels()
        cap = 256
        while True:
            out = np.empty((cap, 4))
            wit = np.empty((cap, 6))
            n = first_call(K.distances, P.kernel_args(), float(cutoff), out, wit)
            if n <= cap:
                return out[:n], wit[:n]
            cap = n

    def in_collision(self, q: ArrayLike, margin: float = 0.0) -> Any:
        """Whether any checked pair is within ``margin`` [m] (touching counts).

        Args:
            q: (dof,) one configuration, or (N, dof) a batch.
            margin: Padding [m]: pairs closer than this count as colliding.

        Returns:
            bool, or (N,) bool for a batch.

        Raises:
            InputError: q of the wrong shape or with a non-finite entry; a margin that is
                not a finite distance >= 0.
        """
        if margin.__class__ is not float or not 0.0 <= margin < _INF:
            margin = _margin(margin)
        one = self._one(q)
        # the lock inline, not by @_locked: its wrapper is ~0.5 µs of a ~7 µs check
        with self._lock:
            if one is None:
                arr = self._q(q)
                if arr.ndim != 1:
                    return self._check_batch(arr, margin)
                one = np.require(arr, np.float64, ("C", "W"))
            # one call poses and checks, and checks q itself (shape, finiteness)
            K = _single()
            _, h, check = self._handled()
            got = first_call(check, h, one, self._robot.dof, margin)
            if got == K.NEEDS_TRIANGLES:
                got = first_call(K.check_one, h, one, self._robot.dof, margin)
        if got == _BAD_Q:
            self._q(q)  # raises the named error
        return got >= 0

    def _check_batch(self, arr: NDArray[np.float64], margin: float) -> NDArray[np.bool_]:
        from armature.collision._kernels import _block

        P = self._packed()
        status = np.empty(len(arr), dtype=np.int64)
        if len(arr):
            # writable: a read-only batch is another numba type (its kernels compiled twice)
            Q = np.require(arr, np.float64, ("C", "W"))
            # blocks of configurations decided by spheres, the rest exactly (_kernels._block)
            first_call(_block.check_block, P.kernel_args(), P.block_args(), Q, margin, status)
        return status == _block.HIT

    def distance(self, q: ArrayLike) -> Any:
        """Minimum distance [m] over the checked pairs; ``<= 0`` in contact.

        Exact for the URDF's geometry while apart. In contact the value is <= 0: the
        swept radii's overlap for spheres and capsules whose cores stay apart, else 0
        (no penetration depth is computed).

        Args:
            q: (dof,) or (N, dof).

        Returns:
            float, or (N,) for a batch; ``inf`` when nothing is checked.

        Raises:
            InputError: q of the wrong shape or with a non-finite entry.
        """
        one = self._one(q)
        if one is None:
            arr = self._q(q)
            if arr.ndim == 2:
                return np.array([self.distance(x) for x in arr])
            one = np.require(arr, np.float64, ("C", "W"))
        with self._lock:  # inline, as in_collision's
            K = _single()
            ok, d = first_call(K.distance_one, self._handled()[1], one, self._robot.dof)
        if not ok:
            self._q(q)  # raises the named error
        return d

    @_locked
    def contacts(self, q: ArrayLike, margin: float = 0.0) -> list[Contact]:
        """The pairs in contact or within ``margin`` [m] at one configuration, closest first.

        Returns:
            One :class:`Contact` per pair of names (its closest shapes), sorted by distance.
        """
        margin = _margin(margin)
        arr = self._q(q)
        if arr.ndim != 1:
            raise InputError("q", "contacts takes one configuration")
        P = self._packed()
        self._pose(P, arr)
        rows, wit = self._distance_rows(P, margin)
        best: dict[int, Contact] = {}
        for (p, _, _, d), w in zip(rows, wit, strict=True):
            pa, pb = w[:3], w[3:]
            if d > margin:
                continue
            a, b = P.pair_names(int(p))
            c = Contact(a, b, float(d), np.array(pa), np.array(pb))
            if int(p) not in best or d < best[int(p)].distance:
                best[int(p)] = c
        return sorted(best.values(), key=lambda c: c.distance)

    @_locked
    def check_path(
        self,
        Q: ArrayLike,
        resolution: float = 0.01,
        margin: float = 0.0,
        *,
        continuous: bool = True,
    ) -> PathHit | None:
        """The first colliding configuration along a joint path, or ``None`` if it is free.

        Certified (``continuous``): every point of each straight segment is answered, not
        only samples, by conservative advancement (a distance query bounds how far the
        links can move before they could touch, and the check jumps that far; see
        ``docs/collision.md``): the hit is the first configuration within ``margin``
        (to within 1 µm of motion). Sampled: each segment is checked at steps of at most
        ``resolution`` [rad | m] in every joint, waypoints included.

        Args:
            Q: (M, dof) waypoints (M >= 1).
            resolution: Largest joint step between checked configurations (certified:
                the step below which a non-convex mesh's triangles are worth computing).
            margin: Padding [m], as for :meth:`in_collision`.
            continuous: Certified (True, the default) or sampled (False). Certified is
                the faster too, the UR5's exact meshes included since their distances go
                by the trees (its planned paths 4.5 against 6.0 ms, random segments 1.9
                against 3.6 ms).

        Returns:
            A :class:`PathHit` (configuration, segment, fraction of the path, pair) or None.
        """
        resolution = _resolution(resolution)
        margin = _margin(margin)
        continuous = _continuous(continuous)
        arr = self._q(Q, "Q")
        if arr.ndim == 1:
            arr = arr[None]
        P = self._packed()
        T = self._terms(P, continuous)
        if T is not None:
            got, q = self._advance_hit(P, T, arr, resolution, margin)
            if got is None:
                return None
            seg, pair = got
        else:
            steps = self.path_samples(arr, resolution)
            hits = self.in_collision(steps[:, 1:], margin)
            if not np.any(hits):
                return None
            k = int(np.argmax(hits))
            q = np.ascontiguousarray(steps[k, 1:])
            p = first_call(_single().check_one, self._handled()[1], q, self._robot.dof, margin)
            pair = P.pair_names(p) if p >= 0 else ("", "")
            seg = int(steps[k, 0])
        seg_len = np.abs(np.diff(arr, axis=0)).max(axis=1) if len(arr) > 1 else np.zeros(0)
        total = float(seg_len.sum())
        done = float(seg_len[:seg].sum()) if seg else 0.0
        if seg < len(seg_len) and seg_len[seg] > 0:
            done += float(np.abs(q - arr[seg]).max())
        fraction = done / total if total > 0 else 0.0
        return PathHit(q=q.copy(), segment=seg, fraction=fraction, a=pair[0], b=pair[1])

    def _terms(self, P: Pack, continuous: bool) -> tuple[Any, ...] | None:
        """The pairs' rate terms for certified checks, or None for sampled ones."""
        from armature.collision._advance import terms

        if not continuous:
            return None
        T = terms(P, self._robot)
        return T if T[3].shape[0] > 0 else None

    def _advance_hit(
        self, P: Pack, T: tuple[Any, ...], Q: NDArray[np.float64], resolution: float,
        margin: float,
    ) -> tuple[tuple[int, tuple[str, str]] | None, NDArray[np.float64]]:  # fmt: skip
        """((segment, pair) of the first contact along Q, or None), its configuration."""
        from armature.collision._kernels import _advance

        hit = np.empty(3, dtype=np.int64)
        q = np.empty(self._robot.dof)
        counter = np.array([0, 2**62], dtype=np.int64)
        seg, s = first_call(_advance.path_hit, P.kernel_args(), T, np.require(Q, None, ("C", "W")),
                            float(margin), float(resolution), hit, q, counter)  # fmt: skip
        if seg < 0:
            return None, q
        return (int(seg), P.pair_names(int(hit[0]))), q

    @staticmethod
    def path_samples(Q: NDArray[np.float64], resolution: float) -> NDArray[np.float64]:
        """Configurations along the polyline Q at joint steps <= resolution.

        Returns (K, 1 + dof): the segment index, then the configuration.
        """
        rows = []
        for i in range(len(Q) - 1):
            n = max(1, int(np.ceil(np.abs(Q[i + 1] - Q[i]).max() / resolution)))
            s = np.arange(n)[:, None] / n
            pts = Q[i] + s * (Q[i + 1] - Q[i])
            rows.append(np.hstack([np.full((n, 1), float(i)), pts]))
        rows.append(np.hstack([[max(len(Q) - 2, 0)], Q[-1]])[None])
        return np.vstack(rows)

    def __repr__(self) -> str:
        return (
            f"Scene({self._robot.name!r}: {len(self._links)} links with geometry, "
            f"{len(self._objects)} objects, {len(self._held)} held, "
            f"{len(self._checked())} pairs checked)"
        )


def _margin(margin: Any) -> float:
    try:
        m = float(margin)
    except (TypeError, ValueError):
        raise InputError("margin", f"expected a distance [m], got {margin!r}") from None
    if not math.isfinite(m) or m < 0:
        raise InputError("margin", f"expected a finite distance >= 0 [m], got {margin!r}")
    return m


def _continuous(continuous: Any) -> bool:
    # True or False only: None meant "the default" before certified edges were the
    # default everywhere, and taken as falsy it would silently sample
    if not isinstance(continuous, bool | np.bool_):
        raise InputError("continuous", f"expected True or False, got {continuous!r}")
    return bool(continuous)


def _resolution(resolution: Any) -> float:
    try:
        r = float(resolution)
    except (TypeError, ValueError):
        raise InputError("resolution", f"expected a joint step, got {resolution!r}") from None
    if not math.isfinite(r) or r <= 0:
        raise InputError("resolution", f"expected a finite step > 0, got {resolution!r}")
    return r
