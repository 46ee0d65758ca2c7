"""``Controller(..., record="run")``: the whole run as a ROS 2 bag, streamed as it goes.

The loop's process copies one row per arm and cycle into a shared-memory ring
(:mod:`armature.ros._tap`); a thread of the user's process drains the rings every 50 ms,
turns the rows into messages and writes them (:class:`~armature.ros._bag.BagWriter`),
and puts the bag on disk every second. Nothing of this runs in the control cycle but the
row copy (a few microseconds per arm).

Topics, per arm ``<name>`` (every stamp in controller time, the bag's log times too):

* ``/<name>/joint_states`` — ``sensor_msgs/msg/JointState`` each cycle: the measured
  positions and velocities (efforts when the driver measures them), stamped when they
  were read (``Log.t - period``; equal to ``Log.q_measured``);
* ``/<name>/joint_commands`` — ``trajectory_msgs/msg/JointTrajectory`` each cycle with one
  point: the commanded positions, velocities and accelerations, stamped ``Log.t``;
* ``/<name>/robot_description`` — ``std_msgs/msg/String``, the URDF with its links named
  ``<name>/<link>``, once, latched (transient local);
* ``/tf_static`` (latched) — ``world -> <name>/<root link>`` (the attach base), the fixed
  joints, ``<name>/<last link> -> <name>/tcp`` (the arm's tool; written again, whole,
  stamped when a tool set by ``set_tool`` comes into use); ``/tf`` — each moving
  joint from the measured positions, at the control rate up to 100 Hz (every k-th
  cycle, ``k = ceil(rate / 100)``);
* ``/<name>/planned_trajectory`` — ``trajectory_msgs/msg/JointTrajectory`` per segment:
  the states its generator commanded, from the state it started from to its end (a
  segment cut short ends where it was cut), stamped at its start;
* ``/<name>/events`` — ``diagnostic_msgs/msg/DiagnosticArray``, one status each: a
  segment's start and end, a stop (its reason), a guard trip, a fault (its text), a state
  change, cycles the recording lost;
* ``/<name>/scene`` — ``visualization_msgs/msg/MarkerArray`` of the scene's objects
  (latched), when the arm has a scene, again when ``arm.scene`` is assigned or the scene
  changes.
"""

from __future__ import annotations

import contextlib
import math
import os
import threading
import time
import warnings
from multiprocessing import shared_memory
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armature._errors import ArmatureWarning, BagError, InputError
from armature.ros import _tap as TP
from armature.ros._messages import (
    ArmFrames,
    FastMsgs,
    Msgs,
    matrix_to_quat,
    scene_markers,
    stamp_ns,
)

__all__ = ["Recorder", "check_path", "open_recording", "set_default"]

FloatArray = NDArray[np.float64]
DRAIN_SECONDS = 0.05  # [s, wall] between drains of the rings
FLUSH_SECONDS = 1.0  # [s, wall] between flushes to disk: what a crash may lose
RING_SECONDS = 4.0  # [s] of cycles a ring holds (the recorder may stall that long)
TF_HZ = 100.0  # /tf at the control rate up to this
EVENT_SLOTS = 4096
_STATES = ("idle", "moving", "stopping", "faulted", "estopped")
_DEFAULT: list[Any] = [None, 0]  # armature run --record: the path, controllers so far


def check_path(path: Any) -> Path:
    """The bag folder to write, checked before the loop starts.

    Raises:
        InputError: Not a path.
        BagError: It exists already (a bag is never overwritten).
    """
    if not isinstance(path, str | os.PathLike):
        raise InputError("record", f"expected a folder path for the bag, not {path!r}")
    p = Path(path)
    if p.exists():
        raise BagError(str(p), "exists already; a recording never overwrites a bag")
    return p


def set_default(path: Any) -> None:
    """Record every controller of this process (``armature run --record``), or stop (None)."""
    _DEFAULT[0] = None if path is None else Path(path)
    _DEFAULT[1] = 0


def open_recording(ctl: Any, record: Any) -> Recorder | None:
    """The controller's recorder (``record=``, else ``armature run --record``), or None."""
    if record is None and _DEFAULT[0] is not None:
        base: Path = _DEFAULT[0]
        _DEFAULT[1] += 1
        record = base if _DEFAULT[1] == 1 else base.with_name(f"{base.name}_{_DEFAULT[1]}")
        check_path(record)
    if record is None:
        return None
    return Recorder(ctl, Path(record))


class _Arm:
    def __init__(self, rid: int, name: str, robot: Any, Z: Any, E: Any, cap: int) -> None:
        self.rid = rid
        self.name = name
        self.robot = robot
        self.dof = robot.dof
        self.names = list(robot.joint_names)
        self.frames = ArmFrames(robot, name, np.asarray(Z), np.asarray(E))
        self.fast = FastMsgs(self.names, [(p, c) for p, c, *_ in self.frames.moving])
        self.cap = cap
        w = TP.row_width(self.dof)
        self.shm = shared_memory.SharedMemory(create=True, size=(TP.HEADER + cap * w) * 8)
        buf = np.ndarray((TP.HEADER + cap * w,), np.float64, buffer=self.shm.buf)
        buf[:] = 0.0
        self.hdr = buf[: TP.HEADER]
        self.rows = buf[TP.HEADER :].reshape(cap, w)
        self.hdr[TP.H_CAP] = cap
        self.hdr[TP.H_WIDTH] = w
        self.read = 0
        self.lost = 0
        self.cycles = 0
        self.seg_serial = 0
        self.seg_rows: list[FloatArray] = []
        self.prev_row: FloatArray | None = None
        self.scene: Any = None
        self.scene_version = -1  # the scene's change count when it was written
        t = f"/{name}/"
        self.topics = {
            k: t + k
            for k in (
                "joint_states",
                "joint_commands",
                "robot_description",
                "planned_trajectory",
                "events",
                "scene",
            )
        }

    def prev_time(self) -> float:
        """Controller time of the last row drained (0 before the first)."""
        return 0.0 if self.prev_row is None else float(self.prev_row[0])

    def release(self) -> None:
        self.hdr = self.rows = None  # type: ignore[assignment]
        with contextlib.suppress(Exception):
            self.shm.close()
            self.shm.unlink()


class Recorder:
    """One controller's recording (made by ``Controller(record=...)``)."""

    def __init__(self, ctl: Any, path: Path) -> None:
        from armature.ros._bag import BagWriter

        self.ctl = ctl
        self.path = path
        self.period = float(ctl.period)
        self.tf_every = max(1, math.ceil(ctl.rate / TF_HZ - 1e-9))
        self.bag = BagWriter(path)
        self.msgs = Msgs()
        self.arms: dict[int, _Arm] = {}
        self.static: list[Any] = []  # every arm's static transforms (one latched message)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.ev_shm = shared_memory.SharedMemory(
            create=True, size=(TP.HEADER + EVENT_SLOTS * TP.SLOT) * 8
        )
        buf = np.ndarray((TP.HEADER + EVENT_SLOTS * TP.SLOT,), np.float64, buffer=self.ev_shm.buf)
        buf[:] = 0.0
        self.ev_hdr = buf[: TP.HEADER]
        self.ev = buf[TP.HEADER :].reshape(EVENT_SLOTS, TP.SLOT)
        self.ev_read = 0
        self.ev_lost = 0
        self.cost = 0.0  # [s] of the recorder thread's work
        self.failed = False
        self.started = time.monotonic()
        ctl._send(TP.TapCommand(-1, self.ev_shm.name, EVENT_SLOTS))
        self._thread = threading.Thread(target=self._run, name="armature-recorder", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ arms
    def add_arm(self, rid: int, name: str, robot: Any, Z: Any, E: Any, scene: Any) -> None:
        """A ring for an arm about to be attached, and its latched topics."""
        cap = max(4096, math.ceil(RING_SECONDS * self.ctl.rate))
        arm = _Arm(rid, name, robot, Z, E, cap)
        with self._lock:
            old = self.arms.pop(rid, None)
            if old is not None:  # an attach that failed: its rid is used again
                old.release()
            self.arms[rid] = arm
        self.ctl._send(TP.TapCommand(rid, arm.shm.name, cap, robot.dof))
        ns = stamp_ns(self.ctl.time)
        m = self.msgs
        with self._lock:
            self.bag.write(
                arm.topics["robot_description"],
                "std_msgs/msg/String",
                ns,
                m.string(arm.frames.urdf),
                latched=True,
            )
            for parent, child, T in arm.frames.static:
                self.static.append(m.transform(ns, parent, child, T, matrix_to_quat(T[:3, :3])))
            self.bag.write(
                "/tf_static", "tf2_msgs/msg/TFMessage", ns, m.tf(list(self.static)), latched=True
            )
            self._scene(arm, scene, ns)

    def _scene(self, arm: _Arm, scene: Any, ns: int) -> None:
        arm.scene = scene
        if scene is None:
            return
        fr = arm.frames
        root = fr.frame(fr.root)
        # the scene's world is the robot's base frame: the URDF root in it is the identity
        # for a robot without a base transform, else the base (robot.fk's frame)
        to_root = np.asarray(np.linalg.inv(_root_in_base(arm.robot)), np.float64)
        with scene._lock:  # the change count of the state written (edits wait)
            arm.scene_version = scene._version
            items = scene_markers(scene, root, to_root, link_frame=fr.frame)
        self.bag.write(
            arm.topics["scene"],
            "visualization_msgs/msg/MarkerArray",
            ns,
            self.msgs.markers(ns, items),
            latched=True,
        )

    # ------------------------------------------------------------------ the thread
    def _run(self) -> None:
        last_flush = time.monotonic()
        while not self._stop.wait(DRAIN_SECONDS):
            try:
                self.drain()
                if time.monotonic() - last_flush >= FLUSH_SECONDS:
                    last_flush = time.monotonic()
                    with self._lock:
                        self.bag.flush()
            except Exception as exc:  # noqa: BLE001 - never let recording kill the program
                warnings.warn(
                    f"armature: recording to {self.path} failed: {type(exc).__name__}: {exc}",
                    ArmatureWarning,
                    stacklevel=1,
                )
                return

    def drain(self) -> None:
        """Write what the rings hold now."""
        t0 = time.perf_counter()
        with self._lock:
            self._drain_events()
            for arm in list(self.arms.values()):
                self._drain_arm(arm)
            self._check_scenes()
        self.cost += time.perf_counter() - t0

    def _check_scenes(self) -> None:
        for rid, arm in self.arms.items():
            mans = self.ctl._arms
            if rid >= len(mans):
                continue
            sc = mans[rid]._scene
            # assigned another scene, or the same one changed since it was written
            if sc is not arm.scene or (sc is not None and sc._version != arm.scene_version):
                self._scene(arm, sc, stamp_ns(arm.prev_time()))

    def _drain_events(self) -> None:
        h = self.ev_hdr
        n = int(h[TP.H_WRITTEN])
        lost = int(h[TP.H_LOST])
        m = self.msgs
        for k in range(self.ev_read, n):
            slot = self.ev[k % EVENT_SLOTS]
            t, rid, kind, nb = float(slot[0]), int(slot[1]), int(slot[2]), int(slot[3])
            text = slot.view(np.uint8)[32 : 32 + nb].tobytes().decode("utf-8", "replace")
            arm = self.arms.get(rid)
            if arm is None:
                continue
            if kind == TP.EV_TOOL:
                self._tool(arm, t, text)
                continue
            level, what, message, values = _event(kind, text)
            if what == "segment" and message.startswith("segment") and "ended" in message:
                continue  # a segment's end is written with its trajectory (_drain_arm)
            ns = stamp_ns(t)
            self.bag.write(
                arm.topics["events"],
                "diagnostic_msgs/msg/DiagnosticArray",
                ns,
                m.event(ns, arm.name, level, what, message, values),
            )
        self.ev_read = n
        h[TP.H_READ] = n
        if lost > self.ev_lost:
            self.ev_lost = lost

    def _tool(self, arm: _Arm, t: float, hexed: str) -> None:
        """A tool the arm uses from ``t``: ``/tf_static`` again with its tcp, when it moved."""
        E = np.frombuffer(bytes.fromhex(hexed), "<f8").reshape(4, 4)
        fr = arm.frames
        parent, child, old = fr.static[fr.tcp_index]
        tcp = fr.tcp(E)
        if np.array_equal(tcp, old):
            return  # the attach tool's first report, or set_tool with the same E
        fr.static[fr.tcp_index] = (parent, child, tcp)
        ns = stamp_ns(t)
        m = self.msgs
        k = next(i for i, ts in enumerate(self.static) if ts.child_frame_id == child)
        self.static[k] = m.transform(ns, parent, child, tcp, matrix_to_quat(tcp[:3, :3]))
        self.bag.write(
            "/tf_static", "tf2_msgs/msg/TFMessage", ns, m.tf(list(self.static)), latched=True
        )
        self.bag.write(
            arm.topics["events"],
            "diagnostic_msgs/msg/DiagnosticArray",
            ns,
            m.event(ns, arm.name, 0, "tool", "tool changed (set_tool)", {}),
        )

    def _drain_arm(self, arm: _Arm) -> None:
        h = arm.hdr
        n = int(h[TP.H_WRITTEN])
        r = arm.read
        lost = int(h[TP.H_LOST])
        if h[TP.H_FAILED]:
            self.failed = True
        if n > r:
            idx = np.arange(r, n) % arm.cap
            block = arm.rows[idx].copy()  # the loop never writes an unread row
            arm.read = n
            h[TP.H_READ] = n
            self._write_rows(arm, block)
        if lost > arm.lost:
            ns = stamp_ns(arm.prev_time())
            self.bag.write(
                arm.topics["events"],
                "diagnostic_msgs/msg/DiagnosticArray",
                ns,
                self.msgs.event(
                    ns,
                    arm.name,
                    2,
                    "record",
                    f"{lost - arm.lost} cycles not recorded (the recorder fell behind)",
                    {},
                ),
            )
            arm.lost = lost

    def _write_rows(self, arm: _Arm, block: FloatArray) -> None:
        d = arm.dof
        bag = self.bag
        P = self.period
        t = block[:, 0]
        Q, QD, QDD = (
            block[:, 1 : 1 + d],
            block[:, 1 + d : 1 + 2 * d],
            block[:, 1 + 2 * d : 1 + 3 * d],
        )
        QM, QDM = block[:, 1 + 3 * d : 1 + 4 * d], block[:, 1 + 4 * d : 1 + 5 * d]
        TAU = block[:, 1 + 5 * d : 1 + 6 * d]
        SEG = block[:, 2 + 6 * d].astype(np.int64)
        ts, tc = arm.topics["joint_states"], arm.topics["joint_commands"]
        fast = arm.fast
        has_tau = not np.isnan(TAU).any()
        for k in range(block.shape[0]):
            ns_cmd = stamp_ns(t[k])
            ns_meas = stamp_ns(t[k] - P)
            bag.write(
                ts,
                "sensor_msgs/msg/JointState",
                ns_meas,
                fast.joint_state(ns_meas, QM[k], QDM[k], TAU[k] if has_tau else None),
            )
            bag.write(
                tc,
                "trajectory_msgs/msg/JointTrajectory",
                ns_cmd,
                fast.command(ns_cmd, Q[k], QD[k], QDD[k]),
            )
            self._segment(arm, block[k], int(SEG[k]))
            arm.prev_row = block[k]
        # /tf every tf_every-th cycle (counted from the arm's first), from the measured joints
        first = arm.cycles
        arm.cycles += block.shape[0]
        sel = np.nonzero((np.arange(first, arm.cycles) % self.tf_every) == 0)[0]
        if sel.size and arm.frames.moving:
            moving = arm.frames.moving_transforms(QM[sel])
            A = np.stack([Ts for _, _, Ts in moving], axis=1)  # (n, joints, 4, 4)
            X = np.empty((sel.size, len(moving), 7))
            X[:, :, :3] = A[:, :, :3, 3]
            X[:, :, 3:] = matrix_to_quat(A[:, :, :3, :3])
            for j, row in enumerate(sel.tolist()):
                ns = stamp_ns(t[row] - P)
                bag.write("/tf", "tf2_msgs/msg/TFMessage", ns, fast.transforms(ns, X[j]))

    def _segment(self, arm: _Arm, row: FloatArray, serial: int) -> None:
        if serial != arm.seg_serial:
            self._end_segment(arm)
            arm.seg_serial = serial
            if serial and arm.prev_row is not None:
                arm.seg_rows = [arm.prev_row]  # the state it starts from
        if serial:
            arm.seg_rows.append(row)

    def _end_segment(self, arm: _Arm) -> None:
        rows = arm.seg_rows
        serial = arm.seg_serial
        arm.seg_rows = []
        if not serial or len(rows) < 2:
            return
        d = arm.dof
        B = np.vstack(rows)
        t0 = float(B[0, 0])
        ns = stamp_ns(t0)
        self.bag.write(
            arm.topics["planned_trajectory"],
            "trajectory_msgs/msg/JointTrajectory",
            ns,
            self.msgs.trajectory(
                ns,
                arm.names,
                B[:, 0] - t0,
                B[:, 1 : 1 + d],
                B[:, 1 + d : 1 + 2 * d],
                B[:, 1 + 2 * d : 1 + 3 * d],
            ),
        )
        end = stamp_ns(float(B[-1, 0]))
        self.bag.write(
            arm.topics["events"],
            "diagnostic_msgs/msg/DiagnosticArray",
            end,
            self.msgs.event(
                end,
                arm.name,
                0,
                "segment",
                f"segment {serial} ended",
                {"segment": str(serial), "duration": f"{B[-1, 0] - t0:.9g}"},
            ),
        )

    # ------------------------------------------------------------------ close
    def close(self) -> None:
        """After the loop ended: the last rows, the open segments, the bag's summary."""
        self._stop.set()
        self._thread.join(timeout=10.0)
        try:
            self.drain()
            with self._lock:
                for arm in self.arms.values():
                    self._end_segment(arm)
                self.bag.close()
        finally:
            for arm in self.arms.values():
                arm.release()
            self.ev_hdr = self.ev = None  # type: ignore[assignment]
            with contextlib.suppress(Exception):
                self.ev_shm.close()
                self.ev_shm.unlink()
        lost = sum(a.lost for a in self.arms.values())
        if self.failed:
            warnings.warn(
                f"armature: the recording {self.path} stopped early: its capture in the "
                "loop failed (the run went on)",
                ArmatureWarning,
                stacklevel=3,
            )
        if lost or self.ev_lost:
            warnings.warn(
                f"armature: the recording {self.path} lost {lost} cycles and "
                f"{self.ev_lost} events (the recorder fell behind the loop)",
                ArmatureWarning,
                stacklevel=3,
            )

    @property
    def bytes_written(self) -> int:
        """Serialised message bytes written so far."""
        return self.bag.bytes


def _root_in_base(robot: Any) -> FloatArray:
    """The URDF root link's pose in the frame ``robot.fk`` answers in."""
    fa = robot.fk_all(robot.q_zero)
    desc = robot.export_description()
    children = {j.child for j in desc.joints}
    root = next(lk.name for lk in desc.links if lk.name not in children)
    if root in fa:
        return np.asarray(fa[root], np.float64)
    return np.eye(4)  # a world link added for the robot's base: robot.fk's own frame


def _event(kind: int, text: str) -> tuple[int, str, str, dict[str, str]]:
    """(level, name, message, values) of one event record."""
    if kind == TP.EV_SEGMENT:
        parts = text.split(" ", 3)
        if parts[0] == "start":
            serial, skind = parts[1], parts[2] if len(parts) > 2 else ""
            label = parts[3] if len(parts) > 3 else ""
            msg = f"segment {serial} started: {skind}" + (f" {label!r}" if label else "")
            return 0, "segment", msg, {"segment": serial, "kind": skind, "label": label}
        return 0, "segment", f"segment {parts[1]} ended", {"segment": parts[1]}
    if kind == TP.EV_STOP:
        if text == "until":
            return 1, "guard", "guard tripped: braking to rest", {"reason": text}
        return 1, "stop", f"stop ({text}): braking to rest at full limits", {"reason": text}
    if kind == TP.EV_FAULT:
        return 2, "fault", text, {}
    if kind == TP.EV_STATE:
        st = int(text)
        name = _STATES[st] if 0 <= st < len(_STATES) else text
        return (2 if st >= 3 else 0), "state", f"state: {name}", {"state": name}
    return 2, "record", text, {}
