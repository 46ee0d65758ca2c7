"""Trajectory generators of one arm: a record in, a record out (Ruckig's own shape).

Each cycle a generator takes the last *accepted* command ``(q, q̇, q̈)`` and proposes the
next one as a :class:`TrackOut`; it changes its own state only in :meth:`accept`, once the
safety gate has let the proposal through. Nothing here writes into the arm.

* :class:`JointTracker` — one Ruckig over the joints (position interface, phase
  synchronised: a straight joint line from rest), or, for a moving goal, Ruckig planning
  the error to the goal in the goal's own frame;
* :class:`CartTracker` — one Ruckig over ``(p, r)``, the tool position and the rotation
  vector from the segment's start orientation (a straight line and a slerp), each sample
  solved by IK seeded with the last command, its joint rates from the Jacobian
  (:func:`joint_rates`);
* :class:`Brake` — the controlled stop to rest at the arm's *full* limits (not a
  segment's scaled ones): the closed-form plan of ``_stopping``, along the joint line
  when the state is on one, else each joint its own shortest stop.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import ruckig
from numpy.typing import NDArray

from armature._errors import LimitError
from armature.control import _rates_kernel
from armature.control._scalar import log_rel
from armature.control._stopping import plan_stop
from armature.ik._into import _EPS as _IK_EPS
from armature.ik._into import _TOL as _IK_TOL
from armature.ik._into import ik_into
from armature.kinematics import _jacobian as _kin_jacobian
from armature.trajectory._ruckig_safe import NUDGES, calculate_safe

if TYPE_CHECKING:
    from armature.control._arm import Arm
from armature.control._segments import Segment

__all__ = ["Brake", "CartTracker", "JointTracker", "PlayTracker", "TrackOut", "moves"]

FloatArray = NDArray[np.float64]
# ValueError: a result code the Python binding's enum lacks (-101, ErrorTrajectoryDuration:
# a profile longer than Ruckig's numerical bound, e.g. an approach at a slider of 0.05)
_RUCKIG_ERRORS = (RuntimeError, ValueError, ruckig.RuckigError)
_WORKING = ruckig.Result.Working
_FINISHED = ruckig.Result.Finished
# a moving goal is reached when the error is this small [rad | m] and its rate [per s]
_REACH_POS = 1e-6
_DELTA_MAX = 1e-5  # [rad | m] larger: another IK branch, not a tolerance (no offset)
_REACH_VEL = 1e-4
_SYNC_FALLBACK = (ruckig.Synchronization.Time, ruckig.Synchronization.No)
_LIMIT_FIELDS = ("max_velocity", "max_acceleration", "max_jerk")


@dataclass(slots=True)
class TrackOut:
    """One proposed command: joint positions, velocities, accelerations; goal reached."""

    q: list[float]
    qd: list[float]
    qdd: list[float]
    finished: bool
    # the same q, qd, qdd as one float64 array (3·dof,) where the tracker computed them
    # in one (the gate copies it whole); it is the tracker's buffer, rewritten next cycle.
    # With a block the lists must be fresh ones of its doubles: the arm keeps them as the
    # accepted command's lists
    block: FloatArray | None = None


def moves(seg: Segment) -> bool:
    """Whether a segment's goal moves (variable, functional or link terms)."""
    pos = seg.position
    return pos is not None and any(t.kind in ("var", "func", "link") for t in pos.terms())


def _update(otg: Any, inp: Any, out: Any, what: str) -> bool:
    """One online step; True when finished.

    Where Ruckig fails (a state on one of its numerical boundaries, a 2·a³/j² move, or
    no phase-synchronised profile), the step is retried with weaker synchronisation,
    then with the limits lowered by the nudges of ``trajectory._ruckig_safe`` (lowered:
    still within the limits), which then stay for the rest of the segment.
    """
    res = _step(otg, inp, out)
    if res == _WORKING or res == _FINISHED:
        return bool(res == _FINISHED)
    first = res
    sync = inp.synchronization
    saved = [list(getattr(inp, f)) for f in _LIMIT_FIELDS]
    for eps in (0.0, *NUDGES):
        if eps:
            for name, vals in zip(_LIMIT_FIELDS, saved, strict=True):
                setattr(inp, name, [x * (1.0 - eps) for x in vals])
        for s in (sync, *_SYNC_FALLBACK):
            inp.synchronization = s
            res = _step(otg, inp, out)
            if res == _WORKING or res == _FINISHED:
                inp.synchronization = sync
                return bool(res == _FINISHED)
    inp.synchronization = sync
    for name, vals in zip(_LIMIT_FIELDS, saved, strict=True):
        setattr(inp, name, vals)
    raise LimitError(f"no trajectory within the limits {what} (ruckig: {first})")


def _step(otg: Any, inp: Any, out: Any) -> Any:
    """``otg.update``'s result, or Ruckig's reason (the first line) when it raised."""
    try:
        return otg.update(inp, out)
    except _RUCKIG_ERRORS as exc:
        return str(exc).strip().splitlines()[0] if str(exc).strip() else "error"


class _Follower:
    """The moving-goal law shared by joint and Cartesian trackers."""

    otg: Any
    inp: Any
    out: Any
    n: int
    vmax: list[float]
    vlim: list[float]
    prev_goal: list[float]
    zeros: list[float]
    period: float
    _follow_bufs: tuple[Any, ...] | None = None  # follow()'s, made on its first call

    def follow(
        self, g1: list[float], x: list[float], xd: list[float], xdd: list[float]
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, bool]:
        """One cycle toward a moving goal, planned in the goal's own frame.

        Ruckig plans the error ``e = x − g`` to zero (it finishes there, exactly, for a goal
        moving at constant speed, where planning toward the goal's current value would lag
        it forever); the limits left to the error are the limits less the goal's speed.
        Returns the absolute state at the end of the cycle, ``x, ẋ, ẍ`` (n each) as views of
        one block ``[x, ẋ, ẍ]`` (the tracker's buffer, rewritten next cycle), the block,
        and whether the goal is reached.
        """
        bufs = self._follow_bufs
        n = self.n
        if bufs is None:
            o = np.empty(4 * n)
            blk = np.empty(3 * n)
            bufs = self._follow_bufs = (
                np.empty(6 * n),
                o,
                o[n : 2 * n],
                o[2 * n : 3 * n],
                o[3 * n :],
                np.empty(3 * n),
                blk,
                blk[:n],
                blk[n : 2 * n],
                blk[2 * n :],
                _packer(6 * n),
                _packer(3 * n),
            )
            # the error's target, and time (not phase) synchronisation (the error is not a
            # straight-line motion): set once, nothing else changes them
            self.inp.target_position = self.zeros
            self.inp.target_velocity = self.zeros
            self.inp.synchronization = ruckig.Synchronization.Time
        vin, o, o_pos, o_vel, o_vmax, e, blk, bx, bxd, bxdd, pack6, pack3 = bufs
        pre, _, post = _FOLLOW or _follow()
        # vg1 = min(max((g1 − prev)/dt, −vlim), vlim); x − prev; xd − vg1;
        # max(vmax − |vg1|, 0.05·vmax): compiled, the same operations
        # vin[:] = g1 + prev + vlim + vmax + x + xd, the same doubles packed in place
        pack6(vin, 0, *g1, *self.prev_goal, *self.vlim, *self.vmax, *x, *xd)
        pre(vin, self.period, o)
        inp = self.inp
        inp.current_position = o_pos.tolist()
        inp.current_velocity = o_vel.tolist()
        inp.current_acceleration = xdd
        inp.max_velocity = o_vmax.tolist()
        _update(self.otg, inp, self.out, "to the moving goal")
        out = self.out
        # blk = [g1 + e, vg1 + ė, ë] and the reach test, compiled on Ruckig's own doubles
        pack3(e, 0, *out.new_position, *out.new_velocity, *out.new_acceleration)
        near = post(vin, o, e, _REACH_POS, _REACH_VEL, blk)
        return bx, bxd, bxdd, blk, near == 1


class JointTracker(_Follower):
    """A joint-space motion to a fixed q, or following a moving goal solved by IK."""

    cartesian = False

    def __init__(
        self,
        arm: Arm,
        seg: Segment,
        q_goal: FloatArray,
        start: tuple[list[float], list[float], list[float]],
    ) -> None:
        self.arm = arm
        self.seg = seg
        self.moving = moves(seg)
        self.n = n = arm.dof
        self.period = arm.period
        self.zeros = [0.0] * n
        self.otg = ruckig.Ruckig(n, arm.period)
        self.inp = inp = ruckig.InputParameter(n)
        self.out = ruckig.OutputParameter(n)
        inp.control_interface = ruckig.ControlInterface.Position
        inp.synchronization = ruckig.Synchronization.Phase
        inp.current_position, inp.current_velocity, inp.current_acceleration = start
        self.override = self.f0 = arm.override  # the speed override it was planned with
        self.acc_f = arm.override  # the override its acceleration and jerk limits follow
        s = seg.speed * arm.override
        lim = arm.limits
        self.vfull = lim.velocity.tolist()  # what the gate holds every command to
        self.vmax = (lim.velocity * s).tolist()
        self.vlim = (lim.velocity * s * 0.9).tolist()
        inp.max_velocity = self.vmax
        inp.max_acceleration = (lim.acceleration * s * s).tolist()
        inp.max_jerk = (lim.jerk * s**3).tolist()
        inp.target_position = q_goal.tolist()
        inp.target_velocity = self.zeros
        inp.target_acceleration = self.zeros
        self.prev_goal = q_goal.tolist()
        self._pending_goal: list[float] = self.prev_goal
        if lim.tool_speed is not None and not self.moving:
            arm.slow_for_tool_speed(self)
        self.line = None if self.moving else _line_input(self, start, q_goal)
        self.line_vfull = 0.0
        self._what = f"to {seg.label or 'the goal'}"
        if self.line is not None:
            d = self.line[4]
            # the line's command, computed into one block (the gate copies it whole)
            self._line_q0 = np.array(self.line[3], np.float64)
            self._line_d = np.array(d, np.float64)
            self._block = np.empty(3 * n)
            self._views = (self._block[:n], self._block[n : 2 * n], self._block[2 * n :])
            self.line_vfull = min(
                (v / abs(x) for v, x in zip(self.vfull, d, strict=True) if x != 0.0),
                default=math.inf,
            )

    def duration(self) -> float:
        """Duration [s] from now to the goal (offline calculation)."""
        if self.line is not None:
            traj = ruckig.Trajectory(1)
            calculate_safe(ruckig.Ruckig(1), self.line[1], traj, names=("path",))
            return float(traj.duration)
        traj = ruckig.Trajectory(self.n)
        calculate_safe(ruckig.Ruckig(self.n), self.inp, traj, names=self.arm.robot.joint_names)
        return float(traj.duration)

    def set_override(self, f: float) -> None:
        """The speed override changed: the same path, its limits times f, f², f³ (online).

        Velocity limits follow at once. Acceleration and jerk follow as far as the motion
        can still brake as its plan did: lowered only while a stop at the lowered limits
        from the current state ends short of the goal and under the full velocity limit
        (see :func:`_safe_ratio`), so a lowered slider never makes it run past its goal.
        """
        r = f / self.override
        if r == 1.0:
            return
        self.override = f
        want = f / self.acc_f  # the acceleration factor's change asked for
        lam = want
        if want < 1.0:
            lam = _safe_ratio(self.inp, want, self.vfull)
            if self.line is not None:
                lam = max(lam, _safe_ratio(self.line[1], want, [self.line_vfull]))
        self.acc_f *= lam
        _scale_input(self.inp, r, lam)
        self.vmax = [v * r for v in self.vmax]
        self.vlim = [v * r for v in self.vlim]
        if self.line is not None:
            _scale_input(self.line[1], r, lam)

    def set_minimum_duration(self, T: float) -> None:
        """Stretch the motion to last at least ``T`` [s] (a synchronised group's longest)."""
        self.inp.minimum_duration = T
        if self.line is not None:
            self.line[1].minimum_duration = T

    def step(self, t: float, x: list[float], xd: list[float], xdd: list[float]) -> TrackOut:
        if self.moving:
            assert self.seg.position is not None
            seed = np.array(self.prev_goal)
            g = self.arm.solve_goal(self.seg.position, t + self.period, seed, self.seg.config)
            self._pending_goal = g.tolist()
            q, qd, qdd, blk, done = self.follow(self._pending_goal, x, xd, xdd)
            return TrackOut(q.tolist(), qd.tolist(), qdd.tolist(), done, blk)
        what = self._what
        if self.line is not None:
            otg, inp, out, q0, d, goal = self.line
            done = _update(otg, inp, out, what)
            if done:  # exactly the goal, at rest
                return TrackOut(list(goal), list(self.zeros), list(self.zeros), True)
            # [q0 + d·s, d·ṡ, d·s̈], element by element as the lists were
            (sp,), (sv,), (sa,) = out.new_position, out.new_velocity, out.new_acceleration
            (_CART or _cart())[3](self._line_q0, self._line_d, sp, sv, sa, self._block)
            vq, vqd, vqdd = self._views
            return TrackOut(vq.tolist(), vqd.tolist(), vqdd.tolist(), False, self._block)
        done = _update(self.otg, self.inp, self.out, what)
        out = self.out
        if done:  # exactly the goal, at rest (Ruckig ends within its 1e-8 precision of it)
            return TrackOut(
                list(self.inp.target_position), list(self.zeros), list(self.zeros), True
            )
        return TrackOut(
            list(out.new_position), list(out.new_velocity), list(out.new_acceleration), False
        )

    def accept(self, o: TrackOut) -> None:
        if self.moving:
            self.prev_goal = self._pending_goal
        elif self.line is not None:
            self.line[2].pass_to_input(self.line[1])
        else:
            self.out.pass_to_input(self.inp)


def _safe_ratio(inp: Any, want: float, vfull: list[float]) -> float:
    """The smallest factor in [want, 1] for the acceleration (squared: jerk cubed) limits.

    A factor is safe when, for every coordinate moving toward its target, the time-optimal
    stop from its current state at the scaled limits (:class:`Stop1D`) ends short of the
    target and never exceeds ``vfull``: lowering further would have Ruckig run past the
    goal (off the path; on a position limit, a refused command) or overshoot the speed.
    """
    from armature.control._stopping import Stop1D

    x = inp.current_position
    xd = inp.current_velocity
    xdd = inp.current_acceleration
    goal = inp.target_position
    A = inp.max_acceleration
    J = inp.max_jerk

    def ok(lam: float) -> bool:
        for i in range(len(x)):
            v, a = xd[i], xdd[i]
            if v == 0.0 and a == 0.0:
                continue
            if not (math.isfinite(A[i]) and math.isfinite(J[i])):
                continue
            st = Stop1D(x[i], v, a, A[i] * lam * lam, J[i] * lam**3)
            if st.v_peak > vfull[i] * (1 + 1e-12):
                return False
            ahead = goal[i] - x[i]
            if ahead > 0 and st.hi > goal[i] + 1e-12 * max(1.0, abs(goal[i])):
                return False
            if ahead < 0 and st.lo < goal[i] - 1e-12 * max(1.0, abs(goal[i])):
                return False
        return True

    if ok(want):
        return want
    lo, hi = want, 1.0  # ok(1.0): the current limits brake as the plan does
    for _ in range(24):
        mid = 0.5 * (lo + hi)
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return hi


def _scale_input(inp: Any, r: float, jr: float) -> None:
    inp.max_velocity = [v * r for v in inp.max_velocity]
    if jr != 1.0:
        inp.max_acceleration = [v * jr * jr for v in inp.max_acceleration]
        inp.max_jerk = [v * jr**3 for v in inp.max_jerk]


def _cart_ratio(f0: float, f_old: float, f_new: float) -> float:
    """A Cartesian segment's acceleration-and-jerk ratio: never below its start's."""
    return max(f_new, f0) / max(f_old, f0)


def _line_input(
    tr: JointTracker, start: tuple[list[float], list[float], list[float]], q_goal: FloatArray
) -> tuple[Any, Any, Any, list[float], list[float], list[float]] | None:
    """A motion from rest along the joint line ``q0 + s·(q1 − q0)``, s from 0 to 1.

    Ruckig's phase synchronisation keeps a multi-joint motion on its line only when one
    joint limits velocity, acceleration and jerk alike; otherwise it quietly falls back to
    time synchronisation, off the line. One profile of the path parameter under the
    tightest joint's limits (``V_s = min V_i / |Δq_i|``, likewise A, J) keeps it exactly
    straight. ``None`` when the motion does not start at rest (then the joints are
    planned together from their state).
    """
    q0, qd0, qdd0 = start
    inp0 = tr.inp
    V, A, J = inp0.max_velocity, inp0.max_acceleration, inp0.max_jerk
    if any(abs(v) > 1e-9 * m for v, m in zip(qd0, V, strict=True)) or any(
        abs(a) > 1e-9 * m for a, m in zip(qdd0, A, strict=True)
    ):
        return None
    goal = q_goal.tolist()
    d = [g - a for g, a in zip(goal, q0, strict=True)]
    # a displacement at rounding level (an IK answer for the pose the arm already holds)
    # is no motion: its limit ratio V / |d| would be ~1e16, which ruckig cannot plan
    moving = [i for i, x in enumerate(d) if abs(x) > 1e-12 * max(1.0, abs(q0[i]))]
    if not moving:
        return None
    vs = min(V[i] / abs(d[i]) for i in moving)
    as_ = min(A[i] / abs(d[i]) for i in moving)
    js = min(J[i] / abs(d[i]) for i in moving)
    otg = ruckig.Ruckig(1, tr.period)
    inp = ruckig.InputParameter(1)
    out = ruckig.OutputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [1.0], [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [vs], [as_], [js]
    md = getattr(inp0, "minimum_duration", None)
    if md is not None:
        inp.minimum_duration = md
    return otg, inp, out, list(q0), d, goal


class CartTracker(_Follower):
    """A straight line and slerp of the tool, or following a moving goal in Cartesian space.

    ``fit`` is the factor the segment's pre-check found (its limits times f, f², f³);
    ``None`` runs the pre-check here.
    """

    cartesian = True

    def __init__(
        self,
        arm: Arm,
        seg: Segment,
        t: float,
        start: tuple[list[float], list[float], list[float]],
        fit: float | None = None,
    ) -> None:
        from armature.control._cartesian_fit import fit_cartesian

        self.arm = arm
        self.seg = seg
        self.moving = moves(seg)
        self.n = 6
        self.period = arm.period
        self.zeros = [0.0] * 6
        self.otg = ruckig.Ruckig(6, arm.period)
        self.inp = inp = ruckig.InputParameter(6)
        self.out = ruckig.OutputParameter(6)
        q0, qd0, qdd0 = (np.array(v) for v in start)
        T0, J = arm.pose_and_jacobian(q0)
        self.R0 = T0[:3, :3].copy()
        self.R0_rows: list[list[float]] = self.R0.tolist()
        self.T = np.eye(4)  # the cycle's IK target, rewritten in place
        v = J @ qd0
        # the tool's acceleration J·q̈ + J̇·q̇ (J̇·q̇ by a finite difference along q̇): a
        # Cartesian segment that starts while the joints accelerate has no jerk step
        h = 1e-6
        a = J @ qdd0 + (arm.robot.jacobian(q0 + h * qd0) @ qd0 - v) / h
        R0T = self.R0.T
        inp.control_interface = ruckig.ControlInterface.Position
        inp.synchronization = ruckig.Synchronization.Phase
        inp.current_position = [*T0[:3, 3], 0.0, 0.0, 0.0]
        inp.current_velocity = [*v[:3], *(R0T @ v[3:])]
        inp.current_acceleration = [*a[:3], *(R0T @ a[3:])]
        lin, ang = arm.cartesian_limits()
        self.override = self.f0 = arm.override
        s = seg.speed * arm.override
        inp.max_velocity = [lin[0] * s] * 3 + [ang[0] * s] * 3
        inp.max_acceleration = [lin[1] * s * s] * 3 + [ang[1] * s * s] * 3
        inp.max_jerk = [lin[2] * s**3] * 3 + [ang[2] * s**3] * 3
        # the IK of the start pose differs from q0 by the solver's tolerance (~1e-7 rad):
        # an offset that, unheeded, reads as a jerk of δ/dt³ in the first cycle. The
        # path is solved relative to it (it stays constant, below any pose tolerance).
        q_ik = np.array(arm.ik_list(T0, q0, "the start of the Cartesian path"))
        d = q0 - q_ik
        self.delta = d if float(np.abs(d).max()) < _DELTA_MAX else np.zeros(arm.dof)
        self.delta_l: list[float] = self.delta.tolist()
        # the cycle's buffers (``_solve``): written in place, nothing allocated per cycle
        n = arm.dof
        self._s = np.empty(18)  # x, xd, xdd
        self._qa = np.empty(n)  # the last accepted q: the IK seed
        self._g = np.empty(6)  # a moving goal's coordinates
        self._nearest = _nearest(arm.robot)
        self._block = np.empty(3 * n)  # the command: q, qd, qdd
        self._qn, self._qd, self._qdd = (
            self._block[:n],
            self._block[n : 2 * n],
            self._block[2 * n :],
        )
        self._q2 = np.empty(n)
        self._v, self._a = np.empty(6), np.empty(6)
        self._J, self._J2 = np.empty((6, n)), np.empty((6, n))
        self._what = f"to position {seg.position.name!r}" if seg.position is not None else ""
        self.x: list[float] = list(inp.current_position)
        self.xd: list[float] = list(inp.current_velocity)
        self.xdd: list[float] = list(inp.current_acceleration)
        assert seg.position is not None
        G = arm.goal_pose(seg.position, t + arm.period)
        x = log_rel(self.R0_rows, G)
        inp.target_position = x
        inp.target_velocity = self.zeros
        inp.target_acceleration = self.zeros
        self.prev_goal = x
        self.fit_path: FloatArray | None = None  # the pre-check's joint samples (fit None)
        if fit is None:
            fit = fit_cartesian(arm, self, q0, qd0, qdd0, seg.position.name)
        self.fit = fit
        self.scale(fit)
        self._pending: tuple[list[float], list[float], list[float], list[float]] | None = None

    def scale(self, f: float) -> None:
        """Slow the segment: velocity limits times f, acceleration f², jerk f³."""
        inp = self.inp
        if f != 1.0:
            inp.max_velocity = [v * f for v in inp.max_velocity]
            inp.max_acceleration = [v * f * f for v in inp.max_acceleration]
            inp.max_jerk = [v * f**3 for v in inp.max_jerk]
        self.vmax = list(inp.max_velocity)
        self.vlim = [v * 0.9 for v in self.vmax]

    def set_override(self, f: float) -> None:
        """The speed override changed: the same line and slerp, limits times f, f², f³."""
        r = f / self.override
        if r != 1.0:
            jr = _cart_ratio(self.f0, self.override, f)
            self.override = f
            _scale_input(self.inp, r, jr)
            self.vmax = list(self.inp.max_velocity)
            self.vlim = [v * 0.9 for v in self.vmax]

    def step(self, t: float, q: list[float], qd: list[float], qdd: list[float]) -> TrackOut:
        arm = self.arm
        if self.moving:
            assert self.seg.position is not None
            G = arm.goal_pose(self.seg.position, t + self.period)
            gb = self._g
            if (
                G.__class__ is np.ndarray
                and G.dtype is _F64  # NumPy's own float64 (not byte-swapped): one object
                and G.flags.c_contiguous
                and (_FOLLOW or _follow())[1](self.R0, G, gb)
            ):
                g = gb.tolist()  # log_rel's numbers, compiled
            else:  # near π (or an unusual array): log_rel itself
                g = log_rel(self.R0_rows, G)
            vx, vxd, vxdd, blk, done = self.follow(g, self.x, self.xd, self.xdd)
            x, xd, xdd = vx.tolist(), vxd.tolist(), vxdd.tolist()
            self._pending = (x, xd, xdd, g)
            return self._solve(q, x, xd, xdd, done, blk)
        inp = self.inp
        inp.current_position, inp.current_velocity = self.x, self.xd
        inp.current_acceleration = self.xdd
        done = _update(self.otg, inp, self.out, self._what)
        out = self.out
        x, xd, xdd = out.new_position, out.new_velocity, out.new_acceleration
        self._pending = (x, xd, xdd, self.prev_goal)
        return self._solve(q, x, xd, xdd, done)

    def _solve(
        self,
        q: list[float],
        x: list[float],
        xd: list[float],
        xdd: list[float],
        done: bool,
        state: FloatArray | None = None,
    ) -> TrackOut:
        """The joint command of Cartesian state ``(x, ẋ, ẍ)``, seeded with ``q``.

        ``state``: the same ``x, ẋ, ẍ`` as one array (18,) where the caller has it.

        What ``exp_pose``, ``ik_list`` plus ``delta`` and :func:`joint_rates` compute, bit
        for bit (the tests compare the two), in compiled calls on the tracker's buffers:
        the target pose, the closed form's nearest solution, unwrapped and shifted, and
        the joint rates from two Jacobians. Where the closed form does not answer, the
        solution comes from ``ik_list`` (``robot.ik``: its fallback, its errors).
        """
        arm = self.arm
        robot = arm.robot
        pose_of, unwrap_shift, fd_point, _ = _CART or _cart()
        rates_first, rates_second = _FUSED or _fused()
        s = self._s
        if state is None:
            _PACK18(s, 0, *x, *xd, *xdd)  # s[:] = x + xd + xdd, the same doubles
        else:
            s[:] = state
        T = self.T
        pose_of(self.R0, s, T)
        if q is arm._cur[0]:  # the last accepted command's list: arm.q holds its values
            qa = arm.q
        else:
            qa = self._qa
            qa[:] = q
        qn = self._qn
        buf = arm._ik_buf
        nb = self._nearest
        if nb is not None:  # ik_into's kernel call, bound at the segment's start
            res = nb[0](nb[1], T, qa, _IK_EPS, buf)
            found = res[3] > 0 and res[0] <= _IK_TOL and res[1] <= _IK_TOL
        else:
            found = ik_into(robot, T, qa, buf)
        if found:
            unwrap_shift(buf, qa, arm.revolute_a, arm.lower_a, arm.upper_a, self.delta, qn)
        else:
            q_l = arm.ik_list(T, qa, "the Cartesian path")
            qn[:] = [a + b for a, b in zip(q_l, self.delta_l, strict=True)]
        J, J2, qd, qdd, a = self._J, self._J2, self._qd, self._qdd, self._a
        _jacobian_into(robot, qn, J)
        sp = rates_first(self.R0, s, J, self._v, a, qd)
        if sp > 0.0 and math.isfinite(sp):  # joint_rates' finite difference, as there
            h = 1e-7 / sp
            fd_point(qn, qd, h, self._q2)
            rates_second(J, _jacobian_into(robot, self._q2, J2), qd, h, a, qdd)
        else:
            rates_second(J, J, qd, 0.0, a, qdd)
        return TrackOut(qn.tolist(), qd.tolist(), qdd.tolist(), done, self._block)

    def accept(self, o: TrackOut) -> None:
        # the Cartesian state moves on only once its joint command passed the gate
        assert self._pending is not None
        self.x, self.xd, self.xdd, self.prev_goal = self._pending


def joint_rates(
    robot: Any,
    q: FloatArray,
    R0: FloatArray,
    x: list[float],
    xd: list[float],
    xdd: list[float],
) -> tuple[list[float], list[float]]:
    """The joint velocity and acceleration of a Cartesian state, from the Jacobian.

    ``x = [p, φ]`` with the tool orientation ``R0·exp(φ)``: the tool's angular velocity is
    ``R0·Jl(φ)·φ̇`` (``Jl`` the left Jacobian of SO(3)); ``q̇ = J⁺·[ṗ; ω]`` and
    ``q̈ = J⁺·([p̈; α] − J̇·q̇)``, ``J̇·q̇`` by a finite difference along ``q̇`` (the term
    ``J̇l·φ̇`` of α is left out: second order in the segment's rotation). Unlike finite
    differences of IK solutions this is the profile's own state: exactly zero at rest.
    ``J⁺`` is the inverse (6 joints) or the least-norm solution (more); a singular ``J``
    gives NaN, which the safety gate refuses.

    Args:
        robot: The robot (its base-frame Jacobian at T6, shape (6, dof)).
        q: Joint positions [rad | m], shape (dof,).
        R0: The segment's start orientation, shape (3, 3), C-contiguous.
        x: Cartesian position ``[p, φ]`` [m, rad], length 6.
        xd: Its velocity [m/s, rad/s], length 6.
        xdd: Its acceleration [m/s², rad/s²], length 6.

    Returns:
        ``(q̇, q̈)`` as lists of length dof.
    """
    first, second = _FUSED or _fused()
    J = np.ascontiguousarray(robot.jacobian(q))
    n = q.shape[0]
    v = np.empty(6)
    a = np.empty(6)
    qd = np.empty(n)
    qdd = np.empty(n)
    sp = first(R0, np.array([*x, *xd, *xdd]), J, v, a, qd)
    if sp > 0.0 and math.isfinite(sp):
        h = 1e-7 / sp  # a step of 1e-7 rad along q̇
        second(J, np.ascontiguousarray(robot.jacobian(q + h * qd)), qd, h, a, qdd)
    else:
        second(J, J, qd, 0.0, a, qdd)
    return qd.tolist(), qdd.tolist()


_RATES: tuple[Any, Any, Any] | None = None  # the rate kernels' entry points, once ready
_FUSED: tuple[Any, Any] | None = None
_CART: tuple[Any, Any, Any, Any] | None = None
_PACKERS: dict[int, Any] = {}


def _nearest(robot: Any) -> tuple[Any, Any] | None:
    """``ik_into``'s closed-form call for ``robot``, bound: ``(kernel, blob)``, or None.

    What :func:`armature.ik._into.ik_into` looks up on every call (the robot's 6R
    closed-form solver and its family's ``nearest`` kernel), looked up once; the cycle
    then calls the kernel with ik_into's arguments on buffers that pass its checks (a
    float64 (4, 4) pose, a float64 (dof,) seed) and reads its answer as ik_into does
    (``_IK_EPS``, ``_IK_TOL`` are ik_into's). None: no closed form (ik_into says False).
    """
    from armature.ik import _into
    from armature.ik._numeric import _fast

    got = robot._derived.get("ik.fast")
    sv, _ = _fast(robot) if got is None else got
    if sv is None:
        return None
    f = _into._NEAREST.get(sv.kind)
    if f is None:
        f = _into._NEAREST[sv.kind] = _into.entry_of(sv.kind, "nearest")
    return f, sv.blob


def _packer(n: int) -> Any:
    """``pack_into(buffer, 0, *values)`` writing ``n`` doubles into a float64 array.

    The values' doubles, bit for bit, as ``array[:] = values`` writes them (a float, an
    int or a NumPy float each), for about half the cost of NumPy's list conversion.
    """
    f = _PACKERS.get(n)
    if f is None:
        f = _PACKERS[n] = struct.Struct(f"{n}d").pack_into
    return f


_PACK18 = _packer(18)
_F64 = np.dtype(np.float64)
_FOLLOW: tuple[Any, Any, Any] | None = None


def _follow() -> tuple[Any, Any, Any]:
    """The moving goal's kernels (compiled or loaded now: warm_kernels' first call)."""
    global _FOLLOW
    _FOLLOW = _rates_kernel.follow()
    return _FOLLOW


def _cart() -> tuple[Any, Any, Any, Any]:
    """``CartTracker._solve``'s kernels (compiled or loaded now: warm_kernels' first call)."""
    global _CART
    _CART = _rates_kernel.cart()
    return _CART


def _jacobian_into(robot: Any, q: FloatArray, J: FloatArray) -> FloatArray:
    """``robot.jacobian(q)`` (the tip's, base axes) written into ``J``, (6, dof) C-order.

    The kinematics' own kernel on the robot's chain, as ``robot.jacobian`` calls it for
    one float64 q; any other case (a tree, a non-finite q) through ``robot.jacobian``
    itself (its errors).
    """
    model = robot._chain
    if model is None or _kin_jacobian._jac_only(model, q, J) != -1:
        J[:] = robot.jacobian(q)
    return J


def _rates() -> tuple[Any, Any, Any]:
    """The rate kernels' entry points (compiled or loaded now: warm_kernels' first call)."""
    global _RATES
    _RATES = _rates_kernel.kernels()
    return _RATES


def _fused() -> tuple[Any, Any]:
    """``joint_rates``' two kernels (compiled or loaded now: warm_kernels' first call)."""
    global _FUSED
    _FUSED = _rates_kernel.fused()
    return _FUSED


class PlayTracker:
    """A planned path (``movej(..., avoid=True)``): its waypoints, one joint line each.

    Each leg is a :class:`JointTracker` from rest to rest along the straight joint line
    to the next waypoint, within the segment's limits (the arm's, times ``speed``): the
    executed path is exactly the polyline the planner checked, whatever limits the robot
    model gives (a URDF gives no accelerations). The gate still checks every command.

    Raises:
        ControlError: It does not start at rest at the path's first waypoint.
    """

    cartesian = False
    moving = False

    def __init__(
        self,
        arm: Arm,
        seg: Segment,
        path: FloatArray,
        start: tuple[list[float], list[float], list[float]],
    ) -> None:
        from armature.control._errors import ControlError

        self.arm = arm
        self.seg = seg
        q0 = np.array(start[0])
        if any(start[1]) or any(start[2]):
            raise ControlError("a planned motion (avoid=True) starts at rest", robot=arm.name)
        if path.ndim != 2 or path.shape[1] != arm.dof or float(np.abs(path[0] - q0).max()) > 0:
            raise ControlError("the planned path does not start at the arm's configuration")
        self.path = np.array(path, np.float64)
        self.path[0] = q0
        self.i = 1
        self.leg = self._leg(1, start)
        self._leg_done = False

    def _leg(self, i: int, start: tuple[list[float], list[float], list[float]]) -> JointTracker:
        seg = self.seg
        label = f"{seg.label or 'the goal'} (waypoint {i} of {len(self.path) - 1})"
        sub = Segment("movej", q=self.path[i], speed=seg.speed, label=label)
        return JointTracker(self.arm, sub, self.path[i], start)

    def set_override(self, f: float) -> None:
        self.leg.set_override(f)

    def step(self, t: float, q: list[float], qd: list[float], qdd: list[float]) -> TrackOut:
        out = self.leg.step(t, q, qd, qdd)
        self._leg_done = out.finished
        if out.finished and self.i + 1 < len(self.path):
            out = TrackOut(out.q, out.qd, out.qdd, False)
        return out

    def accept(self, o: TrackOut) -> None:
        self.leg.accept(o)
        if self._leg_done and self.i + 1 < len(self.path):
            self.i += 1
            z = [0.0] * len(o.q)
            self.leg = self._leg(self.i, (list(o.q), z, list(z)))
            self._leg_done = False


class Brake:
    """A controlled stop at the arm's full limits, from the last accepted command.

    The plan of ``_stopping`` — along the joint-space line when the state is on one,
    else joint by joint — sampled at the control period: the very profile the safety gate
    checked when it accepted that command.
    """

    cartesian = False
    moving = False

    def __init__(self, arm: Arm, reason: str) -> None:
        self.reason = reason
        lim = arm.limits
        self.plan = plan_stop(
            arm.q.tolist(),
            arm.qd.tolist(),
            arm.qdd.tolist(),
            lim.velocity.tolist(),
            lim.acceleration.tolist(),
            lim.jerk.tolist(),
        )
        self.dt = arm.period
        self.k = 0  # samples accepted

    def step(self, t: float, q: list[float], qd: list[float], qdd: list[float]) -> TrackOut:
        tk = (self.k + 1) * self.dt
        qn, qdn, qddn = self.plan.at(tk)
        return TrackOut(qn, qdn, qddn, tk >= self.plan.duration)

    def accept(self, o: TrackOut) -> None:
        self.k += 1
