"""The :class:`Trajectory` type: a piecewise polynomial in time, per joint.

Every planner in :mod:`armature.trajectory` ends in the same representation: breakpoints
``t_0 = 0 < t_1 < ... < t_K = duration`` and, on each piece ``k``, a polynomial in the local
time ``τ = t - t_k`` for each joint. Cubic, quintic, LSPB and jerk-limited (ruckig) profiles
are exactly such polynomials; a toppra parameterisation is one too (a cubic path composed
with a quadratic ``s(t)``, degree 6), and a Cartesian motion is a quintic Hermite
interpolation of IK solutions. Sampling is therefore one ``searchsorted`` and a Horner loop
over the degree (≤ 6), vectorised over samples and joints.
"""

from __future__ import annotations

from dataclasses import MISSING, dataclass, field, fields
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import InputError
from armature.trajectory._kernels import eval_pp

if TYPE_CHECKING:
    from armature.model._robot import Robot

__all__ = ["Limits", "Trajectory", "concatenate", "trusted"]

FloatArray = NDArray[np.float64]


def _ro(a: ArrayLike) -> FloatArray:
    arr = np.array(a, dtype=np.float64, order="C")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, slots=True)
class Limits:
    """Per-joint limits a trajectory was planned (and checked) against.

    Attributes:
        lower: Lower position limits [rad | m], shape (dof,); ``-inf`` when unbounded.
        upper: Upper position limits [rad | m], shape (dof,); ``inf`` when unbounded.
        velocity: Velocity limits [rad/s | m/s], shape (dof,); ``inf`` when unbounded.
        acceleration: Acceleration limits [rad/s² | m/s²], shape (dof,).
        jerk: Jerk limits [rad/s³ | m/s³], shape (dof,); ``inf`` when not given.
        soft_k_position: URDF ``safety_controller`` ``k_position`` [1/s], shape (dof,);
            ``inf`` where a joint has no soft limits (the velocity band is then unbounded).
    """

    lower: FloatArray
    upper: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray
    soft_k_position: FloatArray

    def __post_init__(self) -> None:
        for name in self.__slots__:  # type: ignore[attr-defined]
            x = getattr(self, name)
            # a read-only float64 array that owns its data cannot change: keep it
            if not (type(x) is np.ndarray and x.dtype == np.float64 and x.base is None
                    and not x.flags.writeable):  # fmt: skip
                object.__setattr__(self, name, _ro(x))

    @classmethod
    def _frozen(cls, *arrays: FloatArray) -> Limits:
        """Limits from float64 (dof,) arrays the caller hands over (made read-only here).

        :func:`~armature.trajectory.resolve_limits` builds one per plan; the dataclass
        ``__init__`` and its per-field checks cost more than the rest of its work.
        """
        new = object.__new__(cls)
        for name, x in zip(cls.__slots__, arrays, strict=True):  # type: ignore[attr-defined]
            if x.base is not None or x.flags.writeable:  # a caller's array or a view: copy
                x = _ro(x)
            object.__setattr__(new, name, x)
        return new


@dataclass(frozen=True, slots=True, eq=False)
class Trajectory:
    """A joint trajectory: piecewise polynomials in time, one per joint.

    Build one with :func:`~armature.trajectory.plan_joint`, :func:`plan_path` or
    :func:`plan_cartesian`; the constructor takes the raw pieces.

    Attributes:
        breaks: Piece boundaries [s], shape (K + 1,), strictly increasing from 0.
        coefs: Position coefficients, shape (K, n + 1, dof): on piece k,
            ``q_i(t) = Σ_m coefs[k, m, i] · (t - breaks[k])**m`` (ascending powers).
        joint_names: Names of the active joints, length dof.
        limits: The limits the trajectory was checked against, or ``None``.
        mimic: Mimic joints as ``(name, source index, multiplier, offset)`` tuples.
        profile: The planner that produced it (``"quintic"``, ``"jerk"``, ``"toppra"`` ...).
        robot: The robot, when known (used by :meth:`plot_path_3d`).
        poses: Tool poses along a Cartesian plan, shape (M, 4, 4), at ``pose_times``.
        pose_times: Times [s] of ``poses``, shape (M,).
    """

    breaks: FloatArray
    coefs: FloatArray
    joint_names: tuple[str, ...]
    limits: Limits | None = None
    mimic: tuple[tuple[str, int, float, float], ...] = ()
    profile: str = ""
    robot: Robot | None = field(default=None, repr=False)
    poses: FloatArray | None = field(default=None, repr=False)
    pose_times: FloatArray | None = field(default=None, repr=False)
    _d: tuple[FloatArray, ...] = field(default=(), repr=False)

    def __post_init__(self) -> None:
        b = _ro(self.breaks)
        c = _ro(self.coefs)
        if b.ndim != 1 or b.size < 2 or np.any(np.diff(b) <= 0) or b[0] != 0.0:
            raise InputError("breaks", "must be strictly increasing from 0, at least 2 entries")
        if c.ndim != 3 or c.shape[0] != b.size - 1 or c.shape[2] != len(self.joint_names):
            raise InputError("coefs", f"expected shape ({b.size - 1}, n + 1, dof), got {c.shape}")
        object.__setattr__(self, "breaks", b)
        object.__setattr__(self, "coefs", c)
        if self.poses is not None:
            object.__setattr__(self, "poses", _ro(self.poses))
        if self.pose_times is not None:
            object.__setattr__(self, "pose_times", _ro(self.pose_times))

    def _derivs(self) -> tuple[FloatArray, ...]:
        """Derivative coefficient tables, orders 0..3 (computed on first use)."""
        if not self._d:
            c = self.coefs
            ds = [c]
            cur = c
            for _ in range(3):
                if cur.shape[1] > 1:
                    m = np.arange(1, cur.shape[1], dtype=np.float64)
                    nxt = cur[:, 1:, :] * m[None, :, None]
                else:
                    nxt = np.zeros((c.shape[0], 1, c.shape[2]))
                ds.append(nxt)
                cur = nxt
            object.__setattr__(self, "_d", tuple(_ro(d) for d in ds))
        return self._d

    # ------------------------------------------------------------------ basics
    @property
    def duration(self) -> float:
        """Total time [s]."""
        return float(self.breaks[-1])

    @property
    def dof(self) -> int:
        """Number of active joints."""
        return len(self.joint_names)

    def __repr__(self) -> str:
        return (
            f"Trajectory(profile={self.profile!r}, dof={self.dof}, duration={self.duration:.6g} s,"
            f" pieces={self.coefs.shape[0]})"
        )

    def _eval(self, t: ArrayLike, order: int, count: int = 1) -> FloatArray:
        """Derivatives ``order … order + count - 1`` at t, shape (count,) + shape(t) + (dof,)."""
        tt = np.asarray(t, dtype=np.float64)
        flat = np.ascontiguousarray(tt.reshape(-1))
        if not np.isfinite(flat).all():
            raise InputError("t", "non-finite time")
        out = np.empty((count, flat.size, self.dof))
        eval_pp(self.breaks, self.coefs, flat, order, out)
        return out.reshape((count,) + tt.shape + (self.dof,))

    def sample(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Positions, velocities and accelerations at time(s) t.

        Times outside ``[0, duration]`` are clamped to it (the start or end state).

        Args:
            t: Time [s], a scalar or an array of any shape ``S``.

        Returns:
            ``(q, qd, qdd)`` [rad | m, /s, /s²], each shape ``S + (dof,)``.

        Raises:
            InputError: A time is not finite.
        """
        q, qd, qdd = self._eval(t, 0, 3)
        return q, qd, qdd

    def position(self, t: ArrayLike) -> FloatArray:
        """Positions [rad | m] at t, shape ``shape(t) + (dof,)``."""
        return self._eval(t, 0)[0]

    def velocity(self, t: ArrayLike) -> FloatArray:
        """Velocities [rad/s | m/s] at t, shape ``shape(t) + (dof,)``."""
        return self._eval(t, 1)[0]

    def acceleration(self, t: ArrayLike) -> FloatArray:
        """Accelerations [rad/s² | m/s²] at t, shape ``shape(t) + (dof,)``."""
        return self._eval(t, 2)[0]

    def jerk(self, t: ArrayLike) -> FloatArray:
        """Jerk [rad/s³ | m/s³] at t, shape ``shape(t) + (dof,)``.

        Meaningful inside pieces; at a breakpoint the value of the later piece is returned
        (jerk is piecewise constant for ruckig and LSPB profiles, and jumps there).
        """
        return self._eval(t, 3)[0]

    def times(self, hz: float) -> FloatArray:
        """Sample times [s] at a fixed rate: ``0, 1/hz, ...``, ending exactly at ``duration``.

        Args:
            hz: Control rate [Hz], > 0.

        Raises:
            InputError: ``hz`` is not positive and finite.
        """
        if not (np.isfinite(hz) and hz > 0):
            raise InputError("hz", f"must be a positive rate in Hz, got {hz!r}")
        dt = 1.0 / hz
        n = int(np.floor(self.duration / dt + 1e-9))
        ts: FloatArray = np.arange(n + 1, dtype=np.float64) * dt
        if self.duration - ts[-1] > 1e-12:
            ts = np.append(ts, self.duration)
        else:
            ts[-1] = self.duration
        return ts

    def at_rate(self, hz: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Sample at a fixed control rate.

        Args:
            hz: Control rate [Hz].

        Returns:
            ``(t, q, qd, qdd)``: times [s] shape (N,), and states, each shape (N, dof). The
            last sample is the end state at ``duration`` exactly.

        Raises:
            InputError: ``hz`` is not positive and finite.
        """
        ts = self.times(hz)
        q, qd, qdd = self.sample(ts)
        return ts, q, qd, qdd

    def mimic_positions(self, t: ArrayLike) -> FloatArray:
        """Positions [rad | m] of the mimic joints at t, shape ``shape(t) + (n_mimic,)``.

        Each is ``multiplier * q[source] + offset``; their velocity and acceleration are the
        source's times the multiplier.
        """
        q = self._eval(t, 0)[0]
        if not self.mimic:
            return np.zeros(q.shape[:-1] + (0,))
        src = np.array([m[1] for m in self.mimic])
        mul = np.array([m[2] for m in self.mimic])
        off = np.array([m[3] for m in self.mimic])
        return q[..., src] * mul + off

    @classmethod
    def from_log(cls, log: Any, joint_names: tuple[str, ...] | None = None) -> Trajectory:
        """A trajectory through a controller log's commanded states (``arm.log()``).

        One quintic per cycle through ``(q, q̇, q̈)`` at both ends: sampled at the log's
        times it is the log; ``arm.play(traj)`` replays it (see
        :func:`armature.trajectory._from_log.from_log`).
        """
        from armature.trajectory._from_log import from_log

        return from_log(log, joint_names)

    def scaled(self, factor: float) -> Trajectory:
        """The same path, slowed down uniformly: ``q'(t) = q(t / factor)``.

        Velocities divide by ``factor``, accelerations by ``factor²``, jerks by ``factor³``.

        Args:
            factor: Time stretch, > 0 (> 1 slows down).

        Raises:
            InputError: ``factor`` is not positive and finite.
        """
        if not (np.isfinite(factor) and factor > 0):
            raise InputError("factor", f"must be positive and finite, got {factor!r}")
        m = np.arange(self.coefs.shape[1], dtype=np.float64)
        coefs = self.coefs / (factor**m)[None, :, None]
        return self.replace(breaks=self.breaks * factor, coefs=coefs,
                            pose_times=None if self.pose_times is None
                            else self.pose_times * factor)  # fmt: skip

    def replace(self, **changes: Any) -> Trajectory:
        """A copy with some fields replaced (``dataclasses.replace``)."""
        if not changes.keys() & {"breaks", "coefs", "joint_names", "poses", "pose_times"}:
            # only metadata changes: the validated, read-only arrays are shared
            new = object.__new__(Trajectory)
            for name in _FIELDS:
                object.__setattr__(new, name, changes.get(name, getattr(self, name)))
            return new
        kw: dict[str, Any] = {
            "breaks": self.breaks,
            "coefs": self.coefs,
            "joint_names": self.joint_names,
            "limits": self.limits,
            "mimic": self.mimic,
            "profile": self.profile,
            "robot": self.robot,
            "poses": self.poses,
            "pose_times": self.pose_times,
        }
        kw.update(changes)
        return Trajectory(**kw)

    # ------------------------------------------------------------------ export / plots
    def to_dict(self, hz: float = 100.0) -> dict[str, Any]:
        """Samples at ``hz`` as plain lists (see :func:`armature.trajectory.to_dict`)."""
        from armature.trajectory._export import to_dict

        return to_dict(self, hz)

    def to_json(self, path: str | None = None, *, hz: float = 100.0) -> str:
        """JSON text of :meth:`to_dict`; also written to ``path`` when given."""
        from armature.trajectory._export import to_json

        return to_json(self, path, hz=hz)

    def to_csv(self, path: str | None = None, *, hz: float = 100.0) -> str:
        """CSV text (``t, q_*, qd_*, qdd_*`` columns); also written to ``path`` when given."""
        from armature.trajectory._export import to_csv

        return to_csv(self, path, hz=hz)

    def to_joint_trajectory_msg(
        self, hz: float = 100.0, *, include_mimic: bool = False
    ) -> dict[str, Any]:
        """A dict shaped like ROS ``trajectory_msgs/JointTrajectory``.

        See :func:`armature.trajectory.to_joint_trajectory_msg`.
        """
        from armature.trajectory._export import to_joint_trajectory_msg

        return to_joint_trajectory_msg(self, hz, include_mimic=include_mimic)

    def to_rosbag(
        self, path: Any, robot: Robot, *, topic: str | None = None, hz: float = 100.0
    ) -> Any:
        """Write a ROS 2 bag (rosbag2 folder, MCAP) of this trajectory; its path.

        See :func:`armature.ros.write_trajectory`; needs the ``ros`` extra.
        """
        from armature.ros._write import write_trajectory

        return write_trajectory(self, path, robot, topic=topic, hz=hz)

    def plot(self, path: str | None = None, **kw: Any) -> Any:
        """Per-joint position, velocity, acceleration and jerk with limits (matplotlib).

        See :func:`armature.trajectory.plot`; needs the ``plot`` extra.
        """
        from armature.trajectory._plot import plot

        return plot(self, path, **kw)

    def plot_path_3d(self, path: str | None = None, **kw: Any) -> Any:
        """The tool path in 3D (matplotlib); see :func:`armature.trajectory.plot_path_3d`."""
        from armature.trajectory._plot import plot_path_3d

        return plot_path_3d(self, path, **kw)


_FIELDS = tuple(f.name for f in fields(Trajectory))


def trusted(breaks: FloatArray, coefs: FloatArray, joint_names: tuple[str, ...],
            **meta: Any) -> Trajectory:  # fmt: skip
    """A :class:`Trajectory` from a planner's own fresh arrays: no checks, no copies.

    The caller guarantees what ``Trajectory.__post_init__`` checks (breaks strictly
    increasing from 0, coefs shape (K, n + 1, dof), C-contiguous float64) and hands the
    arrays over (they are made read-only here).
    """
    breaks.setflags(write=False)
    coefs.setflags(write=False)
    new = object.__new__(Trajectory)
    # the slots' own descriptors: a plan that replans every cycle builds one per call
    for name, put, default in _SLOTS:
        put(new, meta.get(name, default) if meta else default)
    _put_breaks(new, breaks)
    _put_coefs(new, coefs)
    _put_names(new, joint_names)
    return new


_DEFAULTS: dict[str, Any] = {
    f.name: f.default for f in fields(Trajectory) if f.default is not MISSING
}
_SLOTS = tuple(
    (name, Trajectory.__dict__[name].__set__, _DEFAULTS.get(name)) for name in _FIELDS
    if name not in ("breaks", "coefs", "joint_names")
)  # fmt: skip
_put_breaks = Trajectory.__dict__["breaks"].__set__
_put_coefs = Trajectory.__dict__["coefs"].__set__
_put_names = Trajectory.__dict__["joint_names"].__set__


def planned(breaks: FloatArray, coefs: FloatArray, joint_names: tuple[str, ...],
            limits: Limits, robot: Any, profile: str) -> Trajectory:  # fmt: skip
    """:func:`trusted` with the metadata of a joint plan (the arrays made read-only here)."""
    breaks.setflags(write=False)
    coefs.setflags(write=False)
    return assembled(breaks, coefs, joint_names, limits, robot, profile)


class _Open:
    """:class:`Trajectory`'s slot layout without its frozen ``__setattr__``.

    :func:`assembled` fills one with plain attribute stores and then makes it a Trajectory
    by ``__class__`` assignment, which CPython allows between classes of the same slot
    layout: ten slot descriptors called one by one cost a microsecond, a sixth of a whole
    rest-to-rest jerk plan, plain stores a fifth of that.
    """

    __slots__ = Trajectory.__slots__  # type: ignore[attr-defined]


def assembled(breaks: FloatArray, coefs: FloatArray, joint_names: tuple[str, ...],
              limits: Limits, robot: Any, profile: str) -> Trajectory:  # fmt: skip
    """A joint plan's :class:`Trajectory` from read-only arrays the caller hands over.

    For the planners that answer in a few microseconds (a rest-to-rest jerk plan): no
    checks, no copies, every slot set (``tests/trajectory/test_jerk_rest.py`` checks it
    against :func:`trusted`). ``breaks`` and ``coefs`` must already be read-only.
    """
    new: Any = _Open()
    new.breaks = breaks
    new.coefs = coefs
    new.joint_names = joint_names
    new.limits = limits
    new.mimic = ()
    new.profile = profile
    new.robot = robot
    new.poses = None
    new.pose_times = None
    new._d = ()
    new.__class__ = Trajectory
    return new  # type: ignore[no-any-return]


def concatenate(parts: list[Trajectory]) -> Trajectory:
    """Join trajectories end to end (each starts where the previous one ends).

    Args:
        parts: Trajectories with the same joints; their metadata is taken from the first.

    Raises:
        InputError: ``parts`` is empty.
    """
    if not parts:
        raise InputError("parts", "nothing to concatenate")
    deg = max(p.coefs.shape[1] for p in parts)
    breaks = [np.zeros(1)]
    coefs = []
    t0 = 0.0
    for p in parts:
        c = np.zeros((p.coefs.shape[0], deg, p.dof))
        c[:, : p.coefs.shape[1]] = p.coefs
        coefs.append(c)
        breaks.append(p.breaks[1:] + t0)
        t0 += p.duration
    b = np.concatenate(breaks)
    c = np.concatenate(coefs)
    keep = np.diff(b) > 1e-13 * b[-1]  # drop zero-length pieces left by the parts
    b = np.concatenate([[0.0], b[1:][keep]])
    return parts[0].replace(breaks=b, coefs=c[keep])


def _taylor_shift(c: FloatArray, shift: FloatArray) -> FloatArray:
    """Re-expand polynomials about a new origin.

    Args:
        c: Coefficients, shape (P, n + 1) ascending.
        shift: New origins in the old local time, shape (P,).

    Returns:
        Coefficients of ``p(shift + τ)`` in τ, shape (P, n + 1).
    """
    from math import comb

    n = c.shape[1] - 1
    out = np.zeros_like(c)
    for m in range(n + 1):
        for k in range(m, n + 1):
            out[:, m] += comb(k, m) * c[:, k] * shift ** (k - m)
    return out


def merge_joints(
    per_joint: list[tuple[FloatArray, FloatArray]], *, rtol: float = 1e-13
) -> tuple[FloatArray, FloatArray]:
    """Put per-joint piecewise polynomials on one common set of breakpoints.

    Args:
        per_joint: For each joint, ``(breaks, coefs)`` with breaks shape (P_i + 1,) from 0 to
            the same end time and coefs shape (P_i, n_i + 1) ascending.
        rtol: Breakpoints closer than ``rtol`` times the end time are merged.

    Returns:
        ``(breaks, coefs)`` with shapes (K + 1,) and (K, n + 1, dof).
    """
    end = max(float(b[-1]) for b, _ in per_joint)
    allb = np.unique(np.concatenate([b for b, _ in per_joint]))
    tol = rtol * end
    keep = [0.0]
    for x in allb[1:]:
        if x - keep[-1] > tol:
            keep.append(float(x))
    keep[-1] = end
    U = np.array(keep)
    deg = max(c.shape[1] for _, c in per_joint)
    out = np.zeros((U.size - 1, deg, len(per_joint)))
    mids = 0.5 * (U[:-1] + U[1:])
    for i, (b, c) in enumerate(per_joint):
        cc = np.zeros((c.shape[0], deg))
        cc[:, : c.shape[1]] = c
        p = np.clip(np.searchsorted(b, mids, side="right") - 1, 0, c.shape[0] - 1)
        out[:, :, i] = _taylor_shift(cc[p], U[:-1] - b[p])
    return U, out
