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
from armature.control._tracking import TrackOut, _update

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


class ServoTracker:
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

    def set_override(self, f: float) -> None:
        if f == self.override:
            return
        self.override = f
        v, a, j = _limits(self.arm)
        self.inp.max_velocity, self.inp.max_acceleration, self.inp.max_jerk = v, a, j
        self.vmax = v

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


class JogTracker:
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

    def set_override(self, f: float) -> None:
        if f == self.override:
            return
        self.override = f
        v, a, j = _limits(self.arm)
        self.inp.max_velocity, self.inp.max_acceleration, self.inp.max_jerk = v, a, j
        self.vmax = v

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
            from armature.control._rates_kernel import solve_min_norm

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
    """A trajectory played from the arm's state: an approach, the samples, a stop."""

    cartesian = False
    moving = False

    def __init__(
        self,
        arm: Arm,
        samples: tuple[FloatArray, FloatArray, FloatArray],
        start: tuple[list[float], list[float], list[float]],
        label: str,
    ) -> None:
        self.arm = arm
        self.n = n = arm.dof
        self.period = arm.period
        self.q, self.qd, self.qdd = samples
        self.k = 0  # samples of the trajectory accepted (sample 0 is its start)
        self.label = label
        self.stopper: _Stopper | None = None
        self.phase = "play"
        q0, qd0, qdd0 = start
        first = (self.q[0].tolist(), self.qd[0].tolist(), self.qdd[0].tolist())
        if first != (q0, qd0, qdd0):
            self.phase = "approach"
            self.otg = ruckig.Ruckig(n, arm.period)
            self.inp = inp = ruckig.InputParameter(n)
            self.out = ruckig.OutputParameter(n)
            inp.control_interface = ruckig.ControlInterface.Position
            inp.synchronization = ruckig.Synchronization.Time
            inp.current_position, inp.current_velocity, inp.current_acceleration = start
            inp.target_position, inp.target_velocity, inp.target_acceleration = first
            v, a, j = _limits(arm)
            inp.max_velocity, inp.max_acceleration, inp.max_jerk = v, a, j
        self._next = "play"

    def set_override(self, f: float) -> None:
        if self.phase == "approach":
            v, a, j = _limits(self.arm)
            self.inp.max_velocity, self.inp.max_acceleration, self.inp.max_jerk = v, a, j

    def step(self, t: float, q: list[float], qd: list[float], qdd: list[float]) -> TrackOut:
        if self.phase == "approach":
            done = _update(self.otg, self.inp, self.out, f"to the start of {self.label}")
            out = self.out
            if done:  # exactly the trajectory's first sample
                self._next = "play"
                return TrackOut(
                    self.q[0].tolist(), self.qd[0].tolist(), self.qdd[0].tolist(), False
                )
            self._next = "approach"
            return TrackOut(
                list(out.new_position), list(out.new_velocity), list(out.new_acceleration), False
            )
        if self.phase == "stop":
            assert self.stopper is not None
            return self.stopper.step()
        k = self.k + 1
        if k >= len(self.q):  # past the end, still moving: a controlled stop
            self.stopper = _Stopper(stop_within(self.arm, q, qd, qdd), self.period)
            self.phase = "stop"
            return self.stopper.step()
        o = TrackOut(self.q[k].tolist(), self.qd[k].tolist(), self.qdd[k].tolist(), False)
        if k == len(self.q) - 1:
            lim = self.arm.limits
            if np.all(np.abs(self.qd[k]) <= 1e-12 * lim.velocity) and np.all(
                np.abs(self.qdd[k]) <= 1e-12 * lim.acceleration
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
        else:
            self.k += 1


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
