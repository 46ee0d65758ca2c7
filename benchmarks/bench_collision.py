"""Collision benchmark: armature's Scene vs Pinocchio + coal and python-fcl, one run.

Same URDF collision meshes (Panda: convex, checked as hulls; UR5: non-convex, decided by
triangles: ours after sphere covers and trees, coal's by its OBB/RSS trees), the same five
primitives (a table, a ball, a post, a shelf, a pipe), the same checked pairs
(``scene.pairs``), the same random configurations within the limits. For each robot it
measures

* check throughput, configurations per second, self + scene, answer "any contact?":
  armature ``scene.in_collision(Q)`` on an (N, dof) batch (the block checks), the exact
  per-configuration kernel it used before (``_scene.check_batch``), and
  ``scene.in_collision(q)`` one call at a time (the single call's overhead);
  Pinocchio ``updateGeometryPlacements`` + ``computeCollisions`` (stop at the first
  contact) per configuration; python-fcl ``fcl.collide`` per pair, its
  placements from ``robot.fk_all`` (python-fcl has no kinematics);
* the minimum distance of one configuration per call: ``scene.distance(q)`` vs Pinocchio's
  ``computeDistances`` (the minimum by the pair index it returns), on N/5 configurations;
* agreement: configurations where coal finds a contact we do not (missed), where we find
  one coal does not (extra: a hull's reach, under 0.4 mm on the Panda, or one shape inside
  another, which coal's surface checks do not see), and the largest |distance - coal's| on
  the free configurations.

Timing: each repeat runs every method once on the same configurations, order rotated; the
table gives the best repeat (the least disturbed) and ratios to armature's batch. Times are
the calling thread's CPU time (``time.thread_time``; every method runs on that one thread):
on a shared machine, time the thread spends preempted by other work is not counted, which
wall-clock best-of-N under load counted unevenly (a peer's 0.1-0.5 s repeat is preempted
more often than our 5 ms one).

    python benchmarks/bench_collision.py                 # a minute or two
    python benchmarks/bench_collision.py --quick         # smoke
    python benchmarks/bench_collision.py --out benchmarks/results/collision.md
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(ROOT))
from _env import environment, markdown_env  # noqa: E402

import armature as am  # noqa: E402
from tests.collision._reference import (  # noqa: E402  (the tests' Pinocchio twin)
    PANDA,
    PANDA_SRDF,
    UR5,
    UR5_SRDF,
    PinReference,
    tabletop,
)

RESULTS = Path(__file__).resolve().parent / "results" / "collision.md"


def _fcl_side(scene: Any, ref: PinReference) -> Any:
    """A python-fcl check of the same geometry (the meshes from Pinocchio's coal models)."""
    try:
        import fcl  # type: ignore[import-not-found]
    except ImportError:
        return None
    import coal

    geoms: list[tuple[str, Any, np.ndarray, bool]] = []
    for i, g in enumerate(ref.gmodel.geometryObjects):
        c = g.geometry
        if isinstance(c, coal.BVHModelBase):
            import trimesh

            mesh = trimesh.load(g.meshPath, force="mesh")
            v = np.asarray(mesh.vertices, dtype=np.float64) * np.asarray(g.meshScale)
            t = np.asarray(mesh.faces, dtype=np.int32)
            m = fcl.BVHModel()
            m.beginModel(len(v), len(t))
            m.addSubModel(v, t)
            m.endModel()
            f = m
        elif isinstance(c, coal.Box):
            f = fcl.Box(*(2 * np.asarray(c.halfSide)))
        elif isinstance(c, coal.Sphere):
            f = fcl.Sphere(c.radius)
        elif isinstance(c, coal.Cylinder):
            f = fcl.Cylinder(c.radius, 2 * c.halfLength)
        elif isinstance(c, coal.Capsule):
            f = fcl.Capsule(c.radius, 2 * c.halfLength)
        else:
            raise TypeError(type(c))
        owner = ref.owner[i]
        world = owner in scene.objects
        # the geometry's pose in its link's frame (Pinocchio's placement is in the joint's)
        geoms.append(
            (owner, fcl.CollisionObject(f, fcl.Transform()), g.placement.homogeneous, world)
        )
    frame_of_joint = {}
    for i, g in enumerate(ref.gmodel.geometryObjects):
        if not geoms[i][3]:
            fr = ref.model.frames[g.parentFrame]
            frame_of_joint[i] = np.linalg.inv(fr.placement.homogeneous) @ g.placement.homogeneous
    for _, obj, T, world in geoms:
        if world:
            obj.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
    pairs = [(p.first, p.second) for p in ref.gmodel.collisionPairs]
    robot = scene.robot

    def check(q: np.ndarray) -> bool:
        frames = robot.fk_all(q)
        for i, (owner, obj, _, world) in enumerate(geoms):
            if not world:
                T = frames[owner] @ frame_of_joint[i]
                obj.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
        req, res = fcl.CollisionRequest(), fcl.CollisionResult()
        for i, j in pairs:
            if fcl.collide(geoms[i][1], geoms[j][1], req, res):
                return True
        return False

    return check


def run(name: str, urdf: Path, srdf: Path, base: str, n: int, repeats: int) -> dict[str, Any]:
    robot = am.Robot.from_urdf(urdf, srdf=srdf, package_roots=[ROOT / "tests/robots/packages"])
    scene = am.Scene(robot)
    obstacles = tabletop(0.85)
    for ob in obstacles:
        ob.add_to(scene)
    scene.allow(base, "table")
    ref = PinReference(urdf, scene, obstacles)
    pin = ref.pin
    Q = np.random.default_rng(0).uniform(robot.lower, robot.upper, (n, robot.dof))
    Qp = [ref.q(q) for q in Q]
    fcl_check = _fcl_side(scene, ref)

    def ours_batch() -> Any:
        return scene.in_collision(Q)

    def ours_single() -> Any:
        return np.array([scene.in_collision(q) for q in Q])

    from armature.collision._kernels import _block
    from armature.collision._kernels import _scene as K

    P = scene._packed()
    Qc = np.ascontiguousarray(Q)
    status = np.empty(n, dtype=np.int64)

    def ours_loop() -> Any:
        # the exact per-configuration kernel the batch used before the block checks
        K.check_batch(P.kernel_args(), Qc, 0.0, status)
        return status == K.HIT

    def pinocchio() -> Any:
        return _pin_collisions(ref, Qp)

    def fcl_loop() -> Any:
        return np.array([fcl_check(q) for q in Q])

    methods = {
        "armature batch": ours_batch,
        "armature per-config kernel": ours_loop,
        "armature single": ours_single,
        "pinocchio+coal": pinocchio,
    }
    if fcl_check is not None:
        methods["python-fcl"] = fcl_loop
    answers = {k: f() for k, f in methods.items()}  # warm-up and answers
    best = _best_times(methods, repeats)
    # near contact: configurations bisected to within 1e-3 rad (max norm) of a change of
    # the answer, both sides kept (where planners' edge checks and shortcuts spend their
    # time, and where culls decide least)
    Qn = np.ascontiguousarray(_near_contact(scene, Q, answers["armature batch"], n // 5))
    Qnp = [ref.q(q) for q in Qn]

    def ours_batch_near() -> Any:
        return scene.in_collision(Qn)

    def pinocchio_near() -> Any:
        return _pin_collisions(ref, Qnp)

    near_methods = {"armature batch": ours_batch_near, "pinocchio+coal": pinocchio_near}
    near_answers = {k: f() for k, f in near_methods.items()}
    near_best = _best_times(near_methods, repeats)
    # how many configurations the block checks' spheres decide (the rest: exact, per pair)
    by_spheres_hit, left_open = _block.decided(P.kernel_args(), P.block_args(), Qc, 0.0)
    # the minimum distance of one configuration per call (no batch form on either side)
    Qd, Qdp = Q[: max(1, n // 5)], Qp[: max(1, n // 5)]

    def ours_distance() -> Any:
        return [scene.distance(q) for q in Qd]

    def pinocchio_distance() -> Any:
        out = []
        for qp in Qdp:
            k = pin.computeDistances(ref.model, ref.data, ref.gmodel, ref.gdata, qp)
            out.append(ref.gdata.distanceResults[k].min_distance)
        return out

    dist_methods = {
        "armature distance(q)": ours_distance,
        "pinocchio computeDistances": pinocchio_distance,
    }
    for f in dist_methods.values():
        f()  # warm-up
    dist_best = _best_times(dist_methods, max(2, repeats // 2))
    # agreement with coal, pair by pair
    missed = extra = 0
    for q in Q:
        mine = {(c.a, c.b) for c in scene.contacts(q)}
        theirs = ref.collisions(q)
        missed += bool(theirs - mine)
        extra += bool(mine - theirs)
    free = Q[~answers["armature batch"]][:100]
    err = max(abs(scene.distance(q) - min(ref.distances(q).values())) for q in free)
    return {
        "robot": name,
        "n": n,
        "pairs": len(scene.pairs),
        "colliding": int(answers["armature batch"].sum()),
        "rate": {k: n / best[k] for k in methods},
        "dist_us": {k: dist_best[k] / len(Qd) * 1e6 for k in dist_methods},
        "n_dist": len(Qd),
        "same": {k: bool(np.array_equal(answers[k], answers["armature batch"])) for k in methods},
        "missed": missed,
        "extra": extra,
        "dist_err": err,
        "n_free": len(free),
        "fcl": fcl_check is not None,
        "spheres_hit": int(by_spheres_hit.sum()),
        "spheres_free": int((~by_spheres_hit & ~left_open).sum()),
        "n_near": len(Qn),
        "near_colliding": int(near_answers["armature batch"].sum()),
        "near_rate": {k: len(Qn) / near_best[k] for k in near_methods},
        # coal's mesh check reports contact within ~1e-6 m of touching: a bisected
        # configuration may sit that close, so the answers are compared, not required equal
        "near_same": int(np.sum(near_answers["armature batch"] == near_answers["pinocchio+coal"])),
    }


def _best_times(methods: dict[str, Any], repeats: int) -> dict[str, float]:
    """Each method's least thread CPU time [s] over the repeats, their order rotated each
    repeat (load on a shared machine hits them alike)."""
    best = {k: np.inf for k in methods}
    names = list(methods)
    for r in range(repeats):
        for k in names[r % len(names) :] + names[: r % len(names)]:
            t = time.thread_time()
            methods[k]()
            best[k] = min(best[k], time.thread_time() - t)
    return best


def _pin_collisions(ref: PinReference, Qp: list[Any]) -> np.ndarray:
    """Pinocchio's answer per configuration: placements, then ``computeCollisions`` stopping
    at the first contact (its fastest documented per-configuration check)."""
    pin = ref.pin
    out = np.empty(len(Qp), dtype=bool)
    for k, qp in enumerate(Qp):
        pin.updateGeometryPlacements(ref.model, ref.data, ref.gmodel, ref.gdata, qp)
        out[k] = pin.computeCollisions(ref.gmodel, ref.gdata, True)
    return out


def _near_contact(scene: Any, Q: np.ndarray, hit: np.ndarray, n: int) -> np.ndarray:
    """Configurations within 1e-3 rad (max norm) of a change of the check's answer.

    Each of n free configurations of Q is bisected toward a colliding one; both ends of
    the last interval are kept (2n configurations, about half of them in contact).
    """
    free, coll = Q[~hit], Q[hit]
    out = []
    for a, b in zip(free[:n], coll[:n], strict=False):
        while np.abs(a - b).max() > 1e-3:
            mid = 0.5 * (a + b)
            if scene.in_collision(mid):
                b = mid
            else:
                a = mid
        out += [a, b]
    return np.array(out)


def markdown(rows: list[dict[str, Any]], env: dict[str, Any]) -> str:
    out = [
        "# Collision checking: armature vs Pinocchio + coal, python-fcl",
        "",
        markdown_env(env),
        "",
    ]
    out += [
        "Same URDF collision meshes, the same 5 primitives, the same checked pairs, the same",
        "random configurations within limits. Throughput: configurations per second, self +",
        "scene, best of the repeats (the thread's CPU time, one core); ratio = armature batch /",
        "peer. `same`: the same boolean answer as armature's batch on every configuration.",
        "",
        "| robot | pairs | configs (colliding) | method | configs/s | armature batch / this "
        "| same |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        base = r["rate"]["armature batch"]
        for k, v in r["rate"].items():
            out.append(
                f"| {r['robot']} | {r['pairs']} | {r['n']} ({r['colliding']}) | {k} | {v:,.0f} "
                f"| {base / v:.1f}x | {'yes' if r['same'][k] else 'NO'} |"
            )
    out += [
        "",
        "`armature batch` checks blocks of 8 configurations: FK of the tree vectorised over",
        "the block; every pair tested in all 8 at once by the objects' bounding spheres (a",
        "link's ball against a world box, cylinder or capsule by its closed form); then per",
        "configuration each near pair (those most often in contact so far first: a contact",
        "ends the configuration) by closed forms of the shapes' bounding capsules and boxes",
        "(posed where a pair needs them) and by sphere covers (outer spheres holding the",
        "solids all apart: apart; spheres inside them within reach: in contact), exact either",
        "way; only the shape pairs these leave open are checked exactly (GJK, triangles), with",
        "only their shapes' poses written for it (GJK's support on a hull of 16+ vertices by",
        "climbing its edge graph, not scanning every vertex). Decided by spheres:",
    ]
    for r in rows:
        out.append(
            f"{r['robot']} {r['spheres_hit'] + r['spheres_free']} of {r['n']} configurations "
            f"({r['spheres_hit']} in contact, {r['spheres_free']} free);"
        )
    out += [
        "`armature per-config kernel` is the exact check one configuration at a time (the",
        "batch's kernel before the block checks), on the same thread.",
        "`armature single` is one `scene.in_collision(q)` call per configuration: the whole",
        "check in one compiled call (the packed scene behind a handle, q validated in the",
        "kernel); `armature batch / this` is its cost against the batch's per configuration.",
        "",
        "## Near contact",
        "",
        "Configurations bisected to within 1e-3 rad (max norm) of a change of the answer",
        "(from the random ones above: each free one toward a colliding one, both ends kept):",
        "where a planner's edge checks and shortcuts spend their time, and where the culls",
        "decide least (the UR5's non-convex meshes by their trees, down to the triangles).",
        "`same`: configurations where coal's answer is armature's (coal reports contact",
        "within ~1e-6 m of touching).",
        "",
        "| robot | configs (colliding) | armature batch configs/s | pinocchio+coal configs/s "
        "| ratio | same |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        a, p = r["near_rate"]["armature batch"], r["near_rate"]["pinocchio+coal"]
        out.append(
            f"| {r['robot']} | {r['n_near']} ({r['near_colliding']}) | {a:,.0f} | {p:,.0f} "
            f"| {a / p:.1f}x | {r['near_same']} of {r['n_near']} |"
        )
    out += [
        "",
        "## Minimum distance, one configuration per call",
        "",
        "`scene.distance(q)` (exact GJK per pair, non-convex meshes by their triangles) vs",
        "Pinocchio's `computeDistances` (placements + every pair's coal distance; the minimum",
        "by the index it returns), the same checked pairs; µs per configuration, best repeat.",
        "coal measures every mesh by its triangles (BVH), the Panda's convex ones too, where",
        "armature uses the hull of a convex mesh (the same distance while apart: see below).",
        "",
        "| robot | configs | armature distance(q) | pinocchio computeDistances "
        "| pinocchio / armature |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        a, p = r["dist_us"]["armature distance(q)"], r["dist_us"]["pinocchio computeDistances"]
        out.append(f"| {r['robot']} | {r['n_dist']} | {a:,.1f} µs | {p:,.1f} µs | {p / a:.1f}x |")
    out += [
        "",
        "## Agreement with coal",
        "",
        "| robot | configs with a missed contact | configs with an extra contact "
        "| max abs distance error (free configs) |",
        "|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['robot']} | {r['missed']} | {r['extra']} "
            f"| {r['dist_err']:.2e} m ({r['n_free']} configs) |"
        )
    out += [
        "",
        "An extra contact is one coal does not report: the Panda's convex meshes are checked as",
        "their hulls (which reach at most 0.38 mm beyond the mesh), and coal's triangle checks",
        "do not see one shape wholly inside a mesh (the UR5's wrist box inside its arm links),",
        "which armature's parity test does. The UR5's meshes are not convex: armature decides",
        "them exactly by their triangles (compiled), after conservative culls: each mesh's",
        "sphere cover (16 spheres holding the solid) and spheres inside it (a contact of one",
        "is a contact), then a binary sphere tree over its triangles (long ones split, the",
        "same surface), searched nearest child first, a triangle against a box decided by",
        "separating axes; most of its configurations here collide.",
        '`Scene(robot, meshes="hull")` trades the triangles for conservative hulls.',
        "",
        "Planning against OMPL's RRT-Connect (with a Pinocchio + coal validity checker) is",
        "`benchmarks/bench_planning.py`, in `benchmarks/results/planning.md`.",
        "",
    ]
    if not all(r["fcl"] for r in rows):
        out.insert(5, "python-fcl is not installed: its column is missing.\n")
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path)
    a = ap.parse_args()
    n, repeats = (100, 2) if a.quick else (1000, 10)
    warnings.simplefilter("ignore")
    rows = [
        run("panda", PANDA, PANDA_SRDF, "panda_link0", n, repeats),
        run("ur5", UR5, UR5_SRDF, "base_link", n, repeats),
    ]
    text = markdown(rows, environment(["pin", "coal", "python-fcl", "numba", "numpy"]))
    print(text)
    if a.out:
        a.out.write_text(text)


if __name__ == "__main__":
    main()
