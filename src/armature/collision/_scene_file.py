"""Scene files (TOML): the obstacles of a cell, their poses and the allowed contacts.

```toml
srdf = "panda.srdf"                 # optional: its disable_collisions pairs are skipped
package_roots = ["../packages"]     # optional: folders for package:// paths (meshes)
self_collision = true               # optional (default true): check link against link

[[object]]
name = "table"
type = "box"                        # box | sphere | cylinder | capsule | mesh | points
size = [1.0, 0.8, 0.04]             # box: edge lengths [m]
xyz = [0.5, 0.0, -0.02]             # pose in the robot's base frame [m] ...
rpy = [0.0, 0.0, 0.0]               # ... and roll, pitch, yaw [rad] (URDF convention)

[[object]]
name = "post"
type = "cylinder"                   # cylinder, capsule: radius, length (along local z)
radius = 0.04
length = 0.6
matrix = [[1, 0, 0, 0.4], [0, 1, 0, 0.4], [0, 0, 1, 0.3], [0, 0, 0, 1]]  # or a 4x4 pose

[[object]]
name = "fixture"
type = "mesh"                       # STL, OBJ, DAE, PLY
path = "fixture.stl"                # relative to this file, absolute, or package://pkg/...
scale = 0.001                       # optional: one number or three

[[object]]
name = "cloud"
type = "points"                     # each point a sphere of radius (default 0.005 m)
points = [[0.5, 0.2, 0.3], [0.5, 0.21, 0.3]]   # or path = "cloud.npy" / a text file x y z
radius = 0.01                       # the pose (xyz/rpy/matrix) maps the points into the world

[[object]]
name = "gripper_camera"
type = "box"
size = [0.04, 0.09, 0.03]
link = "panda_hand"                 # held by a link: the pose is in that link's frame, and
xyz = [0.05, 0.0, 0.02]             # the object moves with it (Scene.attach)
touch_links = ["panda_link7"]       # optional: links it may touch besides its own

[[allow]]                           # a pair never checked: two links, or a link and an object
a = "panda_hand"
b = "table"
```

Every path in the file is relative to the file's folder. Every key is checked: an unknown
key (a misspelling), a missing one, a wrong type or value is a :class:`ConfigError` that
names the file and the key (``object.table.size``, ``object[2]`` for an object without a
usable name, ``allow[0].b``).
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from armature._errors import ArmatureError, ConfigError

if TYPE_CHECKING:
    from armature.collision._scene import Scene
    from armature.model import Robot

__all__ = ["OBJECT_TYPES", "load_scene"]

_MAX_BYTES = 50_000_000  # a point cloud may be written inline
_TOP_KEYS = ("srdf", "package_roots", "self_collision", "object", "allow")
_POSE_KEYS = ("xyz", "rpy", "matrix")
#: The object types and the keys each takes besides ``name``, ``type`` and the pose.
OBJECT_TYPES: dict[str, tuple[str, ...]] = {
    "box": ("size",),
    "sphere": ("radius",),
    "cylinder": ("radius", "length"),
    "capsule": ("radius", "length"),
    "mesh": ("path", "scale"),
    "points": ("points", "path", "radius"),
}
_REQUIRED: dict[str, tuple[str, ...]] = {
    "box": ("size",),
    "sphere": ("radius",),
    "cylinder": ("radius", "length"),
    "capsule": ("radius", "length"),
    "mesh": ("path",),
    "points": (),
}
_ALLOW_KEYS = ("a", "b")
_HELD_KEYS = ("link", "touch_links")  # an object held by a link (Scene.attach)


class _File:
    """The file being read, for its errors and its relative paths."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.name = str(path)
        self.folder = path.parent

    def err(self, reason: str, key: str | None = None) -> ConfigError:
        return ConfigError(reason, file=self.name, key=key)

    def unknown(self, tbl: Mapping[str, Any], valid: Sequence[str], key: str | None) -> None:
        bad = sorted(set(tbl) - set(valid))
        if bad:
            what = "key" if len(bad) == 1 else "keys"
            names = ", ".join(repr(b) for b in bad)
            raise self.err(f"unknown {what} {names}; valid: {', '.join(valid)}", key)

    def number(self, v: Any, key: str, *, positive: bool = False) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.err(f"expected a number, got {v!r}", key)
        x = float(v)
        if not math.isfinite(x):
            raise self.err(f"expected a finite number, got {v!r}", key)
        if positive and x <= 0:
            raise self.err(f"expected a number > 0, got {v!r}", key)
        return x

    def numbers(self, v: Any, n: int, key: str, *, positive: bool = False) -> NDArray[np.float64]:
        if not isinstance(v, list) or len(v) != n:
            raise self.err(f"expected {n} numbers, got {v!r}", key)
        return np.array([self.number(x, key, positive=positive) for x in v])

    def string(self, v: Any, key: str) -> str:
        if not isinstance(v, str) or not v:
            raise self.err(f"expected a non-empty string, got {v!r}", key)
        return v

    def local(self, v: Any, key: str) -> Path:
        """A path written in the file: relative to its folder (``~`` expanded)."""
        p = Path(os.path.expanduser(self.string(v, key)))
        return p if p.is_absolute() else self.folder / p


def _read(f: _File) -> dict[str, Any]:
    try:
        if f.path.stat().st_size > _MAX_BYTES:
            raise f.err(f"file larger than {_MAX_BYTES} bytes")
        return tomllib.loads(f.path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise f.err(f"cannot read: {exc.strerror or exc}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise f.err(f"not valid TOML: {exc}") from None


def _pose(f: _File, obj: Mapping[str, Any], key: str) -> NDArray[np.float64]:
    from armature._checks import as_pose
    from armature.spatial import rpy_to_rotation

    has_xyzrpy = "xyz" in obj or "rpy" in obj
    if "matrix" in obj:
        if has_xyzrpy:
            raise f.err("give the pose as xyz/rpy or as matrix, not both", f"{key}.matrix")
        m = obj["matrix"]
        if not isinstance(m, list) or len(m) != 4:
            raise f.err("expected a 4x4 matrix: four rows of four numbers", f"{key}.matrix")
        rows = [f.numbers(r, 4, f"{key}.matrix") for r in m]
        try:
            return as_pose(np.array(rows), f"{key}.matrix")
        except ArmatureError as exc:
            raise f.err(f"not a pose: {getattr(exc, 'reason', exc)}", f"{key}.matrix") from None
    T = np.eye(4)
    if "rpy" in obj:
        T[:3, :3] = rpy_to_rotation(f.numbers(obj["rpy"], 3, f"{key}.rpy"))
    if "xyz" in obj:
        T[:3, 3] = f.numbers(obj["xyz"], 3, f"{key}.xyz")
    return T


def _package_path(f: _File, text: str, key: str, roots: Sequence[Path]) -> Path:
    from armature.model._resolve import find_package

    pkg, _, rest = text[len("package://") :].partition("/")
    if not pkg or not rest:
        raise f.err(f"malformed package path {text!r} (want package://pkg/path)", key)
    folder = find_package(pkg, package_roots=roots)
    if folder is None:
        shown = ", ".join(str(r) for r in roots) or "none given"
        raise f.err(f"package {pkg!r} not found in the package roots ({shown})", key)
    return folder / rest


def _file(f: _File, v: Any, key: str, roots: Sequence[Path]) -> Path:
    text = f.string(v, key)
    p = _package_path(f, text, key, roots) if text.startswith("package://") else f.local(v, key)
    if not p.is_file():
        raise f.err(f"no such file: {str(p)!r}", key)
    return p


def _points(f: _File, obj: Mapping[str, Any], key: str, roots: Sequence[Path]) -> Any:
    if ("points" in obj) == ("path" in obj):
        raise f.err("a points object needs exactly one of 'points' and 'path'", key)
    if "points" in obj:
        v = obj["points"]
        if not isinstance(v, list) or not v:
            raise f.err("expected a list of [x, y, z] points", f"{key}.points")
        return np.array([f.numbers(p, 3, f"{key}.points") for p in v]).reshape(-1, 3)
    p = _file(f, obj["path"], f"{key}.path", roots)
    try:
        if p.suffix.lower() == ".npy":
            xyz = np.load(p, allow_pickle=False)
        else:  # text: x y z per line (spaces or commas), '#' comments
            with open(p, encoding="utf-8") as fh:
                rows = [ln.replace(",", " ").split() for ln in fh]
            rows = [r for r in rows if r and not r[0].startswith("#")]
            xyz = np.array(rows, dtype=np.float64)
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise f.err(f"cannot read points from {str(p)!r}: {exc}", f"{key}.path") from None
    xyz = np.asarray(xyz, dtype=np.float64)
    if xyz.ndim != 2 or xyz.shape[1] != 3 or len(xyz) == 0 or not np.all(np.isfinite(xyz)):
        raise f.err(
            f"{str(p)!r} holds no finite points of shape (N, 3) (got {xyz.shape})", f"{key}.path"
        )
    return xyz


def _add_object(
    f: _File, scene: Scene, i: int, obj: Any, seen: set[str], roots: Sequence[Path]
) -> None:
    key = f"object[{i}]"
    if not isinstance(obj, dict):
        raise f.err("expected a table ([[object]])", key)
    name = obj.get("name")
    if isinstance(name, str) and name:
        key = f"object.{name}"
    if "name" not in obj:
        raise f.err("missing key 'name'", key)
    name = f.string(obj["name"], f"{key}.name")
    if name in seen:
        raise f.err(f"a second object named {name!r}", f"{key}.name")
    if name in scene.robot.links:
        raise f.err(f"{name!r} is a link of {scene.robot.name}; give the object another name",
                    f"{key}.name")  # fmt: skip
    kind = obj.get("type")
    if kind is None:
        raise f.err(f"missing key 'type' (one of {', '.join(OBJECT_TYPES)})", key)
    if kind not in OBJECT_TYPES:
        raise f.err(f"unknown type {kind!r}; valid: {', '.join(OBJECT_TYPES)}", f"{key}.type")
    own = OBJECT_TYPES[kind]
    f.unknown(obj, ("name", "type", *own, *_POSE_KEYS, *_HELD_KEYS), key)
    for k in _REQUIRED[kind]:
        if k not in obj:
            need = ", ".join(_REQUIRED[kind])
            raise f.err(f"missing key {k!r} (a {kind} needs {need})", key)
    link, touch = _holder(f, scene, obj, key)
    T = _pose(f, obj, key)
    # held: placed by its link's pose at a reference configuration, then handed to it
    q_ref = np.clip(np.zeros(scene.robot.dof), scene.robot.lower, scene.robot.upper)
    if link is not None:
        T = scene.robot.fk_all(q_ref)[link] @ T
    try:
        if kind == "box":
            scene.add_box(name, f.numbers(obj["size"], 3, f"{key}.size", positive=True), T)
        elif kind == "sphere":
            scene.add_sphere(name, f.number(obj["radius"], f"{key}.radius", positive=True), T)
        elif kind in ("cylinder", "capsule"):
            r = f.number(obj["radius"], f"{key}.radius", positive=True)
            L = f.number(obj["length"], f"{key}.length", positive=kind == "cylinder")
            if L < 0:
                raise f.err(f"expected a length >= 0, got {obj['length']!r}", f"{key}.length")
            add = scene.add_cylinder if kind == "cylinder" else scene.add_capsule
            add(name, r, L, T)
        elif kind == "mesh":
            path = _file(f, obj["path"], f"{key}.path", roots)
            s = obj.get("scale", 1.0)
            scale: Any
            if isinstance(s, list):
                scale = f.numbers(s, 3, f"{key}.scale")
            else:
                scale = f.number(s, f"{key}.scale")
            if np.any(np.asarray(scale) == 0):
                raise f.err(f"expected non-zero scales, got {s!r}", f"{key}.scale")
            scene.add_mesh(name, path, T, scale=scale)
        else:
            xyz = _points(f, obj, key, roots)
            r = f.number(obj.get("radius", 0.005), f"{key}.radius", positive=True)
            scene.add_points(name, xyz @ T[:3, :3].T + T[:3, 3], radius=r)
        if link is not None:
            scene.attach(name, link, q_ref, touch_links=touch)
    except ConfigError:
        raise
    except ArmatureError as exc:  # the scene's own checks (a mesh it cannot read ...)
        raise f.err(str(exc), key) from None
    seen.add(name)


def _holder(
    f: _File, scene: Scene, obj: Mapping[str, Any], key: str
) -> tuple[str | None, list[str]]:
    """The link holding an object (``link``) and its ``touch_links``, checked."""
    links = scene.robot.links
    link = None
    if "link" in obj:
        link = f.string(obj["link"], f"{key}.link")
        if link not in links:
            shown = ", ".join(repr(x) for x in links)
            raise f.err(f"no link {link!r}; valid: {shown}", f"{key}.link")
    touch = obj.get("touch_links", [])
    if "touch_links" in obj and link is None:
        raise f.err("touch_links without link (only a held object has them)", f"{key}.touch_links")
    if not isinstance(touch, list):
        raise f.err(f"expected a list of link names, got {touch!r}", f"{key}.touch_links")
    for i, t in enumerate(touch):
        if f.string(t, f"{key}.touch_links[{i}]") not in links:
            raise f.err(f"no link {t!r}", f"{key}.touch_links[{i}]")
    return link, list(touch)


def _allow(f: _File, scene: Scene, i: int, entry: Any) -> None:
    key = f"allow[{i}]"
    if not isinstance(entry, dict):
        raise f.err("expected a table ([[allow]] with a and b)", key)
    f.unknown(entry, _ALLOW_KEYS, key)
    for k in _ALLOW_KEYS:
        if k not in entry:
            raise f.err(f"missing key {k!r} (an allowed pair needs a and b)", key)
    a = f.string(entry["a"], f"{key}.a")
    b = f.string(entry["b"], f"{key}.b")
    names = [*scene.robot.links, *scene.objects, *scene.held]
    for n, k in ((a, "a"), (b, "b")):
        if n not in names:
            shown = ", ".join(repr(x) for x in names)
            raise f.err(f"no link or object {n!r}; valid: {shown}", f"{key}.{k}")
    try:
        scene.allow(a, b)
    except ArmatureError as exc:
        raise f.err(getattr(exc, "reason", str(exc)), f"{key}.b") from None


def load_scene(
    path: str | os.PathLike[str],
    robot: Robot,
    package_roots: Sequence[str | os.PathLike[str]] = (),
) -> Scene:
    """Build a :class:`~armature.collision.Scene` for ``robot`` from a TOML scene file.

    The format is in this module's docstring and in ``docs/collision.md``.

    Args:
        path: The ``.toml`` file; paths inside it are relative to its folder.
        robot: The robot whose links the scene checks (poses are in its base frame).
        package_roots: Folders for ``package://`` URIs, the robot's meshes and the file's
            alike (besides the file's own ``package_roots``).

    Returns:
        The scene, its objects added in the file's order, its pairs allowed.

    Raises:
        ConfigError: The file cannot be read, is not TOML, or has an unknown, missing or
            malformed key or value (names the file and the key).
        URDFError: The SRDF it names is malformed.
    """
    from armature.collision._scene import Scene

    f = _File(Path(path))
    data = _read(f)
    f.unknown(data, _TOP_KEYS, None)
    roots = [Path(p) for p in package_roots]
    if "package_roots" in data:
        v = data["package_roots"]
        if not isinstance(v, list):
            raise f.err("expected a list of folders", "package_roots")
        roots += [f.local(r, "package_roots") for r in v]
    srdf = None
    if "srdf" in data:
        srdf = _file(f, data["srdf"], "srdf", roots)
    self_collision = data.get("self_collision", True)
    if not isinstance(self_collision, bool):
        raise f.err(f"expected true or false, got {self_collision!r}", "self_collision")
    objects = data.get("object", [])
    if not isinstance(objects, list):
        raise f.err("expected [[object]] tables (an array of tables), not one [object]", "object")
    allowed = data.get("allow", [])
    if not isinstance(allowed, list):
        raise f.err("expected [[allow]] tables (an array of tables), not one [allow]", "allow")
    try:
        scene = Scene(robot, srdf=srdf, package_roots=roots, self_collision=self_collision)
    except ConfigError:
        raise
    except ArmatureError as exc:
        if type(exc).__name__ == "URDFError":
            raise  # names the SRDF file and line itself
        raise f.err(str(exc)) from None
    seen: set[str] = set()
    for i, obj in enumerate(objects):
        _add_object(f, scene, i, obj, seen, roots)
    for i, entry in enumerate(allowed):
        _allow(f, scene, i, entry)
    return scene
