"""Shared fixtures."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests._shared import ROBOTS


@pytest.fixture(scope="session")
def robots_dir() -> Path:
    """The real robot files (tests/robots, a verbatim copy of the shared set)."""
    return ROBOTS
