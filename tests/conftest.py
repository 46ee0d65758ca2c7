"""Shared fixtures."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests._shared import ROBOTS


@pytest.fixture(scope="session")
def robots_dir() -> Path:
    if not ROBOTS.is_dir():
        pytest.skip(f"shared robot files not found at {ROBOTS} (set ARMATURE_ROBOTS)")
    return ROBOTS
