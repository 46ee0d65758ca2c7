"""The :class:`Robot`: an immutable, compiled kinematic model.

A Robot is built from a :class:`~armature.model._description.Description` (parsed URDF or
built from a DH table), a base link and an optional tip link. It owns the compiled arrays
the kernels use; its methods are thin faces over ``armature.kinematics`` functions.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature import kinematics as _kin
from armature._checks import as_pose
from armature._errors import FrameError, InputError
from armature.model._compile import (
    ActiveJoint,
    Segment,
    Tree,
    _unbounded_max,
    active_joints,
    build_segments,
    build_tree,
    describe_active,
    joint_motion,
    pack_chain,
    segment_drive,
)
from armature.model._description import Description, Joint, readonly

_T = TypeVar("_T")

if TYPE_CHECKING:
    from armature.model._dh import DH

__all__ = ["MimicJoint", "Robot"]

_EYE = readonly(np.eye(4))


@dataclass(frozen=True, slots=True)
class MimicJoint:
    """A joint that follows an active one: ``q_joint = multiplier * q[source] + offset``."""

    name: str
    source: int
    multiplier: float
    offset: float
    lower: float
    upper: float
    velocity: float
    acceleration: float


def _check_pose(T: ArrayLike, argument: str) -> NDArray[np.float64]:
    arr = as_pose(T, argument)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, slots=True, eq=False)
class Robot:
    """An immutable robot model: a chain (base → tip) or a whole tree.

    Build with :meth:`from_urdf`, :meth:`from_dh` or :meth:`from_description`. The active
    joints (``joint_names``, length ``dof``) are the movable, non-mimic joints of the chain
    from ``base_link`` to ``tip_link`` (every such joint of the tree when there is no tip).
    Joints off the chain are held at 0. Floating joints take six entries of q
    ``(x, y, z, roll, pitch, yaw)`` and planar joints three ``(x, y, theta)``, named
    ``"<joint>/<component>"``.

    Attributes:
        description: The robot description it was compiled from.
        base_link: Link whose frame poses are expressed in (before ``base``).
        tip_link: Link whose pose :meth:`fk` returns, or ``None`` for a tree.
        name: Robot name.
    """

    description: Description
    base_link: str
    tip_link: str | None
    name: str
    _tree: Tree = field(repr=False)
    _active: tuple[ActiveJoint, ...] = field(repr=False)
    _mimics: tuple[MimicJoint, ...] = field(repr=False)
    _qidx: NDArray[np.int64] = field(repr=False)
    _mult: NDArray[np.float64] = field(repr=False)
    _offset: NDArray[np.float64] = field(repr=False)
    _base: NDArray[np.float64] = field(repr=False)
    _tool: NDArray[np.float64] = field(repr=False)
    _chain: NDArray[np.float64] | None = field(repr=False)
    _chains: dict[tuple[str, bool], NDArray[np.float64]] = field(repr=False)
    _derived: dict[str, Any] = field(repr=False)
    _lower: NDArray[np.float64] = field(repr=False)
    _upper: NDArray[np.float64] = field(repr=False)
    _qshape: tuple[int] = field(repr=False)
    _jshape: tuple[int, int] = field(repr=False)
    _named: Mapping[str, NDArray[np.float64]] = field(repr=False)
    _T_root_base: NDArray[np.float64] = field(repr=False)
    _disabled: tuple[tuple[str, str], ...] = field(default=(), repr=False)

    def __setstate__(self, state: list[Any]) -> None:
        """Unpickle as built: pickle returns arrays writable, and the robot's are read-only.

        A writable array is another numba type than a read-only one: a robot sent to
        another process (the real-clock loop's, a reach-map worker's) would compile every
        kernel it is passed to once more there.
        """
        for f, value in zip(fields(self), state, strict=True):
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            elif f.name in ("_named", "_chains"):
                for a in value.values():
                    if isinstance(a, np.ndarray):
                        a.setflags(write=False)
            object.__setattr__(self, f.name, value)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_description(
        cls,
        desc: Description,
        *,
        tip: str | None = None,
        base: str | None = None,
        base_transform: ArrayLike | None = None,
        tool: ArrayLike | None = None,
        named_positions: Mapping[str, ArrayLike] | None = None,
    ) -> Robot:
        """Compile a description.

        Args:
            desc: The description.
            tip: Tip link of the chain; default: the only leaf, or none for a tree.
            base: Base link (an ancestor of ``tip``); default: the root link.
            base_transform: ``T_world_base``, shape (4, 4), applied before the chain.
            tool: ``T_tip_tool``, shape (4, 4), applied after the tip.
            named_positions: Named configurations, name -> q of shape (dof,); default the
                description's ``model_state`` elements (see ``armature.model._named``).

        Raises:
            ModelError: The description is inconsistent (cycles, two roots, bad mimic).
            FrameError: ``tip`` or ``base`` is not a link (or base is not above tip).
            InputError: A transform or named position has the wrong shape.
        """
        tree = build_tree(desc)
        base = tree.root if base is None else base
        if base not in tree.link_segment:
            raise FrameError(base, tree.link_segment, argument="base")
        if tip is None:
            below = [lk for lk in tree.descendants(base) if not tree.children.get(lk)]
            if len(below) == 1 and below[0] != base:
                tip = below[0]
        if tip is not None:
            segments = tree.path(base, tip)
        else:
            # every segment below base, parents first, including multi-DOF intermediates
            segments = [
                s for s in range(len(tree.joint)) if _below(tree, s, tree.link_segment[base])
            ]
        order, mimics = active_joints(desc, tree, segments)
        index = {key: i for i, key in enumerate(order)}
        qidx, mult, offset = segment_drive(desc, tree, mimics, index)
        act = describe_active(desc, order)
        dof = len(act)
        T_base = _EYE if base_transform is None else _check_pose(base_transform, "base_transform")
        T_tool = _EYE if tool is None else _check_pose(tool, "tool")
        chain = None
        if tip is not None:
            chain = pack_chain(tree, segments, qidx, mult, offset, dof, T_base, T_tool)
        by_name = {j.name: j for j in desc.joints}
        mim = []
        for jn, (src, m, o) in mimics.items():
            key = (src, 0)
            if key not in index or not any(tree.joint[s] == jn for s in segments):
                continue
            lim = by_name[jn].limits
            lim = None if lim is None else _unbounded_max(lim)
            cont = by_name[jn].type == "continuous"
            mim.append(
                MimicJoint(
                    name=jn,
                    source=index[key],
                    multiplier=m,
                    offset=o,
                    lower=-np.inf if (lim is None or cont) else lim.lower,
                    upper=np.inf if (lim is None or cont) else lim.upper,
                    velocity=np.inf if lim is None else lim.velocity,
                    acceleration=np.inf if lim is None else lim.acceleration,
                )
            )
        # the pose of base in the root frame, with joints above base held at 0
        root_path = tree.path(tree.root, base)
        T_root_base = np.eye(4)
        if root_path:
            for s in root_path:
                T_root_base = T_root_base @ tree.T_fixed[s]
                if tree.code[s] != 0:
                    T_root_base = T_root_base @ joint_motion(
                        int(tree.code[s]), tree.axis[s], float(offset[s]) if qidx[s] < 0 else 0.0
                    )
        if named_positions is None and desc.model_states:
            from armature.model._named import model_state_positions

            named_positions = model_state_positions(desc, act)
        named: dict[str, NDArray[np.float64]] = {}
        for k, v in (named_positions or {}).items():
            arr = readonly(v)
            if arr.shape != (dof,):
                raise InputError(f"named_positions[{k!r}]", f"expected shape ({dof},)")
            named[k] = arr
        robot = cls(
            description=desc,
            base_link=base,
            tip_link=tip,
            name=desc.name,
            _tree=tree,
            _active=tuple(act),
            _mimics=tuple(mim),
            _qidx=_ro(qidx),
            _mult=_ro(mult),
            _offset=_ro(offset),
            _base=T_base,
            _tool=T_tool,
            _chain=chain,
            _chains={},
            _derived={},
            _lower=readonly([a.lower for a in act]),
            _upper=readonly([a.upper for a in act]),
            _qshape=(dof,),
            _jshape=(6, dof),
            _named=named,
            _T_root_base=readonly(T_root_base),
        )
        return robot

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        *,
        tip: str | None = None,
        base: str | None = None,
        package_roots: Sequence[str | Path] = (),
        xacro_args: Mapping[str, str] | None = None,
        tool: ArrayLike | None = None,
        base_transform: ArrayLike | None = None,
        srdf: str | Path | None = None,
        strict: bool = False,
    ) -> Robot:
        """Load a URDF (or ``.xacro``) file.

        Args:
            path: The file.
            tip: Tip link (see :meth:`from_description`).
            base: Base link; default the root link.
            package_roots: Extra folders to resolve ``package://`` and ``$(find pkg)`` in.
            xacro_args: ``name:=value`` arguments for xacro files.
            tool: ``T_tip_tool``, shape (4, 4).
            base_transform: ``T_world_base``, shape (4, 4).
            srdf: An SRDF file whose ``group_state`` elements become named positions
                (over the URDF's ``model_state`` ones of the same name).
            strict: Raise for every URDF defect that is otherwise a ``URDFWarning``.

        Raises:
            URDFError: The file is malformed or unsafe (names file, line and element), or
                the SRDF names a joint the URDF lacks.
            FrameError: ``tip`` or ``base`` is not a link.
        """
        from armature.model._urdf_parse import load_urdf

        desc = load_urdf(
            path, package_roots=package_roots, xacro_args=dict(xacro_args or {}), strict=strict
        )
        robot = cls.from_description(
            desc, tip=tip, base=base, tool=tool, base_transform=base_transform
        )
        return robot if srdf is None else robot.with_srdf(srdf)

    @classmethod
    def from_urdf_string(
        cls,
        text: str | bytes,
        *,
        tip: str | None = None,
        base: str | None = None,
        srdf: str | Path | None = None,
        strict: bool = False,
    ) -> Robot:
        """Parse URDF text (see :meth:`from_urdf` for ``srdf`` and ``strict``)."""
        from armature.model._urdf_parse import parse_urdf

        robot = cls.from_description(parse_urdf(text, strict=strict), tip=tip, base=base)
        return robot if srdf is None else robot.with_srdf(srdf)

    def with_srdf(self, srdf: str | Path) -> Robot:
        """A copy whose named positions add the ``group_state`` elements of an SRDF file.

        Its ``disable_collisions`` pairs become :attr:`disabled_collisions`, the link pairs
        an :class:`armature.Scene` of the robot skips.

        Raises:
            URDFError: The SRDF is malformed or names a joint the robot's description
                lacks (names the SRDF file and line).
        """
        from armature.model._named import merged, srdf_positions
        from armature.model._srdf import load_srdf

        doc = load_srdf(srdf)
        found = srdf_positions(doc, self.description, self._active)
        doc.check_links(self.description)
        new = ((a, b) for a, b, _, _ in doc.disabled_collisions)
        pairs = tuple(dict.fromkeys([*self._disabled, *new]))
        return replace(self._rebuild(named_positions=merged(self._named, found)), _disabled=pairs)

    def sensor_pose(self, name: str, q: ArrayLike) -> NDArray[np.float64]:
        """Pose of a URDF ``<sensor>`` in the base frame: its link's pose times its origin.

        Args:
            name: The sensor's name (one of ``description.sensors``).
            q: Joint positions [rad | m], shape (dof,) or (N, dof).

        Returns:
            ``T_base_sensor``, shape (4, 4) or (N, 4, 4).

        Raises:
            InputError: No sensor has that name (lists the valid ones), or q is malformed.
            FrameError: The sensor's link is not below this robot's base link.
        """
        for s in self.description.sensors:
            if s.name == name:
                return self.fk(q, link=s.parent) @ s.origin
        valid = ", ".join(repr(s.name) for s in self.description.sensors) or "none"
        raise InputError("name", f"unknown sensor {name!r}; valid: {valid}")

    @classmethod
    def from_config(cls, path: str | Path) -> Robot:
        """Load a robot configuration file (TOML): model, tool, base, named positions, limits.

        The format is in :mod:`armature.model._config`.

        Raises:
            ConfigError: A missing, unknown or malformed key (names the file and key).
            URDFError: The URDF it names is malformed.
        """
        from armature.model._config import load_config

        return load_config(path)

    @classmethod
    def from_dh(cls, table: DH, *, name: str | None = None) -> Robot:
        """Build a serial robot from a DH table (standard or modified).

        Args:
            table: The DH table, with its base and tool transforms.
            name: Robot name (default: the table's).
        """
        from armature.model._dh import dh_to_description

        desc = dh_to_description(table, name=name)
        return cls.from_description(
            desc,
            tip=desc.links[-1].name,
            base_transform=table.base,
            tool=table.tool,
            named_positions=table.named,
        )

    def with_tool(self, tool: ArrayLike) -> Robot:
        """A copy with another tool transform ``T_tip_tool``, shape (4, 4)."""
        return self._rebuild(tool=tool)

    def with_base(self, base_transform: ArrayLike) -> Robot:
        """A copy with another base transform ``T_world_base``, shape (4, 4)."""
        return self._rebuild(base_transform=base_transform)

    def chain(self, tip: str, base: str | None = None) -> Robot:
        """The chain of this robot's description from ``base`` (default ours) to ``tip``."""
        return Robot.from_description(
            self.description, tip=tip, base=base or self.base_link, base_transform=self._base
        )

    def derived(self, key: str, build: Callable[[Robot], _T]) -> _T:
        """Data derived once from this robot and kept with it (a solver, resolved limits).

        The robot is immutable, so ``build(self)`` runs once per key and the result lives
        exactly as long as the robot does — no cache keyed by ``id(robot)`` elsewhere,
        whose ids Python reuses after garbage collection.

        Args:
            key: A name unique to the layer that derives the data (``"trajectory.limits"``).
            build: Called with this robot on the first request.
        """
        try:
            return self._derived[key]  # type: ignore[no-any-return]
        except KeyError:
            got = self._derived[key] = build(self)
            return got

    def _rebuild(self, **kw: Any) -> Robot:
        args: dict[str, Any] = {
            "tip": self.tip_link,
            "base": self.base_link,
            "base_transform": self._base,
            "tool": self._tool,
            "named_positions": dict(self._named),
        }
        args.update(kw)
        robot = Robot.from_description(self.description, **args)
        return replace(robot, _disabled=self._disabled) if self._disabled else robot

    # ------------------------------------------------------------------ properties
    @property
    def dof(self) -> int:
        """Number of entries of q."""
        return self._qshape[0]

    @property
    def disabled_collisions(self) -> tuple[tuple[str, str], ...]:
        """Link pairs an SRDF's ``disable_collisions`` names (see :meth:`with_srdf`)."""
        return self._disabled

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Active joint names, in q order (base to tip)."""
        return tuple(a.name for a in self._active)

    @property
    def joint_types(self) -> tuple[str, ...]:
        """URDF type of each active joint (``revolute``, ``continuous``, ``prismatic`` ...)."""
        return tuple(a.type for a in self._active)

    @property
    def lower(self) -> NDArray[np.float64]:
        """Lower position limits [rad | m], shape (dof,); ``-inf`` when unbounded (a copy)."""
        return self._lower.copy()

    @property
    def upper(self) -> NDArray[np.float64]:
        """Upper position limits [rad | m], shape (dof,); ``inf`` when unbounded (a copy)."""
        return self._upper.copy()

    @property
    def velocity_limits(self) -> NDArray[np.float64]:
        """Velocity limits [rad/s | m/s], shape (dof,); ``inf`` when not given."""
        return np.array([a.velocity for a in self._active])

    @property
    def acceleration_limits(self) -> NDArray[np.float64]:
        """Acceleration limits [rad/s² | m/s²], shape (dof,); ``inf`` when not given."""
        return np.array([a.acceleration for a in self._active])

    @property
    def jerk_limits(self) -> NDArray[np.float64]:
        """Jerk limits [rad/s³ | m/s³], shape (dof,); ``inf`` when not given."""
        return np.array([a.jerk for a in self._active])

    @property
    def effort_limits(self) -> NDArray[np.float64]:
        """Effort limits [N·m | N], shape (dof,); ``inf`` when not given."""
        return np.array([a.effort for a in self._active])

    @property
    def is_prismatic(self) -> NDArray[np.bool_]:
        """Which entries of q are lengths [m] rather than angles, shape (dof,)."""
        return np.array([a.type == "prismatic" or a.name.endswith(("/x", "/y", "/z"))
                         for a in self._active], dtype=bool)  # fmt: skip

    @property
    def mimic_joints(self) -> tuple[MimicJoint, ...]:
        """Mimic joints on the chain and the active joint each follows."""
        return self._mimics

    @property
    def base(self) -> NDArray[np.float64]:
        """Base transform ``T_world_base``, shape (4, 4) (a copy)."""
        return self._base.copy()

    @property
    def tool(self) -> NDArray[np.float64]:
        """Tool transform ``T_tip_tool``, shape (4, 4) (a copy)."""
        return self._tool.copy()

    @property
    def links(self) -> tuple[str, ...]:
        """Every link name, root first (depth-first)."""
        return tuple(self._tree.link_segment)

    @property
    def leaves(self) -> tuple[str, ...]:
        """Links with no children."""
        return self._tree.leaves()

    @property
    def segments(self) -> tuple[Segment, ...]:
        """The compiled tree, read-only: one :class:`Segment` per elementary joint.

        Every joint of the description (on the chain or not), parents before children;
        ``segments[i].parent`` indexes this tuple. What the kinematics computes is this:
        a link's pose is ``root_pose`` times ``segments[s].transform(q)`` along the
        parents from the root to the link's segment.
        """
        return self.derived(
            "model.segments",
            lambda r: build_segments(r.description, r._tree, r._qidx, r._mult, r._offset),
        )

    @property
    def chain_segments(self) -> tuple[int, ...]:
        """Indices into :attr:`segments` from just below ``base_link`` down to ``tip_link``.

        For a tree (no tip): every segment below ``base_link``, parents first.
        """
        t = self._tree
        if self.tip_link is not None:
            return tuple(t.path(self.base_link, self.tip_link))
        stop = t.link_segment[self.base_link]
        return tuple(s for s in range(len(t.joint)) if _below(t, s, stop))

    @property
    def root_pose(self) -> NDArray[np.float64]:
        """``T_world_root``: the root link's pose, shape (4, 4) (a copy).

        The base transform applied; joints above ``base_link`` held at rest.
        """
        return self._base @ np.linalg.inv(self._T_root_base)

    @property
    def named_positions(self) -> dict[str, NDArray[np.float64]]:
        """Named configurations (name -> q, shape (dof,)), copies."""
        return {k: v.copy() for k, v in self._named.items()}

    @property
    def q_zero(self) -> NDArray[np.float64]:
        """All zeros, shape (dof,)."""
        return np.zeros(self.dof)

    def __repr__(self) -> str:
        """One line: name, dof, active joints (elided past eight), base and tip links.

        The whole model is :meth:`describe` (a table) or ``robot.description``.
        """
        names = self.joint_names
        shown = [*names[:5], "...", *names[-2:]] if len(names) > 8 else list(names)
        joints = ", ".join(n if n == "..." else repr(n) for n in shown)
        return (
            f"Robot({self.name!r}, dof={self.dof}, joints=[{joints}], "
            f"base={self.base_link!r}, tip={self.tip_link!r})"
        )

    def describe(self) -> str:
        """The long form of ``print(robot)``: one row per active joint, then the rest.

        Returns:
            Lines of text: the :func:`repr`; a table of each active joint's type, position
            limits [deg for revolute, m for prismatic] and velocity limit [deg/s | m/s]
            (``-`` where unbounded); the mimic joints, the named positions and a base or
            tool transform other than identity.
        """

        def num(x: float, scale: float) -> str:
            return "-" if not np.isfinite(x) else f"{x * scale:.4g}"

        lines = [repr(self)]
        rows = [("#", "joint", "type", "lower", "upper", "velocity")]
        vel = self.velocity_limits
        for i, (n, t, p) in enumerate(zip(self.joint_names, self.joint_types,
                                          self.is_prismatic, strict=True)):  # fmt: skip
            k = 1.0 if p else 180.0 / np.pi
            rows.append((str(i), n, t, num(self._lower[i], k), num(self._upper[i], k),
                         num(vel[i], k)))  # fmt: skip
        widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]
        for r in rows:
            lines.append("  " + "  ".join(v.ljust(w) for v, w in zip(r, widths, strict=True)))
        lines[-len(rows) :] = [ln.rstrip() for ln in lines[-len(rows) :]]
        lines.append("  (deg and deg/s for angles, m and m/s for lengths; - unbounded)")
        for m in self._mimics:
            src = self.joint_names[m.source]
            lines.append(f"  mimic {m.name} = {m.multiplier:g} * {src} + {m.offset:g}")
        if self._named:
            lines.append(f"  named positions: {', '.join(self._named)}")
        for label, T in (("base", self._base), ("tool", self._tool)):
            if not np.array_equal(T, _EYE):
                rows4 = np.array2string(T, precision=4, suppress_small=True, separator=", ")
                lines.append(f"  {label} =\n    " + rows4.replace("\n", "\n    "))
        return "\n".join(lines)

    def tree(self) -> dict[str, Any]:
        """The link/joint hierarchy as nested dicts.

        Returns:
            ``{"link": name, "children": [{"joint": name, "type": t, "link": ..., "children":
            [...]}, ...]}`` from the root link.
        """
        t = self._tree

        def node(link: str) -> dict[str, Any]:
            kids = []
            for child in t.children.get(link, ()):
                j = t.parent_joint[child]
                sub = node(child)
                kids.append({"joint": j.name, "type": j.type, **sub})
            return {"link": link, "children": kids}

        return node(t.root)

    def within_limits(self, q: ArrayLike, tol: float = 0.0) -> bool | NDArray[np.bool_]:
        """Whether q (dof,) or each row of Q (N, dof) is inside the position limits (± tol)."""
        arr = np.asarray(q, dtype=np.float64)
        ok = (arr >= self._lower - tol) & (arr <= self._upper + tol)
        res = np.asarray(ok.all(axis=-1))
        return bool(res) if res.ndim == 0 else res

    def random_q(self, n: int | None = None, *, seed: int | np.random.Generator | None = None):
        """Uniform random configurations inside the limits (unbounded joints: [-π, π]).

        Args:
            n: Number of samples; ``None`` for a single (dof,) configuration.
            seed: Seed or generator, for reproducibility.

        Returns:
            Shape (dof,) or (n, dof).
        """
        rng = np.random.default_rng(seed)
        lo = np.where(np.isfinite(self._lower), self._lower, -np.pi)
        hi = np.where(np.isfinite(self._upper), self._upper, np.pi)
        shape = (self.dof,) if n is None else (n, self.dof)
        return rng.uniform(lo, hi, size=shape)

    def active_joint(self, i: int) -> ActiveJoint:
        """Name, type and limits of entry i of q."""
        return self._active[i]

    def _link_chain(self, link: str, *, with_tool: bool = False) -> NDArray[np.float64]:
        """The packed kernel chain from the base to ``link`` (cached)."""
        key = (link, with_tool)
        got = self._chains.get(key)
        if got is None:
            if link not in self._tree.link_segment:
                raise FrameError(link, self._tree.link_segment, argument="link")
            segments = self._tree.path(self.base_link, link)
            got = pack_chain(
                self._tree,
                segments,
                self._qidx,
                self._mult,
                self._offset,
                self.dof,
                self._base,
                self._tool if with_tool else _EYE,
            )
            self._chains[key] = got
        return got

    def _require_chain(self) -> NDArray[np.float64]:
        """The packed chain to the tip, or a FrameError listing the leaves for a tree."""
        if self._chain is None:
            raise FrameError(
                "<no tip>", self.leaves, argument="tip (this robot is a tree: name a link)"
            )
        return self._chain

    # ------------------------------------------------------------------ kinematics faces
    # Thin faces over the functions where the maths lives (armature.kinematics, armature.ik):
    # ``robot.fk(q)`` is ``armature.kinematics.fk(robot, q)``.

    # The two µs-scale calls are the functions themselves (a wrapper frame costs ~0.1-0.3 µs,
    # a tenth of an FK): ``robot.fk(q)`` is ``armature.kinematics.fk(robot, q)`` — the tool
    # pose ``T_world_tool`` (base and tool transforms applied), while ``robot.fk(q,
    # link=name)`` is that link's own frame ``T_world_link`` (base applied, no tool).
    fk = _kin.fk
    jacobian = _kin.jacobian

    def fk_all(self, q: ArrayLike) -> dict[str, NDArray[np.float64]]:
        """Every link's frame (no tool): see :func:`armature.kinematics.fk_all`."""
        return _kin.fk_all(self, q)

    def jacobian_tool(self, q: ArrayLike, link: str | None = None) -> NDArray[np.float64]:
        """``J_tool`` (6, dof), tool axes; see :func:`armature.kinematics.jacobian_tool`."""
        return _kin.jacobian_tool(self, q, link)

    def jacobian_and_pose(
        self, q: ArrayLike, link: str | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(J_base, T_base_tool)`` in one pass; see ``kinematics.jacobian_and_pose``."""
        return _kin.jacobian_and_pose(self, q, link)

    def jacobian_analytical(
        self, q: ArrayLike, rep: str = "rpy", *, order: str = "zyx", link: str | None = None
    ) -> NDArray[np.float64]:
        """Rates of position and RPY / quaternion: see ``kinematics.jacobian_analytical``."""
        return _kin.jacobian_analytical(self, q, rep, order=order, link=link)

    def manipulability(self, q: ArrayLike, part: str = "all") -> Any:
        """Yoshikawa manipulability; see :func:`armature.kinematics.manipulability`."""
        return _kin.manipulability(self, q, part)

    def condition_number(self, q: ArrayLike, part: str = "all") -> Any:
        """σ_max / σ_min of the Jacobian; see :func:`armature.kinematics.condition_number`."""
        return _kin.condition_number(self, q, part)

    def is_singular(self, q: ArrayLike, tol: float = 1e-6, part: str = "all") -> Any:
        """Whether the Jacobian loses rank; see :func:`armature.kinematics.is_singular`."""
        return _kin.is_singular(self, q, tol, part)

    def ik(self, T_target: ArrayLike, q0: ArrayLike | None = None, **kw: Any) -> Any:
        """Inverse kinematics of ``T_base_tool`` targets; see :func:`armature.ik.ik`."""
        # first call: armature.ik is imported now (``import armature`` does not load the IK
        # stack) and its ``ik`` takes this method's place, as ``fk`` is ``kinematics.fk``:
        # a wrapper frame with ``**kw`` cost ~2 µs of a ~14 µs numeric solve
        solve = _ik().ik
        Robot.ik = solve  # type: ignore[method-assign]
        return solve(self, T_target, q0, **kw)

    def ik_all(self, T_target: ArrayLike, q0: ArrayLike | None = None, **kw: Any) -> Any:
        """Every closed-form solution; see :func:`armature.ik.ik_all`."""
        return _ik().ik_all(self, T_target, q0, **kw)

    def analyze(self, **kw: Any) -> Any:
        """Which closed form applies, and why; see :func:`armature.ik.analyze`."""
        return _ik().analyze(self, **kw)

    def to_urdf(self) -> str:
        """The description as URDF text (base and tool transforms become fixed joints)."""
        from armature.model._urdf_write import write_urdf

        return write_urdf(self.export_description())

    def export_description(self) -> Description:
        """The description plus fixed joints for base and tool: ``world``/``tool``."""
        from armature.model._description import Link

        desc = self.description
        links = list(desc.links)
        joints = [_finite_limits(j) for j in desc.joints]
        if not np.array_equal(self._base, np.eye(4)):
            world = _fresh_name("world", {lk.name for lk in links})
            links.insert(0, Link(name=world))
            joints.insert(
                0,
                Joint(
                    name=_fresh_name(f"{world}_joint", {j.name for j in joints}),
                    type="fixed",
                    parent=world,
                    child=self._tree.root,
                    origin=readonly(self._base @ np.linalg.inv(self._T_root_base)),
                ),
            )
        if self.tip_link is not None and not np.array_equal(self._tool, np.eye(4)):
            tool = _fresh_name("tool", {lk.name for lk in links})
            links.append(Link(name=tool))
            joints.append(
                Joint(
                    name=_fresh_name(f"{tool}_joint", {j.name for j in joints}),
                    type="fixed",
                    parent=self.tip_link,
                    child=tool,
                    origin=self._tool,
                )
            )
        # replace() keeps everything else (sensors, transmissions, model states, extras)
        return replace(desc, links=tuple(links), joints=tuple(joints), source=None)


def _finite_limits(j: Joint) -> Joint:
    """A continuous joint's (meaningless) position bounds written as URDF's default 0.

    Unbounded rates stay ``inf``: the writer says "not given" for them (effort and
    velocity ``0``, no acceleration or jerk; see :mod:`armature.model._urdf_write`), so a
    round trip keeps them unbounded.
    """
    lim = j.limits
    if lim is None or j.type != "continuous":
        return j
    return replace(j, limits=replace(lim, lower=0.0, upper=0.0))


def _fresh_name(stem: str, taken: set[str]) -> str:
    name, k = stem, 1
    while name in taken:
        name = f"{stem}_{k}"
        k += 1
    return name


def _below(tree: Tree, s: int, stop: int) -> bool:
    """Whether segment s is strictly below segment ``stop`` (-1: the root link)."""
    if stop < 0:
        return True
    cur = int(tree.parent[s])
    while cur >= 0:
        if cur == stop:
            return True
        cur = int(tree.parent[cur])
    return False


def _ro(a: NDArray[Any]) -> NDArray[Any]:
    a = np.array(a)
    a.setflags(write=False)
    return a


def _ik() -> Any:
    """armature.ik, imported on first use (``import armature`` should not load the IK stack)."""
    import armature.ik

    return armature.ik
