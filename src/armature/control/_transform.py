"""Named transforms and RCCL position equations.

A position equation is a closed loop of transforms ``Z·T6·E = B·G·…``: any number of terms
on either side, the robot's ``T6`` exactly once. The control loop solves it for ``T6`` at
every cycle, so a motion toward a goal built from moving transforms tracks it.

Transforms are constant, variable (``set()`` reaches the loop within one cycle, through
shared memory), functional (``f(t) -> (4, 4)`` evaluated each cycle at controller time t
[s]), a manipulator's ``T6``, or the link frame of an attached robot.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import InputError
from armature.control._scalar import pose_problem

__all__ = ["Position", "Transform", "check_pose", "pose_problem"]

FloatArray = NDArray[np.float64]

_KINDS = ("const", "var", "func", "t6", "link")
_UIDS = itertools.count(1)


def check_pose(T: Any, argument: str) -> FloatArray:
    """``T`` as a float64 (4, 4) homogeneous transform, or an :class:`InputError`.

    Args:
        T: A pose, shape (4, 4): rotation orthonormal to 1e-6, last row ``[0, 0, 0, 1]``.
        argument: Name for the message.

    Raises:
        InputError: Wrong shape, non-finite entries, or not a rigid transform.
    """
    try:
        A = np.array(T, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(argument, f"expected a (4, 4) pose, got {type(T).__name__}") from None
    reason = pose_problem(A)
    if reason is not None:
        raise InputError(argument, reason)
    return A


class Transform:
    """A named transform of a position equation.

    Build one with :meth:`const`, :meth:`var` or :meth:`func`; manipulators give their
    ``T6`` term, ``arm.frame(link)`` and ``arm.link_frame(link)``.

    Attributes:
        name: The transform's name (for messages and logs).
        kind: ``"const"``, ``"var"``, ``"func"``, ``"t6"`` or ``"link"``.
    """

    __slots__ = (
        "_T",
        "_f",
        "_link",
        "_owner",
        "_robot",
        "_slot",
        "_uid",
        "_view",
        "kind",
        "name",
    )

    def __init__(self, name: str, kind: str) -> None:
        if not isinstance(name, str) or not name:
            raise InputError("name", "a transform needs a non-empty string name")
        if kind not in _KINDS:
            raise InputError("kind", f"unknown {kind!r}; valid: {', '.join(_KINDS)}")
        self.name = name
        self.kind = kind
        self._T: FloatArray | None = None
        self._f: Callable[[float], Any] | None = None
        self._robot: int = -1
        self._link: str | None = None
        self._slot: int = -1
        self._view: FloatArray | None = None
        self._owner: int = 0  # id of the controller whose shared memory holds a var
        # one identity across processes: two arms' copies of one transform (each pickled
        # with its own segment) are evaluated once a cycle
        self._uid: int = (os.getpid() << 32) | next(_UIDS)

    @classmethod
    def const(cls, name: str, T: ArrayLike) -> Transform:
        """A constant transform (RCCL's ``allocTransRot``).

        Args:
            name: Name.
            T: The pose, shape (4, 4) [m].

        Raises:
            InputError: ``T`` is not a pose.
        """
        t = cls(name, "const")
        t._T = check_pose(T, f"Transform.const({name!r}).T")
        t._T.setflags(write=False)
        return t

    @classmethod
    def var(cls, name: str, T: ArrayLike) -> Transform:
        """A variable transform: :meth:`set` changes it while motions run.

        Args:
            name: Name.
            T: Initial pose, shape (4, 4) [m].

        Raises:
            InputError: ``T`` is not a pose.
        """
        t = cls(name, "var")
        t._T = check_pose(T, f"Transform.var({name!r}).T")
        return t

    @classmethod
    def func(cls, name: str, f: Callable[[float], ArrayLike]) -> Transform:
        """A functionally defined transform, ``f(t) -> (4, 4)``, evaluated every cycle.

        ``f`` runs in the control loop's process (sent there with cloudpickle: lambdas and
        closures work), at controller time ``t`` [s]; keep it cheap. When it raises or
        returns a non-pose, the segment using it stops in a controlled way and the error
        reaches ``wait()``.

        Args:
            name: Name.
            f: The function of time.

        Raises:
            InputError: ``f`` is not callable.
        """
        if not callable(f):
            raise InputError(f"Transform.func({name!r}).f", "must be callable f(t) -> (4, 4)")
        t = cls(name, "func")
        t._f = f
        return t

    def set(self, T: ArrayLike) -> None:
        """Change a variable transform; the loop sees it from its next cycle.

        Raises:
            InputError: Not a variable transform, or ``T`` is not a pose.
        """
        if self.kind != "var":
            raise InputError("set", f"transform {self.name!r} is {self.kind}, not var")
        A = check_pose(T, f"Transform {self.name!r}.set(T)")
        self._T = A
        view = self._view
        if view is not None:
            # a sequence lock: odd while writing, so the loop never reads a torn pose
            view[0] += 1.0
            view[1:17] = A.ravel()
            view[0] += 1.0

    @property
    def value(self) -> FloatArray:
        """The current pose of a constant or variable transform, shape (4, 4) (a copy).

        Raises:
            InputError: The transform has no value outside the loop (func, T6, link).
        """
        if self._T is None:
            raise InputError(
                "value", f"transform {self.name!r} ({self.kind}) is evaluated in the loop"
            )
        return self._T.copy()

    def __getstate__(self) -> dict[str, Any]:
        # the shared-memory view stays in its process; the loop attaches its own
        return {k: getattr(self, k) for k in self.__slots__ if k not in ("_view", "_owner")}

    def __setstate__(self, state: dict[str, Any]) -> None:
        for k, v in state.items():
            setattr(self, k, v)
        self._view = None
        self._owner = 0

    def __repr__(self) -> str:
        return f"Transform({self.name!r}, {self.kind})"


class Position:
    """An RCCL position equation ``lhs[0]·…·T6·…·lhs[-1] = rhs[0]·…·rhs[-1]``.

    Terms left of ``T6`` replace the arm's base Z and terms right of it replace its tool E;
    a side with no terms uses the arm's (from ``attach`` or its config).

    Args:
        name: Name (messages).
        lhs: Transforms of the left side, one of them a manipulator's ``T6``.
        rhs: Transforms of the right side.

    Raises:
        InputError: A term is not a Transform, or ``T6`` is missing or appears twice.
    """

    __slots__ = ("lhs", "name", "post", "pre", "rhs", "robot")

    def __init__(self, name: str, lhs: Sequence[Transform], rhs: Sequence[Transform]) -> None:
        self.name = name
        sides = {"lhs": list(lhs), "rhs": list(rhs)}
        for side, terms in sides.items():
            for i, t in enumerate(terms):
                if not isinstance(t, Transform):
                    raise InputError(f"Position({name!r}).{side}[{i}]", f"not a Transform: {t!r}")
        t6 = [(s, i) for s, terms in sides.items() for i, t in enumerate(terms) if t.kind == "t6"]
        if not t6:
            raise InputError(f"Position({name!r})", "the equation has no T6 term (arm.T6)")
        if len(t6) > 1:
            raise InputError(
                f"Position({name!r})", f"T6 appears {len(t6)} times; it must appear once"
            )
        side, i = t6[0]
        own, other = (sides["lhs"], sides["rhs"]) if side == "lhs" else (sides["rhs"], sides["lhs"])
        self.lhs = tuple(own)
        self.rhs = tuple(other)
        self.pre = tuple(own[:i])
        self.post = tuple(own[i + 1 :])
        self.robot = own[i]._robot

    def terms(self) -> tuple[Transform, ...]:
        """Every transform of the equation."""
        return self.lhs + self.rhs

    def __repr__(self) -> str:
        left = "·".join(t.name for t in self.lhs)
        right = "·".join(t.name for t in self.rhs) or "I"
        return f"Position({self.name!r}: {left} = {right})"


def _t6(name: str, robot: int) -> Transform:
    t = Transform(name, "t6")
    t._robot = robot
    return t


def _link(name: str, robot: int, link: str) -> Transform:
    t = Transform(name, "link")
    t._robot = robot
    t._link = link
    return t
