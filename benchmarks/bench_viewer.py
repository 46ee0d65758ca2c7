"""The live viewer's frame rate in a real browser, and the per-frame cost on the Python side.

A Panda (7 joints, the DH model's stick parts) plays a quintic motion in a loop in the full
viewer (panel, IK target, floor) in headless Chromium; the page counts the frames its
renderer drew (viser's own ``rendererInfo``) over ``--seconds``. Rows, interleaved over the
repeats (the machine may be shared):

* *full viewer*: as ``am.viz.Viewer`` draws it;
* *no floor*: the same without the floor lines (an upper bound of what the scene costs).

The browser is Debian's ``chromium`` (or ``$ARMATURE_CHROMIUM``) with WebGL on SwiftShader,
a CPU rasteriser: a machine with a GPU draws more. The Python side's figure is
``link_poses`` of the Panda (what every frame computes) and the viewer process's CPU share.

    python benchmarks/bench_viewer.py                 # about a minute
    python benchmarks/bench_viewer.py --quick
    python benchmarks/bench_viewer.py --out benchmarks/results/viewer.md
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

import armature as am
from armature.viz import _viewer
from armature.viz._geometry import link_poses

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _env import environment, markdown_env  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results" / "viewer.md"

# the flags the browser tests use (tests/viz/conftest.py): WebGL on SwiftShader, headless
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--ignore-gpu-blocklist",
]
VIEWPORT = {"width": 800, "height": 600}

_COUNT = """(seconds) => new Promise(resolve => {
    const info = window.__viserTestpoints.rendererInfo.render;
    const f0 = info.frame, t0 = performance.now();
    setTimeout(() => resolve((info.frame - f0) / ((performance.now() - t0) / 1000)),
               seconds * 1000);
})"""
_READY = "() => !!(window.__viserMutable && window.__viserMutable.nodeRefFromName['/panda/link7'])"


def _fps(browser: object, robot: am.Robot, traj: am.Trajectory, q0: np.ndarray,
         floor: bool, seconds: float) -> tuple[float, float]:  # fmt: skip
    """Frames drawn per second while the motion plays, and the viewer's CPU share."""
    add_floor = _viewer.Viewer._add_floor
    if not floor:
        _viewer.Viewer._add_floor = lambda *a, **k: None  # type: ignore[method-assign]
    try:
        with am.viz.Viewer(robot, port=0, q=q0) as viewer:
            page = browser.new_page(viewport=VIEWPORT)  # type: ignore[attr-defined]
            page.goto(viewer.url)
            page.wait_for_function(_READY, timeout=120_000)
            pb = viewer.play(traj, loop=True)
            time.sleep(2.0)  # past the first frames' set-up
            c0, w0 = time.process_time(), time.monotonic()
            fps = float(page.evaluate(_COUNT, seconds))
            cpu = (time.process_time() - c0) / (time.monotonic() - w0)
            pb.stop()
            page.close()
    finally:
        _viewer.Viewer._add_floor = add_floor  # type: ignore[method-assign]
    return fps, cpu


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    repeats = args.repeats or (1 if args.quick else 5)

    from playwright.sync_api import sync_playwright

    chromium = os.environ.get("ARMATURE_CHROMIUM") or shutil.which("chromium")
    if not chromium:
        print("no Chromium: install Debian's chromium or set ARMATURE_CHROMIUM", file=sys.stderr)
        return 2
    robot = am.models.panda()
    q0 = np.array([0.0, -0.4, 0.0, -2.0, 0.0, 1.7, 0.8])
    q1 = q0 + np.array([0.8, 0.3, -0.5, 0.4, 0.6, -0.4, 0.5])
    traj = am.plan_joint(robot, q0, q1, "quintic", duration=2.0)

    link_poses(robot, q0)  # compile / load the kernels outside the timing
    n = 2000
    qs = traj.position(np.linspace(0.0, traj.duration, n))
    t = time.perf_counter()
    for q in qs:
        link_poses(robot, q)
    per_frame_us = (time.perf_counter() - t) / n * 1e6

    rows: dict[str, list[tuple[float, float]]] = {"full viewer": [], "no floor": []}
    loads = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, headless=True, args=CHROMIUM_ARGS)
        try:
            for _ in range(repeats):
                for name in rows:
                    rows[name].append(
                        _fps(browser, robot, traj, q0, name == "full viewer", args.seconds)
                    )
                    loads.append(os.getloadavg()[0])
        finally:
            browser.close()

    lines = [
        f"# The live viewer's frame rate ({datetime.now(UTC):%Y-%m-%d %H:%M} UTC)",
        "",
        f"Panda playing a quintic motion in a loop, {VIEWPORT['width']} x {VIEWPORT['height']}"
        f" page, headless Chromium with SwiftShader (a CPU rasteriser), {repeats} interleaved"
        f" repeats of {args.seconds:g} s; load average {min(loads):.1f}-{max(loads):.1f}.",
        "",
        "| scene | frames drawn / s (median) | range | viewer process CPU (cores) |",
        "|---|---:|---:|---:|",
    ]
    for name, vals in rows.items():
        fps = [v[0] for v in vals]
        cpu = [v[1] for v in vals]
        lines.append(
            f"| {name} | {statistics.median(fps):.1f} | {min(fps):.1f}-{max(fps):.1f}"
            f" | {statistics.median(cpu):.2f} |"
        )
    lines += [
        "",
        f"`link_poses` of the Panda (one frame's poses on the Python side): {per_frame_us:.0f} µs.",
        "",
        "The issue's goal is 30 frames a second for a 7-DOF arm with meshes; on a CPU",
        "rasteriser with two shared cores it is not reached (docs/viewer.md: what costs).",
        "",
        markdown_env(environment()),
    ]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
