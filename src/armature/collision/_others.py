"""A scene's checks with other robots' links as obstacles that move (a controller's cell).

:class:`CellChecker` packs one robot's scene (its links, its objects, its checked pairs)
together with the links of other robots, each placed by a fixed transform from that
robot's scene frame into this one's. Before a check, :meth:`CellChecker.set_other` poses
another robot's links at its configuration in place (one compiled FK, no repacking), so
a control loop can check each arm against the others every cycle. Another robot's link
is named ``"<name>/<link>"``; it is checked against this robot's links only (the other
robot's own pairs are its own checker's business).
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import InputError
from armature.collision._compile import first_call
from armature.collision._pack import Pack, pack
from armature.collision._result import PathHit

if TYPE_CHECKING:
    from armature.collision._scene import Scene

__all__ = ["CellChecker"]

FloatArray = NDArray[np.float64]


def _kernels() -> Any:
    from armature.collision._kernels import _scene

    return _scene


def _single() -> Any:
    from armature.collision._kernels import _single

    return _single


class _Other:
    """Another robot's links inside a checker's pack: its own tree, our pose rows."""

    def __init__(
        self, name: str, scene: Scene, bodies: dict[str, list[Any]], owners: dict[str, str],
        T: FloatArray, P: Pack, o0: int,
    ) -> None:  # fmt: skip
        self.name = name
        self.scene = scene
        self.bodies = bodies  # its links' and held objects' shapes, as packed
        shadow = pack(scene.robot, bodies, {}, [], owners=owners)
        n_ob, n_sh = len(shadow.names), len(shadow.shapes)
        s0 = int(P.ob_i[o0, 1]) if n_ob else 0
        self.rows = (o0, o0 + n_ob)
        T_wr = np.asarray(shadow.T_wr, np.float64).reshape(3, 4)
        T_wr = np.ascontiguousarray((T @ np.vstack([T_wr, [0.0, 0.0, 0.0, 1.0]]))[:3])
        # its links posed by its own tree straight into our rows (views: no copy, no repack)
        self.shadow = dataclasses.replace(
            shadow,
            T_wr=T_wr.reshape(np.shape(shadow.T_wr)),
            W_ob=P.W_ob[o0 : o0 + n_ob],
            W_sh=P.W_sh[s0 : s0 + n_sh],
            W_px=P.W_px[s0 : s0 + n_sh],
            c_sh=P.c_sh[s0 : s0 + n_sh],
            c_ob=P.c_ob[o0 : o0 + n_ob],
            _S=None,
        )
        self.q: FloatArray | None = None
        self.q_bytes = b""  # q's bytes: the same bytes, the same poses
        self.handle: Any = None  # its shadow's kernel handle (see _kernels._single), once posed


class CellChecker:
    """A scene's checks plus other robots' links, posed at their configurations.

    One check at a time: its poses and scratch are its own, unlocked (a controller keeps
    one checker for the cycle and another for the planner thread's pre-checks).

    Args:
        scene: This robot's scene (its links, objects and checked pairs, as they are now).
        others: ``(name, scene, T)`` per other robot: its scene (its links' geometry),
            and ``T`` (4, 4), its scene frame in this scene's frame.

    Raises:
        InputError: A name that is not a non-empty string without ``/``, or that is taken.
    """

    def __init__(self, scene: Scene, others: Sequence[tuple[str, Scene, ArrayLike]] = ()) -> None:
        self.scene = scene
        with scene._lock:  # one state of it: an edit in another thread waits
            objects: dict[str, list[Any]] = dict(scene._objects)
            pairs = list(scene._checked())
            bodies = scene._bodies()
            owners = scene._owners()
        links = list(bodies)
        plan: list[tuple[str, Scene, dict[str, list[Any]], dict[str, str], FloatArray, int]] = []
        n_ob = len(links) + len(objects)
        for name, other, T in others:
            if not isinstance(name, str) or not name or "/" in name:
                raise InputError("name", f"expected a name without '/', got {name!r}")
            with other._lock:  # not nested in the first: two checkers never wait on each other
                o_bodies, o_owners = other._bodies(), other._owners()
            plan.append((name, other, o_bodies, o_owners, np.asarray(T, np.float64), n_ob))
            for link, shapes in o_bodies.items():
                key = f"{name}/{link}"
                if key in objects or key in bodies:
                    raise InputError("name", f"{key!r} is already a link or object of the scene")
                objects[key] = list(shapes)
                pairs.extend((a, key) for a in links)
                n_ob += 1
        self.pack: Pack = pack(scene.robot, bodies, objects, pairs, owners=owners)
        self.others = [_Other(*spec[:4], spec[4], self.pack, spec[5]) for spec in plan]
        self._dof = scene.robot.dof
        self._handle: Any = None  # the pack's kernel handle, made by the first check
        self._check: Any = None  # the single check's kernel for the pack, chosen with it

    # ------------------------------------------------------------------ posing
    def set_other(self, k: int, q: FloatArray) -> None:
        """Pose other robot ``k``'s links at its configuration ``q`` (dof,) [rad | m].

        Raises:
            InputError: q is not that robot's dof of finite values.
        """
        o = self.others[k]
        qq = np.require(q, np.float64, ("C", "W"))
        b = qq.tobytes()  # a cycle's test for "not moved": ~0.2 µs, np.array_equal's ~2 µs
        if b == o.q_bytes:
            return
        K = _single()
        if o.handle is None:
            o.handle = first_call(K.handle, o.shadow.kernel_args())
        if not first_call(K.pose_one, o.handle, qq, o.scene.robot.dof):
            raise InputError("q", f"expected {o.scene.robot.dof} finite joint values, got {q!r}")
        o.q = qq.copy()
        o.q_bytes = b

    # ------------------------------------------------------------------ checks
    def first_hit(self, q: FloatArray, margin: float) -> tuple[str, str] | None:
        """The pair within ``margin`` [m] at ``q`` (this robot's dof,), or ``None``.

        The per-cycle form: one compiled call poses and checks. ``q`` must be a float64
        C-contiguous array (the kernel checks its length and finiteness).

        Raises:
            InputError: q is not this robot's dof of finite values.
        """
        K = _single()
        h = self._handle
        if h is None:
            h = self._handle = first_call(K.handle, self.pack.kernel_args())
            # without non-convex meshes, the check that does not compile the triangle code
            self._check = K.check_one if self.pack.any_inexact else K.check_convex
        if not q.flags.writeable:  # a read-only q is another numba type: a second compile
            q = q.copy()
        p = first_call(self._check, h, q, self._dof, float(margin))
        if p == K.NEEDS_TRIANGLES:
            p = first_call(K.check_one, h, q, self._dof, float(margin))
        if p < 0:
            if p == K.BAD_Q:
                raise InputError("q", f"expected {self._dof} finite joint values, got {q!r}")
            return None
        return self.pack.pair_names(p)

    def path_hit(self, Q: ArrayLike, resolution: float, margin: float) -> PathHit | None:
        """The first configuration along the joint polyline Q within ``margin``, or None.

        As :meth:`Scene.check_path` (steps of at most ``resolution`` in every joint,
        waypoints included; the fraction by the largest joint travel).
        """
        from armature.collision._scene import Scene

        arr = np.ascontiguousarray(np.atleast_2d(np.asarray(Q, np.float64)))
        steps = Scene.path_samples(arr, float(resolution))
        X = np.ascontiguousarray(steps[:, 1:])
        P = self.pack
        K = _kernels()
        status = np.empty(len(X), dtype=np.int64)
        K.check_batch(P.kernel_args(), X, float(margin), status)
        k_hit, pair = -1, None
        for k in range(len(X)):
            if status[k] == K.FREE:
                continue
            pair = self.first_hit(X[k], margin)
            if pair is not None:
                k_hit = k
                break
        if pair is None:
            return None
        q = X[k_hit]
        seg_len = np.abs(np.diff(arr, axis=0)).max(axis=1) if len(arr) > 1 else np.zeros(0)
        total = float(seg_len.sum())
        seg = int(steps[k_hit, 0])
        done = float(seg_len[:seg].sum()) if seg else 0.0
        if seg < len(seg_len) and seg_len[seg] > 0:
            done += float(np.abs(q - arr[seg]).max())
        fraction = min(1.0, done / total) if total > 0 else 0.0
        return PathHit(q=q.copy(), segment=seg, fraction=fraction, a=pair[0], b=pair[1])

    def planning_scene(self) -> Scene:
        """A copy of the scene with each other robot's links as fixed objects where posed."""
        sc = copy.deepcopy(self.scene)
        P = self.pack
        for o in self.others:
            if o.q is None:
                continue
            a0 = o.rows[0]
            for i, link in enumerate(o.shadow.names):
                W = np.vstack([P.W_ob[a0 + i], [0.0, 0.0, 0.0, 1.0]])
                shapes = o.bodies[link]
                sc.add_shapes(f"{o.name}/{link}", [s.moved(W) for s in shapes])
        return sc
