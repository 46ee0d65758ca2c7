"""Denavit-Hartenberg tables, standard and modified (Craig), and their descriptions.

Standard row i: ``T_{i-1,i} = Rz(θ_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)``.
Modified row i: ``T_{i-1,i} = Rx(α_{i-1}) · Tx(a_{i-1}) · Rz(θ_i) · Tz(d_i)`` — in a
:class:`DHRow` of a modified table, ``a`` and ``alpha`` are that row's ``a_{i-1}``,
``α_{i-1}``, as Craig tabulates them.

For a revolute row, ``theta`` is the joint's zero offset (joint angle = q + theta); for a
prismatic row, ``d`` is (joint length = q + d).

Both compile to the one representation (a fixed part and a joint part per row). Links are
named ``link0`` (base) … ``link{n}``; in a modified table the frame of ``link{i}`` is DH frame
i. In a standard table DH frame i comes after the joint's fixed part, so each row adds a
frame link ``link{i}`` after a moving link ``link{i}_joint`` (on axis z_{i-1}).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import DHError
from armature.model._description import Description, Joint, JointLimits, Link, readonly

__all__ = ["DH", "DHRow", "dh_to_description"]

_COLUMNS = ("a", "alpha", "d", "theta")
_OPTIONAL = ("type", "qlim", "name", "velocity", "acceleration", "jerk", "effort")


@dataclass(frozen=True, slots=True)
class DHRow:
    """One DH row [m, rad].

    Attributes:
        a: Link length (modified tables: a_{i-1}).
        alpha: Link twist (modified tables: α_{i-1}).
        d: Link offset (prismatic: added to q).
        theta: Joint angle offset (revolute: added to q).
        type: ``"revolute"`` or ``"prismatic"``.
        qlim: ``(lower, upper)`` of q, or ``None`` (revolute: unbounded/continuous).
        name: Joint name (default ``joint{i}``).
        velocity: Velocity limit [rad/s | m/s] (default unbounded).
        acceleration: Acceleration limit (default unbounded).
        jerk: Jerk limit (default unbounded).
        effort: Effort limit [N·m | N] (default unbounded).
    """

    a: float = 0.0
    alpha: float = 0.0
    d: float = 0.0
    theta: float = 0.0
    type: str = "revolute"
    qlim: tuple[float, float] | None = None
    name: str | None = None
    velocity: float = math.inf
    acceleration: float = math.inf
    jerk: float = math.inf
    effort: float = math.inf


@dataclass(frozen=True, slots=True)
class DH:
    """A DH table with its convention, base and tool transforms.

    Attributes:
        rows: The rows, base to tip.
        convention: ``"standard"`` or ``"modified"``.
        base: ``T_world_0``, shape (4, 4).
        tool: ``T_n_tool``, shape (4, 4).
        name: Robot name.
        named: Named configurations, name -> q (dof,).
    """

    rows: tuple[DHRow, ...]
    convention: str
    base: NDArray[np.float64] = field(default_factory=lambda: readonly(np.eye(4)))
    tool: NDArray[np.float64] = field(default_factory=lambda: readonly(np.eye(4)))
    name: str = "robot"
    named: Mapping[str, NDArray[np.float64]] = field(default_factory=dict)

    @classmethod
    def standard(cls, rows: Sequence[Any], **kw: Any) -> DH:
        """A standard-DH table. See :meth:`build`."""
        return cls.build(rows, "standard", **kw)

    @classmethod
    def modified(cls, rows: Sequence[Any], **kw: Any) -> DH:
        """A modified (Craig) DH table. See :meth:`build`."""
        return cls.build(rows, "modified", **kw)

    @classmethod
    def build(
        cls,
        rows: Sequence[Any],
        convention: str,
        *,
        base: ArrayLike | None = None,
        tool: ArrayLike | None = None,
        name: str = "robot",
        named: Mapping[str, ArrayLike] | None = None,
    ) -> DH:
        """Validate and build a table.

        Args:
            rows: Each a :class:`DHRow`, a mapping with keys among ``a, alpha, d, theta,
                type, qlim, name, velocity, acceleration, jerk, effort``, or a 4-sequence
                ``(a, alpha, d, theta)`` [m, rad].
            convention: ``"standard"`` or ``"modified"``.
            base: ``T_world_0``, shape (4, 4).
            tool: ``T_n_tool``, shape (4, 4).
            name: Robot name.
            named: Named configurations.

        Raises:
            DHError: A bad entry, named by row and column.
        """
        if convention not in ("standard", "modified"):
            raise DHError(f"convention must be 'standard' or 'modified', not {convention!r}")
        if len(rows) == 0:
            raise DHError("a DH table needs at least one row")
        parsed = tuple(_row(r, i) for i, r in enumerate(rows))
        names = [r.name or f"joint{i + 1}" for i, r in enumerate(parsed)]
        for i, nm in enumerate(names):
            if names.index(nm) != i:
                raise DHError(f"duplicate joint name {nm!r}", row=i, column="name")
        nm_map = {}
        for k, v in (named or {}).items():
            arr = np.asarray(v, dtype=np.float64)
            if arr.shape != (len(parsed),) or not np.all(np.isfinite(arr)):
                raise DHError(f"named position {k!r} must be {len(parsed)} finite numbers")
            nm_map[k] = readonly(arr)
        return cls(
            rows=parsed,
            convention=convention,
            base=_pose(base, "base"),
            tool=_pose(tool, "tool"),
            name=name,
            named=nm_map,
        )

    @property
    def dof(self) -> int:
        """Number of rows (joints)."""
        return len(self.rows)

    def fk_reference(self, q: ArrayLike) -> NDArray[np.float64]:
        """Slow, independent product of the row matrices (for tests), shape (4, 4)."""
        qa = np.asarray(q, dtype=np.float64)
        T = np.array(self.base)
        for r, qi in zip(self.rows, qa, strict=True):
            th = r.theta + (qi if r.type == "revolute" else 0.0)
            d = r.d + (qi if r.type == "prismatic" else 0.0)
            if self.convention == "standard":
                T = T @ _rz(th) @ _tz(d) @ _tx(r.a) @ _rx(r.alpha)
            else:
                T = T @ _rx(r.alpha) @ _tx(r.a) @ _rz(th) @ _tz(d)
        return T @ self.tool


def _pose(T: ArrayLike | None, column: str) -> NDArray[np.float64]:
    if T is None:
        return readonly(np.eye(4))
    arr = np.asarray(T, dtype=np.float64)
    if arr.shape != (4, 4) or not np.all(np.isfinite(arr)):
        raise DHError(f"{column} must be a finite (4, 4) transform", column=column)
    return readonly(arr)


def _num(v: Any, row: int, column: str) -> float:
    if isinstance(v, bool):
        raise DHError(f"expected a number, got {v!r}", row=row, column=column)
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise DHError(f"expected a number, got {v!r}", row=row, column=column) from None
    if math.isnan(x):
        raise DHError("NaN", row=row, column=column)
    return x


def _row(r: Any, i: int) -> DHRow:
    if isinstance(r, DHRow):
        r = {k: getattr(r, k) for k in (*_COLUMNS, *_OPTIONAL)}
    elif isinstance(r, Mapping):
        unknown = set(r) - set(_COLUMNS) - set(_OPTIONAL)
        if unknown:
            raise DHError(f"unknown key(s) {sorted(unknown)}", row=i, column=sorted(unknown)[0])
    elif isinstance(r, Sequence) and not isinstance(r, str):
        if len(r) != 4:
            raise DHError(
                f"a row sequence must be (a, alpha, d, theta), got {len(r)} values", row=i
            )
        r = dict(zip(_COLUMNS, r, strict=True))
    else:
        raise DHError(
            f"a row must be a DHRow, mapping or 4-sequence, not {type(r).__name__}", row=i
        )
    vals = {c: _num(r.get(c, 0.0), i, c) for c in _COLUMNS}
    for c in _COLUMNS:
        if not math.isfinite(vals[c]):
            raise DHError(f"non-finite value {vals[c]}", row=i, column=c)
    typ = r.get("type", "revolute")
    if typ not in ("revolute", "prismatic"):
        raise DHError(f"type must be 'revolute' or 'prismatic', not {typ!r}", row=i, column="type")
    qlim = r.get("qlim")
    if qlim is not None:
        if not isinstance(qlim, Sequence) or isinstance(qlim, str) or len(qlim) != 2:
            raise DHError("qlim must be (lower, upper)", row=i, column="qlim")
        lo, hi = _num(qlim[0], i, "qlim"), _num(qlim[1], i, "qlim")
        if lo > hi:
            raise DHError(f"lower {lo} > upper {hi}", row=i, column="qlim")
        qlim = (lo, hi)
    elif typ == "prismatic":
        raise DHError("a prismatic row needs qlim (its travel)", row=i, column="qlim")
    lims = {}
    for c in ("velocity", "acceleration", "jerk", "effort"):
        x = _num(r.get(c, math.inf), i, c)
        if x <= 0:
            raise DHError(f"must be positive, got {x}", row=i, column=c)
        lims[c] = x
    name = r.get("name")
    if name is not None and (not isinstance(name, str) or not name):
        raise DHError(f"name must be a non-empty string, got {name!r}", row=i, column="name")
    return DHRow(type=typ, qlim=qlim, name=name, **vals, **lims)


def _rz(t: float) -> NDArray[np.float64]:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _rx(t: float) -> NDArray[np.float64]:
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _tz(d: float) -> NDArray[np.float64]:
    T = np.eye(4)
    T[2, 3] = d
    return T


def _tx(a: float) -> NDArray[np.float64]:
    T = np.eye(4)
    T[0, 3] = a
    return T


def _limits(r: DHRow) -> JointLimits:
    lo, hi = r.qlim if r.qlim is not None else (-math.inf, math.inf)
    return JointLimits(
        lower=lo,
        upper=hi,
        effort=r.effort,
        velocity=r.velocity,
        acceleration=r.acceleration,
        jerk=r.jerk,
    )


def dh_to_description(table: DH, *, name: str | None = None) -> Description:
    """The description of a DH table (base and tool transforms are *not* included).

    Each row is split as ``P · J(q) · S``: revolute ``P = Rz(θ)``, ``J = Rz(q)``; prismatic
    ``P = Rz(θ)·Tz(d)``, ``J = Tz(q)``; standard ``S = Tz(d)·Tx(a)·Rx(α)`` (revolute) or
    ``Tx(a)·Rx(α)`` (prismatic); modified tables put ``Rx(α)·Tx(a)`` before ``P``.
    """
    z = readonly([0.0, 0.0, 1.0])
    links = [Link(name="link0")]
    joints: list[Joint] = []
    for i, r in enumerate(table.rows, start=1):
        jname = r.name or f"joint{i}"
        rev = r.type == "revolute"
        P = _rz(r.theta) if rev else _rz(r.theta) @ _tz(r.d)
        jtype = "continuous" if (rev and r.qlim is None) else r.type
        if table.convention == "modified":
            origin = _rx(r.alpha) @ _tx(r.a) @ P
            if rev:
                origin = origin @ _tz(r.d)  # Tz(d) commutes with Rz(q)
            links.append(Link(name=f"link{i}"))
            joints.append(
                Joint(jname, jtype, f"link{i - 1}", f"link{i}", readonly(origin), z, _limits(r))
            )
        else:
            S = _tz(r.d) @ _tx(r.a) @ _rx(r.alpha) if rev else _tx(r.a) @ _rx(r.alpha)
            moving = f"link{i}_joint"
            links.append(Link(name=moving))
            links.append(Link(name=f"link{i}"))
            joints.append(Joint(jname, jtype, f"link{i - 1}", moving, readonly(P), z, _limits(r)))
            joints.append(Joint(f"{jname}_dh", "fixed", moving, f"link{i}", readonly(S)))
    return Description(name=name or table.name, links=tuple(links), joints=tuple(joints))
