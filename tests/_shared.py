"""Test helpers: where the real robot files are, and the stress-test size."""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _find_shared() -> Path:
    env = os.environ.get("ARMATURE_ROBOTS")
    if env:
        return Path(env)
    for cand in (ROOT.parent / "shared" / "robots", ROOT / "shared" / "robots"):
        if cand.is_dir():
            return cand
    return ROOT.parent / "shared" / "robots"


ROBOTS = _find_shared()


def stress_n(default: int) -> int:
    """Stress-test case count: ``ARMATURE_STRESS_N`` when set, else ``default``."""
    return int(os.environ.get("ARMATURE_STRESS_N", default))
