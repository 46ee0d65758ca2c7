"""Collision-free planning: ``am.plan_path`` against OMPL's RRT-Connect on Pinocchio + coal.

Run: ``python benchmarks/bench_planning.py [--problems 30] [--out benchmarks/results/planning.md]``

Tabletop problems for the Panda (7R, its URDF collision meshes and SRDF) and the UR5 (6R,
its non-convex collision meshes): a table under the base, a wall in front, a post and a
ball. Each problem is a start and a goal drawn uniformly within the joint limits (seeded),
both free, whose straight joint line is blocked. Both planners get the same problems, the
same collision geometry (the URDF's meshes plus the same primitives, the same checked
pairs: the scene's, so the SRDF's and the adjacent pairs are skipped by both), a 1 s
budget and the same edge resolution: ours checks edges at joint steps of at most 0.005 rad
(max norm), OMPL at a Euclidean step of 0.005 rad (``setStateValidityCheckingResolution``
as a fraction of the space's extent), which is at least as fine.

* *ours*: ``am.plan_path(scene, q0, q1, timeout=1, seed=k)``, RRT-Connect and shortcutting
  compiled, non-convex meshes decided by their triangles (exact; the UR5 hull rows check
  them as their hulls, ``Scene(meshes="hull")``, conservative). Timed by
  ``PathResult.time`` (the whole call: set-up, search, shortcutting); each problem planned
  ``--runs`` times (5), its time the median of them, as OMPL's (a seed plans the same path
  each time: checked; the first runs' median is given below the table too). *[certified]*: edges
  certified free for every point by conservative advancement (``continuous=True``, the
  default); *[sampled]*: checked at the 0.005 rad samples only (``continuous=False``).
  Each cell runs its default with OMPL, then the other edge check on the same problems
  (ours only; its *checks* column counts distance queries and checks alike).
* *OMPL*: ``og.SimpleSetup`` with ``og.RRTConnect`` (default range), validity by
  ``pin.computeCollisions(..., stop_at_first_collision=True)`` on the same pairs (in the
  UR5 hull cell twice: on the meshes, and *on the hulls*, each mesh replaced by its convex
  hull as ours checks it, the same problem as ours there); timed by
  ``getLastPlanComputationTime()`` (solve only), and ``simplifySolution()`` separately.
  OMPL is seeded once (``ompl.util.RNG.setSeed(1)``, before any planner exists), so a rerun
  plans as the last did, and each problem is solved ``--runs`` times (5), its time the
  median of them (one run's time moves 2x between runs); the first run's path is the one
  simplified, measured and judged.
* *success*: a path was returned whose every configuration, sampled at joint steps of
  0.005 rad, Pinocchio + coal find free (``computeCollisions``; where it reports contact,
  coal's exact distance decides, as its collision check of meshes reports contact within
  ~1e-6 m of touching: ours once cleared a pair by 0.14 µm); one rule for both; each
  planner samples its edges at least that finely — at a coarser resolution a path that
  grazes an obstacle between its checked samples fails the rule, as 25% of ours did at
  0.01 rad).
* Our time includes shortcutting; OMPL's *solve* does not (its simplification is the
  next column).

VAMP's published figure (Thomason et al., 2024: RRT-Connect on the Panda's MotionBenchMaker
problems, median 35 µs on one CPU core, SIMD sphere models) is quoted, not rerun.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _env import environment, markdown_env  # noqa: E402

import armature as am  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
RESOLUTION = 0.005  # [rad] both planners' edge step (ours max norm, OMPL's Euclidean)
ROBOTS = ROOT / "tests" / "robots"
PKG = ROBOTS / "packages"
ERD = PKG / "example-robot-data" / "robots"


def _T(xyz, rpy=(0.0, 0.0, 0.0)):
    from armature.spatial import rpy_to_rotation

    T = np.eye(4)
    T[:3, :3] = rpy_to_rotation(rpy)
    T[:3, 3] = xyz
    return T


def cell(name: str, meshes: str = "exact"):
    """(robot, scene, obstacles, bounds) for 'panda' or 'ur5'; obstacles (name, kind, dims, T).

    ``bounds`` is where both planners search (and problems are drawn): the joint limits,
    except the UR5's ±2π, which are narrowed to ±π (MoveIt's usual choice for a UR), and its
    shoulder lift to [-π, 0], the half-turn that holds the upper arm above the table. Within
    ±π the lift's free configurations are [-π, 0.17] and a band past 2.97 rad, the same
    poses as just above -π but reached the other way round: between them every lift puts the
    upper arm through the table, and the bound at π cuts the band off from the rest, so a
    problem with one end in it has no solution (problems 0 and 13 of the runs before this
    bound; the band holds 1.3% of the free configurations of 200,000 uniform samples).
    """
    if name == "panda":
        robot = am.Robot.from_urdf(ROBOTS / "franka_panda.urdf", package_roots=[PKG],
                                   srdf=ERD / "panda_description" / "srdf" / "panda.srdf",
                                   tip="panda_link8")  # fmt: skip
        base = "panda_link0"
        obs = [
            ("table", "box", (1.6, 1.6, 0.04), _T((0.0, 0.0, -0.021))),
            ("wall", "box", (0.25, 0.04, 0.55), _T((0.5, 0.0, 0.3))),
            ("post", "cylinder", (0.04, 0.8), _T((0.3, 0.45, 0.4))),
            ("ball", "sphere", (0.08,), _T((0.35, -0.4, 0.55))),
            ("shelf", "box", (0.3, 0.6, 0.02), _T((-0.45, 0.0, 0.6))),
        ]
    else:
        robot = am.Robot.from_urdf(ROBOTS / "ur5.urdf", package_roots=[PKG], tip="tool0")
        base = "base_link"
        obs = [
            ("table", "box", (1.8, 1.8, 0.04), _T((0.0, 0.0, -0.021))),
            ("wall", "box", (0.3, 0.04, 0.6), _T((0.55, 0.0, 0.3))),
            ("post", "cylinder", (0.05, 0.9), _T((0.35, 0.5, 0.45))),
            ("ball", "sphere", (0.09,), _T((0.4, -0.45, 0.6))),
            ("shelf", "box", (0.3, 0.6, 0.02), _T((-0.5, 0.0, 0.7))),
        ]
    scene = am.Scene(robot, meshes=meshes)
    for n, kind, dims, T in obs:
        if kind == "box":
            scene.add_box(n, dims, T)
        elif kind == "cylinder":
            scene.add_cylinder(n, dims[0], dims[1], T)
        else:
            scene.add_sphere(n, dims[0], T)
    scene.allow(base, "table")
    lo, hi = robot.lower, robot.upper
    if name == "ur5":
        lo, hi = np.maximum(lo, -np.pi), np.minimum(hi, np.pi)
        hi[1] = 0.0
    return robot, scene, obs, (lo, hi)


def problems(robot, scene, bounds, n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    lo, hi = bounds
    free: list[np.ndarray] = []
    out = []
    while len(out) < n:
        Q = rng.uniform(lo, hi, size=(256, robot.dof))
        free += list(Q[~scene.in_collision(Q)])
        while len(free) >= 2 and len(out) < n:
            a, b = free.pop(), free.pop()
            if scene.check_path(np.vstack([a, b]), 0.01) is not None:
                out.append((a, b))
    return out


class PinChecker:
    """Pinocchio + coal validity on the scene's geometry and pairs.

    ``hulls``: each collision mesh replaced by its convex hull (coal's ``buildConvexHull``,
    qhull on its vertices), the geometry ``Scene(meshes="hull")`` checks: the same problem
    as ours in the hull rows (``run`` counts the configurations, of 1,000 random ones,
    where its verdict is our hull scene's: the results file's "same verdict").
    """

    def __init__(self, robot, scene, obs, hulls: bool = False):
        import coal
        import pinocchio as pin

        self.pin = pin
        urdf = str(robot.description.source)
        self.model = pin.buildModelFromUrdf(urdf)
        self.gmodel = pin.buildGeomFromUrdf(self.model, urdf, pin.GeometryType.COLLISION,
                                            package_dirs=[str(PKG)])  # fmt: skip
        for n, kind, dims, T in obs:
            if kind == "box":
                g = coal.Box(*dims)
            elif kind == "cylinder":
                g = coal.Cylinder(dims[0], dims[1])
            else:
                g = coal.Sphere(dims[0])
            go = pin.GeometryObject(n, 0, pin.SE3(T[:3, :3], T[:3, 3]), g)
            self.gmodel.addGeometryObject(go)
        if hulls:
            for go in self.gmodel.geometryObjects:
                if isinstance(go.geometry, coal.BVHModelBase):
                    go.geometry.buildConvexHull(False, "Qt")
                    go.geometry = go.geometry.convex
        link_of = {}
        for i, go in enumerate(self.gmodel.geometryObjects):
            fr = (
                self.model.frames[go.parentFrame].name
                if go.parentFrame < len(self.model.frames) and go.name not in [o[0] for o in obs]
                else go.name
            )
            link_of.setdefault(fr, []).append(i)
        for a, b in scene.pairs:
            for i in link_of.get(a, []):
                for j in link_of.get(b, []):
                    self.gmodel.addCollisionPair(pin.CollisionPair(i, j))
        self.data = self.model.createData()
        self.gdata = pin.GeometryData(self.gmodel)
        self.idx = [self.model.idx_qs[self.model.getJointId(j)] for j in robot.joint_names]
        self.q = pin.neutral(self.model)

    def to_pin(self, q):
        x = self.q.copy()
        x[self.idx] = q
        return x

    def free(self, q) -> bool:
        return not self.pin.computeCollisions(self.model, self.data, self.gmodel, self.gdata,
                                              self.to_pin(q), True)  # fmt: skip

    def judged_free(self, q) -> bool:
        """The success rule's verdict: free by coal's collision check, or else by its distance.

        coal's collision check of two meshes reports contact within its GJK tolerance
        (~1e-6 m) of touching; where it does, coal's exact distance decides (every pair
        apart: free), so a path is not failed for a clearance of a fraction of a micron.
        """
        if self.free(q):
            return True
        pin = self.pin
        pin.computeDistances(self.model, self.data, self.gmodel, self.gdata, self.to_pin(q))
        return min(r.min_distance for r in self.gdata.distanceResults) > 0.0


def dense(path: np.ndarray, step: float) -> np.ndarray:
    rows = [path[0][None]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(1, int(np.ceil(np.abs(b - a).max() / step)))
        rows.append(a + (np.arange(1, n + 1)[:, None] / n) * (b - a))
    return np.vstack(rows)


def ompl_plan(robot, checker: PinChecker, q0, q1, timeout: float, resolution: float, bounds,
              simplify: bool = True):  # fmt: skip
    from ompl import base as ob
    from ompl import geometric as og

    dof = robot.dof
    sp = ob.RealVectorStateSpace(dof)
    box = ob.RealVectorBounds(dof)
    for j in range(dof):
        box.setLow(j, float(bounds[0][j]))
        box.setHigh(j, float(bounds[1][j]))
    sp.setBounds(box)
    ss = og.SimpleSetup(sp)
    free = checker.free
    ss.setStateValidityChecker(lambda s: free(np.fromiter((s[i] for i in range(dof)), float)))
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(resolution / sp.getMaximumExtent())
    a, b = sp.allocState(), sp.allocState()
    for j in range(dof):
        a[j], b[j] = float(q0[j]), float(q1[j])
    ss.setStartAndGoalStates(a, b)
    ss.setPlanner(og.RRTConnect(si))
    solved = ss.solve(timeout)
    t_plan = ss.getLastPlanComputationTime()
    if not solved or not ss.haveExactSolutionPath():
        return None, t_plan, 0.0
    if not simplify:
        return None, t_plan, 0.0
    t = time.perf_counter()
    ss.simplifySolution(timeout)
    t_simp = time.perf_counter() - t
    p = ss.getSolutionPath()
    path = np.array([[p.getState(i)[j] for j in range(dof)] for i in range(p.getStateCount())])
    return path, t_plan, t_simp


def length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def run(name: str, n: int, timeout: float, use_ompl: bool, meshes: str = "exact",
        continuous: bool = True, runs: int = 1) -> dict:  # fmt: skip
    robot, scene, obs, bounds = cell(name, meshes)
    probs = problems(robot, scene, bounds, n, seed=7)
    checker = PinChecker(robot, scene, obs)
    # our hull rows against OMPL on the meshes (what a user trades for speed) and on the
    # same hulls (the same problem: the like-for-like time and path length)
    peers = [("ompl", checker)]
    agree = None
    if meshes == "hull" and use_ompl:
        hulls = PinChecker(robot, scene, obs, hulls=True)
        peers.append(("hull", hulls))
        # the same geometry: coal's verdicts on the hulls against our hull scene's
        Q = np.random.default_rng(3).uniform(*bounds, size=(1000, robot.dof))
        agree = (int(np.sum([hulls.free(q) for q in Q] == ~scene.in_collision(Q))), len(Q))
    t = time.perf_counter()
    am.plan_path(scene, *probs[0], timeout=timeout, seed=0, bounds=bounds,
                 continuous=continuous)  # compile / load  # fmt: skip
    first = time.perf_counter() - t
    rows = []
    for k, (q0, q1) in enumerate(probs):
        # the same rule as OMPL's: the median of runs plans (a seed plans the same path)
        plans = [am.plan_path(scene, q0, q1, timeout=timeout, seed=k, bounds=bounds,
                              resolution=RESOLUTION, continuous=continuous)
                 for _ in range(max(runs, 1))]  # fmt: skip
        r = plans[0]
        if any(p.success != r.success or not np.array_equal(p.q, r.q) for p in plans):
            raise RuntimeError(f"problem {k}: the same seed planned another path")
        times = [p.time for p in plans]
        ok = r.success and all(checker.judged_free(q) for q in dense(r.q, 0.005))
        row = {"ours_ok": ok, "ours_t": float(np.median(times)), "ours_t1": r.time,
               "ours_len": r.length if ok else np.nan, "checks": r.checks}  # fmt: skip
        for key, valid in peers if use_ompl else ():
            path, tp, ts = ompl_plan(robot, valid, q0, q1, timeout, RESOLUTION, bounds)
            # one success rule for all: the URDF's meshes
            good = path is not None and all(checker.judged_free(q) for q in dense(path, 0.005))
            # OMPL's solve time varies run to run (its seeds differ per planner): the
            # problem's figure is the median of runs solves; its first is the one
            # simplified and checked by the success rule
            solves = [tp]
            for _ in range(runs - 1):
                again = ompl_plan(robot, valid, q0, q1, timeout, RESOLUTION, bounds, False)
                solves.append(again[1])
            row.update(
                {
                    f"{key}_ok": good,
                    f"{key}_t": float(np.median(solves)),
                    f"{key}_simp": ts,
                    f"{key}_len": length(path) if good else np.nan,
                }
            )
        rows.append(row)
    label = name if meshes == "exact" else f"{name} (ours: meshes='hull')"
    label += " [certified]" if continuous else " [sampled]"
    return {"robot": label, "rows": rows, "first": first, "pairs": len(scene.pairs), "agree": agree,
            "runs": runs}  # fmt: skip


def _fmt(res: dict, use_ompl: bool) -> list[str]:
    rows = res["rows"]
    col = {k: np.array([r[k] for r in rows], dtype=float) for k in rows[0]}
    ours_t = col["ours_t"] * 1e3
    out = [
        f"| {res['robot']} | ours | {len(rows)} | {100 * col['ours_ok'].mean():.0f}% "
        f"| {np.median(ours_t):.2f} | {np.percentile(ours_t, 95):.2f} | - "
        f"| {np.nanmedian(col['ours_len']):.3f} | {np.median(col['checks']):.0f} |"
    ]
    peers = (
        ("ompl", "OMPL RRTConnect + pin/coal", "OMPL"),
        ("hull", "OMPL RRTConnect + pin/coal on the hulls", "OMPL on the hulls"),
    )
    for key, planner, short in peers if use_ompl else ():
        if f"{key}_t" not in col:
            continue
        ot = col[f"{key}_t"] * 1e3
        st = col[f"{key}_simp"] * 1e3
        out.append(
            f"| {res['robot']} | {planner} | {len(rows)} "
            f"| {100 * col[f'{key}_ok'].mean():.0f}% | {np.median(ot):.2f} "
            f"| {np.percentile(ot, 95):.2f} | {np.median(st):.1f} "
            f"| {np.nanmedian(col[f'{key}_len']):.3f} | - |"
        )
        both = col["ours_ok"].astype(bool) & col[f"{key}_ok"].astype(bool)
        ratio_t = np.median(ot) / np.median(ours_t)
        ratio_ts = np.median(ot + st) / np.median(ours_t)
        lr = (np.median(col["ours_len"][both] / col[f"{key}_len"][both]) if both.any()
              else np.nan)  # fmt: skip
        out.append(
            f"| {res['robot']} | ratio | | | {short}/ours median: **{ratio_t:.0f}×** (solve), "
            f"**{ratio_ts:.0f}×** (solve + simplify) | | | ours/{short} length median "
            f"{lr:.2f} (simplified) | |"
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", type=int, default=30)
    ap.add_argument("--timeout", type=float, default=1.0)
    ap.add_argument("--no-ompl", action="store_true")
    ap.add_argument(
        "--runs",
        type=int,
        default=5,
        help="runs per problem, ours and OMPL's alike (their median is the problem's time)",
    )
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "planning.md")
    args = ap.parse_args()
    use_ompl = not args.no_ompl
    if use_ompl:
        try:
            from ompl import util as ou

            ou.setLogLevel(ou.LogLevel.LOG_WARN)
            # before any OMPL object draws a number: every planner's seed then follows
            # from this one, and a rerun plans as this run did
            ou.RNG.setSeed(1)
        except ImportError:
            use_ompl = False
    t0 = time.perf_counter()
    env = environment(["ompl", "pin", "coal"])
    results = []
    # each cell: the default (certified edges) with OMPL, then sampled edges on the same
    # problems, ours only
    for name, meshes in (("panda", "exact"), ("ur5", "exact"), ("ur5", "hull")):
        # the UR5's non-convex meshes as hulls on our side (conservative), OMPL on the
        # meshes and on the same hulls
        results.append(run(name, args.problems, args.timeout, use_ompl, meshes=meshes,
                           runs=args.runs))  # fmt: skip
        other = not results[-1]["robot"].endswith("[certified]")
        results.append(run(name, args.problems, args.timeout, False, meshes=meshes,
                           continuous=other, runs=args.runs))  # fmt: skip
    lines = [
        "# Collision-free planning: am.plan_path vs OMPL RRT-Connect (Pinocchio + coal checks)",
        "",
        f"Generated by `benchmarks/bench_planning.py` in {time.perf_counter() - t0:.0f} s; "
        f"{args.problems} problems per robot, {args.timeout:g} s budget each; OMPL seeded "
        f"(`RNG.setSeed(1)`); each problem's time, ours and OMPL's solve alike, the median of "
        f"{args.runs} runs. See the script's docstring for the problems and the rules.",
        "",
        "| robot | planner | problems | success | median ms | p95 ms | simplify ms "
        "| median path length [rad] | median checks |",
        "|---|---|--:|--:|--:|--:|--:|--:|--:|",
    ]
    for res in results:
        lines += _fmt(res, use_ompl and "ompl_t" in res["rows"][0])
    fails = []
    for res in results:
        rows = res["rows"]
        ours = [k for k, r in enumerate(rows) if not r["ours_ok"]]
        part = f"{res['robot']}: ours {ours}"
        if "ompl_ok" in rows[0]:
            part += f", OMPL {[k for k, r in enumerate(rows) if not r['ompl_ok']]}"
        if "hull_ok" in rows[0]:
            part += f", OMPL on the hulls {[k for k, r in enumerate(rows) if not r['hull_ok']]}"
        fails.append(part)
    lines += [
        "",
        "Problems failed (by index; the same problems per cell): " + "; ".join(fails) + ".",
        "",
        "Ours, the first run of each problem alone (one run each, not the median): median "
        + ", ".join(
            f"{r['robot']} {1e3 * np.median([row['ours_t1'] for row in r['rows']]):.2f} ms"
            for r in results
        )
        + ".",
        "",
        "First call (compiling or loading the planner's kernels): "
        + ", ".join(f"{r['robot']} {r['first']:.1f} s" for r in results)
        + ". Checked pairs: "
        + ", ".join(f"{r['robot']} {r['pairs']}" for r in results)
        + ". OMPL on the hulls against our hull scene, the same verdict on random "
        "configurations: "
        + ", ".join(
            f"{r['robot']} {r['agree'][0]} of {r['agree'][1]}" for r in results if r["agree"]
        )
        + ".",
        "",
        "VAMP (Thomason et al., 2024), published, not rerun: RRT-Connect on the Panda's "
        "MotionBenchMaker problems, median 35 µs on one CPU core (SIMD sphere models).",
        "",
        "## Environment",
        "",
        markdown_env(env),
    ]
    args.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
