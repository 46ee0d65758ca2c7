"""Scene: batched and single checks agree, check_path, and bad input named in our errors."""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armature as am
from armature._errors import FrameError, GeometryWarning, InputError, URDFError
from tests.collision._reference import IIWA, PANDA, PANDA_SRDF, pose, robot, tabletop


@pytest.fixture(scope="module")
def panda() -> Any:
    scene = am.Scene(robot(PANDA, PANDA_SRDF))
    for ob in tabletop(0.85):
        ob.add_to(scene)
    scene.allow("panda_link0", "table")
    return scene


@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.integers(0, 2**31 - 1), st.integers(1, 40))
def test_batch_is_per_row(panda: Any, seed: int, n: int) -> None:
    r = panda.robot
    Q = np.random.default_rng(seed).uniform(r.lower, r.upper, (n, r.dof))
    batch = panda.in_collision(Q)
    assert batch.shape == (n,) and batch.dtype == bool
    assert list(batch) == [panda.in_collision(q) for q in Q]
    # distance's sign says the same
    assert list(batch) == [bool(panda.distance(q) <= 0) for q in Q]


def _near_contact(scene: Any, Q: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Pairs of configurations either side of the margin's boundary (batch bisection)."""
    hit = scene.in_collision(Q, margin)
    lo, hi = Q[~hit][: min(4, (~hit).sum())], Q[hit][: min(4, hit.sum())]
    n = min(len(lo), len(hi))
    a, b = lo[:n].copy(), hi[:n].copy()
    for _ in range(32):
        m = 0.5 * (a + b)
        h = scene.in_collision(m, margin)
        a[~h], b[h] = m[~h], m[h]
    return np.vstack([a, b])


# [m] how near the margin a configuration's distance must be for the batch and the single
# check to answer it differently: 10x GJK's convergence tolerance (_gjk.TOL, 1e-9)
BOUNDARY = 1e-8


@settings(max_examples=12, deadline=None, derandomize=True)
@given(st.integers(0, 2**31 - 1), st.sampled_from([0.0, 1e-9, 0.004, 0.03]))
def test_single_calls_answer_as_the_batch(panda: Any, seed: int, margin: float) -> None:
    # the single path (one kernel call that poses, checks and validates q) against the
    # batch kernel and the tuple kernels, random and near-contact configurations
    from armature.collision._others import CellChecker

    r = panda.robot
    Q = np.random.default_rng(seed).uniform(r.lower, r.upper, (24, r.dof))
    Q = np.vstack([Q, _near_contact(panda, Q, margin)])
    batch = panda.in_collision(Q, margin)
    cell = CellChecker(panda)
    for q, b in zip(Q, batch, strict=True):
        single = panda.in_collision(q, margin)
        tuples = cell.first_hit(q, margin) is not None
        if single != b or tuples != b:
            # the batch poses its lanes in another order (equal to round-off), so only a
            # configuration GJK cannot tell from the margin's boundary may be answered
            # either way: within its convergence tolerance (1e-9, relative) of the margin
            assert abs(panda.distance(q) - margin) <= BOUNDARY, (q, margin, b, single, tuples)
    for q in Q:
        d = panda.distance(q)
        # every pair's distance (the tuple kernels contacts runs): their minimum
        assert abs(d - min(c.distance for c in panda.contacts(q, margin=10.0))) < 1e-12
        # the check's answer is the distance's, away from the boundary's rounding
        if abs(d - margin) > 1e-9:
            assert panda.in_collision(q, margin) == (d <= margin)
        pair = cell.first_hit(q, margin)
        assert pair is None or pair in panda.pairs


def test_single_call_input_forms(panda: Any) -> None:
    r = panda.robot
    Q = np.random.default_rng(5).uniform(r.lower, r.upper, (6, r.dof))
    want = panda.in_collision(Q)
    wide = np.repeat(Q, 2, axis=1)  # non-contiguous rows of the same values
    for k, q in enumerate(Q):
        ro = q.copy()
        ro.setflags(write=False)
        forms = [q, list(q), ro, wide[k, ::2], q.astype(np.float32).astype(np.float64)]
        assert [panda.in_collision(x) for x in forms[:4]] == [want[k]] * 4
        assert len({panda.distance(x) for x in forms[:4]}) == 1
    bad: list[Any] = [np.zeros(r.dof - 1), np.zeros(r.dof + 1), np.zeros((2, r.dof - 1))]
    for j in (0, r.dof - 1):
        for v in (np.nan, np.inf, -np.inf):
            x = Q[0].copy()
            x[j] = v
            bad.append(x)
    for x in bad:
        for f in (panda.in_collision, panda.distance):
            with pytest.raises(InputError) as e:
                f(x)
            assert e.value.argument == "q"
    for m in (np.nan, -1e-3, np.inf, "x"):
        with pytest.raises(InputError) as e:
            panda.in_collision(Q[0], m)
        assert e.value.argument == "margin"
    from armature.collision._others import CellChecker

    with pytest.raises(InputError):
        CellChecker(panda).first_hit(np.zeros(r.dof + 1), 0.0)


def test_other_robot_posed_each_time_it_moves(panda: Any) -> None:
    # another Panda 0.6 m along y, moved back and forth: one checker's answers are those of
    # a checker that posed it there once (a pose skipped for a move, or kept stale, would
    # answer for the wrong place)
    from armature.collision._others import CellChecker

    r = panda.robot
    rng = np.random.default_rng(11)
    T = pose((0.0, 0.6, 0.0))
    ck = CellChecker(panda, [("other", panda, T)])
    Q = rng.uniform(r.lower, r.upper, (60, r.dof))
    others = rng.uniform(r.lower, r.upper, (3, r.dof))
    seen = set()
    for q2 in [others[0], others[1], others[0].copy(), others[2], others[2]]:
        ck.set_other(0, q2)
        once = CellChecker(panda, [("other", panda, T)])
        once.set_other(0, q2.copy())
        got = [ck.first_hit(q, 0.0) for q in Q]
        assert got == [once.first_hit(q, 0.0) for q in Q]
        seen |= {g[1].split("/")[0] for g in got if g is not None}
    assert "other" in seen  # the other robot is in the way of some configurations
    with pytest.raises(InputError):
        ck.set_other(0, np.full(r.dof, np.nan))


def test_a_copy_checks_with_the_same_compiled_code(panda: Any) -> None:
    # a deep copy (a controller's planning scene) shares the immutable robot: its packed
    # arrays keep their types (no second compile of every check), and it is independent
    import copy

    from numba import typeof

    twin = copy.deepcopy(panda)
    assert twin.robot is panda.robot
    assert typeof(twin._packed().kernel_args()) == typeof(panda._packed().kernel_args())
    r = panda.robot
    Q = np.random.default_rng(4).uniform(r.lower, r.upper, (20, r.dof))
    assert [twin.in_collision(q) for q in Q] == list(panda.in_collision(Q))
    twin.add_sphere("extra", 0.3, pose((0.0, 0.0, 0.3)))  # around the base: always hit
    assert "extra" in twin.objects and "extra" not in panda.objects
    assert all(twin.in_collision(q) for q in Q)


def test_check_path(panda: Any) -> None:
    r = panda.robot
    Q = np.random.default_rng(3).uniform(r.lower, r.upper, (400, r.dof))
    hit = panda.in_collision(Q)
    free, bad = Q[~hit], Q[hit]
    got = panda.check_path(np.stack([free[0], bad[0]]), resolution=0.02)
    assert got is not None
    assert panda.in_collision(got.q)
    assert got.segment == 0 and 0.0 <= got.fraction <= 1.0
    assert (got.a, got.b) in panda.pairs
    # a free path: short steps between free configurations that the dense check clears
    q0 = free[0]
    for q1 in free[1:]:
        seg = q0 + np.linspace(0, 1, 200)[:, None] * (q1 - q0)
        if not panda.in_collision(seg).any():
            assert panda.check_path(np.stack([q0, q1]), resolution=0.005) is None
            break
    else:
        pytest.fail("no free straight path among the samples")


def test_bad_input_is_named(panda: Any, tmp_path: Path) -> None:
    with pytest.raises(FrameError) as e:
        panda.allow("panda_link3", "no_such_link")
    assert e.value.argument == "b" and e.value.frame == "no_such_link"
    with pytest.raises(InputError) as e2:
        panda.add_box("crate", size=(0.1, 0.1, 0.1), pose=np.ones((4, 4)))
    assert e2.value.argument == "pose"
    with pytest.raises(InputError) as e2:
        panda.add_sphere("crate", radius=0.1, pose="not a pose")
    assert e2.value.argument == "pose"
    missing = tmp_path / "fixture.stl"
    with pytest.raises(InputError) as e2:
        panda.add_mesh("fixture", missing, pose=np.eye(4))
    assert e2.value.argument == "path" and "fixture.stl" in str(e2.value)
    with pytest.raises(InputError) as e2:
        panda.in_collision(np.zeros(3))
    assert e2.value.argument == "q"
    assert "crate" not in panda.objects and "fixture" not in panda.objects


def test_srdf_naming_an_unknown_link(tmp_path: Path) -> None:
    srdf = tmp_path / "bad.srdf"
    srdf.write_text(
        '<robot name="panda"><disable_collisions link1="panda_link1" link2="panda_elbow" '
        'reason="Never"/></robot>'
    )
    with pytest.raises(URDFError) as e:
        am.Scene(robot(PANDA), srdf=srdf)
    assert "panda_elbow" in str(e.value)


def test_missing_urdf_mesh_warns_and_falls_back_to_capsules() -> None:
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        scene = am.Scene(robot(IIWA))
    geo = [w.message for w in got if isinstance(w.message, GeometryWarning)]
    missing = [w for w in geo if w.uri is not None]
    assert missing and all(w.uri.endswith(".stl") for w in missing)
    assert {w.link for w in missing} >= {"link_1", "link_7"}
    assert any("capsules" in w.consequence for w in geo)
    assert scene.links and all(
        s.source == "stick capsule" for n in scene.links for s in scene.shapes(n)
    )


def test_offset_collision_origin_is_not_culled() -> None:
    urdf = """<robot name="r"><link name="a"/><link name="b"><collision>
      <origin xyz="0 0 0.5"/><geometry><sphere radius="0.05"/></geometry></collision></link>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"""
    scene = am.Scene(am.Robot.from_urdf_string(urdf))
    scene.add_sphere("ball", radius=0.05, pose=pose((0, 0, 0.5)))  # concentric
    assert scene.distance(np.zeros(1)) < 0
    assert scene.in_collision(np.zeros(1))
