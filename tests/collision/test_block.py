"""Block checks (``_kernels._block``): lanes decided by spheres answer as the exact check."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import armature as am
from tests.collision._reference import PANDA, PANDA_SRDF, UR5, UR5_SRDF, robot, tabletop


def _scene(urdf: Any, srdf: Any, base: str) -> Any:
    scene = am.Scene(robot(urdf, srdf))
    for ob in tabletop(0.85):
        ob.add_to(scene)
    scene.allow(base, "table")
    # a point cloud where the arms reach (sphere shapes: the spheres decide them too)
    xyz = np.random.default_rng(1).uniform((0.2, -0.5, 0.05), (0.7, 0.5, 0.6), (40, 3))
    scene.add_points("cloud", xyz, radius=0.01)
    return scene


@pytest.fixture(scope="module")
def scenes() -> dict[str, Any]:
    return {
        "panda": _scene(PANDA, PANDA_SRDF, "panda_link0"),
        "ur5": _scene(UR5, UR5_SRDF, "base_link"),
    }


def _near_contact(scene: Any, Q: np.ndarray, margin: float) -> np.ndarray:
    # configurations either side of the margin's boundary, by bisection with single checks
    hit = np.array([scene.in_collision(q, margin) for q in Q])
    a, b = Q[~hit][:3], Q[hit][:3]
    n = min(len(a), len(b))
    a, b = a[:n].copy(), b[:n].copy()
    for _ in range(24):
        m = 0.5 * (a + b)
        h = np.array([scene.in_collision(q, margin) for q in m], dtype=bool)
        a[~h], b[h] = m[~h], m[h]
    return np.vstack([a, b])


@settings(max_examples=16, deadline=None, derandomize=True)
@given(
    st.sampled_from(["panda", "ur5"]),
    hnp.arrays(np.float64, st.tuples(st.integers(1, 48), st.just(9)), elements=st.floats(0, 1)),
    st.sampled_from([0.0, 1e-9, 0.005, 0.03]),
)
def test_block_answers_as_the_per_configuration_check(
    scenes: dict[str, Any], name: str, U: np.ndarray, margin: float
) -> None:
    # every lane of the batch (decided by spheres, or exactly for the pairs they left open)
    # against one single exact check per configuration: random and near-contact rows, a
    # block's spare lanes (N not a multiple of LANES) included
    scene = scenes[name]
    r = scene.robot
    Q = r.lower + U[:, : r.dof] * (r.upper - r.lower)  # 9 columns: as many as any arm's dof
    Q = np.vstack([Q, _near_contact(scene, Q, margin)])
    want = [scene.in_collision(q, margin) for q in Q]
    got = scene.in_collision(Q, margin)
    assert got.dtype == bool and got.shape == (len(Q),)
    bad = np.flatnonzero(got != np.array(want, dtype=bool))
    assert bad.size == 0, (name, margin, Q[bad[:3]])


def test_spheres_decide_most_lanes_both_ways(scenes: dict[str, Any]) -> None:
    # the fast path is the one taken: most configurations are decided by the spheres, in
    # contact and free, and their answers are the exact check's
    from armature.collision._kernels import _block

    scene = scenes["panda"]
    r = scene.robot
    Q = np.random.default_rng(0).uniform(r.lower, r.upper, (64, r.dof))
    P = scene._packed()
    hit_lanes, open_lanes = _block.decided(P.kernel_args(), P.block_args(), Q, 0.0)
    want = np.array([scene.in_collision(q) for q in Q])
    decided_free = ~hit_lanes & ~open_lanes
    assert hit_lanes.sum() >= 8 and decided_free.sum() >= 24, (hit_lanes.sum(), decided_free.sum())
    assert want[hit_lanes].all() and not want[decided_free].any()


def test_an_open_lane_poses_what_its_exact_steps_read(scenes: dict[str, Any]) -> None:
    # the exact check of an open lane reads the poses _load_rows wrote from the block's FK
    # for its open rows only: with the robot's rows of the pack's work arrays poisoned
    # (NaN), the answers must still be the single checks', contacts by GJK among them,
    # and what a lane wrote must be what pose_robot writes (to round-off)
    from armature.collision._kernels import _block

    for scene in scenes.values():
        r = scene.robot
        P = scene._packed()
        S, B = P.kernel_args(), P.block_args()
        Q = np.random.default_rng(2).uniform(r.lower, r.upper, (256, r.dof))
        _, left = _block.decided(S, B, Q, 0.0)
        Qo = np.ascontiguousarray(Q[left])
        want = np.array([scene.in_collision(q) for q in Qo])
        assert want.sum() >= 4 and (~want).sum() >= 4, want.sum()  # GJK decides both ways
        rows = (P.W_ob, P.W_sh, P.W_px, P.c_sh, P.c_ob)
        n_rs = int(P.ob_i[P.n_robot - 1, 1] + P.ob_i[P.n_robot - 1, 2])
        n_rows = (P.n_robot, n_rs, n_rs, n_rs, P.n_robot)
        for q in (Qo, Qo[:1]):
            for a, n in zip(rows, n_rows, strict=True):
                a[:n] = np.nan
            status = np.empty(len(q), dtype=np.int64)
            _block.check_block(S, B, q, 0.0, status)
            assert np.array_equal(status == _block.HIT, want[: len(q)])
        got = [a.copy() for a in rows]
        scene._pose(P, Qo[0])
        for a, b, n in zip(got, rows, n_rows, strict=True):
            wrote = ~np.isnan(a[:n])
            assert wrote.any()
            np.testing.assert_allclose(a[:n][wrote], b[:n][wrote], rtol=0, atol=1e-12)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    hnp.arrays(
        np.float64,
        st.integers(1, 24),
        elements=st.one_of(
            st.floats(-10, 10),
            st.floats(-1e5, 1e5),
            st.floats(allow_nan=False, allow_infinity=False),
            st.sampled_from([0.0, -0.0, np.pi / 4, np.pi / 2, -np.pi, 1e5, -1e5]),
        ),
    )
)
def test_the_lanes_sincos_is_libms_to_round_off(x: np.ndarray) -> None:
    # the block's FK uses its own vectorised sin and cos: within 4e-16 of libm's (the
    # covers' padding, 1e-12 m and up, is what it must stay far below)
    import math

    from armature.collision._kernels import _block

    cs, sn = np.empty_like(x), np.empty_like(x)
    _block.sincos(x, cs, sn)
    assert np.abs(cs - [math.cos(v) for v in x]).max() <= 4e-16
    assert np.abs(sn - [math.sin(v) for v in x]).max() <= 4e-16


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_a_corpus_of_random_configurations_answers_as_singles(
    scenes: dict[str, Any], name: str
) -> None:
    # rarer decisions (a finger's box against a link, by the spheres inside the link)
    # need more configurations than the property test draws: 4,000 cost ~0.1 s
    scene = scenes[name]
    r = scene.robot
    Q = np.random.default_rng(5).uniform(r.lower, r.upper, (4000, r.dof))
    for margin in (0.0, 0.03):
        want = np.array([scene.in_collision(q, margin) for q in Q])
        bad = np.flatnonzero(scene.in_collision(Q, margin) != want)
        assert bad.size == 0, (name, margin, Q[bad[:3]])
