"""Mesh URI resolution: legal forms resolve, escapes are refused, nothing outside is opened."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from armature._errors import URDFError
from armature.model._resolve import find_package, resolve_uri
from armature.model._urdf_parse import load_urdf
from tests._shared import ROBOTS  # noqa: E402

PACKAGES = ROBOTS / "packages"
TUTORIAL = ROBOTS / "r2d2_urdf_tutorial.urdf"
PYBULLET = ROBOTS / "r2d2_pybullet/r2d2.urdf"


def _meshes(d):
    return [
        g.geometry.filename
        for lk in d.links
        for g in (*lk.visuals, *lk.collisions)
        if hasattr(g.geometry, "filename")
    ]


def test_tutorial_package_uris_resolve_against_package_root():
    d = load_urdf(TUTORIAL)
    uris = _meshes(d)
    assert uris and all(u.startswith("package://urdf_tutorial/") for u in uris)
    for u in uris:
        p = resolve_uri(u, urdf_path=TUTORIAL, package_roots=[PACKAGES])
        assert p.is_file() and p.suffix == ".dae"
        assert p.is_relative_to(PACKAGES.resolve())
    # a root that *is* the package works too
    p = resolve_uri(uris[0], urdf_path=TUTORIAL, package_roots=[PACKAGES / "urdf_tutorial"])
    assert p.is_file()


def test_pybullet_relative_meshes_resolve():
    d = load_urdf(PYBULLET)
    uris = _meshes(d)
    assert uris
    for u in uris:
        assert resolve_uri(u, urdf_path=PYBULLET) == (PYBULLET.parent / u).resolve()


def test_unknown_package_and_missing_file():
    with pytest.raises(URDFError, match="package 'nope' not found"):
        resolve_uri("package://nope/x.stl", urdf_path=TUTORIAL, package_roots=[PACKAGES])
    with pytest.raises(URDFError, match="not found"):
        resolve_uri(
            "package://urdf_tutorial/meshes/none.dae", urdf_path=TUTORIAL, package_roots=[PACKAGES]
        )
    with pytest.raises(URDFError, match="not found"):
        resolve_uri("none.stl", urdf_path=PYBULLET)


@pytest.fixture
def tree(tmp_path):
    """root/pkg/{package.xml, urdf/r.urdf, meshes/m.stl, link -> /outside}, outside/secret."""
    root = tmp_path / "root"
    pkg = root / "mypkg"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    (pkg / "package.xml").write_text("<package><name>my_pkg</name></package>")
    (pkg / "meshes" / "m.stl").write_bytes(b"solid")
    urdf = pkg / "urdf" / "r.urdf"
    urdf.write_text('<robot name="r"><link name="a"/></robot>')
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "secret.stl").write_bytes(b"secret")
    (pkg / "meshes" / "link.stl").symlink_to(outside / "secret.stl")
    (pkg / "meshes" / "dirlink").symlink_to(outside)
    return root, pkg, urdf, outside


def test_legal_forms(tree):
    root, pkg, urdf, _ = tree
    m = (pkg / "meshes" / "m.stl").resolve()
    assert resolve_uri("../meshes/m.stl", urdf_path=urdf) == m  # inside the package.xml folder
    assert resolve_uri("package://my_pkg/meshes/m.stl", urdf_path=urdf) == m  # package.xml name
    assert resolve_uri("package://mypkg/meshes/m.stl", urdf_path=None, package_roots=[root]) == m
    assert resolve_uri(f"file://{m}", urdf_path=urdf) == m
    assert resolve_uri(str(m), urdf_path=urdf) == m
    assert resolve_uri("package://mypkg/meshes/m%2Estl", urdf_path=None, package_roots=[root]) == m
    assert find_package("my_pkg", urdf_path=urdf) == pkg


def test_ros_environment(tree, monkeypatch):
    root, pkg, _, _ = tree
    m = (pkg / "meshes" / "m.stl").resolve()
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(root))
    assert resolve_uri("package://mypkg/meshes/m.stl", urdf_path=None) == m
    monkeypatch.delenv("ROS_PACKAGE_PATH")
    prefix = root.parent / "install"
    (prefix / "share").mkdir(parents=True)
    (prefix / "share" / "mypkg").symlink_to(pkg)
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(prefix))
    assert resolve_uri("package://mypkg/meshes/m.stl", urdf_path=None) == m


REFUSED = [
    ("package://mypkg/../mypkg/meshes/m.stl", "'..'"),
    ("package://mypkg/meshes/../../../outside/secret.stl", "'..'"),
    ("package://mypkg/%2e%2e/%2E%2E/outside/secret.stl", "'..'"),
    ("package://mypkg/meshes/link.stl", "symlink"),
    ("package://mypkg/meshes/dirlink/secret.stl", "symlink"),
    ("../../../outside/secret.stl", "outside"),
    ("..%2f..%2f..%2foutside%2fsecret.stl", "outside"),
    ("file:///etc/passwd", "outside"),
    ("file://evil.example.com/etc/passwd", "remote host"),
    ("file:///../etc/passwd", "'..'"),
    ("/etc/passwd", "outside"),
    ("http://example.com/m.stl", "scheme 'http'"),
    ("https://example.com/m.stl", "scheme 'https'"),
    ("ftp://example.com/m.stl", "scheme 'ftp'"),
    ("model://m/m.stl", "scheme 'model'"),
    ("package://mypkg/meshes/m.stl\x00.png", "NUL"),
    ("package://mypkg/meshes/m.stl%00.png", "NUL"),
    ("package:///etc/passwd", "malformed"),
    ("package://mypkg", "malformed"),
    ("", "empty"),
]


@pytest.mark.parametrize("uri,reason", REFUSED)
def test_refused(tree, uri, reason):
    root, _, urdf, outside = tree
    with pytest.raises(URDFError) as ei:
        resolve_uri(
            uri.replace("/outside/", f"/{outside.name}/"), urdf_path=urdf, package_roots=[root]
        )
    assert type(ei.value) is URDFError
    assert reason in ei.value.reason, ei.value.reason


def test_absolute_path_outside_roots_refused_even_if_exists(tree):
    _, _, urdf, outside = tree
    with pytest.raises(URDFError, match="outside"):
        resolve_uri(str(outside / "secret.stl"), urdf_path=urdf)


_AUDIT = r"""
import os, sys, sysconfig, tempfile
allowed = [os.path.realpath(p) for p in sys.argv[1:]] + [
    os.path.realpath(p) for p in {sys.prefix, sys.base_prefix, sys.exec_prefix,
    sysconfig.get_paths()["stdlib"], sysconfig.get_paths()["purelib"],
    sysconfig.get_paths()["platlib"], tempfile.gettempdir(), "/dev", "/proc/self"}]
allowed += [os.path.realpath(p) for p in sys.path if p]
bad = []
opened = []
def hook(event, args):
    if event == "open":
        opened.append(args[0])
    if event.startswith("socket."):
        bad.append((event, repr(args)[:200]))
    elif event == "open" and isinstance(args[0], (str, bytes, os.PathLike)):
        p = os.path.realpath(os.fsdecode(args[0]))
        if not any(p == a or p.startswith(a.rstrip("/") + "/") for a in allowed):
            bad.append((event, p))
"""
_AUDIT_BODY = r"""
from pathlib import Path
# Import first: the package's own import (numpy, numba probing /proc/cpuinfo ...) is not
# what is audited; loading and resolving are.
from armature.model._urdf_parse import load_urdf
from armature.model._resolve import resolve_uri
from armature._errors import URDFError
sys.addaudithook(hook)
robots = Path(ROBOTS)
files = [*robots.glob("*.urdf"), robots / "r2d2_pybullet/r2d2.urdf",
         robots / "xacro/r2d2_macroed.expanded.urdf", *robots.glob("urdfdom/valid/*.urdf")]
n = 0
for f in files:
    d = load_urdf(f)
    for lk in d.links:
        for g in (*lk.visuals, *lk.collisions):
            if hasattr(g.geometry, "filename"):
                try:
                    resolve_uri(g.geometry.filename, urdf_path=f,
                                package_roots=[robots / "packages"])
                    n += 1
                except URDFError:
                    pass  # meshes not shipped: refused without opening anything outside
load_urdf(robots / "xacro/packages/kuka_kr6_support/urdf/kr6r900sixx.xacro",
          package_roots=[robots / "xacro/packages"])
for u in ("file:///etc/passwd", "/etc/passwd", "../../../../etc/passwd", "http://x/y"):
    try:
        resolve_uri(u, urdf_path=robots / "r2d2_pybullet/r2d2.urdf")
    except URDFError:
        pass
print("RESOLVED", n)
print("OPENED", len(opened))
print("BAD", bad)
"""


def test_audit_hook_no_open_outside_roots_no_sockets():
    src = Path(__file__).resolve().parents[2] / "src"
    code = _AUDIT + f"ROBOTS = {str(ROBOTS)!r}\n" + _AUDIT_BODY
    r = subprocess.run(
        [sys.executable, "-c", code, str(ROBOTS), str(src)],
        capture_output=True,
        text=True,
        env=dict(os.environ, PYTHONPATH=str(src)),
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    lines = dict(line.split(" ", 1) for line in r.stdout.splitlines() if " " in line)
    assert int(lines["RESOLVED"]) >= 8  # both r2d2 models' meshes
    assert int(lines["OPENED"]) >= 20  # the hook saw the URDF reads: it was live
    assert lines["BAD"] == "[]", lines["BAD"]
