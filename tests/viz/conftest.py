"""Fixtures of the viewer tests: a headless Chromium with WebGL, artefact folders.

The browser is Debian's ``chromium`` (or ``$ARMATURE_CHROMIUM``), driven by Playwright;
Playwright's own browser download is never used. WebGL runs on SwiftShader (ANGLE's CPU
Vulkan), which needs ``--enable-unsafe-swiftshader`` in headless mode since Chromium 130.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

CHROMIUM_ARGS = [
    "--no-sandbox",  # CI runs as root, where Chromium's sandbox refuses to start
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--ignore-gpu-blocklist",
]

#: Viewport of the test pages [px]: small, so the CPU rasteriser keeps up.
VIEWPORT = {"width": 800, "height": 600}


def chromium_path() -> str:
    """The Chromium binary: ``$ARMATURE_CHROMIUM`` or ``chromium`` on PATH."""
    path = os.environ.get("ARMATURE_CHROMIUM") or shutil.which("chromium")
    if not path:
        raise RuntimeError(
            "no Chromium: install Debian's chromium (scripts/test.sh does) or set"
            " ARMATURE_CHROMIUM to a Chromium binary"
        )
    return path


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """One headless Chromium per test module."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium_path(), headless=True, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture
def artifacts(tmp_path: Path) -> Path:
    """Where a test keeps its screenshots: ``$ARMATURE_TEST_ARTIFACTS`` or tmp_path."""
    root = os.environ.get("ARMATURE_TEST_ARTIFACTS")
    if not root:
        return tmp_path
    out = Path(root) / "viz"
    out.mkdir(parents=True, exist_ok=True)
    return out
