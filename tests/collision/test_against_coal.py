"""The scene against Pinocchio + coal on the URDFs' own collision meshes (Panda, UR5, a 7R).

Same URDF, same mesh folder, same obstacles (built independently on each side), same
checked pairs (``scene.pairs``), random configurations within the limits. The contract:

* no missed collision: every pair coal finds in contact is one of ours;
* no false collision beyond what the geometry explains: a pair we call in contact and coal
  does not is either closer than the hulls' reach beyond their meshes (Panda: a convex mesh
  is checked as its hull, :func:`hull_excess`) or one shape wholly inside the other (coal's
  triangle checks see surfaces only; the winding number confirms it independently);
* distances within 1e-3 m of coal's while apart, and never above coal's (a hull holds its
  mesh), below it by at most the two hulls' excess.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pytest

pytest.importorskip("pinocchio")
pytest.importorskip("coal")

import armature as am  # noqa: E402
from armature._errors import GeometryWarning  # noqa: E402
from tests.collision._reference import (  # noqa: E402
    IIWA,
    NUMERIC,
    PANDA,
    PANDA_SRDF,
    UR5,
    UR5_SRDF,
    UR5_UPPERARM,
    Obstacle,
    PinReference,
    hull_excess,
    pose,
    robot,
    tabletop,
    winding_number,
)

N_CONFIGS = 150  # per robot; ~0.3 s of coal per robot for the contacts, ~1 s for distances
DISTANCE_CONTRACT = 1e-3  # [m] the agreement with coal


class Case:
    """One robot's scene and its Pinocchio reference."""

    def __init__(self, urdf: Any, srdf: Any, base: str, extra: list[Obstacle]) -> None:
        self.robot = robot(urdf, srdf)
        self.scene = am.Scene(self.robot)
        self.obstacles = tabletop(0.85) + extra
        for ob in self.obstacles:
            ob.add_to(self.scene)
        # the arm's base stands on the table
        self.scene.allow(base, "table")
        self.ref = PinReference(urdf, self.scene, self.obstacles)
        self.excess = {
            n: max(hull_excess(s) for s in self.scene.shapes(n))
            for n in (*self.scene.links, *self.scene.objects)
        }
        rng = np.random.default_rng(20)
        self.Q = rng.uniform(self.robot.lower, self.robot.upper, (N_CONFIGS, self.robot.dof))

    def slack(self, a: str, b: str) -> float:
        """How far apart (coal) a pair may be and still touch as hulls."""
        return self.excess[a] + self.excess[b] + NUMERIC


@pytest.fixture(scope="module", params=["panda", "ur5"])
def case(request: pytest.FixtureRequest) -> Case:
    if request.param == "panda":
        return Case(PANDA, PANDA_SRDF, "panda_link0", [])
    # the UR5's meshes are not convex; so is the obstacle mesh added to its scene
    mesh = Obstacle(
        "arm_part", "mesh", (1.0,), pose((0.35, 0.3, 0.1), (0, 1.2, 0)), str(UR5_UPPERARM)
    )
    return Case(UR5, UR5_SRDF, "base_link", [mesh])


def test_the_same_link_frames(case: Case) -> None:
    # the two sides pose the same geometry: our FK against Pinocchio's frame placements
    pin, ref = case.ref.pin, case.ref
    for q in case.Q[:10]:
        pin.framesForwardKinematics(ref.model, ref.data, ref.q(q))
        ours = case.robot.fk_all(q)
        for name in case.scene.links:
            T = ref.data.oMf[ref.model.getFrameId(name)].homogeneous
            np.testing.assert_allclose(ours[name], T, atol=1e-9, err_msg=name)


def test_meshes_are_checked_as_the_urdf_says(case: Case) -> None:
    # the Panda's collision meshes count as convex (their hulls reach < 1 mm beyond them),
    # the UR5's do not (centimetres): those are decided by their triangles
    meshes = [s for n in case.scene.links for s in case.scene.shapes(n) if s.hull is not None]
    assert meshes
    if case.robot.name == "panda":
        assert all(s.exact for s in meshes)
        assert max(case.excess.values()) < DISTANCE_CONTRACT / 2
    else:
        assert not any(s.exact for s in meshes)


def _inside(case: Case, a: str, b: str, q: np.ndarray) -> bool:
    """Whether some shape of b lies inside a shape of a (independently of the scene)."""
    import trimesh

    case.ref.collisions(q)
    where = case.ref.placements()
    for Ta, sa in zip(where[a], case.scene.shapes(a), strict=True):
        for Tb, sb in zip(where[b], case.scene.shapes(b), strict=True):
            local = sb.mesh[0] if sb.mesh is not None else sb.hull
            centre = Tb[:3, 3] if local is None else Tb[:3, :3] @ local.mean(axis=0) + Tb[:3, 3]
            p = Ta[:3, :3].T @ (centre - Ta[:3, 3])
            if sa.mesh is not None:
                if winding_number(p, *sa.mesh) > 0.5:
                    return True
            elif sa.hull is not None:
                if trimesh.convex.convex_hull(sa.hull).contains([p])[0]:
                    return True
    return False


def test_no_missed_collision_no_unexplained_one(case: Case) -> None:
    ours = case.scene.in_collision(case.Q)
    missed, contained, near = 0, 0, 0
    for k, q in enumerate(case.Q):
        mine = {(c.a, c.b) for c in case.scene.contacts(q)}
        assert ours[k] == bool(mine), k
        theirs = case.ref.collisions(q)
        assert theirs <= mine, (k, theirs - mine)
        missed += len(theirs - mine)
        extra = mine - theirs
        if extra:
            d = case.ref.distances(q)
            for a, b in extra:
                if d[a, b] <= case.slack(a, b):
                    near += 1
                    continue
                # one inside the other, which coal's surface checks do not see
                assert _inside(case, a, b, q) or _inside(case, b, a, q), (k, a, b, d[a, b])
                contained += 1
    assert missed == 0
    # both answers occur, or the comparison shows nothing
    assert 0.1 * len(ours) < ours.sum() < 0.9 * len(ours)


def test_distances_agree_while_apart(case: Case) -> None:
    free = case.Q[~case.scene.in_collision(case.Q)][:60]
    assert len(free) >= 20
    worst = 0.0
    for q in free:
        theirs = case.ref.distances(q)
        ours = {(c.a, c.b): c.distance for c in case.scene.contacts(q, margin=100.0)}
        assert set(ours) == set(theirs)
        for (a, b), d in theirs.items():
            # a hull holds its mesh: never farther than coal, closer by its excess at most
            assert ours[a, b] <= d + NUMERIC, (a, b)
            assert d - ours[a, b] <= case.slack(a, b), (a, b)
            worst = max(worst, abs(d - ours[a, b]))
        assert abs(case.scene.distance(q) - min(theirs.values())) <= DISTANCE_CONTRACT
    assert worst <= DISTANCE_CONTRACT


# ---------------------------------------------------------------------------- a 7R on sticks
@pytest.fixture(scope="module")
def iiwa() -> tuple[Any, PinReference]:
    # the iiwa's URDF names meshes that are not shipped: the scene checks stick capsules,
    # which Pinocchio gets as the same coal capsules on the same frames
    import coal
    import pinocchio as pin

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GeometryWarning)
        r = robot(IIWA)
        scene = am.Scene(r)
    obstacles = tabletop(1.0)
    for ob in obstacles:
        ob.add_to(scene)
    scene.allow(scene.links[0], "table")
    ref = PinReference.__new__(PinReference)
    ref.pin = pin
    ref.model = pin.buildModelFromUrdf(str(IIWA))
    ref.gmodel = pin.GeometryModel()
    ref.owner = []
    for link in scene.links:
        fid = ref.model.getFrameId(link)
        frame = ref.model.frames[fid]
        for s in scene.shapes(link):
            assert s.source == "stick capsule"
            g = coal.Capsule(s.radius, 2 * s.params[0])
            M = frame.placement * pin.SE3(s.T)
            ref.gmodel.addGeometryObject(
                pin.GeometryObject(f"{link}_{len(ref.owner)}", frame.parentJoint, fid, M, g)
            )
            ref.owner.append(link)
    for ob in obstacles:
        ref.gmodel.addGeometryObject(
            pin.GeometryObject(ob.name, 0, 0, pin.SE3(ob.T), ob.coal_geometry())
        )
        ref.owner.append(ob.name)
    ref.pair_names = []
    for a, b in scene.pairs:
        for i, na in enumerate(ref.owner):
            for j, nb in enumerate(ref.owner):
                if na == a and nb == b:
                    ref.gmodel.addCollisionPair(pin.CollisionPair(i, j))
                    ref.pair_names.append((a, b))
    ref.finish()
    ref.qmap, ref.qoff = np.eye(r.dof), np.zeros(r.dof)
    return scene, ref


def test_7r_sticks_and_primitives_agree_with_coal(iiwa: tuple[Any, PinReference]) -> None:
    scene, ref = iiwa
    r = scene.robot
    Q = np.random.default_rng(7).uniform(r.lower, r.upper, (200, r.dof))
    ours = scene.in_collision(Q)
    assert 0 < ours.sum() < len(Q)
    for k, q in enumerate(Q):
        mine = {(c.a, c.b) for c in scene.contacts(q)}
        theirs = ref.collisions(q)
        # all primitives: exact on both sides, so the same answer up to round-off
        assert mine == theirs or all(abs(ref.distances(q)[p]) <= NUMERIC for p in mine ^ theirs), (
            k,
            mine ^ theirs,
        )
        if not ours[k]:
            d = ref.distances(q)
            assert abs(scene.distance(q) - min(d.values())) <= NUMERIC
