"""Reading bags back: a trajectory (``JointTrajectory`` or a ``JointState`` stream), a log.

A bag is a rosbag2 folder (``metadata.yaml`` and its storage) or a bare ``.mcap`` file, as
other tools write them; messages are decoded with ``rosbags``. What cannot be read as
asked — not a bag, a missing topic, a topic of another type, a field missing or of the
wrong length, joint names that are not the robot's — is a :class:`~armature.BagError`
naming the bag, the topic and the field.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from armature._errors import BagError, InputError
from armature._extras import require
from armature.ros._messages import typestore

if TYPE_CHECKING:
    from armature.control import Log
    from armature.model import Robot
    from armature.trajectory import Trajectory

__all__ = ["read_log", "read_trajectory", "topics"]

FloatArray = NDArray[np.float64]
_JT = "trajectory_msgs/msg/JointTrajectory"
_JS = "sensor_msgs/msg/JointState"
_DA = "diagnostic_msgs/msg/DiagnosticArray"
_STATES = {"idle": 0, "moving": 1, "stopping": 2, "faulted": 3, "estopped": 4}


class _Bag:
    """An open bag: its connections by topic, decoded messages of one topic."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        require("rosbags", "ros", "reading ROS 2 bags")
        from rosbags.rosbag2 import Reader

        if not isinstance(path, str | os.PathLike):
            raise InputError("bag", f"expected a bag folder or .mcap file, not {path!r}")
        self.path = Path(path)
        self.name = str(self.path)
        if not self.path.exists():
            raise BagError(self.name, "no such bag folder or file")
        try:
            self.reader = Reader(self.path)
            self.reader.open()
        except Exception as exc:  # noqa: BLE001 - rosbags' reasons, in our tree
            raise BagError(self.name, f"not a readable ROS 2 bag ({exc})") from None
        self.ts = typestore()

    def __enter__(self) -> _Bag:
        return self

    def __exit__(self, *exc: object) -> None:
        self.reader.close()

    def topics(self) -> dict[str, str]:
        return {c.topic: c.msgtype for c in self.reader.connections}

    def connection(self, topic: str, types: tuple[str, ...]) -> Any:
        conns = [c for c in self.reader.connections if c.topic == topic]
        if not conns:
            have = ", ".join(sorted(self.topics())) or "none"
            raise BagError(self.name, f"no such topic in the bag (its topics: {have})", topic=topic)
        c = conns[0]
        if c.msgtype not in types:
            raise BagError(
                self.name,
                f"is of type {c.msgtype}, not {' or '.join(types)}",
                topic=topic,
            )
        return c

    def messages(self, conn: Any) -> Iterator[tuple[int, Any]]:
        for _, ns, raw in self.reader.messages(connections=[conn]):
            try:
                msg = self.ts.deserialize_cdr(raw, conn.msgtype)
            except Exception as exc:  # noqa: BLE001
                raise BagError(
                    self.name,
                    f"a message does not decode as {conn.msgtype} ({exc})",
                    topic=conn.topic,
                ) from None
            yield ns, msg


def topics(bag: str | os.PathLike[str]) -> dict[str, str]:
    """The bag's topics and their message types.

    Raises:
        BagError: Not a readable bag.
    """
    with _Bag(bag) as b:
        return b.topics()


def _stamp(h: Any) -> int:
    return int(h.stamp.sec) * 1_000_000_000 + int(h.stamp.nanosec)


def _columns(
    names: list[str], robot: Robot | None, bag: str, topic: str, field: str
) -> tuple[list[str], NDArray[np.int64]]:
    """The joints to take (robot order) and their columns in the message."""
    if len(set(names)) != len(names):
        raise BagError(bag, f"joint names repeat: {names}", topic=topic, field=field)
    if robot is None:
        return names, np.arange(len(names))
    want = list(robot.joint_names)
    missing = [j for j in want if j not in names]
    if missing:
        raise BagError(
            bag,
            f"the robot {robot.name!r}'s joints {missing} are not in the message's {names}",
            topic=topic,
            field=field,
        )
    return want, np.array([names.index(j) for j in want], np.int64)


def _take(
    values: Any,
    cols: NDArray[np.int64],
    n: int,
    bag: str,
    topic: str,
    field: str,
    optional: bool = True,
) -> FloatArray | None:
    a = np.asarray(values, np.float64)
    if a.size == 0 and optional:
        return None
    if a.shape != (n,):
        raise BagError(bag, f"has {a.size} values for {n} joints", topic=topic, field=field)
    if not np.isfinite(a).all():
        raise BagError(bag, "has values that are not finite", topic=topic, field=field)
    return a[cols]


def read_trajectory(
    bag: str | os.PathLike[str],
    topic: str,
    robot: Robot | None = None,
    *,
    index: int = 0,
    check: bool = True,
) -> Trajectory:
    """A trajectory from a bag: one ``JointTrajectory`` message, or a ``JointState`` stream.

    A ``trajectory_msgs/msg/JointTrajectory`` (``index``-th message on the topic; ``-1``
    the last) becomes a piecewise polynomial through its points: quintic where the points
    have positions, velocities and accelerations, cubic with velocities, a cubic spline
    with positions only; time starts at its first point's ``time_from_start``. A
    ``sensor_msgs/msg/JointState`` stream becomes one through every message (times from
    the header stamps, the first at 0). The trajectory passes through each point's
    state exactly.

    Args:
        bag: A rosbag2 folder or a ``.mcap`` file.
        topic: The topic, e.g. ``"/puma/planned_trajectory"``.
        robot: The robot to read it for: its joints are taken by name (the message may
            hold others, in any order), the result carries the robot and its planning
            limits (``plan_joint``'s), and with ``check`` is checked against them.
        index: Which ``JointTrajectory`` message.
        check: Raise :class:`~armature.LimitError` when a point's state breaks the
            robot's position, velocity or acceleration limits (``plan_joint``'s). Between
            the points the interpolation is not the original: where the original's jerk
            steps inside an interval its acceleration may overshoot by a few percent of
            ``jerk · interval``, so play it back at the rate it was sampled (a recorded
            plan: the control rate).

    Raises:
        BagError: Not a bag, no such topic or message, another type, a malformed or
            non-increasing point, joint names that are not the robot's.
        JointLimitError: ``check`` and a point outside the joint range.
        LimitError: ``check`` and a point's velocity or acceleration above its limit.
    """
    with _Bag(bag) as b:
        conn = b.connection(topic, (_JT, _JS))
        if conn.msgtype == _JT:
            t, Q, QD, QDD, names = _from_trajectory(b, conn, robot, index)
        else:
            t, Q, QD, QDD, names = _from_states(b, conn, robot)
    return _build(t, Q, QD, QDD, names, robot, check, b.name, topic)


def _from_trajectory(b: _Bag, conn: Any, robot: Robot | None, index: int) -> tuple[Any, ...]:
    msgs = [m for _, m in b.messages(conn)]
    topic = conn.topic
    if not msgs:
        raise BagError(b.name, "has no messages", topic=topic)
    try:
        msg = msgs[index]
    except IndexError:
        raise BagError(b.name, f"has {len(msgs)} messages, no index {index}", topic=topic) from None
    names_all = list(msg.joint_names)
    names, cols = _columns(names_all, robot, b.name, topic, "joint_names")
    n = len(names_all)
    if len(msg.points) < 2:
        raise BagError(
            b.name,
            f"has {len(msg.points)} points; a trajectory needs two",
            topic=topic,
            field="points",
        )
    t, Q, QD, QDD = [], [], [], []
    for k, p in enumerate(msg.points):
        f = f"points[{k}]"
        q = _take(p.positions, cols, n, b.name, topic, f + ".positions", optional=False)
        Q.append(q)
        QD.append(_take(p.velocities, cols, n, b.name, topic, f + ".velocities"))
        QDD.append(_take(p.accelerations, cols, n, b.name, topic, f + ".accelerations"))
        d = p.time_from_start
        t.append(int(d.sec) * 1_000_000_000 + int(d.nanosec))
    return np.array(t), Q, QD, QDD, names


def _from_states(b: _Bag, conn: Any, robot: Robot | None) -> tuple[Any, ...]:
    topic = conn.topic
    t, Q, QD = [], [], []
    names: list[str] | None = None
    cols: Any = None
    first: list[str] | None = None
    for k, (_, m) in enumerate(b.messages(conn)):
        nm = list(m.name)
        if first is None:
            first = nm
            names, cols = _columns(nm, robot, b.name, topic, "name")
        elif nm != first:
            raise BagError(
                b.name,
                f"message {k} names joints {nm}, the first {first}",
                topic=topic,
                field="name",
            )
        f = f"[{k}]"
        Q.append(_take(m.position, cols, len(nm), b.name, topic, f"{f}.position", False))
        QD.append(_take(m.velocity, cols, len(nm), b.name, topic, f"{f}.velocity"))
        t.append(_stamp(m.header))
    if names is None or len(t) < 2:
        raise BagError(b.name, f"has {len(t)} joint states; a trajectory needs two", topic=topic)
    return np.array(t), Q, QD, [None] * len(Q), names


def _build(
    t_ns: Any,
    Q: list[Any],
    QD: list[Any],
    QDD: list[Any],
    names: list[str],
    robot: Robot | None,
    check: bool,
    bag: str,
    topic: str,
) -> Trajectory:
    from armature.trajectory import Trajectory

    t = (np.asarray(t_ns, np.int64) - int(t_ns[0])) / 1e9
    h = np.diff(t)
    if np.any(h <= 0):
        k = int(np.argmax(h <= 0)) + 1
        raise BagError(
            bag,
            f"times do not increase at point {k}",
            topic=topic,
            field=f"points[{k}].time_from_start",
        )
    P = np.vstack(Q)
    has_v = all(v is not None for v in QD)
    has_a = has_v and all(a is not None for a in QDD)
    if has_a:
        V, A = np.vstack(QD), np.vstack(QDD)
        coefs = _quintic(P, V, A, h)
        profile = "rosbag-quintic"
    elif has_v:
        coefs = _cubic(P, np.vstack(QD), h)
        profile = "rosbag-cubic"
    else:
        from scipy.interpolate import CubicSpline

        cs = CubicSpline(t, P, axis=0)
        # scipy's pieces are descending powers c[m, k, j]: ours ascend, shape (K, 4, dof)
        coefs = np.ascontiguousarray(cs.c[::-1].transpose(1, 0, 2))
        profile = "rosbag-spline"
    limits = None
    if robot is not None:
        from armature.trajectory import resolve_limits

        limits, mimic = resolve_limits(robot)
    traj = Trajectory(t, coefs, tuple(names), limits=limits, profile=profile, robot=robot)
    if robot is not None and check:
        from armature.trajectory._limits import check_state

        assert limits is not None
        for k in range(P.shape[0]):
            v = QD[k] if has_v else None
            a = QDD[k] if has_a else None
            check_state(tuple(names), limits, P[k], f"{topic} point {k}", v, a)
    return traj


def _cubic(P: FloatArray, V: FloatArray, h: FloatArray) -> FloatArray:
    p0, p1, v0, v1 = P[:-1], P[1:], V[:-1], V[1:]
    H = h[:, None]
    c = np.zeros((h.size, 4, P.shape[1]))
    c[:, 0], c[:, 1] = p0, v0
    c[:, 2] = (3 * (p1 - p0) / H - 2 * v0 - v1) / H
    c[:, 3] = (2 * (p0 - p1) / H + v0 + v1) / H**2
    return c


def _quintic(P: FloatArray, V: FloatArray, A: FloatArray, h: FloatArray) -> FloatArray:
    p0, p1, v0, v1, a0, a1 = P[:-1], P[1:], V[:-1], V[1:], A[:-1], A[1:]
    H = h[:, None]
    c = np.zeros((h.size, 6, P.shape[1]))
    c[:, 0], c[:, 1], c[:, 2] = p0, v0, a0 / 2
    c[:, 3] = (20 * (p1 - p0) - (8 * v1 + 12 * v0) * H - (3 * a0 - a1) * H**2) / (2 * H**3)
    c[:, 4] = (30 * (p0 - p1) + (14 * v1 + 16 * v0) * H + (3 * a0 - 2 * a1) * H**2) / (2 * H**4)
    c[:, 5] = (12 * (p1 - p0) - 6 * (v1 + v0) * H - (a0 - a1) * H**2) / (2 * H**5)
    return c


def read_log(bag: str | os.PathLike[str], arm: Any) -> Log:
    """The :class:`~armature.control.Log` of one arm of a recorded run.

    Rebuilt from ``/<name>/joint_commands`` (``t``, ``q``, ``qd``, ``qdd``),
    ``/<name>/joint_states`` (``q_measured``) and the state changes on
    ``/<name>/events``: for a run shorter than its ``log_seconds`` it equals
    ``arm.log()`` (times to the nanosecond of the stamps, values exactly); a longer run's
    bag holds all of it.

    Args:
        bag: The recording (a rosbag2 folder).
        arm: The arm's name, or the :class:`~armature.Manipulator`.

    Raises:
        BagError: Not a bag, the arm's topics missing or of another type, the joint
            commands and states not one per cycle.
    """
    from armature.control import Log

    name = arm if isinstance(arm, str) else getattr(arm, "name", None)
    if not isinstance(name, str):
        raise InputError("arm", f"expected an arm name or a Manipulator, not {arm!r}")
    tc, tsn, te = f"/{name}/joint_commands", f"/{name}/joint_states", f"/{name}/events"
    with _Bag(bag) as b:
        cc = b.connection(tc, (_JT,))
        cs = b.connection(tsn, (_JS,))
        t, Q, QD, QDD = [], [], [], []
        names: list[str] | None = None
        for k, (_, m) in enumerate(b.messages(cc)):
            if names is None:
                names = list(m.joint_names)
            if len(m.points) != 1:
                raise BagError(
                    b.name,
                    f"message {k} has {len(m.points)} points, not 1",
                    topic=tc,
                    field="points",
                )
            p = m.points[0]
            t.append(_stamp(m.header))
            Q.append(np.asarray(p.positions, np.float64))
            QD.append(np.asarray(p.velocities, np.float64))
            QDD.append(np.asarray(p.accelerations, np.float64))
        QM, ts_ns = [], []
        for _, m in b.messages(cs):
            QM.append(np.asarray(m.position, np.float64))
            ts_ns.append(_stamp(m.header))
        if len(QM) != len(Q):
            raise BagError(b.name, f"{len(QM)} joint states for {len(Q)} commands", topic=tsn)
        changes: list[tuple[int, int]] = []
        if te in b.topics():
            for _, m in b.messages(b.connection(te, (_DA,))):
                for s in m.status:
                    if s.name.endswith("/state"):
                        v = {kv.key: kv.value for kv in s.values}
                        if v.get("state") in _STATES:
                            changes.append((_stamp(m.header), _STATES[v["state"]]))
    n = len(Q)
    dof = len(names) if names is not None else 0
    rows = np.zeros((n, 2 + 4 * dof))
    if n:
        rows[:, 0] = np.asarray(t, np.int64) / 1e9
        rows[:, 1 : 1 + dof] = np.vstack(Q)
        rows[:, 1 + dof : 1 + 2 * dof] = np.vstack(QD)
        rows[:, 1 + 2 * dof : 1 + 3 * dof] = np.vstack(QDD)
        rows[:, 1 + 3 * dof : 1 + 4 * dof] = np.vstack(QM)
        if changes:
            changes.sort()
            cs_t = np.array([c[0] for c in changes])
            cs_v = np.array([c[1] for c in changes])
            at = np.searchsorted(cs_t, np.asarray(ts_ns), side="right") - 1
            rows[:, 1 + 4 * dof] = np.where(at >= 0, cs_v[np.maximum(at, 0)], 0)
    try:  # a Log that knows its joint names (being added to the control layer)
        return Log.from_rows(rows, dof, tuple(names or ()))  # type: ignore[call-arg]
    except TypeError:
        return Log.from_rows(rows, dof)
