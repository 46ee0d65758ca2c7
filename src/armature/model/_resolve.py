"""Mesh URI resolution without ROS, confined to the robot's own folders.

``package://pkg/rest`` is looked up, in this order, in

(a) the URDF's folder and the folders above it that hold a ``package.xml`` (one whose
    ``<name>`` or folder name is ``pkg``),
(b) the user's package roots (a folder holding package folders, or a package folder itself),
(c) ``ROS_PACKAGE_PATH`` entries and ``AMENT_PREFIX_PATH`` prefixes (``share/<pkg>``).

``file://`` URIs and absolute paths must lie under one of those roots, relative paths are
taken against the URDF's folder. Whatever the form, the answer never leaves the roots: the
path is checked after lexical normalisation *and* after following symlinks (``realpath``),
percent-encoding is decoded before the checks (so ``%2e%2e`` is ``..``), and NUL bytes and
other schemes (``http(s)://``, ``model://`` ...) are refused. Every refusal is a
:class:`~armature.URDFError` whose reason says why.

Nothing here is called while parsing: a kinematics load never needs meshes.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator, Sequence
from pathlib import Path
from urllib.parse import unquote

from armature._errors import URDFError

__all__ = ["find_package", "resolve_uri"]

_SCHEME = re.compile(r"([A-Za-z][A-Za-z0-9+.-]*):", re.ASCII)
_PKG_NAME = re.compile(r"[A-Za-z0-9_.-]+", re.ASCII)


def _package_xml_name(folder: Path) -> str | None:
    """The ``<name>`` in ``folder/package.xml``, read with the safe, bounded parser."""
    from armature.model._xml import parse_xml

    p = folder / "package.xml"
    try:
        if not p.is_file():
            return None
        with open(p, "rb") as f:
            data = f.read(1_000_001)
        root = parse_xml(data, file=str(p), max_bytes=1_000_000, max_depth=32)
    except (OSError, URDFError):
        return None
    for c in root.children:
        if c.tag == "name":
            return c.text.strip()
    return None


def _ancestor_packages(urdf_path: str | Path | None) -> list[Path]:
    """The URDF's folder, then each folder above it that holds a ``package.xml``."""
    if urdf_path is None:
        return []
    here = Path(os.path.abspath(urdf_path)).parent
    out = [here]
    for d in (here, *here.parents):
        if (d / "package.xml").is_file() and d not in out:
            out.append(d)
    return out


def _env_roots() -> Iterator[tuple[Path, bool]]:
    """(folder, is_share_prefix) pairs from ``ROS_PACKAGE_PATH`` and ``AMENT_PREFIX_PATH``."""
    for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if entry:
            yield Path(entry), False
    for entry in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if entry:
            yield Path(entry) / "share", True


def _roots(urdf_path: str | Path | None, package_roots: Sequence[str | Path]) -> list[Path]:
    roots = _ancestor_packages(urdf_path)
    roots += [Path(os.path.abspath(r)) for r in package_roots]
    roots += [Path(os.path.abspath(r)) for r, _ in _env_roots()]
    return roots


def find_package(
    pkg: str,
    *,
    urdf_path: str | Path | None = None,
    package_roots: Sequence[str | Path] = (),
) -> Path | None:
    """The folder of ROS package ``pkg``, or ``None`` when no root holds it.

    Args:
        pkg: Package name.
        urdf_path: The URDF (or xacro) file; its folder and the package folders above it
            are searched first.
        package_roots: Folders holding package folders, or package folders themselves.

    Returns:
        The package folder (absolute, symlinks not followed), or ``None``.
    """
    if not _PKG_NAME.fullmatch(pkg) or pkg in (".", ".."):
        return None
    for d in _ancestor_packages(urdf_path):
        if (d / "package.xml").is_file() and (d.name == pkg or _package_xml_name(d) == pkg):
            return d
    for r in package_roots:
        root = Path(os.path.abspath(r))
        if (root / pkg).is_dir():
            return root / pkg
        if root.is_dir() and (root.name == pkg or _package_xml_name(root) == pkg):
            return root
    for root, share in _env_roots():
        root = Path(os.path.abspath(root))
        if (root / pkg).is_dir():
            return root / pkg
        if not share and root.name == pkg and root.is_dir():
            return root
    return None


def _inside(path: str, root: Path) -> bool:
    root_s = str(root)
    return path == root_s or path.startswith(root_s.rstrip(os.sep) + os.sep)


def resolve_uri(
    uri: str,
    *,
    urdf_path: str | Path | None,
    package_roots: Sequence[str | Path] = (),
) -> Path:
    """Resolve a mesh or texture URI to an existing file under the robot's roots.

    Args:
        uri: As written in the URDF: ``package://pkg/rest``, ``file:///abs``, an absolute
            path or a path relative to the URDF's folder.
        urdf_path: The URDF file the URI comes from, or ``None`` (then only package roots
            and the ROS environment are searched, and relative paths are refused).
        package_roots: Folders holding package folders, or package folders themselves.

    Returns:
        The absolute path of the file, symlinks resolved.

    Raises:
        URDFError: The URI is refused (NUL byte, other scheme, a path that leaves the
            roots, a symlink out of them), its package is unknown, or the file is missing.
    """

    def fail(reason: str) -> URDFError:
        return URDFError(reason, file=None if urdf_path is None else str(urdf_path))

    if not isinstance(uri, str) or not uri:
        raise fail("empty mesh URI")
    if "\x00" in uri:
        raise fail("NUL byte in URI")
    shown = uri[:200]
    m = _SCHEME.match(uri)
    scheme = m[1].lower() if m and len(m[1]) > 1 else ""
    if scheme not in ("", "package", "file"):
        raise fail(f"URI scheme '{scheme}' is not allowed (only package://, file://, paths)")
    # Decode %xx so "%2e%2e" is checked as ".." and "%00" as a NUL.
    text = unquote(uri[len(scheme) + 1 :] if scheme else uri, errors="strict")
    if "\x00" in text:
        raise fail("NUL byte in URI (percent-encoded)")
    roots = _roots(urdf_path, package_roots)

    if scheme == "package":
        if not text.startswith("//"):
            raise fail(f"malformed package URI {shown!r} (want package://pkg/path)")
        pkg, _, rest = text[2:].partition("/")
        if not pkg or not rest:
            raise fail(f"malformed package URI {shown!r} (want package://pkg/path)")
        parts = rest.replace("\\", "/").split("/")
        if ".." in parts:
            raise fail(f"'..' in package URI {shown!r} is not allowed")
        base = find_package(pkg, urdf_path=urdf_path, package_roots=package_roots)
        if base is None:
            raise fail(f"package '{pkg}' not found (searched {len(roots)} roots)")
        candidate = os.path.normpath(os.path.join(base, *[p for p in parts if p]))
        allowed = [base]
    else:
        if scheme == "file":
            if not text.startswith("//"):
                raise fail(f"malformed file URI {shown!r} (want file:///abs/path)")
            host, _, path = text[2:].partition("/")
            if host not in ("", "localhost"):
                raise fail(f"file URI with remote host '{host}' is not allowed")
            text = "/" + path
        if ".." in text.replace("\\", "/").split("/") and scheme == "file":
            raise fail(f"'..' in file URI {shown!r} is not allowed")
        if os.path.isabs(text):
            candidate = os.path.normpath(text)
        else:
            if urdf_path is None:
                raise fail(f"relative path {shown!r} needs the URDF's path")
            here = os.path.dirname(os.path.abspath(urdf_path))
            candidate = os.path.normpath(os.path.join(here, text))
        allowed = roots
        if not any(_inside(candidate, r) for r in allowed):
            raise fail(f"path {shown!r} lies outside the robot's roots")

    real = os.path.realpath(candidate)
    real_roots = [Path(os.path.realpath(r)) for r in allowed]
    if not any(_inside(real, r) for r in real_roots):
        raise fail(f"path {shown!r} leaves the robot's roots through a symlink")
    if not os.path.isfile(real):
        raise fail(f"mesh file not found: {shown!r}")
    return Path(real)
