"""Static export: render_png (matplotlib, no browser) and export_html (viser's embed page)."""

from __future__ import annotations

import io
import os
import re
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import armature as am
from armature._errors import ArmatureError, InputError
from armature.viz._export import default_q, export_html, render_png
from armature.viz._geometry import GeometryWarning
from tests._shared import ROBOTS

CHROMIUM = os.environ.get("ARMATURE_CHROMIUM", "/usr/bin/chromium")
# software WebGL (SwiftShader): what a headless machine without a GPU can draw with
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--use-gl=swiftshader",
    "--enable-unsafe-swiftshader",
    "--ignore-gpu-blocklist",
]
PATH_RGB = np.array([0.85, 0.12, 0.45])


def _read_png(data: bytes | Path) -> np.ndarray:
    import matplotlib.image as mpimg

    src = io.BytesIO(data) if isinstance(data, bytes) else str(data)
    img = np.asarray(mpimg.imread(src, format="png"), dtype=np.float64)
    return img[..., :3]


def _ink(img: np.ndarray) -> float:
    """Fraction of pixels that are not the white background."""
    return float(np.mean(np.any(img < 0.97, axis=-1)))


def _colourful(img: np.ndarray) -> float:
    """Fraction of saturated pixels (the robot's colours; the floor grid is grey)."""
    return float(np.mean(img.max(axis=-1) - img.min(axis=-1) > 0.25))


@pytest.fixture(scope="module")
def puma():
    return am.models.puma560()


@pytest.fixture(scope="module")
def puma_traj(puma):
    q0 = np.array([0.3, -0.5, 0.3, 0.0, 0.6, 0.0])
    return am.plan_joint(puma, [q0, q0 + [1.2, -0.4, 0.3, 0.5, 0.5, 0.3]], duration=2.0)


# ---------------------------------------------------------------------- PNG
def test_render_png_size_not_blank_and_differs_with_q(tmp_path, puma):
    a = render_png(puma, [0.3, -0.5, 0.3, 0.0, 0.6, 0.0], tmp_path / "a.png")
    b = render_png(puma, [1.5, -1.2, 1.0, 0.5, -0.6, 0.0], tmp_path / "b.png", size=(320, 240))
    c = render_png(puma, [1.5, -1.2, 1.0, 0.5, -0.6, 0.0], tmp_path / "c.png")
    assert a == tmp_path / "a.png"
    img_a, img_b, img_c = _read_png(a), _read_png(b), _read_png(c)
    assert img_a.shape == (720, 960, 3) and img_b.shape == (240, 320, 3)
    assert _ink(img_a) > 0.05 and _colourful(img_a) > 0.01
    assert _ink(img_b) > 0.05
    changed = np.mean(np.any(np.abs(img_a - img_c) > 0.1, axis=-1))
    assert changed > 0.02


def test_render_png_meshes_and_default_q(tmp_path):
    robot = am.Robot.from_urdf(ROBOTS / "r2d2_pybullet" / "r2d2.urdf")
    out = render_png(robot, path=tmp_path / "r2d2.png", size=(400, 300), kind="collision")
    img = _read_png(out)
    assert img.shape == (300, 400, 3) and _colourful(img) > 0.05  # the orange overlay
    q = default_q(robot)
    assert np.all(q >= robot.lower) and np.all(q <= robot.upper)
    assert np.all((q == 0.0) | (q == robot.lower) | (q == robot.upper))


def test_render_png_draws_the_tool_path_and_frames(tmp_path, puma, puma_traj):
    q0 = puma_traj.position(0.0)
    plain = _read_png(render_png(puma, q0, tmp_path / "plain.png"))
    with_path = _read_png(render_png(puma, q0, tmp_path / "path.png", traj=puma_traj))
    with_frames = _read_png(render_png(puma, q0, tmp_path / "frames.png", frames=True))

    def path_pixels(img: np.ndarray) -> int:
        return int(np.sum(np.all(np.abs(img - PATH_RGB) < 0.12, axis=-1)))

    assert path_pixels(with_path) > 200 + path_pixels(plain)
    green = np.array([0.17, 0.63, 0.17])  # the y axes
    assert np.sum(np.all(np.abs(with_frames - green) < 0.12, axis=-1)) > 30
    assert np.sum(np.all(np.abs(plain - green) < 0.12, axis=-1)) < 5


class _Recorded:
    """A recorded run as a viewer holds one: samples, no joint names (a controller log)."""

    def __init__(self, t, q):
        self.t, self.q, self.joint_names = np.asarray(t), np.asarray(q), None

    @property
    def duration(self):
        return float(self.t[-1] - self.t[0])

    def position(self, t):
        ts = self.t[0] + np.asarray(t, dtype=float)
        return np.stack([np.interp(ts, self.t, c) for c in self.q.T], axis=-1)


def test_render_png_takes_recorded_samples(tmp_path, puma, puma_traj):
    t = np.linspace(5.0, 7.0, 40)  # a log starts wherever the run did
    rec = _Recorded(t, puma_traj.position(t - 5.0))
    q0 = puma_traj.position(0.0)
    from_samples = _read_png(render_png(puma, q0, tmp_path / "s.png", traj=rec))
    from_traj = _read_png(render_png(puma, q0, tmp_path / "t.png", traj=puma_traj))
    on = np.all(np.abs(from_samples - PATH_RGB) < 0.12, axis=-1)
    ref = np.all(np.abs(from_traj - PATH_RGB) < 0.12, axis=-1)
    assert on.sum() > 200 and np.mean(on != ref) < 0.01  # the same path, sampled apart
    bad = _Recorded(t, np.zeros((40, 3)))
    with pytest.raises(InputError, match="robot has 6"):
        render_png(puma, q0, tmp_path / "x.png", traj=bad)


def test_render_png_bad_input(tmp_path, puma, puma_traj):
    with pytest.raises(InputError, match="q"):
        render_png(puma, [0.0, 0.0], tmp_path / "x.png")
    with pytest.raises(InputError, match="non-finite"):
        render_png(puma, [0.0, np.nan, 0, 0, 0, 0], tmp_path / "x.png")
    with pytest.raises(InputError, match="one configuration"):
        render_png(puma, np.zeros((2, 6)), tmp_path / "x.png")
    with pytest.raises(InputError, match="size"):
        render_png(puma, None, tmp_path / "x.png", size=(5, 5))
    with pytest.raises(InputError, match="kind"):
        render_png(puma, None, tmp_path / "x.png", kind="ghost")
    with pytest.raises(InputError, match="does not exist"):
        render_png(puma, None, tmp_path / "no" / "x.png")
    ur5 = am.models.ur5()
    with pytest.raises(InputError, match="traj"):
        render_png(ur5, None, tmp_path / "x.png", traj=puma_traj)
    assert not (tmp_path / "x.png").exists()


def test_missing_extras_name_the_install(tmp_path, puma, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    monkeypatch.setitem(sys.modules, "matplotlib.backends.backend_agg", None)
    with pytest.raises(ArmatureError, match=r"matplotlib.*armature\[viz\]"):
        render_png(puma, None, tmp_path / "x.png")
    monkeypatch.setitem(sys.modules, "viser", None)
    with pytest.raises(ArmatureError, match=r"viser.*armature\[viz\]"):
        export_html(puma, None, tmp_path / "x.html")


# ---------------------------------------------------------------------- HTML
_REMOTE = re.compile(
    r"""(?:src|href|action)\s*=\s*["']?\s*(?:https?:)?//|url\(\s*["']?\s*(?:https?:)?//"""
    r"""|@import\s+["']?(?:https?:)?//|fetch\(\s*["']https?://""",
    re.IGNORECASE,
)


def test_export_html_is_self_contained(tmp_path, puma, puma_traj):
    out = export_html(puma, None, tmp_path / "puma.html", traj=puma_traj, frames=True)
    text = out.read_text(encoding="utf-8")
    assert "__VISER_EMBED_DATA__" in text and len(text) > 100_000
    assert not _REMOTE.search(text), _REMOTE.search(text)
    with pytest.raises(InputError, match="fps"):
        export_html(puma, None, tmp_path / "bad.html", traj=puma_traj, fps=0.0)
    with pytest.raises(InputError, match="q"):
        export_html(puma, [1.0], tmp_path / "bad.html")


def _embedded_recording(text: str) -> dict:
    """The scene recording a page holds (viser's format: zstd over msgpack + buffers)."""
    import base64

    import msgspec
    import zstandard

    data = base64.b64decode(re.search(r'__VISER_EMBED_DATA__="([^"]+)"', text)[1])
    size = int.from_bytes(data[:8], "little")
    inner = zstandard.ZstdDecompressor().decompress(data[8:], max_output_size=size)
    n = int.from_bytes(inner[:8], "little")
    return msgspec.msgpack.decode(inner[8 : 8 + n])


def test_export_html_plays_the_motion(tmp_path, puma, puma_traj):
    from armature.viz._export_html import _node

    out = export_html(puma, None, tmp_path / "motion.html", traj=puma_traj, fps=20.0)
    rec = _embedded_recording(out.read_text(encoding="utf-8"))
    assert rec["durationSeconds"] == pytest.approx(puma_traj.duration)
    tip = _node(puma.tip_link)
    moves = [(t, m) for t, m in rec["messages"] if m.get("name") == tip]
    positions = [(t, m["position"]) for t, m in moves if m["type"] == "SetPositionMessage"]
    # the start pose is in the recording at t = 0 (a looping playback restarts from it),
    # and the last update is the end pose, 20 frames per second of trajectory time
    T0 = puma.fk_all(puma_traj.position(0.0))[puma.tip_link]
    T1 = puma.fk_all(puma_traj.position(puma_traj.duration))[puma.tip_link]
    assert positions[0][0] == 0.0
    at_zero = [p for t, p in positions if t == 0.0]
    np.testing.assert_allclose(at_zero[-1], T0[:3, 3], atol=1e-6)
    assert positions[-1][0] == pytest.approx(puma_traj.duration)
    np.testing.assert_allclose(positions[-1][1], T1[:3, 3], atol=1e-6)
    assert len({t for t, _ in positions}) == int(np.ceil(puma_traj.duration * 20.0)) + 1


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    if not Path(CHROMIUM).is_file():
        pytest.fail(f"Chromium not found at {CHROMIUM} (set ARMATURE_CHROMIUM)")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


def _orange(img: np.ndarray) -> float:
    """Fraction of the stick model's orange joint colour, outside the top-left corner
    (where viser's client shows its "software WebGL" notice, with an orange stripe)."""
    h, w = img.shape[:2]
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    mask = (r > 0.6) & (g > 0.25) & (g < 0.75) & (b < 0.4) & (r - b > 0.4)
    mask[: int(0.35 * h), : int(0.5 * w)] = False
    return float(mask.mean())


def _settled_canvas(page, tries: int = 60) -> np.ndarray:
    """The canvas picture once two shots in a row agree (the scene fades in first)."""
    page.wait_for_selector("canvas", state="visible", timeout=60_000)
    canvas = page.locator("canvas").first
    last = None
    for _ in range(tries):
        img = _read_png(canvas.screenshot())
        if last is not None and img.shape == last.shape and np.abs(img - last).max() < 0.02:
            if _orange(img) > 0.0:
                return img
        last = img
        time.sleep(0.5)
    assert last is not None
    return last


def test_export_html_opens_offline_in_chromium(tmp_path, puma, browser):
    with warnings.catch_warnings():
        warnings.simplefilter("error", GeometryWarning)
        path = export_html(puma, [0.3, -0.5, 0.3, 0.0, 0.6, 0.0], tmp_path / "puma.html")
    remote: list[str] = []
    context = browser.new_context(viewport={"width": 480, "height": 360})
    try:

        def only_local(route):
            url = route.request.url
            if url.startswith(("file:", "data:", "blob:")):
                route.continue_()
            else:
                remote.append(url)
                route.abort()

        context.route("**/*", only_local)
        page = context.new_page()
        page.goto(path.resolve().as_uri())
        shot = _settled_canvas(page)
        page.screenshot(path=str(tmp_path / "puma_page.png"))  # kept with the test's files
    finally:
        context.close()
    assert remote == []
    # drawn: not one flat colour, and the stick model's orange joints (nothing else in
    # the scene is orange: white background, grey floor grid and links)
    assert shot.std() > 0.03 and _orange(shot) > 0.003
