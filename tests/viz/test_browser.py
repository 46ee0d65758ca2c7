"""The viewer in a real headless Chromium: the page loads, the robot is drawn, it moves.

What the page holds is read from viser's client itself (``window.__viserMutable``, which
viser exposes for its own end-to-end tests: scene node name -> three.js object), and what
it shows from screenshots: the robot's pixels must be there, and must change when a joint
slider (the real one in the page) moves.
"""

from __future__ import annotations

import io
import json
import re
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import armature as am
from armature.viz._geometry import robot_parts
from armature.viz._panel import slider_range

from .conftest import VIEWPORT

# the page of the docs' screenshots [px]: wide enough for the robot left of the panel
DOCS_VIEWPORT = {"width": 1100, "height": 700}

pytestmark = pytest.mark.filterwarnings("ignore::armature.ArmatureWarning")

# a pixel counts as changed when a channel moves by more than this (of 255): well above
# the rasteriser's anti-aliasing noise between two frames of the same scene
_LEVEL = 40


def _node_js(name: str) -> str:
    return f"(window.__viserMutable && window.__viserMutable.nodeRefFromName[{json.dumps(name)}])"


def _open(browser: Any, url: str, last_node: str) -> Any:
    page = browser.new_page(viewport=VIEWPORT)
    page.goto(url)
    page.wait_for_function(f"() => !!({_node_js(last_node)})", timeout=90_000)
    # the "software WebGL" notice would sit over the scene in every screenshot
    page.add_style_tag(content=".mantine-Notifications-root { display: none !important; }")
    return page


def _panel_left(page: Any) -> int:
    """x [px] where the control panel starts: the scene is compared left of it."""
    box = page.locator(".mantine-Paper-root").first.bounding_box()
    return int(box["x"]) if box else VIEWPORT["width"]


def _shot(page: Any, path: Path | None = None) -> np.ndarray:
    from PIL import Image

    raw = page.screenshot(path=None if path is None else str(path))
    return np.asarray(Image.open(io.BytesIO(raw)).convert("RGB"), dtype=np.int16)


def _changed(a: np.ndarray, b: np.ndarray, x_max: int) -> int:
    """Pixels left of x_max whose colour differs by more than _LEVEL in some channel."""
    d = np.abs(a[:, :x_max] - b[:, :x_max]).max(axis=2)
    return int(np.count_nonzero(d > _LEVEL))


def _contrast(a: np.ndarray, b: np.ndarray, x_max: int) -> float:
    """Median colour change (of 255, largest channel) over the pixels left of x_max that
    change visibly (more than anti-aliasing noise) between two pictures; 0 if none do."""
    d = np.abs(a[:, :x_max] - b[:, :x_max]).max(axis=2)
    moved = d[d > 8]
    return float(np.median(moved)) if moved.size else 0.0


def _next_frames(page: Any) -> None:
    """Wait two animation frames: what the page received is drawn."""
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")


def _with_hidden(page: Any, handles: list[Any]) -> np.ndarray:
    """A screenshot after hiding these scene nodes, once the page has hidden every one
    (each is a message of its own: waiting for one left the others drawn under load)."""
    frames = "window.__viserTestpoints.rendererInfo.render.frame"
    f0 = page.evaluate(f"() => {frames}")
    for h in handles:
        h.visible = False
    hidden = " && ".join(f"!{_node_js(h.name)}.visible" for h in handles)
    # the client renders on demand: the flags can be set before a frame has drawn them
    page.wait_for_function(f"() => {hidden} && {frames} >= {f0 + 2}", timeout=30_000)
    _next_frames(page)
    return _shot(page)


def _position(page: Any, name: str) -> list[float]:
    return page.evaluate(f"() => {_node_js(name)}.position.toArray()")


def _wait_moved(page: Any, name: str, before: list[float]) -> None:
    page.wait_for_function(
        f"(b) => {{ const p = {_node_js(name)}.position;"
        " return Math.abs(p.x - b[0]) + Math.abs(p.y - b[1]) + Math.abs(p.z - b[2]) > 1e-6; }",
        arg=before,
        timeout=30_000,
    )
    # two animation frames: the new poses are drawn, not just received
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")


@pytest.fixture(scope="module")
def puma_view(browser: Any) -> Any:
    robot = am.models.puma560()
    q0 = np.array([0.0, -0.6, 0.9, 0.0, 0.5, 0.0])
    with am.viz.Viewer(robot, port=0, q=q0) as viewer:
        page = _open(browser, viewer.url, "/puma560/link6")
        yield viewer, page
        page.close()


def test_page_holds_one_node_per_link_with_the_robots_meshes(puma_view: Any) -> None:
    viewer, page = puma_view
    robot = am.models.puma560()
    names = page.evaluate("() => Object.keys(window.__viserMutable.nodeRefFromName)")
    link_nodes = {n for n in names if re.fullmatch(r"/puma560/[^/]+", n)} - {"/puma560/ik_target"}
    assert link_nodes == {f"/puma560/{lk}" for lk in robot.links}
    # every part is a three.js mesh under its link's node
    parts = robot_parts(robot, "visual")
    meshes = page.evaluate(
        "(links) => links.map(l => { let n = 0;"
        " window.__viserMutable.nodeRefFromName['/puma560/' + l].traverse("
        "   o => { if (o.isMesh && o.geometry.attributes.position.count > 0) n++; });"
        " return n; })",
        list(robot.links),
    )
    for link, n in zip(robot.links, meshes, strict=True):
        assert n >= sum(p.link == link for p in parts), link
    assert sum(meshes) >= len(parts) > 0


def test_robot_is_drawn_and_a_slider_moves_it(puma_view: Any, artifacts: Path) -> None:
    viewer, page = puma_view
    x_max = _panel_left(page)
    shown = _shot(page, artifacts / "viewer_browser_puma.png")
    root = viewer._shown["puma560"].scene
    root.set_visible(False)
    page.wait_for_function(f"() => !{_node_js('/puma560')}.visible", timeout=30_000)
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    hidden = _shot(page)
    root.set_visible(True)
    page.wait_for_function(f"() => {_node_js('/puma560')}.visible", timeout=30_000)
    # the robot covers a good patch of the picture: it is drawn, not just listed
    drawn = _changed(shown, hidden, x_max)
    assert drawn > 0.002 * x_max * VIEWPORT["height"], drawn

    # drive the first joint's slider in the page (keyboard: End = its upper limit)
    before = _position(page, "/puma560/link6")
    q_before = viewer.q()
    thumb = page.locator(".mantine-Slider-thumb").first
    thumb.focus()
    thumb.press("End")
    _wait_moved(page, "/puma560/link6", before)
    moved = _shot(page, artifacts / "viewer_browser_puma_moved.png")
    q_after = viewer.q()
    lo, hi = slider_range(am.models.puma560())
    assert q_after[0] == pytest.approx(hi[0], abs=1e-3)
    assert np.array_equal(q_after[1:], q_before[1:])
    # the picture changed by about as much as the robot covers
    assert _changed(shown, moved, x_max) > 0.2 * drawn


def test_ik_target_moves_the_robot_and_draws_ghosts_in_the_page(
    puma_view: Any, artifacts: Path
) -> None:
    viewer, page = puma_view
    robot = am.models.puma560()
    T = robot.fk(np.array([0.3, -0.4, 0.7, 0.2, 0.6, -0.3]))
    before = _position(page, "/puma560/link6")
    res = viewer.solve_ik(T)
    assert res.success
    ghosts = viewer.ik_ghosts()
    assert len(ghosts) == len(robot.ik_all(T).q) - 1 > 0
    _wait_moved(page, "/puma560/link6", before)
    visible = page.evaluate(
        "() => Object.entries(window.__viserMutable.nodeRefFromName)"
        ".filter(([k, o]) => /^\\/puma560\\/ghost_\\d+$/.test(k) && o.visible).length"
    )
    assert visible == len(ghosts)
    _next_frames(page)
    # the chosen solution is solid, the others faint (docs/img/viewer_browser.png): the
    # ghosts change the pixels they cover by much less than the robot changes its own
    # on a wider page, so that the panel leaves the robot clear (the docs' picture), and
    # without the first slider's focus (its value tooltip) from the slider test
    page.evaluate("() => document.activeElement && document.activeElement.blur()")
    page.set_viewport_size(DOCS_VIEWPORT)
    _next_frames(page)
    x_max = _panel_left(page)
    e = viewer._shown["puma560"]
    ghosts = [g.root_node for g in e.drag.ghosts]
    # the robot's own meshes (hiding its root would hide the ghosts under it too)
    meshes = e.scene.visual
    # a software rasteriser on a loaded machine may hand back a picture from before the
    # ghosts' faint material reached it: the three pictures are retaken (at most 3 times)
    # until they are of one state; a ghost drawn solid fails every time
    for _ in range(3):
        shown = _shot(page, artifacts / "viewer_browser_ik.png")
        without_ghosts = _with_hidden(page, ghosts)
        background = _with_hidden(page, meshes)
        for h in ghosts + meshes:
            h.visible = True
        page.wait_for_function(f"() => {_node_js('/puma560/ghost_0')}.visible", timeout=30_000)
        _next_frames(page)
        ghost_contrast = _contrast(shown, without_ghosts, x_max)
        robot_contrast = _contrast(without_ghosts, background, x_max)
        if 0 < ghost_contrast < 0.5 * robot_contrast:
            break
    page.set_viewport_size(VIEWPORT)
    print(f"\nmedian colour change: ghosts {ghost_contrast}, robot {robot_contrast} (of 255)")
    assert 0 < ghost_contrast < 0.5 * robot_contrast, (ghost_contrast, robot_contrast)


_PROJECT = """([name, offset]) => {
    const m = window.__viserMutable, n = m.nodeRefFromName[name];
    const V = n.position.constructor, at = new V(), off = new V(...offset);
    n.getWorldPosition(at);
    n.localToWorld(off);
    const r = document.querySelector("canvas").getBoundingClientRect();
    const px = (v) => { const s = v.clone().project(m.camera);
        return [r.left + (s.x + 1) / 2 * r.width, r.top + (1 - s.y) / 2 * r.height]; };
    return [px(at), px(off)];
}"""


def test_dragging_the_target_with_the_mouse_solves_ik_live(puma_view: Any) -> None:
    viewer, page = puma_view
    robot = am.models.puma560()
    e = viewer._shown["puma560"]
    before = viewer.q()
    # the gizmo's z arrow, projected to the page through the client's own camera
    _, arrow = page.evaluate(_PROJECT, ["/puma560/ik_target", [0.0, 0.0, 0.75 * e.drag.scale]])
    x, y = arrow
    page.mouse.move(x, y)
    page.mouse.down()
    for k in range(1, 11):
        page.mouse.move(x, y - 4 * k)
    page.mouse.up()
    # the page sends the gizmo's moves over the websocket: wait for the server to solve
    deadline = time.monotonic() + 30.0
    while np.array_equal(viewer.q(), before) and time.monotonic() < deadline:
        time.sleep(0.05)
    # the last of the drag's events: under load they reach the server after the first
    # solve, and each is solved in turn; wait until the latest target has been solved
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        page.wait_for_timeout(300)
        if np.allclose(robot.fk(viewer.q()), e.drag.target(), atol=1e-9):
            break
    res = e.drag.last
    assert res is not None and res.success and res.solver == "closed-form"
    q = viewer.q()
    assert np.max(np.abs(q - before)) > 1e-3  # the drag moved the robot ...
    assert np.allclose(robot.fk(q), e.drag.target(), atol=1e-9)  # ... onto the target
    assert "solved" in e.panel.status.content


def test_panda_frame_rate_while_it_moves(browser: Any, artifacts: Path) -> None:
    robot = am.models.panda()
    q0 = np.array([0.0, -0.4, 0.0, -2.0, 0.0, 1.7, 0.8])
    traj = am.plan_joint(robot, q0, q0 + np.array([0.8, 0.3, -0.5, 0.4, 0.6, -0.4, 0.5]),
                         "quintic", duration=2.0)  # fmt: skip
    with am.viz.Viewer(robot, port=0, q=q0) as viewer:
        page = _open(browser, viewer.url, "/panda/link7")
        pb = viewer.play(traj, loop=True)
        time.sleep(2.0)  # shaders compiled, playback running
        # frames the renderer drew (three.js counts them) and animation frames, over a
        # fixed 2 s of page time (a timer, so a slow frame cannot stretch the window)
        stats = page.evaluate(
            """() => new Promise(resolve => {
                const info = window.__viserTestpoints.rendererInfo.render;
                const f0 = info.frame; let raf = 0; const t0 = performance.now();
                let on = true;
                function tick() { raf++; if (on) requestAnimationFrame(tick); }
                requestAnimationFrame(tick);
                setTimeout(() => {
                    on = false;
                    const dt = (performance.now() - t0) / 1000;
                    resolve({raf: raf / dt, renders: (info.frame - f0) / dt, seconds: dt});
                }, 2000);
            })"""
        )
        pb.stop()
        page.close()
    (artifacts / "viewer_browser_fps.json").write_text(json.dumps(stats))
    print(f"\npanda in headless Chromium (SwiftShader): {stats}")
    # frames are being drawn while the robot moves; the rate itself is a figure of this
    # machine's CPU rasteriser, recorded above, not a property to assert
    assert stats["renders"] > 0


def _two_moves(ctl: Any, arm: Any, on_mid_run: Any = None) -> Any:
    q0 = arm.q
    arm.movej(q0 + 0.3)
    arm.wait()
    if on_mid_run is not None:
        on_mid_run()
    arm.movej(q0 - 0.2)
    arm.wait()
    return arm.log(), ctl.timing()


def test_closing_the_tab_mid_run_changes_nothing_in_the_loop(browser: Any) -> None:
    park = np.array([0.0, -0.6, 0.9, 0.0, 0.5, 0.0])
    with am.Controller(rate=500, clock="sim", response_timeout=5.0) as ctl:
        log0, timing0 = _two_moves(ctl, ctl.attach(am.models.puma560(), name="puma", q0=park))
    with am.viz.Viewer(port=0) as viewer:
        with am.Controller(rate=500, clock="sim", response_timeout=5.0) as ctl:
            arm = ctl.attach(am.models.puma560(), name="puma", q0=park)
            follower = viewer.follow(ctl)
            page = _open(browser, viewer.url, "/puma/link6")
            log, timing = _two_moves(ctl, arm, on_mid_run=page.close)
            assert follower.running  # a closed tab does not stop the viewer either
    for f in ("t", "q", "qd", "qdd", "q_measured"):
        assert np.array_equal(getattr(log, f), getattr(log0, f)), f
    assert (timing.late, timing.missed, timing.cycles) == (
        timing0.late,
        timing0.missed,
        timing0.cycles,
    )
