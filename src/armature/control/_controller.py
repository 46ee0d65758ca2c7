"""The controller: the user's side of the control loop (RCCL's ``rcclStart``/``rcclRelease``).

The loop runs in its own process (started by ``forkserver``, or ``spawn`` where there is
none) so that the user's Python — a CPU-heavy thread included — does not share its
interpreter lock. Commands go to it over a queue as typed records (``_commands``,
cloudpickle: transform functions and guards may be lambdas and closures); state comes
back in shared memory, read without a round trip; replies (``wait``, ``log``) and faults
come back on a pipe, read by one thread that hands each to the caller waiting for it.

Liveness is the loop's heartbeat (written every cycle, and while it idles), not one
reply's latency: a loaded machine delays replies, a dead loop stops beating. Leaving the
``with`` block — normally, by an exception, Ctrl-C or SIGTERM — brakes every arm to rest
at its full limits, holds and closes each driver, within a bound.
"""

from __future__ import annotations

import atexit
import contextlib
import io
import itertools
import logging
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
import warnings
import weakref
from collections.abc import Iterator, Mapping, Sequence
from multiprocessing import shared_memory
from typing import TYPE_CHECKING, Any

import cloudpickle
import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import ArmatureWarning, InputError
from armature._frozen_attrs import StrictAttributes
from armature.control import _commands as C
from armature.control import _shm as S
from armature.control._arm import warm_kernels
from armature.control._errors import ControlError, ControlTimeoutError
from armature.control._limits import default_following_error, resolve_control_limits
from armature.control._records import Timing
from armature.control._transform import Transform, check_pose
from armature.control._validate import check_duration, check_q
from armature.control._wire import unpack_error

if TYPE_CHECKING:
    from armature.control._manipulator import Manipulator
    from armature.control._segments import Segment
    from armature.drivers import Driver
    from armature.model import Robot

__all__ = ["Controller"]

FloatArray = NDArray[np.float64]
_CLOCKS = ("real", "sim")
DEFAULT_LOG_SECONDS = 60.0  # [s] of log kept per arm (a ring buffer)
_CLOSE_SECONDS = 60.0  # [s, wall] bound on the loop's controlled shutdown while it beats
_LOG = logging.getLogger(__name__)
_OPEN: weakref.WeakSet[Controller] = weakref.WeakSet()
# what the loop's forkserver imports before it forks the loop (armature.cli._demo starts
# the server early with the same preload)
_PRELOAD = "armature.control._preload"


class _Future:
    __slots__ = ("event", "ok", "value")

    def __init__(self) -> None:
        self.event = threading.Event()
        self.ok = False
        self.value: Any = None


class Controller(StrictAttributes, seal_after_init=True):
    """One fixed-rate control loop for every attached robot, in its own process.

    Use it as a context manager (RCCL's ``rcclStart() … rcclRelease()``)::

        with am.Controller(rate=500, clock="sim") as ctl:
            arm = ctl.attach(am.models.puma560(), name="puma")
            arm.movej(q); arm.wait()

    Leaving the block, however it is left (an exception, Ctrl-C, SIGTERM), brakes every
    moving arm to rest at its full limits, tells each driver to hold, then closes it.

    Args:
        rate: Control rate [Hz] (default 500).
        clock: ``"real"`` — the loop runs on the wall clock, on absolute deadlines;
            ``"sim"`` — simulated time that advances only while the program waits
            (``wait``, ``sleep``, ``wait_all``), as fast as the machine allows and
            deterministic: the same program gives the same log bit for bit.
        response_timeout: Wall-clock bound [s] on a loop whose heartbeat stopped (a dead
            or stuck loop): a call that needs it raises :class:`ControlTimeoutError`.
            Default 2 s. A hung *driver* is its arm's fault (``watchdog_timeout``), not this.
        start_timeout: Bound [s] on starting the loop and on attaching a robot (its
            kernels load and warm up in the loop's process before the first cycle).
        record: A folder to record the whole run to, as a ROS 2 bag (rosbag2, MCAP;
            see :mod:`armature.ros`), streamed as it runs; ``None``: no recording.

    Raises:
        InputError: ``rate`` is not a positive finite number or ``clock`` is unknown.
        BagError: ``record`` exists already.
    """

    def __init__(
        self,
        rate: float = 500.0,
        clock: str = "real",
        *,
        response_timeout: float | None = None,
        start_timeout: float = 300.0,
        record: str | os.PathLike[str] | None = None,
    ) -> None:
        if not isinstance(rate, int | float) or not (np.isfinite(rate) and 0 < rate <= 20000):
            raise InputError("rate", f"must be a control rate in (0, 20000] Hz, not {rate!r}")
        if clock not in _CLOCKS:
            raise InputError("clock", f"unknown {clock!r}; valid: 'real', 'sim'")
        self._rate = float(rate)
        self._clock = clock
        if response_timeout is None:
            response_timeout = 2.0
        if not (np.isfinite(response_timeout) and response_timeout > 0):
            raise InputError(
                "response_timeout", f"must be a positive time [s], not {response_timeout!r}"
            )
        self._response_timeout = float(response_timeout)
        self._start_timeout = float(start_timeout)
        self._arms: list[Manipulator] = []
        self._ids = itertools.count(1)
        self._futures: dict[int, _Future] = {}
        self._lock = threading.Lock()
        self._sync_buf: dict[int, list[Segment]] | None = None
        self._proc: Any = None
        self._next_var = 0
        self._closed = False
        self._state: FloatArray | None = None
        self._sigterm: Any = None
        self._recorder: Any = None  # armature.ros._recorder.Recorder, while recording
        self._starting: _Future | None = None  # the loop's first reply, not yet awaited
        self._starter: threading.Thread | None = None  # Process.start(), in its thread
        self._start_error: BaseException | None = None
        self._record = None if record is None else _ros_recorder().check_path(record)
        self._speed = 1.0

    # ------------------------------------------------------------------ settings
    @property
    def rate(self) -> float:
        """Control rate [Hz]."""
        return self._rate

    @property
    def period(self) -> float:
        """Control period [s]."""
        return 1.0 / self._rate

    @property
    def clock(self) -> str:
        """``"real"`` or ``"sim"``."""
        return self._clock

    @property
    def response_timeout(self) -> float:
        """Bound [s] on a stopped heartbeat before :class:`ControlTimeoutError`."""
        return self._response_timeout

    @property
    def start_timeout(self) -> float:
        """Bound [s] on starting the loop and attaching a robot."""
        return self._start_timeout

    @property
    def speed(self) -> float:
        """The speed slider of every arm, in (0, 1] (the UR speed slider).

        Running and queued motions slow down or speed up smoothly on the same path (an
        arm's own :attr:`Manipulator.speed_override` multiplies it); stops keep the full
        limits.

        Raises:
            InputError: Not in (0, 1].
        """
        return self._speed

    @speed.setter
    def speed(self, value: float) -> None:
        from armature.control._manipulator import _check_factor

        f = _check_factor(value, "speed")
        self._speed = f
        if self._arms:
            self._send(C.SetSpeed(tuple((a._rid, f * a.speed_override) for a in self._arms)))

    @property
    def arms(self) -> list[Manipulator]:
        """The attached manipulators, in attach order (a copy)."""
        return list(self._arms)

    # ------------------------------------------------------------------ lifecycle
    def __enter__(self) -> Controller:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def start(self) -> None:
        """Start the loop's process (``with Controller(...)`` calls this).

        Returns at once: the process comes up while this one goes on, and the first call
        that needs the loop (``attach`` after its kernel warm-up, ``time``, ``sleep``, …)
        waits for it, raising ``ControlTimeoutError`` when it did not come up within
        ``start_timeout``.
        """
        if self._proc is not None:
            return
        from armature.control import _loop

        ctx: Any
        try:
            ctx = mp.get_context("forkserver")
            ctx.set_forkserver_preload([_PRELOAD])
            Process: Any = _LoopProcess
            if Process is None:  # pragma: no cover
                raise ValueError("no forkserver")
        except ValueError:  # pragma: no cover - platforms without forkserver
            ctx = mp.get_context("spawn")
            Process = ctx.Process
        nbytes = (1 + S.MAX_ARMS) * S.ROW * 8
        self._shm_state = shared_memory.SharedMemory(create=True, size=nbytes)
        self._shm_vars = shared_memory.SharedMemory(create=True, size=S.MAX_VARS * 17 * 8)
        self._state = np.ndarray((1 + S.MAX_ARMS, S.ROW), np.float64, buffer=self._shm_state.buf)
        self._vars = np.ndarray((S.MAX_VARS, 17), np.float64, buffer=self._shm_vars.buf)
        self._state[:] = 0.0
        self._vars[:] = 0.0
        self._cmd = ctx.Queue()
        # replies travel on a plain pipe: a Queue would need a feeder thread in the loop's
        # process, which inherits its real-time priority and CPU and stalls its first send
        self._rep, rep_w = ctx.Pipe(duplex=False)
        # the life pipe: its write end lives here only; when this process dies the loop
        # reads EOF and brakes every arm to rest
        life_r, self._life = ctx.Pipe(duplex=False)
        fut0 = self._futures[0] = _Future()
        self._proc = Process(
            target=_loop.main,
            args=(
                self._cmd,
                rep_w,
                self._shm_state.name,
                self._shm_vars.name,
                self._rate,
                self._clock,
                life_r,
            ),
            daemon=True,
            name="armature-control-loop",
        )
        if isinstance(self._proc, _LoopProcess):
            # forkserver: Process.start() returns once the server has imported the loop's
            # modules (its preload) and forked, ~1 s the first time; started in a thread,
            # that happens while this process goes on (``_up`` joins it)
            self._starter = threading.Thread(
                target=self._launch, args=(rep_w, life_r), name="armature-loop-start", daemon=True
            )
            self._starter.start()
        else:  # pragma: no cover - spawn, where there is no forkserver
            with _main_not_reimported():
                self._launch(rep_w, life_r)
        self._reader = threading.Thread(
            target=self._read_replies, name="armature-replies", daemon=True
        )
        self._reader.start()
        _OPEN.add(self)
        self._catch_sigterm()
        # not waited for here: the loop's process imports armature and loads its kernels
        # (about a second, cached) while this one goes on to attach (its own kernels'
        # warm-up, on the other core); the first use of the loop waits (``_up``)
        self._starting = fut0

    def _catch_sigterm(self) -> None:
        """SIGTERM leaves the program's ``with`` block like an exception (a controlled stop)."""
        if threading.current_thread() is not threading.main_thread():
            return
        with contextlib.suppress(ValueError, OSError):
            if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
                self._sigterm = signal.SIG_DFL
                signal.signal(signal.SIGTERM, _raise_on_sigterm)

    def close(self) -> None:
        """Brake every arm to rest, hold and close the drivers, end the loop (bounded).

        Idempotent. When the loop's heartbeat stops (a hung driver called in the loop's
        own thread), the process is terminated after ``response_timeout`` and a warning
        says so.
        """
        if self._proc is None or self._closed:
            return
        if self._starting is not None:  # never used: up first (its recorder opens, as asked)
            with contextlib.suppress(Exception):
                self._up()
        if self._starter is not None:
            self._starter.join()  # is_alive() below needs the started process
            if self._start_error is not None:
                self._closed = True
                _OPEN.discard(self)
                return
        self._closed = True
        problems: Any = None
        if self._proc.is_alive():
            req = next(self._ids)
            fut = _Future()
            with self._lock:
                self._futures[req] = fut
            with contextlib.suppress(Exception):
                self._cmd.put(cloudpickle.dumps((req, C.Close())))
            t0 = time.monotonic()
            while not fut.event.wait(0.02):
                now = time.monotonic()
                if not self._proc.is_alive():
                    break
                if now - self._alive_at() > self._response_timeout or now - t0 > _CLOSE_SECONDS:
                    warnings.warn(
                        f"armature: the control loop did not shut down (heartbeat stopped "
                        f"or over {_CLOSE_SECONDS:g} s: a driver hung?); terminating it. "
                        "Drivers' own watchdogs hold the robots.",
                        ArmatureWarning,
                        stacklevel=2,
                    )
                    self._proc.terminate()
                    break
            if fut.event.is_set() and fut.ok:
                problems = fut.value
        self._proc.join(timeout=5.0)
        if self._proc.is_alive():  # pragma: no cover - terminate() ignored
            self._proc.kill()
            self._proc.join(timeout=2.0)
        self._reader.join(timeout=2.0)
        if self._recorder is not None:
            self._recorder.close()
        self._state = None
        self._vars = None  # type: ignore[assignment]
        for shm in (self._shm_state, self._shm_vars):
            with contextlib.suppress(Exception):
                shm.close()
                shm.unlink()
        with contextlib.suppress(Exception):
            self._cmd.close()
            self._cmd.join_thread()
        for conn in (self._rep, self._life):
            with contextlib.suppress(Exception):
                conn.close()
        for f in self._futures.values():
            f.ok, f.value = False, ControlError("the controller was closed")
            f.event.set()
        if self._sigterm is not None:
            with contextlib.suppress(ValueError, OSError):
                if signal.getsignal(signal.SIGTERM) is _raise_on_sigterm:
                    signal.signal(signal.SIGTERM, self._sigterm)
        _OPEN.discard(self)
        if problems:
            warnings.warn(
                "armature: closing the controller: " + "; ".join(problems),
                ArmatureWarning,
                stacklevel=2,
            )

    # ------------------------------------------------------------------ messaging
    def _read_replies(self) -> None:
        while True:
            try:
                raw = self._rep.recv_bytes()
            except (EOFError, OSError):
                return
            try:
                msg = cloudpickle.loads(raw)
            except Exception:  # pragma: no cover - the loop only sends what loads
                continue
            if isinstance(msg, C.FaultEvent):
                self._notify(msg.rid, _load_error(msg.error))
                continue
            ok = msg.ok
            try:
                payload = cloudpickle.loads(msg.payload) if ok else _load_error(msg.payload)
            except Exception as exc:  # never let one bad reply kill the reader
                ok, payload = False, ControlError(f"a reply from the loop did not load: {exc}")
            with self._lock:
                fut = self._futures.pop(msg.req, None)
            if fut is not None:
                fut.ok, fut.value = ok, payload
                fut.event.set()

    def _notify(self, rid: int, err: Any) -> None:
        arm = self._arms[rid] if rid < len(self._arms) else None
        cb = None if arm is None else arm.on_error
        if cb is None:
            return
        try:
            cb(err)
        except Exception:  # a callback's own error must not stop the replies
            _LOG.exception("on_error callback of arm %d raised", rid)

    def _launch(self, rep_w: Any, life_r: Any) -> None:
        try:
            self._proc.start()
        except BaseException as exc:  # noqa: BLE001 - reported by _up, in the caller's thread
            self._start_error = exc
        finally:
            rep_w.close()  # the loop holds the write end: its exit ends the reader (EOF)
            life_r.close()

    def _check_started(self) -> None:
        if self._proc is None:
            raise ControlError("the controller is not started; use it as `with Controller(...)`")
        if self._closed:
            raise ControlError("the controller is closed")

    def _check_open(self) -> None:
        """Started, not closed, and the loop up (waited for here on first use).

        Raises:
            ControlTimeoutError: The loop's process did not come up within
                ``start_timeout``.
            ControlError: Not started, closed, or the loop's process died starting.
        """
        self._check_started()
        if self._starting is not None:
            self._up()

    def _up(self) -> None:
        fut, self._starting = self._starting, None
        assert fut is not None
        if self._starter is not None:
            self._starter.join(self._start_timeout)
            if self._starter.is_alive():
                raise ControlTimeoutError(
                    f"starting the control loop: its process did not start within "
                    f"{self._start_timeout:g} s"
                )
        if self._start_error is not None:
            raise ControlError(
                f"starting the control loop: {type(self._start_error).__name__}: "
                f"{self._start_error}"
            ) from self._start_error
        self._await(
            0, self._start_timeout, liveness=False, what="starting the control loop", fut=fut
        )
        self._recorder = _ros_recorder().open_recording(self, self._record)

    def _send(self, cmd: C.Command) -> None:
        self._check_open()
        self._cmd.put(cloudpickle.dumps((-1, cmd)))

    def _request(
        self,
        cmd: C.Command,
        *,
        timeout: float | None = None,
        liveness: bool = True,
        what: str = "",
    ) -> Any:
        self._check_open()
        req = next(self._ids)
        fut = _Future()
        with self._lock:
            self._futures[req] = fut
        self._cmd.put(cloudpickle.dumps((req, cmd)))
        return self._await(
            req, timeout, liveness=liveness, what=what or type(cmd).__name__, fut=fut
        )

    def _alive_at(self) -> float:
        st = self._state
        return float(st[0, S.HDR_ALIVE]) if st is not None else 0.0

    def _await(
        self,
        req: int,
        timeout: float | None,
        *,
        liveness: bool,
        what: str,
        fut: _Future | None = None,
    ) -> Any:
        if fut is None:
            fut = self._futures[req]
        sent = time.monotonic()
        step = min(0.02, self._response_timeout / 4)
        while not fut.event.wait(step):
            now = time.monotonic()
            if not self._proc.is_alive():
                raise ControlError(
                    f"{what}: the control loop's process died (exit code {self._proc.exitcode})"
                )
            if liveness:
                # the heartbeat, not this reply's latency: a loaded machine is slow, not dead
                if now - max(self._alive_at(), sent) > self._response_timeout:
                    with self._lock:
                        self._futures.pop(req, None)
                    raise ControlTimeoutError(
                        f"{what}: the control loop's heartbeat stopped "
                        f"{self._response_timeout:g} s ago (a driver hung inside the loop?)"
                    )
            elif timeout is not None and now - sent > timeout:
                with self._lock:
                    self._futures.pop(req, None)
                raise ControlTimeoutError(f"{what}: no answer within {timeout:g} s")
        if not fut.ok:
            err = fut.value
            if isinstance(err, BaseException):
                raise err
            raise ControlError(str(err))  # pragma: no cover
        return fut.value

    def _snapshot(self) -> FloatArray:
        """A consistent copy of the shared state block (retries around the loop's writes)."""
        self._check_open()
        st = self._state
        assert st is not None
        for _ in range(1000):
            s0 = st[0, S.HDR_SEQ]
            copy = st.copy()
            if s0 == st[0, S.HDR_SEQ] and int(s0) % 2 == 0:
                return copy
        return st.copy()  # pragma: no cover - a writer 1000 times in a row

    # ------------------------------------------------------------------ robots
    def attach(
        self,
        robot: Robot,
        name: str | None = None,
        driver: str | Driver = "sim",
        base: ArrayLike | None = None,
        tool: ArrayLike | None = None,
        *,
        q0: ArrayLike | None = None,
        positions: Mapping[str, ArrayLike] | None = None,
        limits: Mapping[str, Any] | None = None,
        stop_group: str | None = None,
        log_seconds: float = DEFAULT_LOG_SECONDS,
        following_error: float | ArrayLike | None = None,
        scene: Any = None,
        clearance: float = 0.0,
    ) -> Manipulator:
        """Attach a robot to the loop (RCCL's ``rcclCreate``).

        Under the real clock the arms already moving keep their deadlines while it opens.

        Args:
            robot: A serial robot (one chain).
            name: Its unique name (default the robot's).
            driver: ``"sim"`` (kinematic simulator), ``"mujoco"`` (physics) or a
                :class:`~armature.drivers.Driver`.
            base: ``T_world_base`` Z, shape (4, 4) [m]; default identity.
            tool: ``T_T6_tool`` E, shape (4, 4) [m]; default identity.
            q0: Initial joint positions [rad | m], shape (dof,); default the named
                position ``"park"`` when there is one, else zero clipped into the limits.
            positions: Extra named positions, name -> q of shape (dof,).
            limits: Limit overrides (keys of :class:`~armature.control.Limits`).
            stop_group: Arms of one stop group stop together when one of them faults.
            log_seconds: How much of the past :meth:`Manipulator.log` keeps [s] (default
                60): a ring buffer of ``ceil(log_seconds · rate)`` cycles.
            following_error: Bound [rad | m] on ``|measured − commanded|`` per joint
                (a scalar or shape (dof,)); above it the arm faults (``DriverError``).
                Default: 0.25 s of travel at the velocity limit, at least 0.05 rad
                (0.01 m).
            scene: An :class:`armature.Scene` of this robot (its world frame is the
                robot's base frame): every segment is checked along its path before it
                starts, and every command each cycle (see :attr:`Manipulator.scene`).
            clearance: Protective margin [m] of those checks (default 0: contact).

        Returns:
            The manipulator.

        Raises:
            InputError: A bad argument (duplicate name, too many arms or joints, bad pose,
                ``log_seconds`` not positive and finite).
            JointLimitError: ``q0`` or a named position outside the joint limits.
            LimitError: A limit the controller needs is missing and has no default.
            DriverError: The driver's ``open`` or first ``read`` failed.
        """
        from armature.control._manipulator import Manipulator
        from armature.drivers import make_driver
        from armature.model import Robot as _Robot

        self._check_started()  # the loop may still be coming up while the kernels warm
        if not isinstance(robot, _Robot):
            raise InputError("robot", f"expected an armature Robot, got {type(robot).__name__}")
        robot._require_chain()
        name = robot.name if name is None else name
        if not isinstance(name, str) or not name:
            raise InputError("name", "must be a non-empty string")
        if any(a.name == name for a in self._arms):
            raise InputError("name", f"a manipulator named {name!r} is already attached")
        if len(self._arms) >= S.MAX_ARMS:
            raise InputError("robot", f"at most {S.MAX_ARMS} arms per controller")
        if robot.dof == 0:
            raise InputError("robot", f"{robot.name!r} has no joints to control")
        if robot.dof > S.MAX_DOF:
            raise InputError("robot", f"at most {S.MAX_DOF} joints per arm, not {robot.dof}")
        keep = check_duration(log_seconds, "log_seconds")
        if keep == 0.0:
            raise InputError("log_seconds", "must be positive: the log keeps at least one cycle")
        Z = np.eye(4) if base is None else check_pose(base, "base")
        E = np.eye(4) if tool is None else check_pose(tool, "tool")
        named = dict(robot.named_positions)
        for k, v in (positions or {}).items():
            named[k] = np.asarray(v, np.float64)
        for k in list(named):
            named[k] = check_q(robot, named[k], f"positions[{k!r}]")
        if q0 is not None:
            q_init = check_q(robot, q0, "q0")
        elif "park" in named:
            q_init = named["park"].copy()
        else:
            lo = np.where(np.isfinite(robot.lower), robot.lower, -1e300)
            hi = np.where(np.isfinite(robot.upper), robot.upper, 1e300)
            q_init = np.clip(np.zeros(robot.dof), lo, hi)
        lim = resolve_control_limits(robot)
        if limits:
            lim = lim.updated(**dict(limits))
        ferr = default_following_error(robot, lim, following_error)
        from armature.control._collide import check_scene

        scene, clear = check_scene(robot, scene, clearance)
        drv = make_driver(driver)
        # a first compile of the kernels happens here, in the user's process and without a
        # timeout; the loop's process then loads them from numba's cache within its own
        warm_kernels(robot, q_init)
        self._check_open()
        rid = len(self._arms)
        cmd = C.Attach(
            rid, name, robot, drv, Z, E, q_init, lim, stop_group, keep, ferr, scene, clear
        )
        if self._recorder is not None:
            self._recorder.add_arm(rid, name, robot, Z, E, scene)
        self._request(cmd, liveness=False, timeout=self._start_timeout, what=f"attach({name!r})")
        arm = Manipulator(self, rid, name, robot, Z, E, named, lim, drv.name, scene, clear)
        self._arms.append(arm)
        if self._speed != 1.0:
            self._send(C.SetSpeed(((rid, self._speed),)))
        return arm

    # ------------------------------------------------------------------ time
    @property
    def time(self) -> float:
        """Controller time [s] since the loop started."""
        return float(self._snapshot()[0, S.HDR_TIME])

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` of controller time pass (under the simulated clock, the loop runs).

        Raises:
            InputError: ``seconds`` is negative or not finite.
        """
        s = check_duration(seconds, "seconds")
        if self._clock == "sim":
            self._request(C.Sleep(s), what="sleep")
        else:
            self._check_open()
            time.sleep(s)

    def wait_all(self, timeout: float | None = None) -> None:
        """Wait until every arm's queue is done (raises the first arm error).

        Args:
            timeout: Bound in controller time [s], or ``None``.

        Raises:
            ControlTimeoutError: Still moving after ``timeout``, or the loop stopped beating.
            ArmatureError: The error of a failed segment or a fault.
        """
        self._wait([a._rid for a in self._arms], timeout)

    def _wait(self, rids: list[int], timeout: float | None) -> None:
        t = None if timeout is None else check_duration(timeout, "timeout")
        self._request(C.Wait(tuple(rids), t), what="wait")

    def timing(self, reset: bool = False) -> Timing:
        """The loop's timing figures (see :class:`~armature.control.Timing`).

        Args:
            reset: Start a new measurement window after this reading.
        """
        return Timing(**self._request(C.GetTiming(bool(reset)), what="timing()"))

    # ------------------------------------------------------------------ safety
    def estop(self) -> None:
        """Emergency stop of every arm: a controlled stop at full limits, drivers holding.

        Nothing moves until :meth:`reset`; new motions are refused with ``EStopError``.
        """
        self._request(C.EStop(tuple(a._rid for a in self._arms)), what="estop()")

    def reset(self) -> None:
        """Clear every arm's emergency stop and latched fault (nothing moves by itself)."""
        self._request(C.Reset(tuple(a._rid for a in self._arms)), what="reset()")

    def halt(self) -> None:
        """Halt every arm: a controlled stop at full limits, queues cleared."""
        self._request(C.Halt(tuple(a._rid for a in self._arms)), what="halt()")

    @contextlib.contextmanager
    def sync(self, arms: Sequence[Manipulator]) -> Iterator[None]:
        """Motions issued inside the block start on every arm in one cycle and end in one.

        Each arm's k-th motion inside the block is synchronised with the others' k-th::

            with ctl.sync([a, b]):
                a.movej(qa); b.movej(qb)

        The block is atomic: its motions are sent together when it ends, or none is (an
        exception inside propagates as itself; unequal motion counts queue nothing).

        Raises:
            InputError: Fewer than two arms, an arm twice, an arm of another controller,
                a nested block, or arms with different numbers of motions in the block.
        """
        rids = [a._rid for a in arms]
        if len(rids) < 2 or len(set(rids)) != len(rids):
            raise InputError("arms", "sync needs two or more distinct manipulators")
        for a in arms:
            if a._ctl is not self:
                raise InputError("arms", f"{a.name!r} is attached to another controller")
        if self._sync_buf is not None:
            raise InputError("sync", "sync blocks do not nest")
        buf: dict[int, list[Segment]] = {r: [] for r in rids}
        self._sync_buf = buf
        try:
            yield
        finally:
            self._sync_buf = None
        counts = {self._arms[r].name: len(v) for r, v in buf.items()}
        if len(set(counts.values())) != 1:
            raise InputError(
                "sync", f"each arm needs the same number of motions in the block, got {counts}"
            )
        gid = next(self._ids)
        items: list[tuple[int, Segment]] = []
        for k in range(len(buf[rids[0]])):
            for r in rids:
                seg = buf[r][k]
                seg.sync = (gid * 1000 + k, len(rids))
                items.append((r, seg))
        if items:
            self._request(C.PushSync(tuple(items)), what="sync")

    def _buffered(self, rid: int, seg: Segment) -> bool:
        """Keep a motion of a sync block for the block's end (True), or not (False)."""
        buf = self._sync_buf
        if buf is None or rid not in buf:
            return False
        buf[rid].append(seg)
        return True

    def _bind(self, tr: Transform) -> None:
        """Give a variable transform its slot in this controller's shared memory."""
        if tr._owner == id(self) and tr._view is not None:
            return
        if self._next_var >= S.MAX_VARS:
            raise InputError(
                "transform", f"at most {S.MAX_VARS} variable transforms per controller"
            )
        tr._slot = self._next_var
        self._next_var += 1
        tr._view = self._vars[tr._slot]
        tr._owner = id(self)
        assert tr._T is not None
        tr._view[0] = 0.0
        tr._view[1:17] = tr._T.ravel()

    def __repr__(self) -> str:
        names = ", ".join(a.name for a in self._arms)
        return f"Controller({self._rate:g} Hz, clock={self._clock!r}, arms=[{names}])"


def _load_error(packed: bytes) -> BaseException:
    obj = cloudpickle.loads(packed)
    exc = unpack_error(obj)
    if exc is None:
        return ControlError(str(obj))
    return exc


def _ros_recorder() -> Any:
    from armature.ros import _recorder

    return _recorder


def _raise_on_sigterm(signum: int, frame: Any) -> None:
    raise SystemExit(128 + signum)


@atexit.register
def _close_all() -> None:
    """A program that ends without leaving its ``with`` block still stops its arms."""
    for ctl in list(_OPEN):
        with contextlib.suppress(Exception):
            ctl.close()


class _ForkServerLoop(getattr(mp.context, "ForkServerProcess", object)):  # type: ignore[misc]
    """A forkserver process that does not re-run the user's ``__main__`` (see below).

    Its ``start()`` may run in a thread while the user's program goes on: the
    preparation data just leaves out the main module, instead of hiding the attributes of
    ``__main__`` around the start as :func:`_main_not_reimported` does (which another
    thread could see).
    """

    @staticmethod
    def _Popen(process_obj: Any) -> Any:  # noqa: N802 - multiprocessing's name
        return _LoopPopen(process_obj)


def _loop_popen() -> Any:
    from multiprocessing import forkserver, popen_forkserver, reduction, spawn, util
    from multiprocessing.context import set_spawning_popen

    class _Popen(popen_forkserver.Popen):  # type: ignore[misc]
        def _launch(self, process_obj: Any) -> None:
            # multiprocessing.popen_forkserver.Popen._launch (CPython 3.10-3.13), with the
            # main module left out of the preparation data
            prep_data = spawn.get_preparation_data(process_obj._name)
            prep_data.pop("init_main_from_name", None)
            prep_data.pop("init_main_from_path", None)
            buf = io.BytesIO()
            set_spawning_popen(self)
            try:
                reduction.dump(prep_data, buf)
                reduction.dump(process_obj, buf)
            finally:
                set_spawning_popen(None)
            self.sentinel, w = forkserver.connect_to_new_process(self._fds)  # type: ignore[attr-defined]
            _parent_w = os.dup(w)
            self.finalizer = util.Finalize(self, util.close_fds, (_parent_w, self.sentinel))  # type: ignore[attr-defined]
            with open(w, "wb", closefd=True) as f:
                f.write(buf.getbuffer())
            self.pid = forkserver.read_signed(self.sentinel)

    return _Popen


_LoopPopen = _loop_popen()
_LoopProcess: Any = _ForkServerLoop if hasattr(mp.context, "ForkServerProcess") else None


@contextlib.contextmanager
def _main_not_reimported() -> Iterator[None]:
    """Start the loop without re-running the user's script in it.

    ``spawn`` and ``forkserver`` import the parent's ``__main__`` in the child, which would
    run an unguarded RCCL-style program (no ``if __name__ == "__main__"``) a second time.
    Nothing in the loop needs it: user functions travel by value (cloudpickle).
    """
    main = sys.modules.get("__main__")
    if main is None:
        yield
        return
    saved: dict[str, Any] = {
        k: main.__dict__[k] for k in ("__file__", "__spec__") if k in main.__dict__
    }
    main.__dict__.pop("__file__", None)
    main.__dict__["__spec__"] = None
    try:
        yield
    finally:
        main.__dict__.pop("__spec__", None)
        main.__dict__.update(saved)
