"""Streamed and recorded motion: servo targets, jog velocities, a trajectory played back.

Each generator follows the trackers' contract (``_tracking``): it takes the last accepted
command, proposes the next as a :class:`~armature.control._tracking.TrackOut`, and moves
its own state on only in ``accept``; the safety gate checks every proposal.

* :class:`ServoTracker` — ``arm.servo(q | pose)``: Ruckig's online position interface
  toward the latest target, extrapolated at the stream's own velocity (a steady stream is
  tracked without lag), within the arm's limits times the speed override. The arm's
  deadman (``servo_timeout``) is checked by the arm, which brakes.
* :class:`JogTracker` — ``arm.jog(qd | twist)``: Ruckig's velocity interface toward the
  joint velocity (a twist mapped through the Jacobian's inverse every cycle), with a
  look-ahead: a candidate whose stop at the jog's limits would leave the position limits
  is not proposed; the jog stops instead (from the last accepted command, whose stop was
  inside by the same rule).
* :class:`TrajTracker` — ``arm.play(traj)``: a :class:`~armature.Trajectory` sampled at
  the control period (a joint-space Ruckig approach first when it does not start at the
  arm's state), then a controlled stop if it does not end at rest.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import ruckig
from numpy.typing import NDArray

from armature._errors import LimitError
from armature.control._stopping import StopPlan, plan_stop
from armature.control._tracking import TrackOut, _safe_ratio, _scale_input, _update

if TYPE_CHECKING:
    from armature.control._arm import Arm

__all__ = ["JogTracker", "ServoTracker", "TrajTracker", "check_samples"]

FloatArray = NDArray[np.float64]
_VEL_SHARE = 0.9  # a stream's target velocity, at most this share of the velocity limit
_MARGIN = 1e-6  # [rad | m] a jog stops this far inside a position limit


def _limits(arm: Arm) -> tuple[list[float], list[float], list[float]]:
    f = arm.override
    lim = arm.limits
    return (
        (lim.velocity * f).tolist(),
        (lim.acceleration * f * f).tolist(),
        (lim.jerk * f**3).tolist(),
    )


class _OnlineLimits:
    """The speed override of a tracker that steers Ruckig's online input ``self.inp``."""

    arm: Arm
    inp: Any
    override: float
    vmax: list[float]

    def set_override(self, f: float) -> None:
        """The arm's limits times the override ``f`` (its first value, or a new one)."""
        if f == self.override:
            return
        self.override = f
        v, a, j = _limits(self.arm)
        self.inp.max_velocity, self.inp.max_acceleration, self.inp.max_jerk = v, a, j
        self.vmax = v


class ServoTracker(_OnlineLimits):
    """The latest streamed joint target, tracked from the last accepted command."""

    cartesian = False
    moving = True

    def __init__(self, arm: Arm, t: float, q: list[float], timeout: float) -> None:
        self.arm = arm
        self.n = n = arm.dof
        self.period = arm.period
        self.otg = ruckig.Ruckig(n, arm.period)
        self.inp = inp = ruckig.InputParameter(n)
        self.out = ruckig.OutputParameter(n)
        inp.control_interface = ruckig.ControlInterface.Position
        inp.synchronization = ruckig.Synchronization.Time
        inp.target_position = [0.0] * n
        inp.target_velocity = [0.0] * n
        inp.target_acceleration = [0.0] * n
        self.target = list(q)
        self.vel = [0.0] * n
        self.t_target = t
        self.timeout = timeout
        self.stopping: _Stopper | None = None
        self.override = -1.0
        self.set_override(arm.override)

    def set_target(self, q: list[float], t: float, timeout: float) -> None:
        """A new streamed target arrived at controller time ``t``."""
        gap = t - self.t_target
        if gap > 0.5 * self.period:
            self.vel = [
                min(max((a - b) / gap, -_VEL_SHARE * m), _VEL_SHARE * m)
                for a, b, m in zip(q, self.target, self.vmax, strict=True)
            ]
        self.target = list(q)
        self.t_target = t
        self.timeout = timeout

    def stale(self, t: float) -> bool:
        """No target for longer than the deadman allows."""
        return t - self.t_target > self.timeout + 1e-12

    def step(self, t: float, q: list[float], qd: list[float], qdd: list[float]) -> TrackOut:
        if self.stopping is not None:
            return self.stopping.step()
        arm = self.arm
        age = t + self.period - self.t_target
        lo, hi = arm.lower_l, arm.upper_l
        A = self.inp.max_acceleration
        goal = []
        vel = []
        for i, (g, v) in enumerate(zip(self.target, self.vel, strict=True)):
            x = g + v * age
            # arrive at rest where the extrapolated goal could not be stopped inside
            room = v * v / (2.0 * A[i]) + abs(v) * self.period
            if x + room > hi[i] - _MARGIN and v > 0 or x - room < lo[i] + _MARGIN and v < 0:
                x, v = min(max(g, lo[i]), hi[i]), 0.0
            goal.append(x)
            vel.append(v)
        # planned in the goal's own frame (as a moving goal, ``_Follower``): the error to
        # the extrapolated goal goes to zero, so a steady stream is tracked without lag
        # and a new target only changes the error, never the commanded state
        dt = self.period
        inp = self.inp
        inp.current_position = [a - g + v * dt for a, g, v in zip(q, goal, vel, strict=True)]
        inp.current_velocity = [a - v for a, v in zip(qd, vel, strict=True)]
        inp.current_acceleration = qdd
        inp.max_velocity = [max(m - abs(v), 0.05 * m) for m, v in zip(self.vmax, vel, strict=True)]
        _update(self.otg, inp, self.out, "to the servo target")
        out = self.out
        cand = TrackOut(
            [g + e for g, e in zip(goal, out.new_position, strict=True)],
            [v + e for v, e in zip(vel, out.new_velocity, strict=True)],
            list(out.new_acceleration),
            False,
        )
        lim = arm.limits
        V, A2, J = lim.velocity.tolist(), lim.acceleration.tolist(), lim.jerk.tolist()
        if _inside(plan_stop(cand.q, cand.qd, cand.qdd, V, A2, J), lo, hi):
            return cand
        # a stream into a position limit: the candidate could not stop inside it; the
        # servo stops from the last command instead (inside by the same rule), no fault
        self.stopping = _Stopper(stop_within(arm, q, qd, qdd), self.period)
        return self.stopping.step()

    def accept(self, o: TrackOut) -> None:
        if self.stopping is not None:  # the next step otherwise starts from the command
            self.stopping.k += 1


class _Stopper:
    """A stop at given limits, sampled at the period (a jog that stops, a play's end)."""

    def __init__(self, plan: StopPlan, dt: float) -> None:
        self.plan = plan
        self.dt = dt
        self.k = 0

    def step(self) -> TrackOut:
        tk = (self.k + 1) * self.dt
        q, qd, qdd = self.plan.at(tk)
        return TrackOut(q, qd, qdd, tk >= self.plan.duration)


def _inside(plan: StopPlan, lo: list[float], hi: list[float]) -> bool:
    return all(
        p >= a + _MARGIN and r <= b - _MARGIN
        for p, r, a, b in zip(plan.lo, plan.hi, lo, hi, strict=True)
    )


def stop_within(arm: Arm, q: list[float], qd: list[float], qdd: list[float]) -> StopPlan:
    """A stop at the override's limits when it stays inside, else at the full limits."""
    V, A, J = _limits(arm)
    plan = plan_stop(q, qd, qdd, V, A, J)
    if arm.override < 1.0 and not _inside(plan, arm.lower_l, arm.upper_l):
        lim = arm.limits
        plan = plan_stop(
            q, qd, qdd, lim.velocity.tolist(), lim.acceleration.tolist(), lim.jerk.tolist()
        )
    return plan


class JogTracker(_OnlineLimits):
    """A held joint velocity or tool twist (velocity interface, stopping before a limit)."""

    cartesian = False
    moving = True

    def __init__(self, arm: Arm) -> None:
        self.arm = arm
        self.n = n = arm.dof
        self.period = arm.period
        self.otg = ruckig.Ruckig(n, arm.period)
        self.inp = inp = ruckig.InputParameter(n)
        self.out = ruckig.OutputParameter(n)
        inp.control_interface = ruckig.ControlInterface.Velocity
        inp.synchronization = ruckig.Synchronization.No
        inp.target_acceleration = [0.0] * n
        self.qd: list[float] = [0.0] * n
        self.twist: FloatArray | None = None
        self.frame = "base"
        self.stopping: _Stopper | None = None
        self.override = -1.0
        self.set_override(arm.override)

    def set(self, qd: FloatArray | None, twist: FloatArray | None, frame: str) -> None:
        self.qd = [0.0] * self.n if qd is None else np.asarray(qd, np.float64).tolist()
        self.twist = None if twist is None else np.asarray(twist, np.float64)
        self.frame = frame
        self.stopping = None

    @property
    def idle(self) -> bool:
        return self.twist is None and not any(self.qd)

    def _target(self, q: list[float]) -> list[float]:
        vmax = self.vmax
        if self.twist is None:
            want = self.qd
        else:
            arm = self.arm
            qa = np.array(q)
            T, J = arm.pose_and_jacobian(qa)
            w = self.twist
            v, om = w[:3], w[3:]
            if self.frame == "tool":
                R = T[:3, :3] @ arm.E[:3, :3]
                v, om = R @ v, R @ om
            lever = T[:3, :3] @ arm.E[:3, 3]
            tw = np.concatenate([v - np.cross(om, lever), om])  # the T6 origin's twist
            from armature.control._tracking import _RATES, _rates

            solve_min_norm = (_RATES or _rates())[2]
            out = np.empty(self.n)
            solve_min_norm(np.ascontiguousarray(J), tw, out)
            want = out.tolist()
        peak = max((abs(x) / m for x, m in zip(want, vmax, strict=True)), default=0.0)
        if self.twist is not None and peak > 1.0:  # keep the twist's direction
            return [x / peak for x in want]
        return [min(max(x, -m), m) for x, m in zip(want, vmax, strict=True)]

    def step(self, t: float, q: list[float], qd: list[float], qdd: list[float]) -> TrackOut:
        if self.stopping is not None:
            return self.stopping.step()
        inp = self.inp
        inp.current_position, inp.current_velocity, inp.current_acceleration = q, qd, qdd
        inp.target_velocity = self._target(q)
        done = _update(self.otg, inp, self.out, "jogging")
        out = self.out
        cand = TrackOut(
            list(out.new_position), list(out.new_velocity), list(out.new_acceleration), False
        )
        if done and self.idle:
            return TrackOut(cand.q, [0.0] * self.n, [0.0] * self.n, True)
        V, A, J = _limits(self.arm)
        if _inside(plan_stop(cand.q, cand.qd, cand.qdd, V, A, J), *self._bounds()):
            return cand
        # the candidate could not stop inside a position limit: stop from the last command
        self.stopping = _Stopper(stop_within(self.arm, q, qd, qdd), self.period)
        return self.stopping.step()

    def _bounds(self) -> tuple[list[float], list[float]]:
        return self.arm.lower_l, self.arm.upper_l

    def accept(self, o: TrackOut) -> None:
        if self.stopping is not None:
            self.stopping.k += 1


class TrajTracker:
    """A trajectory played from the arm's state: an approach, the samples, a stop.

    Played at the time scale ``σ = speed × override`` on its own path: its time ``τ``
    advances ``σ`` per second and the command is ``Q(τ)``, ``Q'(τ)·σ``, ``Q''(τ)·σ²``
    (``Q`` the quintic Hermite through the samples and their velocities and accelerations
    — a trajectory of ``Trajectory.from_log`` is that quintic piece by piece —; ``Q''``
    the samples' accelerations interpolated linearly, the per-cycle constant jerk of the
    trajectory generator that made them, and ``Q'`` its integral from each sample's
    velocity: the quintic's own derivatives amplify a 1e-8 rad inconsistency between
    recorded positions and accelerations into tenths of rad/s² mid-period; at ``σ = 1`` on
    the sample grid, the samples themselves, bit for bit). A trajectory within the limits
    is within them at any constant ``σ ≤ 1`` (velocities times σ, accelerations σ², jerks
    σ³).

    The slider is read when the trajectory starts and at each of its rests (a command at
    rest: zero velocity and acceleration): ``σ`` changes there, where the change adds
    nothing to the command. In between it holds: re-timing a trajectory mid-motion adds
    ``Q'·σ'`` to its acceleration and ``3Q''σσ' + Q'σ''`` to its jerk, which a trajectory
    planned at its limits has no room for (a greedy re-timing checked by the gate every
    cycle ran into a state from which no step passed — a fault — on a recorded UR5 program,
    jerk 40.09 against 40; bounded by a look-ahead over the next 0.25 s it found no room on
    that program at all).
    """

    cartesian = False
    moving = False

    def __init__(
        self,
        arm: Arm,
        samples: tuple[FloatArray, FloatArray, FloatArray],
        start: tuple[list[float], list[float], list[float]],
        label: str,
        speed: float = 1.0,
        duration: float = 0.0,
    ) -> None:
        self.arm = arm
        self.n = n = arm.dof
        self.period = dt = arm.period
        self.q, self.qd, self.qdd = samples
        K = len(self.q)
        # the samples' times: the period, the last one at the trajectory's end
        last = (K - 1) * dt if duration <= 0 else max(duration, (K - 2) * dt)
        self.t_end = last if K > 1 else 0.0
        self.k = 0  # samples of the trajectory accepted (sample 0 is its start)
        self.label = label
        self.stopper: _Stopper | None = None
        self.phase = "play"
        self.speed = float(speed)
        self.sigma = self.speed * arm.override  # the time scale
        self.tau = 0.0  # the trajectory's time of the last accepted command [s]
        self.exact = self.sigma == 1.0  # on the sample grid at scale 1: the samples as they are
        self._pending: tuple[float, float, bool] | None = None
        self._piece = -1
        self._coef = np.zeros((6, n))
        self._acc = (np.zeros(n), np.zeros(n))
        self._first = self._first_state()
        if self._first != start:
            self.phase = "approach"
            self.otg = ruckig.Ruckig(n, arm.period)
            self.inp = inp = ruckig.InputParameter(n)
            self.out = ruckig.OutputParameter(n)
            inp.control_interface = ruckig.ControlInterface.Position
            inp.synchronization = ruckig.Synchronization.Time
            inp.current_position, inp.current_velocity, inp.current_acceleration = start
            inp.target_position, inp.target_velocity, inp.target_acceleration = self._first
            self._approach_limits()
        self._vel_f = self._acc_f = self.speed * arm.override  # the approach's limit factors
        self._next = "play"

    def _first_state(self) -> tuple[list[float], list[float], list[float]]:
        s = self.sigma
        return self.q[0].tolist(), (self.qd[0] * s).tolist(), (self.qdd[0] * s * s).tolist()

    def _approach_limits(self) -> None:
        v, a, j = _limits(self.arm)
        s = self.speed
        self.inp.max_velocity = [x * s for x in v]
        self.inp.max_acceleration = [x * s * s for x in a]
        self.inp.max_jerk = [x * s**3 for x in j]

    def set_override(self, f: float) -> None:
        if self.phase == "approach":
            # the approach is a joint motion: its velocity limits follow at once, its
            # acceleration and jerk only as far as it can still brake as planned (the rule
            # of JointTracker.set_override; lowering them at once had the gate refuse
            # braking states: "velocity while braking 3.151 > 3.15")
            g = self.speed * f
            want = g / self._acc_f
            lam = want
            if want < 1.0:
                lam = _safe_ratio(self.inp, want, self.arm.limits.velocity.tolist())
            self._acc_f *= lam
            _scale_input(self.inp, g / self._vel_f, lam)
            self._vel_f = g
            # the approach ends in the trajectory's first state at its time scale (from
            # rest, as recorded and planned trajectories start, the same state)
            self.sigma = self.speed * f
            self.exact = self.sigma == 1.0
            first = self._first_state()
            if first != self._first:
                self._first = first
                self.inp.target_position, self.inp.target_velocity = first[0], first[1]
                self.inp.target_acceleration = first[2]

    # ------------------------------------------------------------------ the path
    def _eval(self, tau: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``Q, Q', Q''`` at trajectory time ``tau`` (see the class)."""
        dt = self.period
        K = len(self.q)
        # (a time a rounding short of a sample is that sample's piece, at its start)
        i = min(int(tau / dt + 1e-9), K - 2)
        if i != self._piece:
            self._piece = i
            t0 = i * dt
            h = (self.t_end if i == K - 2 else (i + 1) * dt) - t0
            q0, v0, a0 = self.q[i], self.qd[i], self.qdd[i]
            q1, v1, a1 = self.q[i + 1], self.qd[i + 1], self.qdd[i + 1]
            c = self._coef
            c[0], c[1], c[2] = q0, v0, 0.5 * a0
            dq = q1 - q0
            c[3] = (20 * dq - (8 * v1 + 12 * v0) * h - (3 * a0 - a1) * h * h) / (2 * h**3)
            c[4] = (-30 * dq + (14 * v1 + 16 * v0) * h + (3 * a0 - 2 * a1) * h * h) / (2 * h**4)
            c[5] = (12 * dq - 6 * (v1 + v0) * h + (a1 - a0) * h * h) / (2 * h**5)
            self._acc = (a0, (a1 - a0) / h)
        c = self._coef
        x = tau - i * dt
        p = c[0] + x * (c[1] + x * (c[2] + x * (c[3] + x * (c[4] + x * c[5]))))
        a0, jerk = self._acc
        # the velocity integrates that acceleration (the quintic's own would step by more
        # than a·dt where the samples are at the acceleration limit)
        v = c[1] + x * (a0 + 0.5 * x * jerk)
        return p, v, a0 + x * jerk

    def _play(self, at_rest: bool) -> TrackOut:
        target = self.speed * self.arm.override
        if at_rest and target != self.sigma:
            self.sigma = target  # the slider, taken at a rest
            self.exact = False
            # on a rest (this sample and the next at rest, in the same place) the
            # trajectory's time moves to the next sample without moving anything: on the
            # grid again, and at scale 1 the samples themselves again
            k = int(np.ceil(self.tau / self.period - 1e-9))
            if k < len(self.q) - 1 and self._rests(k):
                self.k, self.tau = k, k * self.period
                self.exact = target == 1.0
        if self.exact:
            k = self.k + 1
            self._pending = None
            return TrackOut(self.q[k].tolist(), self.qd[k].tolist(), self.qdd[k].tolist(), False)
        s = self.sigma
        tau = self.tau + s * self.period
        end = tau >= self.t_end - 1e-12
        if end:
            tau = self.t_end
        if end and len(self.q) > 1:
            Q, V, A = self.q[-1], self.qd[-1], self.qdd[-1]
        else:
            Q, V, A = self._eval(tau)
        self._pending = (tau, s, end)
        return TrackOut(Q.tolist(), (V * s).tolist(), (A * (s * s)).tolist(), False)

    def _rests(self, k: int) -> bool:
        """Samples k and k + 1 are at rest in the same place (and so is the way there)."""
        i = max(int(self.tau / self.period), 0)
        rows = slice(i, k + 2)
        return bool(
            not self.qd[rows].any()
            and not self.qdd[rows].any()
            and (self.q[rows] == self.q[i]).all()
        )

    def step(self, t: float, q: list[float], qd: list[float], qdd: list[float]) -> TrackOut:
        if self.phase == "approach":
            done = _update(self.otg, self.inp, self.out, f"to the start of {self.label}")
            out = self.out
            if done:  # exactly the trajectory's first sample (at its time scale)
                self._next = "play"
                return TrackOut(*self._first, False)
            self._next = "approach"
            return TrackOut(
                list(out.new_position), list(out.new_velocity), list(out.new_acceleration), False
            )
        if self.phase == "stop":
            assert self.stopper is not None
            return self.stopper.step()
        past = self.k + 1 >= len(self.q) if self.exact else self.tau >= self.t_end - 1e-12
        if past:  # past the end, still moving: a controlled stop
            self.stopper = _Stopper(stop_within(self.arm, q, qd, qdd), self.period)
            self.phase = "stop"
            return self.stopper.step()
        o = self._play(not any(qd) and not any(qdd))
        last = (self.k + 1 == len(self.q) - 1) if self._pending is None else self._pending[2]
        if last:
            lim = self.arm.limits
            if all(abs(x) <= 1e-12 * v for x, v in zip(o.qd, lim.velocity, strict=True)) and all(
                abs(x) <= 1e-12 * a for x, a in zip(o.qdd, lim.acceleration, strict=True)
            ):  # at rest, to the rounding of the last piece's end
                z = [0.0] * self.n
                o = TrackOut(o.q, z, list(z), True)
        return o

    def accept(self, o: TrackOut) -> None:
        if self.phase == "approach":
            if self._next == "play":
                self.phase = "play"
            else:
                self.out.pass_to_input(self.inp)
        elif self.phase == "stop":
            assert self.stopper is not None
            self.stopper.k += 1
        elif self._pending is None:
            self.k += 1
            self.tau = self.k * self.period if self.k < len(self.q) - 1 else self.t_end
        else:
            self.tau = self._pending[0]
            self._pending = None


def check_samples(arm: Arm, q: FloatArray, qd: FloatArray, qdd: FloatArray, label: str) -> None:
    """A trajectory's samples at the period within the gate's limits, before anything moves.

    Raises:
        LimitError: A sample or a step the gate would refuse (the first, with its joint).
    """
    lim = arm.limits
    dt = arm.period
    v, a, j = lim.velocity, lim.acceleration, lim.jerk
    lo, hi = arm.lower, arm.upper
    tests: list[tuple[str, Any, Any]] = [
        ("a finite value", ~np.isfinite(np.hstack([q, qd, qdd])), None),
        ("position", (q < lo - 1e-9 * (1 + np.abs(q))) | (q > hi + 1e-9 * (1 + np.abs(q))), None),
        ("velocity", np.abs(qd) > v * (1 + 1e-9) + 1e-12, v),
        ("acceleration", np.abs(qdd) > a * (1 + 1e-9) + 1e-12, a),
    ]
    if len(q) > 1:
        tests += [
            ("position step", np.abs(np.diff(q, axis=0)) > v * dt * (1 + 1e-6) + 1e-12, v * dt),
            ("velocity step", np.abs(np.diff(qd, axis=0)) > a * dt * (1 + 1e-6) + 1e-9, a * dt),
            ("jerk", np.abs(np.diff(qdd, axis=0)) > j * dt * (1 + 1e-6) + 1e-6, j * dt),
        ]
    for what, bad, bound in tests:
        if bad.any():
            row, col = np.argwhere(bad)[0]
            col = int(col) % arm.dof
            joint = arm.robot.joint_names[col]
            lim_v = (
                float("nan") if bound is None else float(np.broadcast_to(bound, (arm.dof,))[col])
            )
            raise LimitError(
                f"{arm.name}: {label} needs joint '{joint}' {what} beyond its limit at "
                f"sample {int(row)} (t = {row * dt:.4g} s); not started",
                joint=joint,
                quantity=what,
                value=float("nan"),
                limit=lim_v,
            )
