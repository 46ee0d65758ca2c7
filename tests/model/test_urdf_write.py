"""URDF writer: parse -> write -> parse is the identity, for real robots and random ones."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from armature.model._description import (
    Box,
    Calibration,
    Capsule,
    Collision,
    Cylinder,
    Description,
    Dynamics,
    Inertial,
    Joint,
    JointLimits,
    Link,
    Material,
    Mesh,
    Mimic,
    SafetyController,
    Sphere,
    Visual,
    readonly,
)
from armature.model._urdf_parse import load_urdf, parse_urdf, rpy_to_matrix
from armature.model._urdf_write import matrix_to_rpy, write_urdf
from tests._shared import ROBOTS, assert_same  # noqa: E402

ALL_URDFS = sorted(
    [*ROBOTS.glob("*.urdf"), ROBOTS / "r2d2_pybullet/r2d2.urdf"]
    + [ROBOTS / "xacro/r2d2_macroed.expanded.urdf", *ROBOTS.glob("urdfdom/valid/*.urdf")]
)


def same(a: Description, b: Description) -> None:
    """assert_same, apart from the warnings (they name the file and line they came from)."""
    assert_same(dataclasses.replace(a, warnings=()), dataclasses.replace(b, warnings=()))


@pytest.mark.parametrize("path", ALL_URDFS, ids=lambda p: str(p.relative_to(ROBOTS)))
def test_shared_robot_round_trip(path):
    d = load_urdf(path)
    text = write_urdf(d)
    d2 = parse_urdf(text)
    same(d, d2)
    assert [w.reason for w in d.warnings] == [w.reason for w in d2.warnings]
    assert write_urdf(d2) == text  # and the writer's output is a fixed point


def test_rpy_round_trip_including_gimbal_lock():
    rng = np.random.default_rng(42)
    for rpy in [*rng.uniform(-np.pi, np.pi, (200, 3)), (0.3, np.pi / 2, -1.0), (1, -np.pi / 2, 2)]:
        R = rpy_to_matrix(*rpy)
        np.testing.assert_allclose(rpy_to_matrix(*matrix_to_rpy(R)), R, atol=1e-12)


def test_unbounded_revolute_written_with_infinite_limit():
    d = Description("r", (Link("a"), Link("b")), (Joint("j", "revolute", "a", "b"),))
    lim = parse_urdf(write_urdf(d)).joints[0].limits
    assert lim == JointLimits()


def test_special_characters_escaped():
    name = "a\"<&>'\n\tb"
    d = Description(name, (Link(name),), ())
    assert parse_urdf(write_urdf(d)).name == name


# ---- random valid descriptions -----------------------------------------------------------
finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
pos = st.floats(0, 1e3, allow_nan=False, allow_infinity=False)
rate = st.floats(1e-6, 1e3, allow_nan=False, allow_infinity=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False)
# XML-safe names, markup characters and non-ASCII included; not whitespace-only (refused).
names = st.text("ab_-.<&\"' \u00e9\u4e2d", min_size=1, max_size=6).filter(str.strip)


@st.composite
def origins(draw):
    if draw(st.booleans()):
        return readonly(np.eye(4))
    T = np.eye(4)
    T[:3, :3] = rpy_to_matrix(draw(angle), draw(angle), draw(angle))
    T[:3, 3] = [draw(finite) for _ in range(3)]
    return readonly(T)


@st.composite
def axes(draw):
    v = np.array([draw(st.floats(-1, 1)) for _ in range(3)])
    if np.linalg.norm(v) < 1e-3:
        v = np.array([0.0, 0.0, 1.0])
    return readonly(v / np.linalg.norm(v))


geometries = st.one_of(
    st.builds(Box, st.tuples(pos, pos, pos)),
    st.builds(Cylinder, pos, pos),
    st.builds(Capsule, pos, pos),
    st.builds(Sphere, pos),
    st.builds(
        Mesh,
        st.sampled_from(["package://p/a.stl", "m.dae", "file:///x.obj"]),
        st.tuples(finite, finite, finite),
    ),
)
colors = st.tuples(*[st.floats(0, 1)] * 4)


@st.composite
def inertials(draw):
    p = np.array([draw(st.floats(0.01, 10)) for _ in range(3)])  # principal moments
    p = np.sort(p)
    p[2] = min(p[2], p[0] + p[1])  # triangle inequality
    R = rpy_to_matrix(draw(angle), draw(angle), draw(angle))
    return Inertial(draw(pos), draw(origins()), readonly(R @ np.diag(p) @ R.T))


@st.composite
def descriptions(draw):
    n = draw(st.integers(1, 6))
    link_names = [f"l{i}" for i in range(n)]
    materials = (Material("gm", draw(colors)),) if draw(st.booleans()) else ()
    links = []
    for ln in link_names:
        visuals = tuple(
            Visual(
                draw(geometries),
                draw(origins()),
                draw(
                    st.one_of(
                        st.none(),
                        st.builds(Material, st.just("im"), colors),
                        st.just(materials[0]) if materials else st.none(),
                    )
                ),
                draw(st.one_of(st.none(), names)),
            )
            for _ in range(draw(st.integers(0, 2)))
        )
        collisions = tuple(
            Collision(draw(geometries), draw(origins()), draw(st.one_of(st.none(), names)))
            for _ in range(draw(st.integers(0, 2)))
        )
        inertial = draw(st.one_of(st.none(), inertials()))
        links.append(Link(ln, inertial, visuals, collisions))
    # inline material "im" must read back the same everywhere: one colour per robot
    im = Material("im", draw(colors))
    links = [
        dataclasses.replace(
            lk,
            visuals=tuple(
                dataclasses.replace(v, material=im)
                if v.material is not None and v.material.name == "im"
                else v
                for v in lk.visuals
            ),
        )
        for lk in links
    ]
    joints = []
    version12 = draw(st.booleans())
    for i in range(1, n):
        jtype = draw(
            st.sampled_from(["revolute", "continuous", "prismatic", "fixed", "floating", "planar"])
        )
        lim = None
        if jtype in ("revolute", "prismatic") or draw(st.booleans()):
            lo, hi = sorted([draw(finite), draw(finite)])
            if jtype == "continuous":
                lo, hi = -math.inf, math.inf
            acc = draw(rate) if version12 and draw(st.booleans()) else math.inf
            # a rate of 0 is URDF's "not given" and reads back as inf: draw > 0 or inf
            lim = JointLimits(lo, hi, draw(st.one_of(rate, st.just(math.inf))),
                              draw(st.one_of(rate, st.just(math.inf))), acc)  # fmt: skip
        mimic = None
        if joints and draw(st.booleans()):
            mimic = Mimic(
                draw(st.sampled_from([j.name for j in joints])), draw(finite), draw(finite)
            )
        joints.append(
            Joint(
                f"j{i}",
                jtype,
                link_names[draw(st.integers(0, i - 1))],
                link_names[i],
                draw(origins()),
                readonly([1.0, 0, 0]) if jtype == "floating" else draw(axes()),
                lim,
                mimic,
                draw(st.one_of(st.none(), st.builds(Dynamics, finite, finite))),
                draw(
                    st.one_of(
                        st.none(),
                        st.builds(
                            Calibration, st.one_of(st.none(), finite), st.one_of(st.none(), finite)
                        ),
                    )
                ),
                draw(
                    st.one_of(
                        st.none(), st.builds(SafetyController, finite, finite, finite, finite)
                    )
                ),
            )
        )
    needs11 = any(
        isinstance(g.geometry, Capsule) for lk in links for g in (*lk.visuals, *lk.collisions)
    )
    version = "1.2" if version12 else ("1.1" if needs11 else "1.0")
    return Description(draw(names), tuple(links), tuple(joints), materials, version=version)


@settings(
    max_examples=int(__import__("os").environ.get("HYP_N", "150")),
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(descriptions())
def test_random_description_round_trip(d):
    same(d, parse_urdf(write_urdf(d)))
