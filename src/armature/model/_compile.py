"""Compile a :class:`Description` into the arrays the kernels run on.

One representation serves DH and URDF: every URDF joint becomes one or more *segments*
(elementary joints), each a fixed transform from its parent segment followed by a rotation
about, or a translation along, a unit axis. Floating and planar joints expand into several
segments:

* floating: q = (x, y, z, roll, pitch, yaw); ``T = origin · Trans(x, y, z) · Rz(yaw) · Ry(pitch)
  · Rx(roll)`` (the URDF rpy convention).
* planar (normal n): q = (x, y, θ); ``T = origin · Trans(x·u + y·v) · Rot(n, θ)`` with (u, v, n)
  a right-handed basis chosen by :func:`plane_basis`.

A chain (base link → tip link) is then packed into one flat float64 array (layout and
joint codes in :mod:`armature.kinematics._layout`), folding fixed segments into their
neighbours.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from armature._errors import FrameError, ModelError
from armature.kinematics._layout import ChainRecord, JointCode, PackedChain, pack
from armature.model._description import Description, Joint, JointLimits, Mimic
from armature.spatial import so3_exp

__all__ = [
    "ActiveJoint",
    "JointCode",
    "Segment",
    "Tree",
    "build_segments",
    "build_tree",
    "pack_chain",
    "plane_basis",
]

_CODE_FIXED, _CODE_REV, _CODE_PRISM = JointCode.FIXED, JointCode.REVOLUTE, JointCode.PRISMATIC


def plane_basis(n: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Two unit vectors (u, v) with (u, v, n) right-handed and orthonormal.

    u is the unit vector after n's dominant axis (x → y, y → z, z → x), made orthogonal
    to n; so a plane with normal z has (u, v) = (x, y), as Pinocchio's planar joint.
    """
    n = n / np.linalg.norm(n)
    e = np.zeros(3)
    e[(int(np.argmax(np.abs(n))) + 1) % 3] = 1.0
    u = e - (e @ n) * n
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    return u, v


@dataclass(frozen=True, slots=True)
class ActiveJoint:
    """One entry of q: the joint (or the component of a multi-DOF joint) it drives."""

    name: str
    joint: str
    type: str  # "revolute" | "continuous" | "prismatic" | component of "floating" / "planar"
    lower: float
    upper: float
    velocity: float
    acceleration: float
    jerk: float
    effort: float


@dataclass(frozen=True, slots=True)
class Tree:
    """The segment arrays of a whole description, in topological order.

    Attributes:
        parent: (S,) parent segment index, -1 for a child of the root link.
        T_fixed: (S, 4, 4) fixed transform of each segment from its parent.
        code: (S,) :class:`~armature.kinematics._layout.JointCode` FIXED, REVOLUTE or PRISMATIC.
        axis: (S, 3) unit axis in the segment frame.
        joint: (S,) name of the URDF joint each segment comes from.
        component: (S,) index of the component within a multi-DOF joint (0 otherwise).
        mimic: (S,) ``(source joint, multiplier, offset)`` or ``None``.
        link_segment: link name -> index of the segment whose frame it is (-1: root).
        root: Root link name.
        children: link name -> child link names, in file order.
        parent_joint: link name -> the joint whose child it is.
    """

    parent: NDArray[np.int64]
    T_fixed: NDArray[np.float64]
    code: NDArray[np.int64]
    axis: NDArray[np.float64]
    joint: tuple[str, ...]
    component: tuple[int, ...]
    mimic: tuple[tuple[str, float, float] | None, ...]
    link_segment: dict[str, int]
    root: str
    children: dict[str, tuple[str, ...]]
    parent_joint: dict[str, Joint]

    def leaves(self) -> tuple[str, ...]:
        """Links with no children, in depth-first order."""
        return tuple(lk for lk in self.link_segment if not self.children.get(lk))

    def path(self, base: str, tip: str) -> list[int]:
        """Segment indices from just below ``base`` down to ``tip`` (base must be an ancestor)."""
        for name, arg in ((base, "base"), (tip, "tip")):
            if name not in self.link_segment:
                raise FrameError(name, self.link_segment, argument=arg)
        stop = self.link_segment[base]
        segs: list[int] = []
        s = self.link_segment[tip]
        while s != stop:
            if s < 0:
                raise FrameError(tip, self.descendants(base), argument=f"tip (below base {base!r})")
            segs.append(s)
            s = int(self.parent[s])
        segs.reverse()
        return segs

    def descendants(self, link: str) -> list[str]:
        """Links below ``link`` (inclusive)."""
        out, stack = [], [link]
        while stack:
            lk = stack.pop()
            out.append(lk)
            stack.extend(reversed(self.children.get(lk, ())))
        return out


@dataclass(frozen=True, slots=True)
class Segment:
    """One elementary joint of a compiled robot, as ``robot.segments`` lists them.

    Every URDF joint is one segment (a floating joint six, a planar joint three): the fixed
    transform from the parent segment's frame, then a rotation about ``axis`` (REVOLUTE), a
    translation along it (PRISMATIC) or nothing (FIXED). The value of the motion is
    ``multiplier * q[q_index] + offset``, or ``offset`` when no entry of q drives the
    segment (joints off the chain, mimics of inactive joints; 0 for an ordinary joint).

    Attributes:
        name: The segment's name: the joint's, ``"<joint>/<component>"`` for a component
            of a floating or planar joint (as in ``robot.joint_names``).
        joint: The URDF joint the segment comes from.
        component: Index of the component within a multi-DOF joint (0 otherwise), in
            ``(x, y, z, roll, pitch, yaw)`` or ``(x, y, theta)`` order.
        parent: Index in ``robot.segments`` of the parent segment, -1 below the root link.
        link: The link whose frame is this segment's frame, or ``None`` for the
            intermediate frames of a multi-DOF joint.
        code: :class:`JointCode` FIXED, REVOLUTE or PRISMATIC.
        q_index: Entry of q that drives the motion, or -1 when none does.
        multiplier: Gain from ``q[q_index]`` to the motion value (1, or a mimic's).
        offset: Offset of the motion value [rad | m] (0, or a mimic's).
        mimic: Whether the joint follows another (URDF ``<mimic>``).
        T_fixed: ``T_parent_segment`` before the motion, shape (4, 4), read-only.
        axis: Unit axis of the motion in the segment frame, shape (3,), read-only.
    """

    name: str
    joint: str
    component: int
    parent: int
    link: str | None
    code: JointCode
    q_index: int
    multiplier: float
    offset: float
    mimic: bool
    T_fixed: NDArray[np.float64]
    axis: NDArray[np.float64]

    @property
    def moves(self) -> bool:
        """Whether the segment has a motion (REVOLUTE or PRISMATIC) driven by an entry of q."""
        return self.code != JointCode.FIXED and self.q_index >= 0

    def value(self, q: NDArray[np.float64]) -> float:
        """The motion value [rad | m] at joint positions q, shape (dof,) (0 when FIXED)."""
        if self.code == JointCode.FIXED:
            return 0.0
        if self.q_index < 0:
            return self.offset
        return self.multiplier * float(q[self.q_index]) + self.offset

    def motion(self, value: float) -> NDArray[np.float64]:
        """The motion's transform at ``value`` [rad | m], shape (4, 4) (identity when FIXED)."""
        if self.code == JointCode.FIXED:
            return np.eye(4)
        return joint_motion(self.code, self.axis, value)

    def transform(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """``T_parent_segment`` at joint positions q, shape (dof,): ``T_fixed @ motion``."""
        return self.T_fixed @ self.motion(self.value(q))


def build_segments(
    desc: Description,
    tree: Tree,
    qidx: NDArray[np.int64],
    mult: NDArray[np.float64],
    offset: NDArray[np.float64],
) -> tuple[Segment, ...]:
    """The read-only :class:`Segment` view of a compiled tree, one per segment, in order."""
    types = {j.name: j.type for j in desc.joints}
    seg_link = {s: lk for lk, s in tree.link_segment.items() if s >= 0}
    out = []
    for s in range(len(tree.joint)):
        jn, comp = tree.joint[s], tree.component[s]
        names = _COMPONENT_NAMES.get(types[jn])
        T = np.array(tree.T_fixed[s], dtype=np.float64)
        T.setflags(write=False)
        ax = np.array(tree.axis[s], dtype=np.float64)
        ax.setflags(write=False)
        code = JointCode(int(tree.code[s]))
        out.append(
            Segment(
                name=jn if names is None else f"{jn}/{names[comp]}",
                joint=jn,
                component=comp,
                parent=int(tree.parent[s]),
                link=seg_link.get(s),
                code=code,
                q_index=-1 if code == JointCode.FIXED else int(qidx[s]),
                multiplier=float(mult[s]),
                offset=float(offset[s]),
                mimic=tree.mimic[s] is not None,
                T_fixed=T,
                axis=ax,
            )
        )
    return tuple(out)


def _axis_of(j: Joint) -> NDArray[np.float64]:
    a = np.asarray(j.axis, dtype=np.float64)
    nrm = float(np.linalg.norm(a))
    if not np.isfinite(nrm) or nrm < 1e-12:
        raise ModelError(f"joint '{j.name}': zero or non-finite axis on a {j.type} joint")
    return a / nrm


def build_tree(desc: Description) -> Tree:
    """Segments of every joint of ``desc`` in depth-first order from the root link."""
    children: dict[str, list[Joint]] = {}
    child_links = set()
    for j in desc.joints:
        children.setdefault(j.parent, []).append(j)
        child_links.add(j.child)
    roots = [lk.name for lk in desc.links if lk.name not in child_links]
    if len(roots) != 1:
        raise ModelError(f"robot '{desc.name}' must have exactly one root link, found {roots}")
    root = roots[0]

    parent: list[int] = []
    T_fixed: list[NDArray[np.float64]] = []
    code: list[int] = []
    axis: list[NDArray[np.float64]] = []
    joint: list[str] = []
    component: list[int] = []
    mimic: list[tuple[str, float, float] | None] = []
    link_segment: dict[str, int] = {root: -1}
    parent_joint: dict[str, Joint] = {}
    eye = np.eye(4)

    def add(
        p: int, T: NDArray[np.float64], c: JointCode, ax: NDArray[np.float64], j: Joint, k: int
    ) -> int:
        parent.append(p)
        T_fixed.append(np.asarray(T, dtype=np.float64))
        code.append(c)
        axis.append(np.asarray(ax, dtype=np.float64))
        joint.append(j.name)
        component.append(k)
        mimic.append(
            (j.mimic.joint, j.mimic.multiplier, j.mimic.offset) if j.mimic is not None else None
        )
        return len(parent) - 1

    stack = [root]
    while stack:
        link = stack.pop()
        p = link_segment[link]
        for j in reversed(children.get(link, [])):
            if j.child in link_segment:
                raise ModelError(f"joint '{j.name}': link '{j.child}' is reached twice (cycle)")
            parent_joint[j.child] = j
            ex, ey, ez = np.eye(3)
            if j.type == "fixed":
                s = add(p, j.origin, _CODE_FIXED, ex, j, 0)
            elif j.type in ("revolute", "continuous"):
                s = add(p, j.origin, _CODE_REV, _axis_of(j), j, 0)
            elif j.type == "prismatic":
                s = add(p, j.origin, _CODE_PRISM, _axis_of(j), j, 0)
            elif j.type == "floating":
                s = add(p, j.origin, _CODE_PRISM, ex, j, 0)
                s = add(s, eye, _CODE_PRISM, ey, j, 1)
                s = add(s, eye, _CODE_PRISM, ez, j, 2)
                s = add(s, eye, _CODE_REV, ez, j, 5)
                s = add(s, eye, _CODE_REV, ey, j, 4)
                s = add(s, eye, _CODE_REV, ex, j, 3)
            elif j.type == "planar":
                n = _axis_of(j)
                u, v = plane_basis(n)
                s = add(p, j.origin, _CODE_PRISM, u, j, 0)
                s = add(s, eye, _CODE_PRISM, v, j, 1)
                s = add(s, eye, _CODE_REV, n, j, 2)
            else:
                raise ModelError(f"joint '{j.name}': unknown type '{j.type}'")
            link_segment[j.child] = s
            stack.append(j.child)
    unreached = [lk.name for lk in desc.links if lk.name not in link_segment]
    if unreached:
        raise ModelError(f"links not connected to root '{root}' (cycle?): {unreached}")

    kids: dict[str, tuple[str, ...]] = {k: tuple(j.child for j in v) for k, v in children.items()}
    return Tree(
        parent=np.asarray(parent, dtype=np.int64).reshape(-1),
        T_fixed=np.asarray(T_fixed, dtype=np.float64).reshape(-1, 4, 4),
        code=np.asarray(code, dtype=np.int64).reshape(-1),
        axis=np.asarray(axis, dtype=np.float64).reshape(-1, 3),
        joint=tuple(joint),
        component=tuple(component),
        mimic=tuple(mimic),
        link_segment=link_segment,
        root=root,
        children=kids,
        parent_joint=parent_joint,
    )


_COMPONENT_NAMES = {
    "floating": ("x", "y", "z", "roll", "pitch", "yaw"),
    "planar": ("x", "y", "theta"),
}


_N_COMPONENTS = {"floating": 6, "planar": 3}


def resolve_mimic(desc: Description) -> dict[str, tuple[str, float, float]]:
    """Joint -> (ultimate source, multiplier, offset), composing mimic-of-mimic chains."""
    direct: dict[str, Mimic] = {j.name: j.mimic for j in desc.joints if j.mimic is not None}
    names = {j.name for j in desc.joints}
    out: dict[str, tuple[str, float, float]] = {}
    for name in direct:
        m, o, src, seen = 1.0, 0.0, name, [name]
        while src in direct:
            mm = direct[src]
            # q_this = m * q_src + o and q_src = mm.multiplier * q_next + mm.offset
            o = m * mm.offset + o
            m = m * mm.multiplier
            src = mm.joint
            if src in seen:
                raise ModelError(f"joint '{name}': mimic cycle {' -> '.join([*seen, src])}")
            seen.append(src)
        if src not in names:
            raise ModelError(f"joint '{name}' mimics unknown joint '{src}'")
        out[name] = (src, m, o)
    return out


def _source_key(
    desc_types: dict[str, str], mimics: dict[str, tuple[str, float, float]], jn: str, comp: int
) -> tuple[str, int]:
    if jn not in mimics:
        return jn, comp
    src = mimics[jn][0]
    # a multi-DOF mimic follows the same component of a source of the same type
    return (src, comp) if desc_types[src] == desc_types[jn] else (src, 0)


def active_joints(
    desc: Description, tree: Tree, segments: list[int]
) -> tuple[list[tuple[str, int]], dict[str, tuple[str, float, float]]]:
    """The q layout for the given segments: [(joint name, component)], and resolved mimics.

    Movable non-mimic joints in order of appearance, each multi-DOF joint expanded into its
    components in layout order; the source of a mimic joint is placed where the mimic first
    appears when it is not on the segments itself.
    """
    mimics = resolve_mimic(desc)
    types = {j.name: j.type for j in desc.joints}
    first: list[str] = []
    for s in segments:
        if tree.code[s] == _CODE_FIXED:
            continue
        jn = _source_key(types, mimics, tree.joint[s], tree.component[s])[0]
        if jn not in first:
            first.append(jn)
    order = [(jn, k) for jn in first for k in range(_N_COMPONENTS.get(types[jn], 1))]
    return order, mimics


def describe_active(desc: Description, order: list[tuple[str, int]]) -> list[ActiveJoint]:
    """Names and limits of each entry of q."""
    by_name = {j.name: j for j in desc.joints}
    out = []
    for jn, comp in order:
        j = by_name[jn]
        lim = j.limits
        if j.type in _COMPONENT_NAMES:
            name = f"{jn}/{_COMPONENT_NAMES[j.type][comp]}"
            lo, hi = -np.inf, np.inf
        else:
            name = jn
            lo = -np.inf if (lim is None or j.type == "continuous") else lim.lower
            hi = np.inf if (lim is None or j.type == "continuous") else lim.upper
        inf = np.inf
        if lim is not None:
            lim = _unbounded_max(lim)
        out.append(
            ActiveJoint(
                name=name,
                joint=jn,
                type=j.type,
                lower=float(lo),
                upper=float(hi),
                velocity=float(lim.velocity) if lim else inf,
                acceleration=float(lim.acceleration) if lim else inf,
                jerk=float(lim.jerk) if lim else inf,
                effort=float(lim.effort) if lim else inf,
            )
        )
    return out


_FMAX = float(np.finfo(np.float64).max)


def _unbounded_max(lim: JointLimits) -> JointLimits:
    """The one reading of a model's rate limits: ``inf`` wherever none is given.

    A URDF must write ``effort`` and ``velocity``, and writes ``0`` where the limit is not
    known (the ROS wiki's PUMA 560; ROS tools read ``0`` as "no limit" too); older
    armature versions wrote float max. Both mean unbounded here, for the planners and the
    controller alike.
    """
    vals = {
        k: (np.inf if not (0.0 < getattr(lim, k) < _FMAX) else getattr(lim, k))
        for k in ("effort", "velocity", "acceleration", "jerk")
    }
    return JointLimits(lower=lim.lower, upper=lim.upper, **vals)


def segment_drive(
    desc: Description,
    tree: Tree,
    mimics: dict[str, tuple[str, float, float]],
    index: dict[tuple[str, int], int],
) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """Per segment: (q index or -1 when not driven by q, multiplier, offset)."""
    types = {j.name: j.type for j in desc.joints}
    S = len(tree.joint)
    qidx = np.full(S, -1, dtype=np.int64)
    mult = np.ones(S)
    offset = np.zeros(S)
    for s in range(S):
        if tree.code[s] == _CODE_FIXED:
            continue
        jn = tree.joint[s]
        if jn in mimics:
            _, m, o = mimics[jn]
            mult[s], offset[s] = m, o
            qidx[s] = index.get(_source_key(types, mimics, jn, tree.component[s]), -1)
            if qidx[s] < 0:
                # source inactive: it rests at 0, the mimic at its offset
                mult[s] = 0.0
        else:
            qidx[s] = index.get((jn, tree.component[s]), -1)
    return qidx, mult, offset


def pack_chain(
    tree: Tree,
    segments: list[int],
    qidx: NDArray[np.int64],
    mult: NDArray[np.float64],
    offset: NDArray[np.float64],
    dof: int,
    T_pre: NDArray[np.float64],
    T_post: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Pack the movable segments of a path into the flat kernel layout.

    ``T_pre`` is applied before the first segment (the robot's base transform) and
    ``T_post`` after the last (the tool). Fixed segments and segments not driven by q
    (held at their offset) fold into the fixed transforms around them.
    """
    records: list[ChainRecord] = []
    acc = np.array(T_pre, dtype=np.float64)
    for s in segments:
        acc = acc @ tree.T_fixed[s]
        c = JointCode(int(tree.code[s]))
        if c == _CODE_FIXED:
            continue
        if qidx[s] < 0:
            acc = acc @ joint_motion(c, tree.axis[s], float(offset[s]))
            continue
        code, ax, m, o = _specialise(c, tree.axis[s], float(mult[s]), float(offset[s]))
        records.append(ChainRecord(acc, ax, code, int(qidx[s]), m, o))
        acc = np.eye(4)
    return pack(PackedChain(dof=dof, records=tuple(records), T_tip=acc @ T_post))


def _specialise(
    c: JointCode, ax: NDArray[np.float64], m: float, o: float
) -> tuple[JointCode, NDArray[np.float64], float, float]:
    """Chain code of a segment, folding a negative principal axis into m and o."""
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1.0
        for sign in (1.0, -1.0):
            if np.array_equal(ax, sign * e):
                base = JointCode.REVOLUTE_X if c == _CODE_REV else JointCode.PRISMATIC_X
                return JointCode(base + k), e, sign * m, sign * o
    return c, np.asarray(ax, dtype=np.float64), m, o


def joint_motion(c: int, ax: NDArray[np.float64], v: float) -> NDArray[np.float64]:
    """The (4, 4) motion of a segment (tree code c: REVOLUTE or PRISMATIC) at value v."""
    T = np.eye(4)
    if c == _CODE_PRISM:
        T[:3, 3] = v * ax
        return T
    T[:3, :3] = so3_exp(v * ax)
    return T
