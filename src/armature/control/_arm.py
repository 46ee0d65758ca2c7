"""One manipulator inside the control loop: its state, its queue, its generators, its gate.

Runs in the loop's process. The arm's :class:`~armature.control._state.ArmState` is
written here only, by the transition methods (``_begin``, ``_finish``, ``stop``,
``fault``, ``estop``, ``reset``, ``_rest``). Each cycle the arm

1. asks its generator (a tracker, a brake, or holding) for the next command, as a record;
2. lets it through the safety gate (``_safety``): limits, steps, and a stop from it that
   stays inside the position limits; a refused command faults the segment and the arm
   brakes from the last accepted one;
3. commits and logs it, and hands it to its driver (``_driver_io``);
4. checks what the driver measured: a driver exception, a hang, a non-finite reading, a
   jump the velocity limit cannot make, a following error above its bound fault the arm
   and latch (``DriverError``) until ``reset()``.

Every stop — halt, guard, estop, a fault, the controller closing — is a :class:`Brake` at
the arm's full limits from the last accepted command, then ``hold()``.
"""

from __future__ import annotations

import math
from collections import deque
from concurrent.futures import Future
from typing import TYPE_CHECKING, Any

import numpy as np
import ruckig
from numpy.typing import NDArray

from armature._errors import ArmatureError, CollisionError, LimitError, UnreachableError
from armature.control import _gate_kernel
from armature.control._driver_io import DriverPort
from armature.control._errors import ControlError, DriverError, EStopError
from armature.control._safety import Gate, Verdict
from armature.control._scalar import unwrap
from armature.control._segments import Measured, Segment
from armature.control._state import ArmState
from armature.control._streaming import JogTracker, ServoTracker, TrajTracker, check_samples
from armature.control._tracking import (
    Brake,
    CartTracker,
    JointTracker,
    PlayTracker,
    TrackOut,
    _packer,
    moves,
)
from armature.ik._into import ik_buffer, ik_into
from armature.trajectory._ruckig_safe import calculate_safe

if TYPE_CHECKING:
    from armature.collision import Scene
    from armature.control._collide import ArmCollision
    from armature.control._commands import Attach
    from armature.control._limits import Limits
    from armature.control._loop import Loop
    from armature.control._records import Payload
    from armature.control._transform import Position

__all__ = ["Arm", "warm_config", "warm_kernels"]

FloatArray = NDArray[np.float64]
Tracker = JointTracker | CartTracker | PlayTracker | ServoTracker | JogTracker | TrajTracker
_STREAMS = ("servo", "jog")  # segments that hand over to a queued motion at once
_CHECKED = "collision-checked"  # a joint segment's pre-check ran off the cycle
_RATES = frozenset(
    ("velocity", "acceleration", "position step", "velocity step", "jerk", "velocity while braking")
)
_RETRIES = 4
_SLOW = 0.7  # per retry: velocity x0.7, acceleration x0.49, jerk x0.34


class Arm:
    """One attached manipulator in the loop's process."""

    def __init__(self, loop: Loop, cmd: Attach) -> None:
        robot = cmd.robot
        self.loop = loop
        self.rid = cmd.rid
        self.name = cmd.name
        self.robot = robot
        self.driver = cmd.driver
        self.port = DriverPort(cmd.driver, robot.dof, cmd.name)
        self.dof = robot.dof
        self.period = loop.period
        self.Z = cmd.base
        self.E = cmd.tool
        self.Zinv = np.linalg.inv(cmd.base)
        self.Einv = np.linalg.inv(cmd.tool)
        self.Z_is_identity = bool(np.array_equal(cmd.base, np.eye(4)))
        self.E_is_identity = bool(np.array_equal(cmd.tool, np.eye(4)))
        self.limits: Limits = cmd.limits
        self._next_limits: Limits | None = None
        self.stop_group = cmd.stop_group
        lim = cmd.limits
        # the gate's position limits: the resolved ones (soft, mimic), widened to hold a
        # start outside them (it may only move back in)
        q0 = np.asarray(cmd.q0, np.float64)
        lo = robot.lower if lim.lower is None else lim.lower
        hi = robot.upper if lim.upper is None else lim.upper
        self.lower = np.minimum(lo, q0)
        self.upper = np.maximum(hi, q0)
        self.revolute_l: list[bool] = (~np.asarray(robot.is_prismatic, bool)).tolist()
        # the compiled unwrap's (``CartTracker._solve``): the lists' values as arrays
        self.revolute_a = np.array(self.revolute_l, np.float64)
        self.lower_l: list[float] = np.asarray(self.lower, np.float64).tolist()
        self.upper_l: list[float] = np.asarray(self.upper, np.float64).tolist()
        self.lower_a = np.array(self.lower_l, np.float64)
        self.upper_a = np.array(self.upper_l, np.float64)
        self.gate = Gate(
            self.lower,
            self.upper,
            cmd.limits.velocity,
            cmd.limits.acceleration,
            cmd.limits.jerk,
            loop.period,
        )
        # the candidate command, checked before it becomes the arm's (q, qd, qdd)
        d = self.dof
        self._cand = np.zeros(3 * d)  # one block: committed in one copy
        self._cq, self._cqd, self._cqdd = self._cand[:d], self._cand[d : 2 * d], self._cand[2 * d :]
        self._pack3 = _packer(3 * d)
        self._rd = np.zeros(3)  # the reading check's joint, value, bound
        self._check_reading = _gate_kernel.kernels()[1]  # compiled or loaded here
        self._take_reading, self._log_row, self.publish_row, _ = _gate_kernel.cycle()
        self._ik_buf = ik_buffer(robot)  # ik_into's output, every Cartesian cycle
        self.following = np.ascontiguousarray(cmd.following_error, np.float64)
        # the last accepted command, and the measured state
        self._cmd = np.zeros(3 * d)  # q, qd, qdd: views of one block (one copy to log)
        self.q, self.qd, self.qdd = self._cmd[:d], self._cmd[d : 2 * d], self._cmd[2 * d :]
        self.q[:] = cmd.q0
        self._cur = self._lists()
        self._at_rest = True
        self.q_meas = self.q.copy()
        self.qd_meas = np.zeros(self.dof)
        self._q_prev_meas = self.q.copy()
        self.state = ArmState.IDLE
        self.queue: deque[Segment] = deque()
        self.current: Segment | None = None
        self.tracker: Tracker | None = None
        self.brake: Brake | None = None
        self.stop_left = 0.0
        self.error: BaseException | None = None  # for the next wait()
        self.latched: DriverError | None = None
        self.settle_time = 0.0
        self.held = True
        self._prep: tuple[Segment, Future[float], tuple[float, ...], Any, Any] | None = None
        # (segment, what it was built from, tracker, error): prepare_start's, sim clock
        self._sim_prep: tuple[Segment, tuple[Any, ...], Any, BaseException | None] | None = None
        self._config_warm = False  # config='s kernel loaded in this process (warm_config)
        self._config_load: Future[None] | None = None
        self.measured = Measured()
        self.measured._eval = lambda tr: loop.eval_term(tr, self.measured.t)
        n = max(1, math.ceil(cmd.log_seconds * loop.rate - 1e-9))
        self._ring = np.empty((n, 2 + 4 * self.dof))
        self._rows = 0
        self.published: tuple[float, ...] = ()  # the status the loop last wrote for it
        self.published_row: FloatArray | None = None  # its shared-memory row (the loop's)
        # collision checks (``_collide``): the scene, the clearance; built by the loop
        self.collision_scene: Scene | None = cmd.scene
        self.clearance = float(cmd.clearance)
        self.collision: ArmCollision | None = None
        self.override = 1.0  # the speed override (ctl.speed x arm.speed_override)
        # set_tool's latest E, in program order: each segment queued after it takes it
        self.tool_latest: FloatArray = cmd.tool
        self.payload: Payload | None = None  # the last payload the driver took
        self.payload_requests: list[tuple[int, Payload]] = []  # (request id, payload)

    # ---------------------------------------------------------------- setup
    def open(self, timeout: float) -> None:
        """Open the driver, read it, and warm the kernels (off the cycle).

        Raises:
            DriverError: The driver's open or first read raised or did not return.
        """
        err = self.port.call("open", self.robot, self.q.copy(), self.period, timeout=timeout)
        if err is None:
            err = self.port.read_now(timeout=timeout)
        if err is not None:
            raise _driver_error(self, "open", err)
        if not np.isfinite(self.port.q).all() or self.port.q.shape != (self.dof,):
            raise DriverError(
                f"the driver's first reading is not finite: {self.port.q}", robot=self.name
            )
        self.q_meas[:] = self.port.q
        self._q_prev_meas[:] = self.port.q
        self.q[:] = self.port.q
        self._cur = self._lists()
        warm_kernels(self.robot, self.q)

    # ---------------------------------------------------------------- kinematics
    def ik(self, T_base: FloatArray, q0: FloatArray, config: str | None, what: str) -> FloatArray:
        """IK of a T6 goal in the robot's base frame, or :class:`UnreachableError`."""
        if config is None:
            return np.array(self.ik_list(T_base, q0, what))
        r = self.robot.ik(T_base, q0=q0, config=config)
        if not r.success:
            raise UnreachableError(f"{self.name}: {what} is out of reach ({r.reason})", result=r)
        return np.array(self.unwrap(r.q.tolist(), q0.tolist()))

    def ik_list(self, T_base: FloatArray, q0: FloatArray, what: str) -> list[float]:
        """:meth:`ik` without a configuration, as a list (the per-cycle form).

        The closed form's answer straight into the arm's buffer where ``robot.ik`` would
        succeed with it (the same q, bit for bit: :func:`armature.ik._into.ik_into`);
        every other case through ``robot.ik`` (its numeric fallback, its failure reasons).
        """
        buf = self._ik_buf
        if ik_into(self.robot, T_base, q0, buf):
            return self.unwrap(buf[: self.dof].tolist(), q0.tolist())
        r = self.robot.ik(T_base, q0=q0)
        if not r.success:
            raise UnreachableError(f"{self.name}: {what} is out of reach ({r.reason})", result=r)
        return self.unwrap(r.q.tolist(), q0.tolist())

    def unwrap(self, q: list[float], q0: list[float]) -> list[float]:
        return unwrap(q, q0, self.revolute_l, self.lower_l, self.upper_l)

    def goal_pose(self, pos: Position, t: float) -> FloatArray:
        """The position equation solved for T6 at time t, in the robot's base frame."""
        ev = self.loop.eval_term
        Z = self.Zinv
        if pos.pre:
            Z = np.linalg.inv(_product([ev(x, t) for x in pos.pre]))
        E = self.Einv
        if pos.post:
            E = np.linalg.inv(_product([ev(x, t) for x in pos.post]))
        rhs = pos.rhs
        if len(rhs) == 1:  # one term (a conveyor's part): itself, no list and product
            R = ev(rhs[0], t)
        else:
            R = _product([ev(x, t) for x in rhs]) if rhs else np.eye(4)
        if Z is not self.Zinv or not self.Z_is_identity:
            R = Z @ R
        if E is not self.Einv or not self.E_is_identity:
            R = R @ E
        return R

    def solve_goal(
        self, pos: Position, t: float, seed: FloatArray, config: str | None
    ) -> FloatArray:
        return self.ik(self.goal_pose(pos, t), seed, config, f"position {pos.name!r}")

    def pose_and_jacobian(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        return self.robot.fk(q), self.robot.jacobian(q)

    def world_pose(self, q: FloatArray, link: str | None = None) -> FloatArray:
        if link is None:
            return self.Z @ self.robot.fk(q) @ self.E
        return self.Z @ self.robot.fk(q, link=link)

    def cartesian_limits(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        lin, ang = self.limits.linear, self.limits.angular
        ts = self.limits.tool_speed
        if ts is not None:
            # the tool point moves at |v| + |w| * lever at most: split the bound between them
            lever = float(np.linalg.norm(self.E[:3, 3]))
            if lever > 0:
                lin = (min(lin[0], 0.6 * ts), lin[1], lin[2])
                ang = (min(ang[0], 0.4 * ts / lever), ang[1], ang[2])
            else:
                lin = (min(lin[0], 0.98 * ts), lin[1], lin[2])
        return lin, ang

    def slow_for_tool_speed(self, tr: JointTracker) -> None:
        """Lengthen a joint motion until its tool speed stays under the reduced-speed bound."""
        ts = self.limits.tool_speed
        assert ts is not None
        for _ in range(6):
            traj = ruckig.Trajectory(self.dof)
            try:
                calculate_safe(ruckig.Ruckig(self.dof), tr.inp, traj)
            except LimitError:
                return  # the online step says why, with its own fallbacks
            if traj.duration <= 0:
                return
            peak = 0.0
            for k in range(1, 65):
                q, qd, _ = traj.at_time(traj.duration * k / 65)
                q = np.asarray(q)
                T = self.robot.fk(q)
                v = self.robot.jacobian(q) @ np.asarray(qd)
                lever = T[:3, :3] @ self.E[:3, 3]
                peak = max(peak, float(np.linalg.norm(v[:3] + np.cross(v[3:], lever))))
            if peak <= 0.97 * ts:
                return
            tr.inp.minimum_duration = traj.duration * peak / (0.95 * ts)

    # ---------------------------------------------------------------- transitions
    def _lists(self) -> tuple[list[float], list[float], list[float]]:
        return self.q.tolist(), self.qd.tolist(), self.qdd.tolist()

    def _commanded(self) -> tuple[list[float], list[float], list[float]]:
        """The last accepted command as lists (taken once per commit, in :meth:`command`)."""
        return self._cur

    def make_tracker(self, seg: Segment, t: float, fit: Any = None) -> Tracker:
        """The generator of a segment from the last accepted command (errors: nothing moves).

        ``fit`` is what :meth:`ready` prepared off the cycle (a Cartesian fit, a planned
        trajectory, or a joint segment's passed collision pre-check), or ``None``: then
        the preparation — the collision pre-check included — runs here.

        Raises:
            CollisionError: The segment's path comes within the clearance of something.
        """
        start = self._commanded()
        col = self.collision
        if seg.kind == "play":
            assert seg.samples is not None
            label = seg.label or "the trajectory"
            check_samples(self, *seg.samples, label)
            tt = TrajTracker(self, seg.samples, start, label, seg.speed, seg.duration)
            if col is not None:
                col.check_path(np.vstack([self.q, seg.samples[0]]), f"to the start of {label}")
                col.check_path(seg.samples[0], label)
            return tt
        if seg.avoid:
            path = fit if fit is not None else self.plan_avoiding(seg, t)
            pt = PlayTracker(self, seg, path, start)
            if fit is None and col is not None:
                col.check_path(pt.path, f"planned to {seg.label or 'the goal'}")
            return pt
        if seg.kind == "movej" or seg.mode == "joint":
            q_goal = seg.q
            if q_goal is None:
                assert seg.position is not None
                q_goal = self.solve_goal(seg.position, t + self.period, self.q, seg.config)
            jt = JointTracker(self, seg, q_goal, start)
            if fit is None and col is not None and not jt.moving:
                col.check_path(self.joint_path(jt, q_goal), f"to {seg.label or 'the goal'}")
            return jt
        ct = CartTracker(self, seg, t, start, fit)
        if fit is None and col is not None and ct.fit_path is not None:
            assert seg.position is not None
            col.check_path(ct.fit_path, f"to position {seg.position.name!r}")
        return ct

    def joint_path(self, tr: JointTracker, q_goal: FloatArray) -> FloatArray:
        """The joint path a joint tracker will follow: its line, or its sampled profile."""
        from armature.control._collide import sampled_profile

        if tr.line is not None:
            return np.vstack([self.q, q_goal])
        return sampled_profile(tr.inp, self.dof, self.period, self.robot.joint_names)

    def plan_avoiding(self, seg: Segment, t: float) -> FloatArray:
        """``movej(..., avoid=True)``: a path around the scene and the other arms, from here.

        ``armature.plan_path`` (RRT-Connect and shortcutting) from the last accepted
        command to the goal, with the other arms' links where they are now, at joint steps
        of :data:`~armature.control._collide.RESOLUTION` and a margin of the clearance
        plus :data:`~armature.control._collide.PLAN_PAD`. A Position goal (fixed terms)
        is its value at ``t``: with a ``config``, its IK solution of that configuration;
        without, ``armature.plan_to_pose`` to the nearest collision-free IK solution.

        Raises:
            CollisionError: No collision-free path was found (the planner's reason).
            ControlError: No scene, or the planner is not available.
        """
        from armature.control._collide import PLAN_PAD, RESOLUTION

        col = self.collision
        if col is None:
            raise ControlError("movej(avoid=True) needs a scene (arm.scene = ...)", robot=self.name)
        try:
            from armature.collision import plan_path
        except ImportError as exc:  # pragma: no cover - the planner is part of the package
            raise ControlError(
                f"movej(avoid=True) needs armature.collision.plan_path ({exc})", robot=self.name
            ) from None
        from armature.collision import plan_to_pose

        scene = col.planning_scene(col.others_now())
        q0 = self.q.copy()
        margin = self.clearance + PLAN_PAD
        q1, T1 = seg.q, None
        if q1 is None:
            assert seg.position is not None
            if seg.config is not None:
                q1 = self.solve_goal(seg.position, t, q0, seg.config)
            else:
                T1 = self.goal_pose(seg.position, t)

        def plan() -> Any:
            if T1 is not None:
                return plan_to_pose(scene, q0, T1, timeout=seg.timeout, seed=0,
                                    resolution=RESOLUTION, margin=margin)  # fmt: skip
            assert q1 is not None
            return plan_path(
                scene, q0, q1, timeout=seg.timeout, seed=0, resolution=RESOLUTION, margin=margin
            )

        res = self.loop.blocking(plan)
        if not res.success:
            _, _, pair = res.reason.partition(": ")
            a, _, b = pair.partition(" - ")
            raise CollisionError(
                f"{self.name}: no collision-free path to {seg.label or 'the goal'} "
                f"({res.reason}); not started",
                a=a,
                b=b,
            )
        return np.asarray(res.q, np.float64)

    def _begin(self, seg: Segment, t: float, fit: Any = None) -> None:
        """IDLE -> MOVING: ``seg`` becomes the current segment."""
        if self._next_limits is not None:
            self._apply_limits()
        if seg.kind != "stop" and seg.tool is not None and seg.tool is not self.E:
            self._use_tool(seg.tool)  # the tool it was queued under
        if seg.kind == "stop":
            self.stop_left = seg.duration
        else:
            tr = self._prepared(seg, t)
            self.tracker = tr if tr is not None else self.make_tracker(seg, t, fit)
        self.current = seg
        self.state = ArmState.MOVING
        self.held = False

    def prepare_start(self, t: float) -> bool:
        """Simulated clock, between cycles: build the tracker of the segment about to begin.

        The loop calls this before each cycle under the simulated clock, where the
        planner thread of the real clock does not run: a segment that will begin in the
        next cycle (the arm idle, the segment at the head of its queue and ready) has its
        generator built here — its planning, its IK, a Cartesian segment's pre-check — so
        that the cycle only takes it. Only where that tracker is the one the cycle would
        build, exactly: a joint or Cartesian motion to a fixed goal, no synchronised,
        planned or played motion, no scene, no limits or tool to change first, no
        configuration kernel to load. The cycle takes it only while nothing it was built
        from changed (:meth:`_prepared`); an error it raised is raised there, where the
        segment would have begun. True when something was prepared.
        """
        self._sim_prep = None
        if (
            not self.queue
            or self.state != ArmState.IDLE
            or self.current is not None
            or self.brake is not None
            or self.collision is not None
            or self._next_limits is not None
        ):
            return False
        seg = self.queue[0]
        if (
            seg.kind not in ("movej", "move")
            or seg.sync is not None
            or seg.avoid
            or seg.samples is not None
            or (seg.config is not None and not self._config_warm)
            or (seg.tool is not None and seg.tool is not self.E)
            or moves(seg)
        ):
            return False
        key = (self._cur, self.limits, self.E, self.override, self.loop.cycle, t)
        try:
            self._sim_prep = (seg, key, self.make_tracker(seg, t), None)
        except Exception as exc:  # noqa: BLE001 - raised in the cycle, as it would have been
            self._sim_prep = (seg, key, None, exc)
        return True

    def _prepared(self, seg: Segment, t: float) -> Tracker | None:
        """The tracker :meth:`prepare_start` built for ``seg`` at ``t``, if still valid."""
        prep = self._sim_prep
        if prep is None:
            return None
        self._sim_prep = None
        pseg, key, tr, exc = prep
        if not (
            pseg is seg
            and key[0] is self._cur
            and key[1] is self.limits
            and key[2] is self.E
            and key[3] == self.override
            and key[4] == self.loop.cycle
            and key[5] == t
        ):
            return None  # something it was built from changed: the cycle builds its own
        if exc is not None:
            raise exc
        return tr

    def _finish(self) -> None:
        """MOVING -> IDLE: the current segment is done."""
        self.current = None
        self.state = ArmState.IDLE

    def stop(self, reason: str) -> None:
        """A controlled stop at the full limits (halt, guard); clears the queue but for a guard."""
        if reason != "until":
            self.queue.clear()
            self._prep = None
        self.current = None
        self.tracker = None
        if self.brake is None:
            self.brake = Brake(self, reason)
        if self.state in (ArmState.IDLE, ArmState.MOVING, ArmState.STOPPING):
            self.state = ArmState.STOPPING

    def fault(self, err: BaseException, *, latch: bool = False, group: bool = True) -> None:
        """Stop under control and report ``err`` to the next wait() (and on_error at once)."""
        first = self.error is None and self.latched is None
        if self.error is None:
            self.error = err
        if latch and self.latched is None:
            self.latched = err if isinstance(err, DriverError) else None
        if first:
            self.loop.notify_fault(self, err)
        self.stop("fault")
        if latch:
            self.state = ArmState.FAULTED
        if group:
            self.loop.stop_group_of(self)

    def estop(self) -> None:
        """-> ESTOPPED: brake, hold, refuse motions until reset()."""
        self.stop("estop")
        self.state = ArmState.ESTOPPED
        if self.error is None:  # a wait() in progress learns why its motion ended
            self.error = EStopError("emergency stop", robot=self.name)

    def reset(self) -> None:
        """ESTOPPED / FAULTED -> IDLE (or STOPPING while the brake still runs).

        Raises:
            DriverError: The driver hung: it cannot be reset.
        """
        if self.port.hung:
            raise DriverError(
                "the driver hung and was abandoned; it cannot be reset", robot=self.name
            )
        if self.state in (ArmState.ESTOPPED, ArmState.FAULTED):
            self.state = ArmState.STOPPING if self.brake is not None else ArmState.IDLE
            if self.brake is None and np.isfinite(self.q_meas).all():
                # resume from where the robot is held, not from where it was last told to
                # be (a fault may have left the two apart): no motion, no jump
                self.q[:] = np.clip(self.q_meas, self.lower, self.upper)
                self.qd[:] = 0.0
                self.qdd[:] = 0.0
                self._cur = self._lists()
                self._at_rest = True
            self._q_prev_meas[:] = self.q_meas
        self.latched = None
        if isinstance(self.error, (EStopError, DriverError)):
            self.error = None

    def _rest(self, reason: str) -> None:
        """The brake reached rest: hold, and STOPPING -> IDLE."""
        self.brake = None
        self.qd[:] = 0.0
        self.qdd[:] = 0.0
        self._at_rest = True
        if reason != "until":
            self._hold()
        if self.state == ArmState.STOPPING:
            self.state = ArmState.IDLE

    def _hold(self) -> None:
        if not self.held:
            self.held = True
            err = self.port.call("hold")
            if err is not None and self.latched is None:
                self.fault(_driver_error(self, "hold", err), latch=True)

    def set_limits(self, limits: Limits) -> None:
        """New limits, from the next segment (or now, at rest)."""
        self._next_limits = limits
        if self.state == ArmState.IDLE and self.tracker is None:
            self._apply_limits()

    def set_tool(self, E: FloatArray) -> None:
        """A new tool transform E for the segments queued from now on.

        The running segment (or a moving goal still ridden) keeps its own; with nothing
        running or queued it is in use at once (the guards' and streams' tool).
        """
        self.tool_latest = E
        tr = self.tracker
        if self.current is None and (tr is None or not tr.moving) and not self.queue:
            self._use_tool(E)

    def _use_tool(self, E: FloatArray) -> None:
        self.E = E
        self.Einv = np.linalg.inv(E)
        self.E_is_identity = bool(np.array_equal(E, np.eye(4)))

    def apply_payloads(self) -> None:
        """Hand the requested payloads to the driver (not while it is inside an exchange).

        Each request is answered: done, or the driver's error (the arm's state unchanged:
        a payload the driver refused is not the arm's).
        """
        if self.port.pending:
            return  # the real clock's exchange overran its cycle: after it is collected
        reqs, self.payload_requests = self.payload_requests, []
        for req, p in reqs:
            err = self.port.call("set_payload", p.mass, p.com, p.inertia)
            if err is None:
                self.payload = p
                self.loop.reply(req, True, None)
            elif isinstance(err, ArmatureError):
                self.loop.reply(req, False, err)
            else:
                self.loop.reply(req, False, _driver_error(self, "set_payload", err))

    def _apply_limits(self) -> None:
        lim = self._next_limits
        assert lim is not None
        self._next_limits = None
        self.limits = lim
        self.gate.set_limits(lim.velocity.tolist(), lim.acceleration.tolist(), lim.jerk.tolist())

    def push(self, seg: Segment, replace: bool) -> None:
        if self.state == ArmState.ESTOPPED:
            self.error = EStopError("emergency stop active; reset() first", robot=self.name)
            return
        if self.state == ArmState.FAULTED:
            return  # refused in the user's process; a race: wait() raises the latched fault
        if replace:
            # preemption: the new motion starts this cycle from the last accepted command
            self.queue.clear()
            self._prep = None
            self.current = None
            self.tracker = None
            self.brake = None
            self.state = ArmState.IDLE
        seg.tool = self.tool_latest
        self.queue.append(seg)

    # ---------------------------------------------------------------- the cycle
    def can_start(self) -> bool:
        return (
            self.state == ArmState.IDLE
            and self.current is None
            and self.brake is None
            and bool(self.queue)
        )

    def ready(self, seg: Segment, t: float) -> tuple[bool, Any]:
        """Whether ``seg`` can begin this cycle, and what was prepared for it off the cycle.

        Under the real clock a Cartesian segment's pre-check (milliseconds of IK), a
        planned motion (``avoid=True``) and a joint segment's collision pre-check starting
        at rest run in the loop's planner thread, from the state the arm rests in; the
        segment begins once it is in. Under the simulated clock they run in the cycle
        (time does not pass).
        """
        if seg.kind == "stop":
            return True, None
        if self._at_rest and self.brake is None:
            # what _begin applies first applies now, at rest before the segment: the
            # preparation off the cycle (a Cartesian pre-check, a collision check, a plan)
            # must see the limits and the tool the segment will run under
            if self._next_limits is not None:
                self._apply_limits()
            if seg.tool is not None and seg.tool is not self.E:
                self._use_tool(seg.tool)
        if seg.config is not None and not self._config_warm:
            # config='s all-solutions kernel: loaded (the user's process compiled it) in
            # the planner thread, or here under the simulated clock, before the segment
            if not self._warm_config():
                return False, None
        if not seg.avoid and (seg.kind == "movej" or seg.mode == "joint"):
            if self.collision is None or moves(seg) or not self._at_rest:
                return True, None
        planner = self.loop.planner
        if planner is None:
            return True, None
        key = (*self.q.tolist(), *self.qd.tolist(), *self.qdd.tolist())
        prep = self._prep
        if (
            prep is not None
            and prep[0] is seg
            and prep[2] == key
            and prep[3] is self.limits
            and prep[4] is self.E
            and self._next_limits is None
        ):
            fut = prep[1]
            if not fut.done():
                return False, None
            self._prep = None
            exc = fut.exception()
            if exc is not None:
                raise exc
            return True, fut.result()
        t_start = t
        # prepared under the limits and tool in use now; stale once either changes
        self._prep = (seg, planner.submit(self._fit_off_cycle, seg, t_start), key, self.limits,
                      self.E)  # fmt: skip
        return False, None

    def _warm_config(self) -> bool:
        """Whether config='s kernel is ready here (starting its load off the cycle if not)."""
        planner = self.loop.planner
        if planner is None:
            warm_config(self.robot, self.q)
            self._config_warm = True
            return True
        fut = self._config_load
        if fut is None:
            self._config_load = planner.submit(warm_config, self.robot, self.q.copy())
            return False
        if not fut.done():
            return False
        fut.result()  # a failed load raises here: the segment faults, nothing moves
        self._config_warm = True
        return True

    def _fit_off_cycle(self, seg: Segment, t: float) -> Any:
        tr = self.make_tracker(seg, t)
        if isinstance(tr, CartTracker):
            return tr.fit
        if isinstance(tr, PlayTracker):
            return tr.path
        return _CHECKED

    def command(self, t: float) -> None:
        """Steps 1-3 of the cycle: propose, gate, commit and log."""
        if (
            self._at_rest
            and self.brake is None
            and self.current is None
            and not self.queue
            and (self.tracker is None or not self.tracker.moving)
        ):
            # holding still with nothing to do: the command is the last one, which the
            # gate passed (at rest, no step); no tracker to ask
            self._log(t)
            return
        try:
            out, source = self._propose(t)
        except ArmatureError as exc:
            self.fault(exc)
            out, source = self._brake_step(t), self.brake
        except Exception as exc:  # a user's transform or guard: stop, report through wait()
            self.fault(ControlError(f"{type(exc).__name__}: {exc}", robot=self.name))
            out, source = self._brake_step(t), self.brake
        q0, qd0, qdd0 = self._commanded()
        verdict = self._check(out)
        if verdict is not None and source is self.tracker and isinstance(source, CartTracker):
            # a Cartesian tracker whose joint rates exceed a rate limit (its pre-check
            # sampled a fixed goal; a moving one asks more) slows down and tries again
            # from the same state: its state moves only once a command is accepted
            tries = 0
            while verdict is not None and verdict.quantity in _RATES and tries < _RETRIES:
                tries += 1
                source.scale(_SLOW)
                try:
                    out = source.step(t, q0, qd0, qdd0)
                except Exception:  # noqa: BLE001 - the first verdict stands
                    break
                verdict = self._check(out)
        if verdict is not None and (source is None or source is not self.brake):
            # the brake's own commands pass by construction: it starts from a command the
            # gate accepted, whose stop the gate checked exactly (``_stopping``)
            self.fault(self._limit_error(verdict))
            out, source = self._brake_step(t), self.brake
            self._check(out)  # into the candidate arrays: the brake's command goes out
        elif self.collision is not None and source is not None and source is not self.brake:
            # a command that comes within the clearance is refused like a limit: brake
            # from the last accepted one (a brake is never stopped by this check)
            hit = self.collision.breach(self._cq)
            if hit is not None:
                self.fault(hit)
                out, source = self._brake_step(t), self.brake
                self._check(out)
        if source is not None:
            source.accept(out)
        self._cmd[:] = self._cand
        # the command as lists: a tracker's block came with its own (fresh ``tolist``s of
        # the block, the same doubles as the arrays now hold), else read from the arrays
        self._cur = (out.q, out.qd, out.qdd) if out.block is not None else self._lists()
        self._at_rest = not (any(out.qd) or any(out.qdd))
        if source is self.brake and self.brake is not None and out.finished:
            self._rest(self.brake.reason)
        self._log(t)

    def _check(self, out: TrackOut) -> Verdict | None:
        """The gate's verdict on ``out`` (copied into the candidate arrays)."""
        block = out.block
        if block is not None:  # the tracker's own (q, qd, qdd) array: one copy
            self._cand[:] = block
        elif len(out.q) == len(out.qd) == len(out.qdd) == self.dof:
            # the three lists' doubles into the candidate block, in one call
            self._pack3(self._cand, 0, *out.q, *out.qd, *out.qdd)
        else:
            self._cq[:] = out.q
            self._cqd[:] = out.qd
            self._cqdd[:] = out.qdd
        return self.gate.check(self._cq, self._cqd, self._cqdd, self.q, self.qd, self.qdd)

    def _brake_step(self, t: float) -> TrackOut:
        if self.brake is None:
            self.stop("fault")
        assert self.brake is not None
        return self.brake.step(t, *self._commanded())

    def _propose(self, t: float) -> tuple[TrackOut, Any]:
        if self.brake is not None:
            return self._brake_step(t), self.brake
        q, qd, qdd = self._commanded()
        if self.state in (ArmState.FAULTED, ArmState.ESTOPPED):
            return _hold(q), None
        if self.current is None and self.can_start() and self.queue[0].sync is None:
            ok, fit = self.ready(self.queue[0], t)
            if ok:
                self._begin(self.queue.popleft(), t, fit)
        tr = self.tracker
        seg = self.current
        if seg is None:
            if tr is not None and tr.moving:  # riding a moving goal after its segment
                out = tr.step(t, q, qd, qdd)
                return out, tr
            return _hold(q), None
        if seg.kind == "stop":
            self.stop_left -= self.period
            if tr is not None and tr.moving:
                out = tr.step(t, q, qd, qdd)
            else:
                out, tr = _hold(q), None
            if self.stop_left <= 1e-12:
                self._finish()
            return out, tr
        assert tr is not None
        if self.queue and (seg.blend > 0.0 or seg.kind in _STREAMS) and self._blend(seg, tr, t):
            seg, tr = self.current, self.tracker  # flowed into the next motion
            assert seg is not None and tr is not None
        elif seg.kind == "servo" and tr.stale(t) and not tr.stopping:  # type: ignore[union-attr]
            self.stop("servo timeout")  # the deadman: a controlled stop
            return self._brake_step(t), self.brake
        out = tr.step(t, q, qd, qdd)
        if seg.until is not None and self._guard_trips(seg, t):
            self.stop("until")
            return self._brake_step(t), self.brake
        if out.finished:
            self._finish()
            if seg.kind in ("play", "jog", "servo"):
                self.tracker = None
        return out, tr

    # ---------------------------------------------------------------- blending
    def _blend(self, seg: Segment, tr: Any, t: float) -> bool:
        """Flow into the queued motion now (True) when inside the blend zone and ready.

        The next segment starts from the last accepted command, moving: its Ruckig plan is
        continuous in velocity and acceleration, and the gate checks it like any other.
        Not into a ``stop``, a synchronised or planned (``avoid``) motion, or across a
        change of limits or of the tool: those start from rest at the goal (their
        preparation must see what they run under).
        """
        nxt = self.queue[0]
        if nxt.kind == "stop" or nxt.sync is not None or nxt.avoid or self._next_limits:
            return False
        if nxt.tool is not None and nxt.tool is not self.E:
            return False
        if seg.kind not in _STREAMS and not self._in_zone(seg, tr):
            return False
        if nxt.config is not None and not self._config_warm and not self._warm_config():
            return False  # its kernel loads off the cycle first (see ready)
        fit = None
        planner = self.loop.planner
        if nxt.kind == "move" and nxt.mode == "cartesian" and planner is not None:
            # its fit runs off the cycle from the state as the zone is entered; the gate
            # (and the Cartesian tracker's slow-down) still checks every command
            prep = self._prep
            if prep is None or prep[0] is not nxt:
                self._prep = (nxt, planner.submit(self._fit_off_cycle, nxt, t), (), self.limits,
                              self.E)  # fmt: skip
                return False
            if not prep[1].done():
                return False
            self._prep = None
            exc = prep[1].exception()
            if exc is not None:
                raise exc
            fit = prep[1].result()
        self._finish()
        self.tracker = None
        self._begin(self.queue.popleft(), t, fit)
        return True

    def _in_zone(self, seg: Segment, tr: Any) -> bool:
        """The last accepted command is within ``seg.blend`` of the segment's goal."""
        if isinstance(tr, JointTracker):
            goal = tr.prev_goal
            q = self._cur[0]
            return max(abs(a - b) for a, b in zip(q, goal, strict=True)) <= seg.blend
        if isinstance(tr, CartTracker):
            from armature.control._scalar import exp_pose

            e = self.E[:3, 3]
            G = exp_pose(tr.R0_rows, tr.prev_goal, np.eye(4))
            X = exp_pose(tr.R0_rows, tr.x, np.eye(4))
            d = (X[:3, :3] @ e + X[:3, 3]) - (G[:3, :3] @ e + G[:3, 3])
            return float(np.linalg.norm(d)) <= seg.blend
        return False

    # ---------------------------------------------------------------- streaming
    def _can_stream(self) -> bool:
        if self.state in (ArmState.ESTOPPED, ArmState.FAULTED):
            return False
        # a fault's brake is not preempted; a halt's or a deadman's may be
        return self.brake is None or self.brake.reason not in ("fault", "estop")

    def _start_stream(self, kind: str, tracker: Any) -> None:
        self.queue.clear()
        self._prep = None
        self.brake = None
        if self._next_limits is not None and self._at_rest:
            self._apply_limits()
        if self.tool_latest is not self.E:
            self._use_tool(self.tool_latest)
        self.current = Segment(kind, label=kind)
        self.tracker = tracker
        self.state = ArmState.MOVING
        self.held = False

    def servo(self, q: Any, pose: Any, timeout: float, t: float) -> None:
        """A streamed target: the running servo's replaced, or a servo begins (preempting)."""
        if not self._can_stream():
            return
        tr = self.tracker
        active = isinstance(tr, ServoTracker) and self.current is not None
        if not active and self.tool_latest is not self.E:
            self._use_tool(self.tool_latest)  # a new stream: the tool set last
        if pose is not None:
            seed = np.array(tr.target) if active else self.q  # type: ignore[union-attr]
            T = self.Zinv @ np.asarray(pose, np.float64) @ self.Einv
            try:
                q_l = self.ik_list(T, seed, "the servo pose")
            except ArmatureError as exc:
                self.fault(exc)
                return
        else:
            q_l = np.asarray(q, np.float64).tolist()
        if active:
            tr.set_target(q_l, t, timeout)  # type: ignore[union-attr]
        else:
            self._start_stream("servo", ServoTracker(self, t, q_l, timeout))

    def jog(self, qd: Any, twist: Any, frame: str) -> None:
        """A held velocity: the running jog's replaced, or a jog begins (preempting)."""
        if not self._can_stream():
            return
        tr = self.tracker
        if isinstance(tr, JogTracker) and self.current is not None:
            tr.set(qd, twist, frame)
            return
        if qd is None and twist is None:
            return  # not jogging: nothing to stop
        jt = JogTracker(self)
        jt.set(qd, twist, frame)
        self._start_stream("jog", jt)

    def set_override(self, f: float) -> None:
        """The speed override: the running motion's limits change online, the next plan with it."""
        self.override = float(f)
        tr = self.tracker
        if tr is not None and hasattr(tr, "set_override"):
            tr.set_override(self.override)

    def _guard_trips(self, seg: Segment, t: float) -> bool:
        m = self.measured
        m.t = t
        m.q, m.qd, m.tau, m.wrench = self.q_meas, self.qd_meas, self.port.tau, self.port.wrench
        m.pose = self.world_pose(self.q_meas)
        assert seg.until is not None
        return bool(seg.until(m))

    def _limit_error(self, v: Verdict) -> LimitError:
        joint = self.robot.joint_names[v.joint]
        where = "Cartesian " if isinstance(self.tracker, CartTracker) else ""
        return LimitError(
            f"{self.name}: the {where}motion needs joint '{joint}' {v.quantity} "
            f"{v.value:.4g} beyond its limit {v.limit:.4g}; stopped under control "
            "(slow it down with speed=, or move in joint mode)",
            joint=joint,
            quantity=v.quantity,
            value=v.value,
            limit=v.limit,
        )

    def post(self) -> None:
        """Step 3b: hand the accepted command to the driver."""
        if not self.port.pending:
            self.port.post(self.q, self.qd, self.qdd, self.period, self._cmd)

    def measure(self) -> None:
        """Step 4: what the driver answered (after :meth:`DriverPort.collect`)."""
        port = self.port
        if port.pending:
            if port.hung:
                self._driver_fault(
                    DriverError(
                        f"the driver's {port.stage}() did not return within its "
                        f"watchdog_timeout {port.timeout:g} s; abandoned (its own watchdog "
                        "holds the robot)",
                        robot=self.name,
                    )
                )
            return
        if port.error is not None:
            err, port.error = port.error, None
            self._driver_fault(_driver_error(self, port.stage, err))
            return
        q = port.q
        if self.state == ArmState.FAULTED:
            self.q_meas[:] = q
            self.qd_meas[:] = port.qd
            self._q_prev_meas[:] = q
            return
        rd = self._rd
        # checked, and taken (into _q_prev_meas, q_meas, qd_meas) where it passes
        code = self._take_reading(
            q,
            port.qd,
            self._q_prev_meas,
            self.q,
            self.gate.v,
            self.period,
            self.following,
            rd,
            self.q_meas,
            self.qd_meas,
        )
        if code:
            name = self.robot.joint_names[int(rd[0])]
            if code == 1:
                what = f"the driver measured joint '{name}' as q = {rd[1]}, qd = {rd[2]}"
            elif code == 2:
                what = (
                    f"the driver measured joint '{name}' jumping {rd[1]:.4g} in one cycle; "
                    f"its velocity limit allows {rd[2]:.4g}"
                )
            else:
                what = (
                    f"following error of joint '{name}' is {rd[1]:.4g}, above its bound {rd[2]:.4g}"
                )
            self._driver_fault(DriverError(what, robot=self.name))

    def _driver_fault(self, err: DriverError) -> None:
        if self.latched is None:
            self.fault(err, latch=True)

    # ---------------------------------------------------------------- status
    def done(self) -> bool:
        """Nothing queued, running or braking, and (drivers that lag) settled."""
        if self.current is not None or self.queue or self.brake is not None:
            return False
        tol = self.driver.settle_tolerance
        if tol is None or self.state in (ArmState.FAULTED, ArmState.ESTOPPED):
            return True
        return bool(np.abs(self.q_meas - self.q).max() <= tol)

    def settle_check(self) -> None:
        """Count time unsettled after the trajectory ends; an error past the timeout."""
        if self.driver.settle_tolerance is None:
            return
        if self.current is not None or self.queue or self.brake is not None or self.latched:
            self.settle_time = 0.0
            return
        self.settle_time += self.period
        if self.settle_time > self.driver.settle_timeout:
            err = float(np.abs(self.q_meas - self.q).max())
            self.settle_time = 0.0
            if err > self.driver.settle_tolerance and self.error is None:
                self.error = ControlError(
                    f"did not settle within {self.driver.settle_timeout:g} s "
                    f"(joint error {err:.3g} > tolerance {self.driver.settle_tolerance:g})",
                    robot=self.name,
                )

    # ---------------------------------------------------------------- log
    def _log(self, t: float) -> None:
        ring = self._ring
        # [t, q, qd, qdd, q_measured, state]: the command is the state at the end of this cycle
        self._log_row(
            ring, self._rows % ring.shape[0], t + self.period, self._cmd, self.q_meas,
            float(self.state),
        )  # fmt: skip
        self._rows += 1

    def log_rows(self) -> FloatArray:
        """The retained rows ``[t, q, qd, qdd, q_measured, state]``, oldest first (a copy)."""
        ring, n = self._ring, self._rows
        cap = ring.shape[0]
        if n <= cap:
            return ring[:n].copy()
        i = n % cap
        return np.concatenate([ring[i:], ring[:i]])


def _hold(q: list[float]) -> TrackOut:
    n = len(q)
    return TrackOut(q, [0.0] * n, [0.0] * n, True)


def _driver_error(arm: Arm, stage: str, exc: BaseException) -> DriverError:
    err = DriverError(
        f"driver {type(arm.driver).__name__}.{stage}() raised {type(exc).__name__}: {exc}",
        robot=arm.name,
    )
    err.__cause__ = exc
    return err


def _product(Ts: list[FloatArray]) -> FloatArray:
    out = Ts[0]
    for T in Ts[1:]:
        out = out @ T
    return out


def warm_kernels(robot: Any, q: FloatArray) -> None:
    """Compile, or load from numba's on-disk cache, every kernel an arm may call in a cycle.

    The control loop's own checks and joint-rate kernels, FK, Jacobian, the closed form's
    nearest solution and the numeric solver: none of them may compile inside a cycle. The
    numeric solver stays, for a robot with a closed form too: it is the closed form's
    fallback where that gives up without proving the pose out of reach (near a
    singularity, mid-path), which a Cartesian cycle cannot foresee, and compiling it then
    would stall the loop for seconds. The closed form's all-solutions kernel (for
    ``config=``) is not here: :func:`warm_config` readies it when a segment asks for a
    configuration, before that segment starts. The controller calls this in the user's
    process before it asks the loop to attach, so that a first compile happens there,
    with no timeout, and the loop's process only loads the cached code; on a warm cache
    this loads the kernels in milliseconds.
    """
    from armature.control import _gate_kernel, _rates_kernel, _stop_kernel

    _stop_kernel.compile_beside()  # the exact stop check: in a helper, where not cached
    _gate_kernel.kernels()
    _gate_kernel.cycle()
    _rates_kernel.kernels()
    _rates_kernel.fused()
    _rates_kernel.cart()
    _rates_kernel.follow()
    T = robot.fk(q)
    robot.jacobian(q)
    robot.ik(T, q0=q)
    robot.ik(T, q0=q, solver="numeric")


def warm_config(robot: Any, q: FloatArray) -> None:
    """Compile, or load, what ``robot.ik(T, config=...)`` calls (``ik_all``'s kernel).

    Nothing for a robot without a closed form: it has no ``config``.
    """
    if robot.dof == 6 and robot.analyze().solvable:
        robot.ik_all(robot.fk(q), q0=q)
