"""ROS 2 messages from armature's data: stamps, joint states, TF trees, trajectories, markers.

Messages are built with the ``rosbags`` type store of ROS 2 Jazzy (the definitions every
bag carries in its MCAP schemas) and serialised to CDR. The frames of one arm follow the
URDF written to ``/<name>/robot_description`` link for link (each link ``L`` is the frame
``<name>/L``), so that ``robot_state_publisher``, rviz and Foxglove draw the same tree the
bag's ``/tf`` holds.
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from armature._extras import require

if TYPE_CHECKING:
    from armature.model import Robot

__all__ = [
    "ArmFrames",
    "FastMsgs",
    "Msgs",
    "matrix_to_quat",
    "quat_to_matrix",
    "scene_markers",
    "stamp_ns",
    "typestore",
]

FloatArray = NDArray[np.float64]
_STORE: Any = None


def typestore() -> Any:
    """The ROS 2 Jazzy type store of ``rosbags`` (the ``ros`` extra)."""
    global _STORE
    if _STORE is None:
        require("rosbags", "ros", "ROS 2 bags")
        from rosbags.typesys import Stores, get_typestore

        _STORE = get_typestore(Stores.ROS2_JAZZY)
    return _STORE


def stamp_ns(t: float) -> int:
    """Controller time [s] as integer nanoseconds."""
    return int(round(float(t) * 1e9))


def matrix_to_quat(R: FloatArray) -> FloatArray:
    """Unit quaternions ``(x, y, z, w)`` of rotation matrices, shape (..., 3, 3) -> (..., 4)."""
    R = np.asarray(R, np.float64)
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    tr = m00 + m11 + m22
    q = np.empty((*R.shape[:-2], 4))
    # Shepperd: the largest of w, x, y, z first, the others from off-diagonal sums
    c = np.stack([tr, m00, m11, m22], axis=-1).argmax(axis=-1)
    s0 = np.sqrt(np.maximum(1.0 + tr, 1e-300)) * 2
    s1 = np.sqrt(np.maximum(1.0 + m00 - m11 - m22, 1e-300)) * 2
    s2 = np.sqrt(np.maximum(1.0 - m00 + m11 - m22, 1e-300)) * 2
    s3 = np.sqrt(np.maximum(1.0 - m00 - m11 + m22, 1e-300)) * 2
    r = R
    cand = [
        np.stack(
            [
                (r[..., 2, 1] - r[..., 1, 2]) / s0,
                (r[..., 0, 2] - r[..., 2, 0]) / s0,
                (r[..., 1, 0] - r[..., 0, 1]) / s0,
                s0 / 4,
            ],
            -1,
        ),
        np.stack(
            [
                s1 / 4,
                (r[..., 0, 1] + r[..., 1, 0]) / s1,
                (r[..., 0, 2] + r[..., 2, 0]) / s1,
                (r[..., 2, 1] - r[..., 1, 2]) / s1,
            ],
            -1,
        ),
        np.stack(
            [
                (r[..., 0, 1] + r[..., 1, 0]) / s2,
                s2 / 4,
                (r[..., 1, 2] + r[..., 2, 1]) / s2,
                (r[..., 0, 2] - r[..., 2, 0]) / s2,
            ],
            -1,
        ),
        np.stack(
            [
                (r[..., 0, 2] + r[..., 2, 0]) / s3,
                (r[..., 1, 2] + r[..., 2, 1]) / s3,
                s3 / 4,
                (r[..., 1, 0] - r[..., 0, 1]) / s3,
            ],
            -1,
        ),
    ]
    for k in range(4):
        sel = c == k
        q[sel] = cand[k][sel]
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return q


def quat_to_matrix(x: float, y: float, z: float, w: float) -> FloatArray:
    """The rotation matrix of a quaternion ``(x, y, z, w)`` (normalised first)."""
    n = np.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _axis_motion(axis: FloatArray, q: FloatArray, prismatic: bool) -> FloatArray:
    """The joint's motion ``(N, 4, 4)`` for joint values ``q`` (N,) about/along ``axis``."""
    n = q.shape[0]
    T = np.zeros((n, 4, 4))
    T[:, 3, 3] = 1.0
    if prismatic:
        T[:, 0, 0] = T[:, 1, 1] = T[:, 2, 2] = 1.0
        T[:, :3, 3] = q[:, None] * axis
        return T
    a = axis / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    s, c = np.sin(q), np.cos(q)
    T[:, :3, :3] = np.eye(3) + s[:, None, None] * K + (1 - c)[:, None, None] * (K @ K)
    return T


class ArmFrames:
    """One arm's TF tree: ``world -> <name>/<root>`` (the attach base), then the URDF's joints.

    Links joined by fixed joints, and the ``<name>/tcp`` frame (the arm's tool ``E`` on
    its last link: ``world -> ... -> <name>/tcp`` is ``arm.pose``), are static; the others
    move with the measured joints.
    """

    def __init__(self, robot: Robot, name: str, base: FloatArray, tool: FloatArray) -> None:
        desc = robot.export_description()
        self.name = name
        self.robot = robot
        self.prefix = f"{name}/"
        names = list(robot.joint_names)
        index = {j: i for i, j in enumerate(names)}
        children = {j.child for j in desc.joints}
        roots = [lk.name for lk in desc.links if lk.name not in children]
        self.root = roots[0]
        self.urdf = _prefixed_urdf(robot.to_urdf(), self.prefix)
        self.static: list[tuple[str, str, FloatArray]] = [("world", self.frame(self.root), base)]
        self.moving: list[tuple[str, str, FloatArray, FloatArray, bool, int, float, float]] = []
        by_name = {j.name: j for j in desc.joints}
        parent_of: dict[str, str] = {}
        for j in desc.joints:
            parent_of[j.child] = j.parent
            origin = np.asarray(j.origin, np.float64)
            if j.type == "fixed":
                self.static.append((self.frame(j.parent), self.frame(j.child), origin))
                continue
            src, mul, off = j.name, 1.0, 0.0
            if j.mimic is not None:
                src = j.mimic.joint
                mul, off = float(j.mimic.multiplier), float(j.mimic.offset)
                while src not in index and src in by_name and by_name[src].mimic is not None:
                    m = by_name[src].mimic
                    assert m is not None
                    src, mul, off = m.joint, mul * m.multiplier, off + mul * m.offset
            col = index.get(src, -1)
            axis = np.asarray(j.axis, np.float64)
            self.moving.append(
                (
                    self.frame(j.parent),
                    self.frame(j.child),
                    origin,
                    axis,
                    j.type == "prismatic",
                    col,
                    mul,
                    off,
                )
            )
        # the arm's tool E on the last link of the chain (the URDF's tool link when there is)
        last = robot.tip_link
        for j in desc.joints:
            if j.type == "fixed" and j.parent == last and j.child.startswith("tool"):
                last = j.child
        # the model's own tool sits between tip_link and the URDF tool link when there is none
        self._model_tool = last == robot.tip_link
        if last is None:  # pragma: no cover - a controller arm is a chain
            last = self.root
        self.tip = last
        self.tcp_index = len(self.static)
        self.static.append((self.frame(last), f"{name}/tcp", self.tcp(tool)))

    def tcp(self, tool: FloatArray) -> FloatArray:
        """The static ``<tip> -> <name>/tcp`` transform for the arm's tool ``E``, (4, 4)."""
        E = np.asarray(tool, np.float64)
        return np.asarray(self.robot.tool @ E if self._model_tool else E, np.float64)

    def frame(self, link: str) -> str:
        """The TF frame of one of the arm's links."""
        return self.prefix + link

    def moving_transforms(self, Q: FloatArray) -> list[tuple[str, str, FloatArray]]:
        """Each moving joint's ``parent -> child`` transforms for joint rows Q (N, dof)."""
        out = []
        n = Q.shape[0]
        for parent, child, origin, axis, prismatic, col, mul, off in self.moving:
            qj = np.zeros(n) if col < 0 else Q[:, col] * mul + off
            out.append((parent, child, origin @ _axis_motion(axis, qj, prismatic)))
        return out


def _prefixed_urdf(text: str, prefix: str) -> str:
    """The URDF with every link name (and each joint's parent and child) prefixed."""

    def link(m: re.Match[str]) -> str:
        return f"{m.group(1)}{m.group(2)}{prefix}{m.group(3)}{m.group(2)}"

    text = re.sub(r'(<link\s+name=)(["\'])([^"\']*)\2', link, text)
    return re.sub(r'(<(?:parent|child)\s+link=)(["\'])([^"\']*)\2', link, text)


class Msgs:
    """Message builders over the type store (one instance per writer)."""

    def __init__(self) -> None:
        ts = typestore()
        self.ts = ts
        T = ts.types
        self.Time = T["builtin_interfaces/msg/Time"]
        self.Duration = T["builtin_interfaces/msg/Duration"]
        self.Header = T["std_msgs/msg/Header"]
        self.String = T["std_msgs/msg/String"]
        self.JointState = T["sensor_msgs/msg/JointState"]
        self.JTP = T["trajectory_msgs/msg/JointTrajectoryPoint"]
        self.JT = T["trajectory_msgs/msg/JointTrajectory"]
        self.TF = T["tf2_msgs/msg/TFMessage"]
        self.TS = T["geometry_msgs/msg/TransformStamped"]
        self.Transform = T["geometry_msgs/msg/Transform"]
        self.Vector3 = T["geometry_msgs/msg/Vector3"]
        self.Quaternion = T["geometry_msgs/msg/Quaternion"]
        self.DA = T["diagnostic_msgs/msg/DiagnosticArray"]
        self.DS = T["diagnostic_msgs/msg/DiagnosticStatus"]
        self.KV = T["diagnostic_msgs/msg/KeyValue"]
        self.Marker = T["visualization_msgs/msg/Marker"]
        self.MarkerArray = T["visualization_msgs/msg/MarkerArray"]
        self.Pose = T["geometry_msgs/msg/Pose"]
        self.Point = T["geometry_msgs/msg/Point"]
        self.ColorRGBA = T["std_msgs/msg/ColorRGBA"]
        self.UVCoordinate = T.get("visualization_msgs/msg/UVCoordinate")
        self.CompressedImage = T.get("sensor_msgs/msg/CompressedImage")
        self._empty = np.zeros(0, np.float64)

    def ser(self, msg: Any, typename: str) -> bytes:
        return bytes(self.ts.serialize_cdr(msg, typename))

    def time(self, ns: int) -> Any:
        return self.Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))

    def header(self, ns: int, frame: str = "") -> Any:
        return self.Header(stamp=self.time(ns), frame_id=frame)

    def joint_state(
        self,
        ns: int,
        names: list[str],
        q: FloatArray,
        qd: FloatArray | None = None,
        effort: FloatArray | None = None,
    ) -> bytes:
        e = self._empty
        msg = self.JointState(
            header=self.header(ns),
            name=names,
            position=np.ascontiguousarray(q, np.float64),
            velocity=e if qd is None else np.ascontiguousarray(qd, np.float64),
            effort=e if effort is None else np.ascontiguousarray(effort, np.float64),
        )
        return self.ser(msg, "sensor_msgs/msg/JointState")

    def point(self, q: Any, qd: Any, qdd: Any, tfs_ns: int) -> Any:
        return self.JTP(
            positions=np.ascontiguousarray(q, np.float64),
            velocities=np.ascontiguousarray(qd, np.float64),
            accelerations=np.ascontiguousarray(qdd, np.float64),
            effort=self._empty,
            time_from_start=self.Duration(
                sec=int(tfs_ns // 1_000_000_000), nanosec=int(tfs_ns % 1_000_000_000)
            ),
        )

    def command(self, ns: int, q: Any, qd: Any, qdd: Any) -> bytes:
        return self.ser(self.point(q, qd, qdd, 0), "trajectory_msgs/msg/JointTrajectoryPoint")

    def trajectory(
        self, ns: int, names: list[str], t: FloatArray, q: Any, qd: Any, qdd: Any
    ) -> bytes:
        tns = np.round(np.asarray(t) * 1e9).astype(np.int64)
        points = [self.point(q[k], qd[k], qdd[k], int(tns[k])) for k in range(len(tns))]
        msg = self.JT(header=self.header(ns), joint_names=names, points=points)
        return self.ser(msg, "trajectory_msgs/msg/JointTrajectory")

    def transform(self, ns: int, parent: str, child: str, T: FloatArray, quat: Any) -> Any:
        p = T[:3, 3]
        return self.TS(
            header=self.header(ns, parent),
            child_frame_id=child,
            transform=self.Transform(
                translation=self.Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                rotation=self.Quaternion(
                    x=float(quat[0]), y=float(quat[1]), z=float(quat[2]), w=float(quat[3])
                ),
            ),
        )

    def tf(self, items: list[Any]) -> bytes:
        return self.ser(self.TF(transforms=items), "tf2_msgs/msg/TFMessage")

    def string(self, text: str) -> bytes:
        return self.ser(self.String(data=text), "std_msgs/msg/String")

    def event(
        self, ns: int, arm: str, level: int, kind: str, message: str, values: dict[str, str]
    ) -> bytes:
        st = self.DS(
            level=level,
            name=f"{arm}/{kind}",
            message=message,
            hardware_id=arm,
            values=[self.KV(key=k, value=v) for k, v in values.items()],
        )
        msg = self.DA(header=self.header(ns), status=[st])
        return self.ser(msg, "diagnostic_msgs/msg/DiagnosticArray")

    def markers(self, ns: int, items: list[dict[str, Any]]) -> bytes:
        out = []
        for k, it in enumerate(items):
            T = it["pose"]
            quat = matrix_to_quat(T[:3, :3])
            pts = [
                self.Point(x=float(x), y=float(y), z=float(z)) for x, y, z in it.get("points", ())
            ]
            kw: dict[str, Any] = {}
            if self.UVCoordinate is not None:
                kw = {
                    "texture_resource": "",
                    "texture": self.CompressedImage(
                        header=self.header(0), format="", data=np.zeros(0, np.uint8)
                    ),
                    "uv_coordinates": [],
                    "mesh_file": self.ts.types["visualization_msgs/msg/MeshFile"](
                        filename="", data=np.zeros(0, np.uint8)
                    ),
                }
            out.append(
                self.Marker(
                    header=self.header(ns, it["frame"]),
                    ns=it["ns"],
                    id=k,
                    type=it["type"],
                    action=0,
                    pose=self.Pose(
                        position=self.Point(x=float(T[0, 3]), y=float(T[1, 3]), z=float(T[2, 3])),
                        orientation=self.Quaternion(
                            x=float(quat[0]), y=float(quat[1]), z=float(quat[2]), w=float(quat[3])
                        ),
                    ),
                    scale=self.Vector3(x=it["scale"][0], y=it["scale"][1], z=it["scale"][2]),
                    color=self.ColorRGBA(r=0.9, g=0.45, b=0.1, a=0.6),
                    lifetime=self.Duration(sec=0, nanosec=0),
                    frame_locked=True,
                    points=pts,
                    colors=[],
                    text=it["ns"],
                    mesh_resource="",
                    mesh_use_embedded_materials=False,
                    **kw,
                )
            )
        return self.ser(self.MarkerArray(markers=out), "visualization_msgs/msg/MarkerArray")


def scene_markers(
    scene: Any, frame: str, to_frame: FloatArray, link_frame: Any = None
) -> list[dict[str, Any]]:
    """Marker descriptions of a scene's objects, in ``frame``.

    ``to_frame`` maps the scene's world (the robot's base frame) into ``frame``. An object
    the robot holds is in its link's frame, ``link_frame(link)`` (its name; frame-locked
    markers move with it), when given.
    """
    from armature.collision._kernels._gjk import BOX, CYLINDER, HULL, POINT, SEGMENT

    out: list[dict[str, Any]] = []
    # one state of the scene: the user's program may edit it meanwhile (the recorder's
    # thread calls this), and an object listed then removed would be an error here
    with scene._lock:
        places = [(name, frame, to_frame) for name in scene.objects]
        if link_frame is not None:
            places += [(name, link_frame(link), np.eye(4)) for name, link in scene.held.items()]
        shapes = {name: scene.shapes(name) for name, _, _ in places}
    for name, frame_id, M in places:
        for sh in shapes[name]:
            T = M @ np.asarray(sh.T, np.float64)
            r = float(sh.radius)
            p0, p1, p2 = (float(x) for x in sh.params)
            if sh.kind == POINT:
                out.append(
                    {
                        "ns": name,
                        "frame": frame_id,
                        "pose": T,
                        "type": 2,
                        "scale": (2 * r, 2 * r, 2 * r),
                    }
                )
            elif sh.kind == BOX:
                s = (2 * (p0 + r), 2 * (p1 + r), 2 * (p2 + r))
                out.append({"ns": name, "frame": frame_id, "pose": T, "type": 1, "scale": s})
            elif sh.kind == CYLINDER:
                s = (2 * (p0 + r), 2 * (p0 + r), 2 * (p1 + r))
                out.append({"ns": name, "frame": frame_id, "pose": T, "type": 3, "scale": s})
            elif sh.kind == SEGMENT:  # a capsule along z: a cylinder and two end spheres
                out.append(
                    {
                        "ns": name,
                        "frame": frame_id,
                        "pose": T,
                        "type": 3,
                        "scale": (2 * r, 2 * r, 2 * p0),
                    }
                )
                for sgn in (-1.0, 1.0):
                    E = np.eye(4)
                    E[2, 3] = sgn * p0
                    out.append(
                        {
                            "ns": name,
                            "frame": frame_id,
                            "pose": T @ E,
                            "type": 2,
                            "scale": (2 * r, 2 * r, 2 * r),
                        }
                    )
            elif sh.kind == HULL:
                tris = _triangles(sh)
                out.append(
                    {
                        "ns": name,
                        "frame": frame_id,
                        "pose": T,
                        "type": 11,
                        "scale": (1.0, 1.0, 1.0),
                        "points": tris,
                    }
                )
    return out


def _triangles(sh: Any) -> FloatArray:
    if sh.mesh is not None:
        V, F = sh.mesh
        return np.asarray(V, np.float64)[np.asarray(F).reshape(-1)]
    from scipy.spatial import ConvexHull

    H = np.asarray(sh.hull, np.float64)
    try:
        hull = ConvexHull(H)
    except Exception:  # noqa: BLE001 - a flat hull: no triangles to draw
        return np.zeros((0, 3))
    return H[hull.simplices.reshape(-1)]


class _Template:
    """A CDR message of fixed layout: a byte template and its variable fields' offsets.

    Filled per message without the type store.

    CDR aligns each primitive to its size, counted from the end of the 4-byte
    encapsulation header; a message whose strings and sequence lengths are fixed has
    every field at a fixed offset.
    """

    def __init__(self) -> None:
        self.buf = bytearray(b"\x00\x01\x00\x00")
        self.slots: dict[str, int] = {}

    def _align(self, n: int) -> None:
        pad = (-(len(self.buf) - 4)) % n
        self.buf += b"\x00" * pad

    def u32(self, v: int = 0, slot: str | None = None) -> _Template:
        self._align(4)
        if slot is not None:
            self.slots[slot] = len(self.buf)
        self.buf += int(v).to_bytes(4, "little", signed=v < 0)
        return self

    def string(self, s: str) -> _Template:
        raw = s.encode("utf-8") + b"\x00"
        self.u32(len(raw))
        self.buf += raw
        return self

    def strings(self, items: list[str]) -> _Template:
        self.u32(len(items))
        for s in items:
            self.string(s)
        return self

    def f64(self, n: int, slot: str) -> _Template:
        """``n`` doubles in a row (a fixed array, no length)."""
        if n:
            self._align(8)
        self.slots[slot] = len(self.buf)
        self.buf += b"\x00" * (8 * n)
        return self

    def f64seq(self, n: int, slot: str) -> _Template:
        self.u32(n)
        return self.f64(n, slot)

    def stamp(self, slot: str) -> _Template:
        self._align(4)
        self.slots[slot] = len(self.buf)
        self.buf += b"\x00" * 8
        return self


_STAMP = __import__("struct").Struct("<iI")


class FastMsgs:
    """The per-cycle messages of one arm, serialised from fixed templates.

    Byte-equal to the type store's CDR (``tests/ros`` checks it).
    """

    def __init__(self, names: list[str], frames: list[tuple[str, str]]) -> None:
        d = len(names)
        self.d = d
        js = _Template().stamp("stamp").string("").strings(names).f64seq(d, "q").f64seq(d, "qd")
        self.js = bytes(js.buf)
        self.js_slots = dict(js.slots)
        tmp = _Template()
        tmp.buf = bytearray(self.js)
        tmp.f64seq(d, "tau")
        self.js_tau = bytes(tmp.buf)
        self.js_tau_slots = {**self.js_slots, **tmp.slots}
        tmp2 = _Template()
        tmp2.buf = bytearray(self.js)
        tmp2.u32(0)
        self.js_noeffort = bytes(tmp2.buf)
        jt = _Template().stamp("stamp").string("").strings(names).u32(1)
        jt.f64seq(d, "q").f64seq(d, "qd").f64seq(d, "qdd").u32(0).u32(0).u32(0)
        self.jt = bytes(jt.buf)
        self.jt_slots = dict(jt.slots)
        tf = _Template().u32(len(frames))
        self.tf_slots: list[tuple[int, int]] = []
        for k, (parent, child) in enumerate(frames):
            tf.stamp(f"s{k}").string(parent).string(child).f64(7, f"x{k}")
            self.tf_slots.append((tf.slots[f"s{k}"], tf.slots[f"x{k}"]))
        self.tf = bytes(tf.buf)

    def joint_state(self, ns: int, q: Any, qd: Any, tau: Any | None) -> bytes:
        s = self.js_tau_slots
        buf = bytearray(self.js_tau if tau is not None else self.js_noeffort)
        _STAMP.pack_into(buf, s["stamp"], ns // 1_000_000_000, ns % 1_000_000_000)
        d8 = 8 * self.d
        buf[s["q"] : s["q"] + d8] = np.ascontiguousarray(q, "<f8").tobytes()
        buf[s["qd"] : s["qd"] + d8] = np.ascontiguousarray(qd, "<f8").tobytes()
        if tau is not None:
            buf[s["tau"] : s["tau"] + d8] = np.ascontiguousarray(tau, "<f8").tobytes()
        return bytes(buf)

    def command(self, ns: int, q: Any, qd: Any, qdd: Any) -> bytes:
        s = self.jt_slots
        buf = bytearray(self.jt)
        _STAMP.pack_into(buf, s["stamp"], ns // 1_000_000_000, ns % 1_000_000_000)
        d8 = 8 * self.d
        buf[s["q"] : s["q"] + d8] = np.ascontiguousarray(q, "<f8").tobytes()
        buf[s["qd"] : s["qd"] + d8] = np.ascontiguousarray(qd, "<f8").tobytes()
        buf[s["qdd"] : s["qdd"] + d8] = np.ascontiguousarray(qdd, "<f8").tobytes()
        return bytes(buf)

    def transforms(self, ns: int, xyzq: FloatArray) -> bytes:
        """One TFMessage of every frame pair, ``xyzq`` (n_frames, 7): xyz then quaternion."""
        buf = bytearray(self.tf)
        sec, nsec = ns // 1_000_000_000, ns % 1_000_000_000
        for k, (so, xo) in enumerate(self.tf_slots):
            _STAMP.pack_into(buf, so, sec, nsec)
            buf[xo : xo + 56] = np.ascontiguousarray(xyzq[k], "<f8").tobytes()
        return bytes(buf)
