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
