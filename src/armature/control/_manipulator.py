"""A manipulator attached to a controller: RCCL's ``move``/``movej``/``stop``/``wait``."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import FrameError, InputError
from armature._frozen_attrs import StrictAttributes
from armature.control import _commands as C
from armature.control import _shm as S
from armature.control._errors import DriverError, EStopError
from armature.control._limits import Limits
from armature.control._records import Log, Payload
from armature.control._segments import Condition, Segment
from armature.control._state import ArmState
from armature.control._transform import Position, Transform, _link, _t6
from armature.control._validate import check_duration, check_q, check_speed

if TYPE_CHECKING:
    from armature.control._controller import Controller
    from armature.model import Robot

__all__ = ["Manipulator"]

FloatArray = NDArray[np.float64]
_MODES = ("joint", "cartesian")


class Manipulator(StrictAttributes, seal_after_init=True):
    """One robot attached to a :class:`~armature.Controller`.

    Motions are queued and run in order by the loop; ``wait()`` returns when the queue is
    done. Poses are in the world frame: ``pose = Z · T6 · E`` with Z the base and E the
    tool given to ``attach``.

    Attributes:
        name: The manipulator's name.
        robot: The robot model.
        positions: Named positions, name -> q (shape (dof,)).
        driver: Name of its driver (``"sim"``, ``"mujoco"``, ...).
    """

    def __init__(
        self,
        ctl: Controller,
        rid: int,
        name: str,
        robot: Robot,
        base: FloatArray,
        tool: FloatArray,
        positions: dict[str, FloatArray],
        limits: Limits,
        driver: str,
        scene: Any = None,
        clearance: float = 0.0,
    ) -> None:
        self._ctl = ctl
        self._rid = rid
        self._name = name
        self._robot = robot
        self._Z = base
        self._E = tool
        self._positions = positions
        self._limits = limits
        self._driver = driver
        self._mode = "joint"
        self._T6 = _t6(f"{name}.T6", rid)
        self._scene = scene
        self._clearance = float(clearance)
        if scene is not None:
            scene._watch(self)
        self._blend = 0.0
        self._speed_override = 1.0
        self._payload = Payload(0.0, np.zeros(3), None)
        self._config_warm = False  # config='s kernel compiled (warm_config)
        #: Called as ``on_error(exc)`` (in a background thread) when a segment of this arm
        #: fails, as it happens; ``wait()`` raises the same error. ``None``: no callback.
        self.on_error: Callable[[BaseException], Any] | None = None

    # ------------------------------------------------------------------ identity
    @property
    def name(self) -> str:
        """The manipulator's name."""
        return self._name

    @property
    def robot(self) -> Robot:
        """The robot model."""
        return self._robot

    @property
    def positions(self) -> dict[str, FloatArray]:
        """Named positions, name -> q of shape (dof,)."""
        return self._positions

    @property
    def driver(self) -> str:
        """Name of its driver (``"sim"``, ``"mujoco"``, ...)."""
        return self._driver

    # ------------------------------------------------------------------ state
    def _row(self) -> FloatArray:
        return self._ctl._snapshot()[1 + self._rid]

    @property
    def q(self) -> FloatArray:
        """Measured joint positions [rad | m], shape (dof,) (a copy)."""
        return self._row()[S.ARM_Q : S.ARM_Q + self.robot.dof].copy()

    @property
    def qd(self) -> FloatArray:
        """Measured joint velocities [rad/s | m/s], shape (dof,) (a copy)."""
        return self._row()[S.ARM_QD : S.ARM_QD + self.robot.dof].copy()

    @property
    def q_commanded(self) -> FloatArray:
        """The last commanded joint positions [rad | m], shape (dof,)."""
        return self._row()[S.ARM_QCMD : S.ARM_QCMD + self.robot.dof].copy()

    @property
    def pose(self) -> FloatArray:
        """Measured tool pose in the world ``Z · T6 · E``, shape (4, 4)."""
        return self._Z @ self.robot.fk(self.q) @ self._E

    @property
    def base(self) -> FloatArray:
        """The robot's base in the world ``Z`` (the ``base`` given to ``attach``), shape (4, 4)."""
        return self._Z.copy()

    @property
    def tool(self) -> FloatArray:
        """The tool transform ``E`` (``attach(tool=)``, or the last ``set_tool``), shape (4, 4)."""
        return self._E.copy()

    def set_tool(self, tool: ArrayLike) -> None:
        """Change the tool transform ``E`` of this arm's position equations (UR's ``set_tcp``).

        The motion running when it arrives keeps the tool it started with (its goal does
        not jump); the next segment — a queued motion, a blend into one, a new servo or
        jog stream — uses the new one, and at rest it applies at once. :attr:`tool` and
        :attr:`pose` use the new tool from this call on.

        Args:
            tool: ``T_T6_tool``, shape (4, 4) [m]: a rigid transform.

        Raises:
            InputError: Not a pose (wrong shape, non-finite, not orthonormal, bad last row).
        """
        from armature.control._transform import check_pose

        E = check_pose(tool, "tool")
        self._ctl._send(C.SetTool(self._rid, E))
        self._E = E

    @property
    def payload(self) -> Payload:
        """What the arm carries (the last :meth:`set_payload`; none at attach)."""
        return self._payload

    def set_payload(
        self, mass: float, com: ArrayLike = (0.0, 0.0, 0.0), inertia: ArrayLike | None = None
    ) -> None:
        """Declare the payload beyond the flange (ur_rtde's ``setPayload``), at once.

        A payload is physical: it takes effect in the driver now, mid-motion included —
        the MuJoCo driver's model (the mass, centre of mass and inertia of a body welded
        to the flange) and with it the gravity and inertia feed-forward; the kinematic
        simulator records it; a hardware driver forwards it to the robot's controller.
        The trajectories do not change (the limits are the robot's, whatever it carries).

        Args:
            mass: Mass [kg], finite and >= 0 (0: nothing carried).
            com: Centre of mass [m] in the flange frame (the tip link's own frame, before
                any tool transform), shape (3,).
            inertia: Inertia tensor about the centre of mass [kg·m²] in the flange's
                axes, shape (3, 3), symmetric positive semi-definite with principal
                moments that satisfy the triangle inequality; ``None``: a point mass.

        Raises:
            InputError: A bad mass, centre of mass or inertia; or a driver that cannot
                take a payload (the driver's own error, naming it).
            DriverError: The driver failed while taking it (the arm's state is unchanged).
        """
        from armature.drivers._base import check_payload

        p = Payload(*check_payload(mass, com, inertia))
        self._ctl._request(C.SetPayload(self._rid, p), what=f"{self.name}.set_payload()")
        self._payload = p

    @property
    def busy(self) -> bool:
        """True while motions are queued, running or braking."""
        return bool(self._row()[S.ARM_BUSY])

    @property
    def state(self) -> ArmState:
        """The arm's state in the loop: idle, moving, stopping, faulted or estopped."""
        return ArmState(int(self._row()[S.ARM_STATE]))

    @property
    def T6(self) -> Transform:
        """This arm's T6 term for position equations."""
        return self._T6

    @property
    def mode(self) -> str:
        """How ``move`` interpolates: ``"joint"`` or ``"cartesian"`` (RCCL's ``setMod``)."""
        return self._mode

    @mode.setter
    def mode(self, value: str) -> None:
        if value not in _MODES:
            raise InputError("mode", f"unknown {value!r}; valid: 'joint', 'cartesian'")
        self._mode = value

    @property
    def blend(self) -> float:
        """The default ``blend`` of :meth:`movej` and :meth:`move` (0.0: stop at each goal).

        Setting it above zero gives RCCL's rule — every motion transitions into the next
        one queued, and only ``stop(d)`` comes to rest — with that blend zone [rad for
        joint motions, m of the tool position for Cartesian ones].

        Raises:
            InputError: Negative or not finite.
        """
        return self._blend

    @blend.setter
    def blend(self, value: float) -> None:
        self._blend = _check_blend(value)

    @property
    def speed_override(self) -> float:
        """This arm's speed slider in (0, 1] (times the controller's ``speed``).

        The running and queued motions slow down or speed up smoothly, on the same path:
        their velocity limits times f, accelerations f², jerks f³, applied online. Stops
        are never slowed: they take the full limits.

        Raises:
            InputError: Not in (0, 1].
        """
        return self._speed_override

    @speed_override.setter
    def speed_override(self, value: float) -> None:
        f = _check_factor(value, "speed_override")
        self._speed_override = f
        self._ctl._send(C.SetSpeed(((self._rid, f * self._ctl.speed),)))

    @property
    def limits(self) -> Limits:
        """The limits its trajectory generator respects."""
        return self._limits

    def set_limits(self, **kw: Any) -> None:
        """Change limits (keys of :class:`~armature.control.Limits`); from the next segment.

        ``set_limits(tool_speed=0.25)`` is the reduced-speed mode of ISO 10218 (the tool
        under 250 mm/s); ``tool_speed=None`` ends it.

        Raises:
            InputError: An unknown key or a value that is not positive and finite.
        """
        self._limits = self._limits.updated(**kw)
        self._ctl._send(C.SetLimits(self._rid, self._limits))

    # ------------------------------------------------------------------ collisions
    @property
    def scene(self) -> Any:
        """The :class:`armature.Scene` this arm is checked against, or ``None``.

        Its world frame is the robot's base frame. The loop checks its own copy: assigning
        sends the scene as it is now (from the loop's next cycle), and every later change
        of it (``scene.add_box(...)``, ``set_pose``, ``remove``, ``allow``, ...) is sent
        again by that call, before it returns, so the loop never checks an outdated
        scene (many edits: in one ``with scene.editing():`` block, sent once at its end).
        ``None`` turns the checks off.

        Raises:
            InputError: Not a Scene of this robot.
        """
        return self._scene

    @scene.setter
    def scene(self, value: Any) -> None:
        from armature.control._collide import check_scene

        sc, c = check_scene(self.robot, value, self._clearance)
        self._ctl._request(C.SetScene(self._rid, sc, c), what=f"{self.name}.scene")
        old, self._scene = self._scene, sc
        if old is not None and old is not sc:
            old._unwatch(self)
        if sc is not None:
            sc._watch(self)

    def _scene_changed(self, scene: Any) -> None:
        """Send ``scene`` again to the loop after a change (called by the scene itself)."""
        from armature.control._collide import check_scene

        if scene is not self._scene or self._ctl._closed:
            scene._unwatch(self)  # detached from it, or the controller is gone
            return
        sc, c = check_scene(self.robot, scene, self._clearance)  # compiles what it adds
        self._ctl._request(C.SetScene(self._rid, sc, c), what=f"{self.name}.scene (changed)")

    @property
    def clearance(self) -> float:
        """Protective margin [m] of the collision checks (``attach(..., clearance=)``).

        Assigning sends it to the loop with the scene (from its next cycle; the segments
        that start afterwards are pre-checked within it).

        Raises:
            InputError: Not a finite distance >= 0.
        """
        return self._clearance

    @clearance.setter
    def clearance(self, value: float) -> None:
        from armature.control._collide import check_scene

        sc, c = check_scene(self.robot, self._scene, value)
        self._ctl._request(C.SetScene(self._rid, sc, c), what=f"{self.name}.clearance")
        self._clearance = c

    # ------------------------------------------------------------------ frames
    def frame(self, link: str) -> Transform:
        """The fixed transform from T6 to a URDF sensor or a link rigidly after the last joint.

        For a camera in hand: ``Position("look", lhs=[arm.T6, arm.frame("camera")],
        rhs=[...])`` places the camera (a URDF ``<sensor>`` or link) instead of the tool.

        Raises:
            FrameError: Neither a sensor nor a link of the robot.
            InputError: The frame moves relative to T6.
        """
        r = self.robot
        sensors = [s.name for s in r.description.sensors]
        if link in sensors:

            def pose(q: FloatArray) -> FloatArray:
                return r.sensor_pose(link, q)

        elif link in r.links:

            def pose(q: FloatArray) -> FloatArray:
                return r.fk(q, link=link)

        else:
            raise FrameError(link, [*sensors, *r.links], argument="link")
        rng = np.random.default_rng(0)
        Ts = []
        for q in (r.q_zero, r.random_q(seed=rng)):
            Ts.append(np.linalg.inv(r.fk(q)) @ pose(q))
        if np.abs(Ts[0] - Ts[1]).max() > 1e-9:
            raise InputError("link", f"{link!r} moves relative to T6; use link_frame({link!r})")
        return Transform.const(f"{self.name}.{link}", Ts[0])

    def link_frame(self, link: str) -> Transform:
        """The world pose of one of this arm's links, from its measured joints, each cycle.

        Another arm's position equation may use it (a second arm's flange as a goal).

        Raises:
            FrameError: Unknown link.
        """
        if link not in self.robot.links:
            raise FrameError(link, self.robot.links, argument="link")
        return _link(f"{self.name}.{link}", self._rid, link)

    # ------------------------------------------------------------------ motions
    def _target_position(self, pos: Position, argument: str) -> Position:
        if not isinstance(pos, Position):
            raise InputError(argument, f"expected a Position, got {type(pos).__name__}")
        if pos.robot != self._rid or pos.lhs[len(pos.pre)] is not self._T6:
            raise InputError(
                argument, f"position {pos.name!r} is not an equation of {self.name}.T6"
            )
        for tr in pos.terms():
            if tr.kind == "var":
                self._ctl._bind(tr)
            if tr.kind == "link" and tr._robot >= len(self._ctl.arms):
                raise InputError(argument, f"transform {tr.name!r} belongs to no attached arm")
        return pos

    def _push(self, seg: Segment, replace: bool) -> None:
        row = self._row()
        if bool(row[S.ARM_ESTOP]):
            raise EStopError("emergency stop active; reset() first", robot=self.name)
        if bool(row[S.ARM_LATCHED]):
            raise DriverError("a driver fault is latched; reset() first", robot=self.name)
        if seg.config is not None and not self._config_warm:
            # the closed form's all-solutions kernel, compiled here (no timeout) before the
            # loop's process needs it; it loads it from the cache before the segment starts
            from armature.control._arm import warm_config

            warm_config(self.robot, self.q)
            self._config_warm = True
        if seg.kind != "stop" and self._ctl._buffered(self._rid, seg):
            return
        self._ctl._send(C.Push(self._rid, seg, bool(replace)))

    def movej(
        self,
        target: ArrayLike | str | Position,
        speed: float = 1.0,
        config: str | None = None,
        *,
        replace: bool = False,
        avoid: bool = False,
        timeout: float = 1.0,
        blend: float | None = None,
    ) -> None:
        """Queue a joint-space motion (jerk-limited, all joints arriving together).

        Args:
            target: Joint positions [rad | m] of shape (dof,), a named position, or a
                :class:`Position` (solved by IK at the segment's start; tracked if it moves).
            speed: Fraction of the velocity limits in (0, 1] (accelerations scale with
                its square, jerks with its cube: the same path, slower).
            config: Closed-form IK configuration for a Position target.
            replace: Preempt: drop the queue and the running motion, and start this one
                in the next cycle from the current state (no velocity jump).
            avoid: Plan around the scene and the other arms when the motion starts
                (``armature.plan_motion`` from the arm's configuration then, within the
                clearance plus a pad) and play the planned trajectory; no path found is
                a ``CollisionError`` from :meth:`wait`, and nothing moves. Needs a
                scene and a fixed goal: an array, a named position, or a Position
                without moving terms (planned to the collision-free IK solution nearest
                the arm, ``armature.plan_to_pose``; with ``config``, to that one); not
                with ``replace`` or inside ``sync``.
            timeout: The planner's budget [s of wall time] (``avoid=True``).
            blend: Blend zone [rad, the largest joint error]: when another motion is
                queued behind this one, the arm does not stop at this target but flows
                into the next once every joint is within ``blend`` of it (continuous in
                velocity and acceleration, within every limit). ``None``: :attr:`blend`
                (0.0 unless set: stop at the target). A ``stop(d)`` behind it still
                comes to rest.

        Raises:
            InputError: Wrong shape, NaN or infinite values, unknown name, bad speed.
            JointLimitError: A joint target outside the limits.
            EStopError: The emergency stop is active.
        """
        s = check_speed(speed)
        if avoid:
            self._check_avoid(target, replace, timeout)
        if isinstance(target, Position):
            seg = Segment(
                "movej",
                position=self._target_position(target, "target"),
                config=config,
                speed=s,
                label=target.name if avoid else "",
                avoid=bool(avoid),
            )
        elif isinstance(target, str):
            if target not in self.positions:
                valid = ", ".join(map(repr, sorted(self.positions))) or "none"
                raise InputError("target", f"unknown named position {target!r}; valid: {valid}")
            q = self._within(self.positions[target], f"positions[{target!r}]")
            seg = Segment("movej", q=q, speed=s, label=target, avoid=bool(avoid))
        else:
            seg = Segment("movej", q=self._within(target, "target"), speed=s, avoid=bool(avoid))
        if avoid:
            seg.timeout = float(timeout)
        seg.blend = self._blend if blend is None else _check_blend(blend)
        self._push(seg, replace)

    def _check_avoid(self, target: Any, replace: bool, timeout: float) -> None:
        if self._scene is None:
            raise InputError("avoid", f"{self.name} has no scene to avoid (arm.scene = ...)")
        if isinstance(target, Position) and any(
            t.kind in ("var", "func", "link") for t in target.terms()
        ):
            raise InputError("avoid", f"the goal {target.name!r} moves: a plan needs a fixed goal")
        if isinstance(target, Position):
            # the loop's planner solves it by IK: compiled here first, as warm_kernels does
            # for the kinematics (the loop's process then loads it from numba's cache)
            q = np.clip(np.zeros(self.robot.dof), self.robot.lower, self.robot.upper)
            self.robot.ik(self.robot.fk(q), q0=q, max_restarts=0)
        if replace:
            raise InputError("avoid", "a planned motion starts at rest: not with replace=True")
        if self._ctl._sync_buf is not None:
            raise InputError("avoid", "a planned motion cannot be synchronised (sync block)")
        if not (isinstance(timeout, int | float) and np.isfinite(timeout) and timeout > 0):
            raise InputError("timeout", f"must be a positive time [s], not {timeout!r}")

    def _within(self, q: ArrayLike, argument: str) -> FloatArray:
        """A joint goal inside the limits the controller holds (soft and mimic included)."""
        lim = self._limits
        return check_q(self.robot, q, argument, lim.lower, lim.upper).copy()

    def move(
        self,
        position: Position,
        mode: str | None = None,
        speed: float = 1.0,
        *,
        until: Condition | None = None,
        replace: bool = False,
        blend: float | None = None,
    ) -> None:
        """Queue a motion toward a position equation's current value (RCCL's ``move``).

        Args:
            position: The goal; when its transforms move, the motion tracks it.
            mode: ``"joint"`` or ``"cartesian"`` (straight line of the tool and slerp of
                its orientation); default :attr:`mode`.
            speed: Fraction of the limits in (0, 1].
            until: A guard: when it holds on the measured state the segment stops (a
                controlled stop) and the queue goes on.
            replace: Preempt the running motion (see :meth:`movej`).
            blend: Blend zone (see :meth:`movej`): rad of the largest joint error in
                joint mode, m of the tool position in Cartesian mode. A moving goal blends
                too (the zone around its current value).

        Raises:
            InputError: Not a Position of this arm's T6, bad mode, speed or guard.
            EStopError: The emergency stop is active.
        """
        m = self._mode if mode is None else mode
        if m not in _MODES:
            raise InputError("mode", f"unknown {m!r}; valid: 'joint', 'cartesian'")
        if until is not None and not isinstance(until, Condition):
            raise InputError("until", "expected a Condition (am.control.until_force(...), ...)")
        pos = self._target_position(position, "position")
        b = self._blend if blend is None else _check_blend(blend)
        seg = Segment("move", mode=m, position=pos, speed=check_speed(speed), until=until, blend=b)
        self._push(seg, replace)

    # ------------------------------------------------------------------ streaming
    def _stream_ok(self, what: str) -> None:
        row = self._row()
        if bool(row[S.ARM_ESTOP]):
            raise EStopError("emergency stop active; reset() first", robot=self.name)
        if bool(row[S.ARM_LATCHED]):
            raise DriverError("a driver fault is latched; reset() first", robot=self.name)
        if self._ctl._sync_buf is not None:
            raise InputError(what, "streaming cannot be synchronised (sync block)")

    def servo(
        self,
        q: ArrayLike | None = None,
        pose: ArrayLike | None = None,
        *,
        servo_timeout: float = 0.1,
    ) -> None:
        """Stream a target (ur_rtde's ``servoJ``/``servoL``): tracked from the next cycle.

        Each call replaces the last target. The arm tracks it with Ruckig's online
        interface within its limits (times the speed override), extrapolating at the
        stream's own velocity, so a steady stream is followed without lag. The first call
        preempts what runs (its queue is dropped); a motion queued afterwards takes over
        from the moving state. No call for longer than ``servo_timeout`` (controller time)
        brings the arm to a controlled stop (the deadman).

        Args:
            q: Joint target [rad | m], shape (dof,), inside the limits.
            pose: Or a world tool pose ``Z·T6·E``, shape (4, 4) (solved by IK in the
                loop, seeded with the previous target; out of reach faults the arm).
            servo_timeout: The deadman [s of controller time], > 0.

        Raises:
            InputError: Neither or both of ``q`` and ``pose``, a bad shape or timeout.
            JointLimitError: ``q`` outside the limits.
            EStopError, DriverError: The emergency stop is active, or a fault latched.
        """
        from armature.control._transform import check_pose

        if (q is None) == (pose is None):
            raise InputError("q", "give exactly one of q and pose")
        to = check_duration(servo_timeout, "servo_timeout")
        if to <= 0:
            raise InputError("servo_timeout", "must be a positive time [s]")
        self._stream_ok("servo")
        qq = None if q is None else self._within(q, "q")
        P = None if pose is None else check_pose(pose, "pose")
        self._ctl._send(C.Servo(self._rid, qq, P, to))

    def jog(
        self, qd: ArrayLike | None = None, twist: ArrayLike | None = None, frame: str = "base"
    ) -> None:
        """Hold a velocity until the next call or :meth:`halt` (ur_rtde's ``speedJ``/``jogStart``).

        A joint velocity ``qd`` (clipped to the velocity limits) or a tool ``twist``
        ``[v, ω]`` [m/s, rad/s] of the tool point, in the robot's ``"base"`` frame or the
        ``"tool"`` frame (mapped through the Jacobian every cycle, scaled down as a whole
        to the velocity limits). Reached and changed within the acceleration and jerk
        limits; a joint that would reach a position limit stops the jog before it.
        ``jog()`` with neither comes to rest at the jog's limits.

        Raises:
            InputError: Both given, a bad shape, non-finite values, an unknown frame.
            EStopError, DriverError: The emergency stop is active, or a fault latched.
        """
        if qd is not None and twist is not None:
            raise InputError("qd", "give at most one of qd and twist")
        if frame not in ("base", "tool"):
            raise InputError("frame", f"unknown {frame!r}; valid: 'base', 'tool'")
        self._stream_ok("jog")
        a = None if qd is None else _vector(qd, self.robot.dof, "qd")
        w = None if twist is None else _vector(twist, 6, "twist")
        self._ctl._send(C.Jog(self._rid, a, w, frame))

    def play(self, traj: Any, *, speed: float = 1.0) -> None:
        """Queue a :class:`~armature.Trajectory` (planned, recorded, or read from a file).

        It is sampled at the control period and played from wherever the arm then is: a
        joint-space approach (Ruckig, within the limits times ``speed``) to its first
        sample when the arm is not there, then its samples, each through the safety gate
        (a sample the gate would refuse is a ``LimitError`` from :meth:`wait` before
        anything moves); if it ends moving, a controlled stop. ``Trajectory.from_log``
        of this arm's log, played from the logged start, reproduces the log.

        Raises:
            InputError: Not a Trajectory of this arm's joints.
            JointLimitError: A sample outside the position limits.
        """
        from armature.trajectory import Trajectory

        if not isinstance(traj, Trajectory):
            raise InputError("traj", f"expected a Trajectory, got {type(traj).__name__}")
        if traj.dof != self.robot.dof or tuple(traj.joint_names) != tuple(self.robot.joint_names):
            raise InputError("traj", f"its joints {traj.joint_names} are not {self.name}'s")
        check_speed(speed)
        dt = self._ctl.period
        n = int(np.floor(traj.duration / dt + 1e-9))
        t = np.arange(n + 1) * dt
        if t[-1] < traj.duration - 1e-12:
            t = np.append(t, traj.duration)
        q, qd, qdd = traj.sample(t)
        K = traj.coefs.shape[0]
        if t.size == K + 1 and np.array_equal(traj.breaks, t) and traj.coefs.shape[1] >= 3:
            # pieces of one period (a log): each piece's own start state, exactly
            c = traj.coefs
            q[:K], qd[:K], qdd[:K] = c[:, 0], c[:, 1], 2.0 * c[:, 2]
        lim = self._limits
        from armature.control._validate import check_q as _cq

        bad = ~np.asarray(self.robot.within_limits(q, tol=1e-9), bool)
        if bad.any():
            _cq(self.robot, q[int(np.argmax(bad))], "traj", lim.lower, lim.upper)
        seg = Segment(
            "play",
            samples=(q, qd, qdd),
            speed=check_speed(speed),
            label="trajectory",
            duration=float(traj.duration),
        )
        self._push(seg, False)

    def stop(self, seconds: float) -> None:
        """Queue a stop: hold the last goal for ``seconds`` (tracking it if it moves).

        Raises:
            InputError: ``seconds`` is negative or not finite.
        """
        self._push(Segment("stop", duration=check_duration(seconds, "seconds")), False)

    def wait(self, timeout: float | None = None) -> None:
        """Wait until this arm's queue is done (RCCL's ``waitForCompleted``).

        Args:
            timeout: Bound in controller time [s], or ``None``.

        Raises:
            ArmatureError: The error of a failed segment (unreachable goal, limit, transform
                error, a fault in its stop group); the arm stopped in a controlled way.
            ControlTimeoutError: Still moving after ``timeout``, or the loop stopped answering.
        """
        self._ctl._wait([self._rid], timeout)

    def halt(self) -> None:
        """A controlled stop now, on the path, within the limits; the queue is cleared."""
        self._ctl._request(C.Halt((self._rid,)), what="halt()")

    def estop(self) -> None:
        """Emergency stop of this arm: a controlled stop at full limits, then hold until reset."""
        self._ctl._request(C.EStop((self._rid,)), what="estop()")

    def reset(self) -> None:
        """Clear this arm's emergency stop or latched driver fault (it does not move by itself).

        Raises:
            DriverError: The driver hung and was abandoned: it cannot be reset.
        """
        self._ctl._request(C.Reset((self._rid,)), what="reset()")

    def log(self) -> Log:
        """The retained cycles, oldest first: commanded ``q, qd, qdd`` and measured q.

        The last ``log_seconds`` of attach (default 60 s) are kept; earlier cycles are
        overwritten.
        """
        rows = self._ctl._request(C.GetLog(self._rid), what=f"{self.name}.log()")
        return Log.from_rows(rows, self.robot.dof, tuple(self.robot.joint_names))

    def __repr__(self) -> str:
        return f"Manipulator({self.name!r}, {self.robot.name}, driver={self.driver!r})"


def _check_blend(value: Any) -> float:
    try:
        b = float(value)
    except (TypeError, ValueError):
        raise InputError("blend", f"must be a distance >= 0, not {value!r}") from None
    if not (np.isfinite(b) and b >= 0):
        raise InputError("blend", f"must be a finite distance >= 0 [rad | m], not {value!r}")
    return b


def _check_factor(value: Any, argument: str) -> float:
    try:
        f = float(value)
    except (TypeError, ValueError):
        raise InputError(argument, f"must be a number in (0, 1], not {value!r}") from None
    if not (np.isfinite(f) and 0 < f <= 1):
        raise InputError(argument, f"must be a factor in (0, 1], not {value!r}")
    return f


def _vector(x: ArrayLike, n: int, argument: str) -> FloatArray:
    a = np.asarray(x, dtype=np.float64)
    if a.shape != (n,):
        raise InputError(argument, f"expected shape ({n},), got {a.shape}")
    if not np.isfinite(a).all():
        raise InputError(argument, "must be finite")
    return a.copy()
