"""Single checks (``_kernels._single``): the convex-only kernel answers as the full one."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from armature.collision import _pack
from armature.collision._kernels import _single as K
from tests.collision._reference import PANDA, PANDA_SRDF, UR5, UR5_SRDF, tabletop_scene


@pytest.fixture(scope="module")
def scenes() -> dict[str, Any]:
    return {
        "panda": tabletop_scene(PANDA, PANDA_SRDF, "panda_link0"),
        "ur5": tabletop_scene(UR5, UR5_SRDF, "base_link"),
    }


def _configs(scene: Any, U: np.ndarray) -> np.ndarray:
    r = scene.robot
    lo, hi = np.maximum(r.lower, -np.pi), np.minimum(r.upper, np.pi)
    return np.ascontiguousarray(lo + U[:, : r.dof] * (hi - lo))


@settings(max_examples=12, deadline=None, derandomize=True)
@given(
    st.sampled_from(["panda", "ur5"]),
    hnp.arrays(np.float64, st.tuples(st.integers(1, 40), st.just(9)), elements=st.floats(0, 1)),
    st.sampled_from([0.0, 0.005, 0.03]),
)
def test_the_convex_check_answers_as_the_full_one_or_defers(
    scenes: dict[str, Any], name: str, U: np.ndarray, margin: float
) -> None:
    """Where no pair is left to triangles it is the full check; else it answers nothing."""
    scene = scenes[name]
    P, h, _ = scene._handled()
    dof = scene.robot.dof
    for q in _configs(scene, U):
        full = K.check_one(h, q, dof, margin)
        convex = K.check_convex(h, q, dof, margin)
        if convex == K.NEEDS_TRIANGLES:
            assert P.any_inexact  # only non-convex meshes are checked by triangles
        else:
            assert convex == full, (q, convex, full)


def test_a_scene_of_convex_shapes_takes_the_convex_check(scenes: dict[str, Any]) -> None:
    assert scenes["panda"]._handled()[2] is K.check_convex
    assert scenes["ur5"]._handled()[2] is K.check_one  # its meshes are not convex


def test_the_scene_asks_the_full_check_when_the_convex_one_defers(
    scenes: dict[str, Any], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The deferral is followed: a UR5 scene made to take the convex check answers the same."""
    ur5 = scenes["ur5"]
    Q = _configs(ur5, np.random.default_rng(4).uniform(0, 1, (120, 9)))
    expected = ur5.in_collision(Q)
    monkeypatch.setattr(_pack.Pack, "any_inexact", property(lambda self: False))
    fresh = tabletop_scene(UR5, UR5_SRDF, "base_link")
    assert fresh._handled()[2] is K.check_convex
    deferred = sum(K.check_convex(fresh._handled()[1], q, 6, 0.0) == K.NEEDS_TRIANGLES for q in Q)
    assert deferred > 0  # the fallback is exercised
    got = np.array([fresh.in_collision(q) for q in Q])
    np.testing.assert_array_equal(got, expected)
