"""Test helpers: where the real robot files are, and the stress-test size."""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


# A verbatim copy of the project's shared robot files (sources and licences in
# tests/robots/SOURCES.md), so that a clean clone tests itself; ARMATURE_ROBOTS overrides.
ROBOTS = Path(os.environ.get("ARMATURE_ROBOTS", ROOT / "tests" / "robots"))


def stress_n(default: int) -> int:
    """Stress-test case count: ``ARMATURE_STRESS_N`` when set, else ``default``."""
    return int(os.environ.get("ARMATURE_STRESS_N", default))
