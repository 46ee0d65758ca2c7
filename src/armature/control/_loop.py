"""The control loop's process: every attached arm in one fixed-rate loop.

Each cycle starts synchronised groups, lets every arm propose, gate and commit its
command, hands the commands to the drivers (those that may block in their own threads,
collected before the deadline), checks what they measured, and publishes the state.
Under the real clock it wakes on absolute deadlines (sleep to just before the tick, then
spin) and skips cycles it missed (counted) instead of bursting; under the simulated clock
it runs only while the user's program waits, as fast as the machine allows, so that a
program's log is the same bit for bit on every run.

Commands arrive as typed records (``_commands``) and are dispatched by a handler table.
Work that can miss a deadline never runs in a cycle: attaching an arm (driver open,
kernel loading) and a Cartesian segment's pre-check run in threads of this process under
the real clock. The loop ends only through :meth:`Loop.shutdown`: every arm brakes to rest
at its full limits, each driver holds, then closes — on ``Close``, on SIGTERM, and when
the user's process dies (its end of the life pipe closes).
"""

from __future__ import annotations

import contextlib
import gc
import os
import queue
import signal
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from multiprocessing import shared_memory
from typing import Any

import cloudpickle
import numpy as np
from numpy.typing import NDArray

from armature._errors import ArmatureError, InputError
from armature.control import _commands as C
from armature.control import _shm as S
from armature.control._arm import Arm
from armature.control._errors import ControlError, ControlTimeoutError, DriverError, EStopError
from armature.control._state import ArmState
from armature.control._tracking import JointTracker
from armature.control._transform import Transform, pose_problem
from armature.control._wire import pack_error
from armature.ros._tap import TapCommand

__all__ = ["Loop", "main"]

FloatArray = NDArray[np.float64]
_RING = 1 << 17  # cycles of timing kept (over 2 min at 1 kHz)
_MESSAGES_PER_CYCLE = 4
_SPIN = 3e-4  # [s] spun before each deadline: sleep() wakes up to ~0.1 ms late
_IDLE_BEAT = 0.05  # [s] heartbeat while the simulated clock waits for the program
_SHUTDOWN_SECONDS = 30.0  # [s of controller time] bound on braking everything to rest
_PENDING = object()


class Loop:
    """The loop's state (in its own process)."""

    def __init__(
        self,
        rate: float,
        clock: str,
        state: FloatArray,
        vars_: FloatArray,
        replies: Any,
        life: Any = None,
    ) -> None:
        self.rate = rate
        self.period = 1.0 / rate
        self.clock = clock
        self.state = state
        self._header = state[0]  # a view: the header's writes each cycle
        self.vars = vars_
        self.replies = replies
        self.life = life
        self.arms: list[Arm] = []
        self.by_rid: dict[int, Arm] = {}
        self.cycle = 0
        self.t = 0.0
        self.waits: list[tuple[int, list[Arm], int]] = []  # (request, arms, deadline cycle)
        self.sleeps: list[tuple[int, int]] = []  # (request, cycle)
        self.running = True
        self.closing = False
        self.close_req: int | None = None
        self.lateness = np.zeros(_RING)
        self.wakes = np.zeros(_RING)
        self.late = 0
        self.missed = 0
        self.window = 0
        self.missed_window = 0
        self.realtime = "sim clock" if clock == "sim" else _realtime()
        self.cost = np.zeros(_RING)
        # simulated clock: segment starts prepared between cycles, their time [s] each
        self.prep_times: list[float] = []
        self._func_cache: dict[int, tuple[float, FloatArray]] = {}
        self._is_pose: Any = None  # the compiled pose rule (_gate_kernel.is_pose), once
        self.planner: ThreadPoolExecutor | None = None
        if clock == "real":
            self.planner = ThreadPoolExecutor(1, thread_name_prefix="armature-planner")
        self._joining: list[tuple[int, Arm, threading.Thread, list[BaseException | None]]] = []
        self.tap: Any = None  # a recording's per-cycle capture (armature.ros._tap), or None
        self.handlers: dict[type, Callable[[int, Any], Any]] = {
            C.Attach: self._on_attach,
            C.Push: self._on_push,
            C.PushSync: self._on_push_sync,
            C.Halt: self._on_halt,
            C.Servo: self._on_servo,
            C.Jog: self._on_jog,
            C.SetSpeed: self._on_speed,
            C.EStop: self._on_estop,
            C.Reset: self._on_reset,
            C.SetLimits: self._on_limits,
            C.SetScene: self._on_scene,
            C.SetTool: self._on_tool,
            C.SetPayload: self._on_payload,
            C.Wait: self._on_wait,
            C.Sleep: self._on_sleep,
            C.GetLog: self._on_log,
            C.GetTiming: self._on_timing,
            C.Close: self._on_close,
            C.Ping: lambda req, cmd: self.cycle,
            TapCommand: lambda req, cmd: cmd.apply(self),
        }

    # -------------------------------------------------------------- transforms
    def eval_term(self, tr: Transform, t: float) -> FloatArray:
        """The world pose of one term of a position equation at time t."""
        k = tr.kind
        if k == "const":
            return tr._T  # type: ignore[return-value]
        if k == "var":
            return self._read_var(tr)
        if k == "func":
            key = tr._uid  # one evaluation a cycle, however many equations and arms use it
            hit = self._func_cache.get(key)
            if hit is not None and hit[0] == t:
                return hit[1]
            try:
                A = np.asarray(tr._f(t), dtype=np.float64)  # type: ignore[misc]
            except Exception as exc:
                from armature.control._errors import TransformError

                raise TransformError(
                    tr.name, f"f({t:.6g}) raised {type(exc).__name__}: {exc}"
                ) from None
            is_pose = self._is_pose
            if is_pose is None:
                from armature.control import _gate_kernel

                is_pose = self._is_pose = _gate_kernel.cycle()[3]
            if (
                A.__class__ is np.ndarray
                and A.shape == (4, 4)
                and A.flags.c_contiguous
                and is_pose(A)
            ):
                reason = None  # the pose rule, compiled (pose_problem's verdict)
            else:
                reason = pose_problem(A)
            if reason is not None:
                from armature.control._errors import TransformError

                raise TransformError(tr.name, f"f({t:.6g}) is not a pose: {reason}")
            self._func_cache[key] = (t, A)
            return A
        if k == "link":
            arm = self.by_rid[tr._robot]
            return arm.world_pose(arm.q_meas, tr._link)
        raise InputError(
            "transform", f"{tr.name!r}: a T6 term can only stand once in its own equation"
        )

    def _read_var(self, tr: Transform) -> FloatArray:
        row = self.vars[tr._slot]
        for _ in range(100):
            s0 = row[0]
            vals = row[1:17].copy()
            if s0 == row[0] and int(s0) % 2 == 0:
                return vals.reshape(4, 4)
        from armature.control._errors import TransformError

        raise TransformError(tr.name, "could not read a consistent value")  # pragma: no cover

    # -------------------------------------------------------------- faults
    def notify_fault(self, arm: Arm, err: BaseException) -> None:
        """Push a fault to the user's process at once (the on_error callback)."""
        with contextlib.suppress(Exception):
            self.replies.send_bytes(cloudpickle.dumps(C.FaultEvent(arm.rid, pack_error(err))))

    def stop_group_of(self, arm: Arm) -> None:
        """A fault stops the other arms of its stop group too."""
        if arm.stop_group is None:
            return
        for other in self.arms:
            if other is not arm and other.stop_group == arm.stop_group and other.error is None:
                other.fault(
                    ControlError(
                        f"stopped: fault of {arm.name!r} in stop group {arm.stop_group!r}",
                        robot=other.name,
                    ),
                    group=False,
                )

    # -------------------------------------------------------------- messages
    def reply(self, req: int, ok: bool, payload: Any) -> None:
        """Send a reply (the payload pickled on its own: a bad one cannot kill the reader)."""
        inner = cloudpickle.dumps(payload) if ok else pack_error(payload)
        self.replies.send_bytes(cloudpickle.dumps(C.Reply(req, ok, inner)))

    def handle(self, raw: bytes) -> None:
        try:
            req, cmd = cloudpickle.loads(raw)
        except Exception:  # pragma: no cover - the user's side only sends what loads
            return
        handler = self.handlers.get(type(cmd))
        try:
            if handler is None:
                raise InputError("command", f"unknown loop command {type(cmd).__name__}")
            out = handler(req, cmd)
        except ArmatureError as exc:
            self.reply(req, False, exc)
            return
        except Exception as exc:
            self.reply(
                req, False, ControlError(f"{type(cmd).__name__}: {type(exc).__name__}: {exc}")
            )
            return
        if out is not _PENDING and req >= 0:
            self.reply(req, True, out)

    def _arm(self, rid: int) -> Arm:
        arm = self.by_rid.get(rid)
        if arm is None:
            raise InputError("robot", f"no arm {rid} is attached")
        return arm

    def _on_attach(self, req: int, cmd: C.Attach) -> Any:
        arm = Arm(self, cmd)
        if self.clock == "sim":
            arm.open(timeout=max(60.0, 10 * arm.port.timeout))
            self._add(arm)
            return None
        # under the real clock the driver opens and the kernels load in a thread: the arms
        # already moving keep their deadlines meanwhile
        box: list[BaseException | None] = [None]

        def job() -> None:
            try:
                arm.open(timeout=max(60.0, 10 * arm.port.timeout))
            except BaseException as exc:  # noqa: BLE001 - sent to attach()
                box[0] = exc

        th = threading.Thread(target=job, name=f"armature-attach-{cmd.name}", daemon=True)
        th.start()
        self._joining.append((req, arm, th, box))
        return _PENDING

    def _add(self, arm: Arm) -> None:
        self.arms.append(arm)
        self.by_rid[arm.rid] = arm
        self.rebuild_collisions()
        # what attaching imported and built is permanent: keep it out of the collector's way
        gc.freeze()
        self._publish()

    def _join_attached(self) -> None:
        keep = []
        for req, arm, th, box in self._joining:
            if th.is_alive():
                keep.append((req, arm, th, box))
                continue
            if box[0] is not None:
                exc = box[0]
                self.reply(
                    req, False, exc if isinstance(exc, ArmatureError) else ControlError(repr(exc))
                )
                continue
            self._add(arm)
            self.reply(req, True, None)
        self._joining = keep

    def _on_push(self, req: int, cmd: C.Push) -> None:
        self._arm(cmd.rid).push(cmd.segment, cmd.replace)
        self._publish()

    def _on_push_sync(self, req: int, cmd: C.PushSync) -> None:
        arms = [self._arm(rid) for rid, _ in cmd.segments]
        for arm in arms:
            if arm.state == ArmState.ESTOPPED:
                raise EStopError("emergency stop active; reset() first", robot=arm.name)
            if arm.latched is not None:
                raise arm.latched
        for (_rid, seg), arm in zip(cmd.segments, arms, strict=True):
            arm.push(seg, False)
        self._publish()

    def _on_halt(self, req: int, cmd: C.Halt) -> None:
        for rid in cmd.rids:
            arm = self._arm(rid)
            if arm.state in (ArmState.IDLE, ArmState.MOVING, ArmState.STOPPING):
                arm.stop("halt")
        self._publish()

    def _on_estop(self, req: int, cmd: C.EStop) -> None:
        for rid in cmd.rids:
            self._arm(rid).estop()
        self._publish()

    def _on_reset(self, req: int, cmd: C.Reset) -> None:
        for rid in cmd.rids:
            self._arm(rid).reset()
        self._publish()

    def _on_limits(self, req: int, cmd: C.SetLimits) -> None:
        self._arm(cmd.rid).set_limits(cmd.limits)

    def _on_tool(self, req: int, cmd: C.SetTool) -> None:
        self._arm(cmd.rid).set_tool(cmd.tool)

    def _on_payload(self, req: int, cmd: C.SetPayload) -> Any:
        arm = self._arm(cmd.rid)
        arm.payload_requests.append((req, cmd.payload))
        arm.apply_payloads()  # now, unless the driver is inside an exchange
        return _PENDING

    def _on_scene(self, req: int, cmd: C.SetScene) -> None:
        arm = self._arm(cmd.rid)
        arm.collision_scene = cmd.scene
        arm.clearance = float(cmd.clearance)
        self.rebuild_collisions()

    def blocking(self, fn: Callable[[], Any]) -> Any:
        """``fn()`` for long work (a planned motion) with the heartbeat kept going.

        Under the simulated clock it runs in the cycle (time does not pass) but in a
        thread, so that the loop keeps beating while it plans; under the real clock it
        is already called off the cycle (the planner thread) and runs as it is.
        """
        if self.clock != "sim" or threading.current_thread() is not threading.main_thread():
            return fn()
        box: list[Any] = [None, None]

        def job() -> None:
            try:
                box[0] = fn()
            except BaseException as exc:  # noqa: BLE001 - raised in the loop's thread
                box[1] = exc

        th = threading.Thread(target=job, name="armature-plan", daemon=True)
        th.start()
        while th.is_alive():
            th.join(0.02)
            self._beat()
        if box[1] is not None:
            raise box[1]
        return box[0]

    def rebuild_collisions(self) -> None:
        """Each arm's checks against its scene and the other arms' links (``_collide``)."""
        from armature.control._collide import ArmCollision

        for arm in self.arms:
            sc = arm.collision_scene
            others = [o for o in self.arms if o is not arm]
            arm.collision = None if sc is None else ArmCollision(arm, sc, arm.clearance, others)

    def _on_servo(self, req: int, cmd: C.Servo) -> None:
        self._arm(cmd.rid).servo(cmd.q, cmd.pose, cmd.timeout, self.t)
        self._publish()

    def _on_jog(self, req: int, cmd: C.Jog) -> None:
        self._arm(cmd.rid).jog(cmd.qd, cmd.twist, cmd.frame)
        self._publish()

    def _on_speed(self, req: int, cmd: C.SetSpeed) -> None:
        for rid, f in cmd.factors:
            self._arm(rid).set_override(f)

    def _on_wait(self, req: int, cmd: C.Wait) -> Any:
        for rid in cmd.rids:
            self._arm(rid)
        deadline = (
            -1
            if cmd.timeout is None
            else self.cycle + max(0, int(round(cmd.timeout / self.period)))
        )
        self.waits.append((req, [self.by_rid[rid] for rid in cmd.rids], deadline))
        self._check_waits()
        return _PENDING

    def _on_sleep(self, req: int, cmd: C.Sleep) -> Any:
        n = max(0, int(round(cmd.seconds / self.period)))
        self.sleeps.append((req, self.cycle + n))
        self._check_waits()
        return _PENDING

    def _on_log(self, req: int, cmd: C.GetLog) -> FloatArray:
        return self._arm(cmd.rid).log_rows()

    def _on_timing(self, req: int, cmd: C.GetTiming) -> dict[str, Any]:
        out = self._timing()
        if cmd.reset:
            self.prep_times = []
            self.window = self.cycle
            self.late = 0
            self.missed_window = self.missed
        return out

    def _on_close(self, req: int, cmd: C.Close) -> Any:
        self.closing = True
        self.close_req = req
        return _PENDING

    # -------------------------------------------------------------- the cycle
    def run_cycle(self, deadline: float | None = None) -> None:
        """One cycle of every arm (``deadline``: the wall-clock time I/O must be in by)."""
        t = self.t
        if self._joining:
            self._join_attached()
        self._start_sync_groups(t)
        arms = self.arms
        for arm in arms:
            arm.command(t)
        if self.tap is not None:
            self.tap.capture(arms)
        for arm in arms:
            arm.post()
        for arm in arms:
            port = arm.port
            if port.pending:
                if deadline is None:  # simulated clock: wait for it, up to its watchdog
                    until = time.monotonic() + port.timeout
                    while not port.collect(min(0.01, port.timeout)):
                        self._beat()
                        if port.hung or time.monotonic() > until:
                            port.hung = True
                            break
                else:
                    port.collect(deadline - time.monotonic())
            arm.measure()
            arm.settle_check()
            if arm.payload_requests:
                arm.apply_payloads()
        self.cycle += 1
        self.t = (self.cycle + self.missed) * self.period
        self._publish()
        self._check_waits()
        if self.cycle % 64 == 0:
            self._check_life()

    def prepare_starts(self) -> bool:
        """Simulated clock, before a cycle: build the trackers of the segments it begins.

        See :meth:`Arm.prepare_start`; True when one was prepared.
        """
        t = self.t
        done = False
        for arm in self.arms:
            if arm.queue and arm.prepare_start(t):
                done = True
        return done

    def _start_sync_groups(self, t: float) -> None:
        heads: dict[int, list[Arm]] = {}
        for arm in self.arms:
            if arm.queue and arm.can_start() and arm.queue[0].sync is not None:
                heads.setdefault(arm.queue[0].sync[0], []).append(arm)  # type: ignore[index]
        for _gid, arms in heads.items():
            n = arms[0].queue[0].sync[1]  # type: ignore[index]
            if len(arms) < n:
                continue
            try:
                fits = []
                for arm in arms:
                    ok, fit = arm.ready(arm.queue[0], t)
                    fits.append(fit)
                    if not ok:
                        break
                else:
                    for arm, fit in zip(arms, fits, strict=True):
                        arm._begin(arm.queue.popleft(), t, fit)
                    joint = [a.tracker for a in arms if isinstance(a.tracker, JointTracker)]
                    if joint:
                        T = max(tr.duration() for tr in joint)
                        for tr in joint:
                            tr.set_minimum_duration(T)
            except ArmatureError as exc:  # one cannot start: none starts
                for arm in arms:
                    arm.current = None
                    arm.tracker = None
                    arm.state = ArmState.IDLE
                    arm.fault(
                        ControlError(f"synchronised motion not started: {exc}", robot=arm.name),
                        group=False,
                    )

    def _beat(self) -> None:
        self.state[0, S.HDR_ALIVE] = time.monotonic()

    def _publish(self) -> None:
        st = self.state
        hdr = self._header
        hdr[S.HDR_SEQ] += 1.0  # odd while writing
        hdr[S.HDR_CYCLE] = self.cycle
        hdr[S.HDR_TIME] = self.t
        hdr[S.HDR_ALIVE] = time.monotonic()
        for arm in self.arms:
            row = arm.published_row
            if row is None:  # the arm's row, as a view made once
                row = arm.published_row = st[1 + arm.rid]
            d = arm.dof
            state = arm.state
            # ARM_BUSY, ARM_ERROR, ARM_ESTOP, ARM_DOF, ARM_STATE, ARM_LATCHED: written when
            # they change (a tuple compare costs less than the array write)
            status = (
                0.0 if arm.done() else 1.0,
                0.0 if arm.error is None else 1.0,
                1.0 if state == ArmState.ESTOPPED else 0.0,
                d,
                state,
                0.0 if arm.latched is None else 1.0,
            )
            if status != arm.published:
                row[: S.ARM_Q] = status
                arm.published = status
            # its measured q, qd and commanded q, in their columns (one compiled call)
            arm.publish_row(row, arm.q_meas, arm.qd_meas, arm.q, S.ARM_Q, S.ARM_QD, S.ARM_QCMD)
        hdr[S.HDR_SEQ] += 1.0

    def _check_waits(self) -> None:
        if self.waits:
            keep = []
            for req, arms, deadline in self.waits:
                failed = None
                for a in arms:
                    if (a.error is not None or a.latched is not None) and a.brake is None:
                        failed = a
                        break
                if failed is not None:
                    a = failed
                    err = a.error if a.error is not None else a.latched
                    a.error = None
                    self.reply(req, False, err)
                elif all(a.done() for a in arms):
                    self.reply(req, True, self.t)
                elif deadline >= 0 and self.cycle >= deadline:
                    busy = ", ".join(a.name for a in arms if not a.done())
                    self.reply(
                        req,
                        False,
                        ControlTimeoutError(
                            f"wait timed out at t = {self.t:.4g} s; still moving: {busy}"
                        ),
                    )
                else:
                    keep.append((req, arms, deadline))
            self.waits = keep
        if self.sleeps:
            keep2 = []
            for req, c in self.sleeps:
                if self.cycle >= c:
                    self.reply(req, True, self.t)
                else:
                    keep2.append((req, c))
            self.sleeps = keep2

    def _check_life(self) -> None:
        """The user's process died (its end of the life pipe closed): shut down."""
        if self.life is None:
            return
        try:
            if self.life.poll():
                self.life.recv_bytes()
        except (EOFError, OSError):
            self.closing = True
            self.life = None

    # -------------------------------------------------------------- shutdown
    def shutdown(self, step: Callable[[], None]) -> list[str]:
        """Brake every arm to rest at its full limits, hold each driver, close each.

        ``step`` runs one cycle of the clock in use. Returns what could not be done cleanly
        (a driver that raised or hung), for the close reply.
        """
        problems: list[str] = []
        for arm in self.arms:
            if arm.state in (ArmState.IDLE, ArmState.MOVING, ArmState.STOPPING):
                arm.stop("halt")
        limit = self.cycle + int(_SHUTDOWN_SECONDS / self.period)
        while self.cycle < limit and any(a.brake is not None for a in self.arms):
            step()
        for arm in self.arms:
            if arm.brake is not None:
                problems.append(f"{arm.name}: not at rest after {_SHUTDOWN_SECONDS:g} s")
            if arm.port.hung:
                problems.append(f"{arm.name}: its driver hung; not closed")
                continue
            for method in ("hold", "close"):
                if method == "hold" and arm.held:
                    continue
                err = arm.port.call(method, timeout=max(2.0, arm.port.timeout))
                if err is not None:
                    problems.append(f"{arm.name}: {method}() failed: {type(err).__name__}: {err}")
            arm.port.stop_worker()
        if self.planner is not None:
            self.planner.shutdown(wait=False, cancel_futures=True)
        return problems

    def _timing(self) -> dict[str, Any]:
        n = min(self.cycle - self.window, _RING)
        if self.clock == "sim" or n < 2:
            lat = np.zeros(1)
            mean = self.period
            cost = self.cost[:n] if n else np.zeros(1)
        else:
            idx = np.arange(self.cycle - n, self.cycle) % _RING
            lat = self.lateness[idx]
            w = self.wakes[idx]
            mean = float((w[-1] - w[0]) / (n - 1))
            cost = self.cost[idx]
        return {
            "period": self.period,
            "period_mean": mean,
            "jitter_p50": float(np.percentile(np.abs(lat), 50)),
            "jitter_p99": float(np.percentile(np.abs(lat), 99)),
            "jitter_max": float(np.abs(lat).max()),
            "late": self.late,
            "missed": self.missed - self.missed_window,
            "cycles": self.cycle - self.window,
            "cost_mean": float(cost.mean()) if cost.size else 0.0,
            "cost_p50": float(np.percentile(cost, 50)) if cost.size else 0.0,
            "cost_p99": float(np.percentile(cost, 99)) if cost.size else 0.0,
            "realtime": self.realtime,
            "starts_prepared": len(self.prep_times),
            "start_prep_p50": float(np.median(self.prep_times)) if self.prep_times else 0.0,
            "start_prep_max": float(max(self.prep_times)) if self.prep_times else 0.0,
        }


def _realtime() -> str:
    """Ask for SCHED_FIFO and one CPU; say what the OS granted."""
    parts = []
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(50))
        parts.append("SCHED_FIFO")
    except (AttributeError, PermissionError, OSError):
        parts.append("SCHED_OTHER (SCHED_FIFO not permitted)")
    try:
        cpus = sorted(os.sched_getaffinity(0))
        if len(cpus) > 1:
            os.sched_setaffinity(0, {cpus[-1]})
            parts.append(f"pinned to CPU {cpus[-1]}")
    except (AttributeError, OSError):
        parts.append("no affinity")
    return ", ".join(parts)


def main(
    commands: Any,
    replies: Any,
    state_name: str,
    vars_name: str,
    rate: float,
    clock: str,
    life: Any = None,
) -> None:
    """The loop process's entry point."""
    # Ctrl-C reaches the whole process group: the user's side turns it into a controlled
    # stop (leaving its ``with`` block); SIGTERM here does the same from this side
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    holder: list[Loop] = []

    def on_term(signum: int, frame: Any) -> None:
        if holder:
            holder[0].closing = True

    signal.signal(signal.SIGTERM, on_term)
    # the planner and attach threads hand the interpreter back within 0.2 ms, not 5 ms
    sys.setswitchinterval(2e-4)
    shm_s = shared_memory.SharedMemory(name=state_name)
    shm_v = shared_memory.SharedMemory(name=vars_name)
    try:
        state = np.ndarray((1 + S.MAX_ARMS, S.ROW), np.float64, buffer=shm_s.buf)
        vars_ = np.ndarray((S.MAX_VARS, 17), np.float64, buffer=shm_v.buf)
        loop = Loop(rate, clock, state, vars_, replies, life)
        holder.append(loop)
        loop._publish()
        loop._timing()  # np.percentile's first call imports and costs tens of ms: not in a cycle
        pack_error(DriverError("warm-up"))
        replies.send_bytes(cloudpickle.dumps(C.Reply(0, True, cloudpickle.dumps(os.getpid()))))
        if clock == "sim":
            _run_sim(loop, commands)
        else:
            _run_real(loop, commands)
    finally:
        del state, vars_  # release the buffer views before closing
        shm_s.close()
        shm_v.close()


def _drain(loop: Loop, commands: Any, limit: int = 1 << 30) -> None:
    for _ in range(limit):
        try:
            raw = commands.get_nowait()
        except queue.Empty:
            return
        loop.handle(raw)


def _finish(loop: Loop, step: Callable[[], None]) -> None:
    problems = loop.shutdown(step)
    loop.running = False
    if loop.close_req is not None:
        with contextlib.suppress(Exception):
            loop.reply(loop.close_req, True, problems)


def _run_sim(loop: Loop, commands: Any) -> None:
    gc.freeze()
    while loop.running:
        if loop.closing:
            _finish(loop, loop.run_cycle)
            return
        if not loop.waits and not loop.sleeps:
            try:
                raw = commands.get(timeout=_IDLE_BEAT)
            except queue.Empty:
                loop._beat()
                loop._check_life()
                continue
            loop.handle(raw)
            continue
        _drain(loop, commands)
        if loop.running and not loop.closing and (loop.waits or loop.sleeps):
            # the segments this cycle begins are built first, as the real clock's planner
            # thread prepares them off the cycle; their time is counted apart
            t0 = time.perf_counter()
            prepared = loop.prepare_starts()
            t1 = time.perf_counter()
            loop.run_cycle()
            cost = time.perf_counter() - t1
            if prepared:
                if len(loop.prep_times) < _RING:
                    loop.prep_times.append(t1 - t0)
            else:
                cost += t1 - t0  # the check itself is the cycle's
            loop.cost[(loop.cycle - 1) % _RING] = cost


def _run_real(loop: Loop, commands: Any) -> None:
    gc.freeze()
    gc.disable()
    period = loop.period
    clock = time.monotonic
    next_t = clock() + period

    def tick() -> None:
        nonlocal next_t
        rest = next_t - clock() - _SPIN
        if rest > 0:
            time.sleep(rest)
        while clock() < next_t:
            pass
        wake = clock()
        lat = wake - next_t
        i = loop.cycle % _RING
        loop.lateness[i] = lat
        loop.wakes[i] = wake
        if lat > 0.5 * period:
            loop.late += 1
        # the drivers' answers are due before the next deadline (less a margin to publish)
        loop.run_cycle(deadline=next_t + 0.8 * period)
        loop.cost[i] = clock() - wake
        next_t += period
        now = clock()
        if now > next_t + period:  # skip the cycles missed: no burst of catch-up cycles
            skip = int((now - next_t) / period)
            loop.missed += skip
            next_t += skip * period
        if loop.cycle % 1024 == 0:
            gc.collect(0)  # young objects only: ruckig's outputs are lists

    try:
        while loop.running:
            if loop.closing:
                _finish(loop, tick)
                return
            # a few messages a cycle: a burst of commands is spread over cycles
            _drain(loop, commands, _MESSAGES_PER_CYCLE)
            tick()
    finally:
        gc.enable()
