import os

import pytest

import armature as am

STRESS = int(os.environ.get("ARMATURE_STRESS_N", "0"))


def n_samples(default: int) -> int:
    """Sample count: the default, or ARMATURE_STRESS_N when set."""
    return STRESS if STRESS > 0 else default


@pytest.fixture(scope="session")
def models():
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = am.models.get(name)
        return cache[name]

    return get
