"""IK benchmark: armature's closed form and numeric IK beside peer libraries, in one run.

For every solver: success rate (success = FK of the answer within 1e-6 m and 1e-6 rad of
the target AND inside the joint limits), median and p95 time per target [µs], and the
ratio of its median to armature's on the same robot. Targets are FK of random q inside
the limits. JIT warm-up is excluded (every solver is called once before timing). Peers
that are not importable are skipped and listed. Peers built from their own robot models
(Robotics Toolbox) are checked with their own FK and limits.

    python benchmarks/bench_ik.py [--n 1000] [--n-slow 30] [--out benchmarks/results/ik.md]
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path

import numpy as np

import armature as am
from armature.ik import _cf_kernels as CK
from armature.ik import _layout as L
from armature.ik import ik, ik_all
from armature.ik._analysis import chain_geometry
from armature.ik._closed import cached_analysis, cached_solver
from armature.kinematics import fk

sys.path.insert(0, str(Path(__file__).resolve().parent))
try:
    from _env import environment, markdown_env  # type: ignore[import-not-found]
except ImportError:  # pragma: no cover
    environment = None

Row = tuple[str, str, float, float, float]  # robot, solver, success, median µs, p95 µs
TOL = 1e-6


def _rot_err(R1, R2):  # type: ignore[no-untyped-def]
    c = np.clip(0.5 * (np.trace(R1.T @ R2) - 1.0), -1.0, 1.0)
    return float(np.arccos(c))


def _success(robot, q, T):  # type: ignore[no-untyped-def]
    q = np.asarray(q, dtype=float)
    if q.shape != (robot.dof,) or not np.isfinite(q).all():
        return False
    E = fk(robot, q)
    inside = bool(((q >= robot.lower) & (q <= robot.upper)).all())
    return (
        inside
        and np.linalg.norm(E[:3, 3] - T[:3, 3]) <= TOL
        and _rot_err(E[:3, :3], T[:3, :3]) <= TOL
    )


def _stats(times, ok):  # type: ignore[no-untyped-def]
    t = np.asarray(times) * 1e6
    return float(np.mean(ok)), float(np.median(t)), float(np.percentile(t, 95))


def _timed(fn, Ts, check, repeats=1, means=None):  # type: ignore[no-untyped-def]
    """Per-target times (min over repeats) and success of fn(T); the mean time [µs] is
    appended to ``means`` when given."""
    fn(Ts[0])
    best = np.full(len(Ts), np.inf)
    ok = []
    for r in range(repeats):
        for i, T in enumerate(Ts):
            t0 = time.perf_counter()
            out = fn(T)
            best[i] = min(best[i], time.perf_counter() - t0)
            if r == 0:
                ok.append(check(out, T))
    if means is not None:
        means.append(float(np.mean(best)) * 1e6)
    return _stats(best, ok)


# ------------------------------------------------------------------ closed form


def bench_closed(name: str, n: int) -> list[Row]:
    robot = am.models.get(name)
    Ts = fk(robot, robot.random_q(n, seed=1))
    rows: list[Row] = []

    def all_ok(S, T):  # type: ignore[no-untyped-def]
        return len(S) > 0 and all(_success(robot, q, T) for q in S.q)

    label = "armature ik_all (all ≤8 solutions, FK-verified, in limits)"
    rows.append((name, label, *_timed(lambda T: ik_all(robot, T, equivalents=False), Ts,
                                      all_ok, 3)))  # fmt: skip
    label = "armature robot.ik (nearest closed-form solution)"
    rows.append((name, label, *_timed(lambda T: robot.ik(T), Ts,
                                      lambda r, T: _success(robot, r.q, T), 3)))  # fmt: skip
    cf = cached_analysis(robot)._closed
    assert cf is not None
    sv = cached_solver(robot)
    assert sv is not None
    sols = np.empty((8, 6))
    br = np.empty(8, dtype=np.int64)
    sg = np.empty(2, dtype=np.int64)
    rows.append((name, "armature raw kernel (8 raw solutions, no checks)",
                 *_timed(lambda T: CK.cf_raw(sv.blob, T, sols, br, sg), Ts,
                         lambda o, T: True, 3)))  # fmt: skip
    big = fk(robot, robot.random_q(20 * n, seed=3))
    ik(robot, big[:8])
    dts = []
    for _ in range(5):
        t0 = time.perf_counter()
        B = ik(robot, big)
        dts.append((time.perf_counter() - t0) / len(big) * 1e6)
    ok = np.mean([_success(robot, B.q[i], big[i]) for i in range(0, len(big), 20)])
    rows.append((name, f"armature ik batch (N={len(big)}, nearest), per target", float(ok),
                 float(np.median(dts)), float(np.max(dts))))  # fmt: skip
    g = chain_geometry(robot)
    # peers get the same POE geometry: p_01 = P0, p_i,i+1 = P_i − P_i−1, p_6T = tip − P5
    Pv = np.vstack([g.P[0], np.diff(g.P, axis=0), g.M[:3, 3] - g.P[5]])

    def to_q(theta):  # type: ignore[no-untyped-def]
        q = np.empty(6)
        q[g.qidx] = (np.asarray(theta) - g.off) / g.mult
        return (q + np.pi) % (2 * np.pi) - np.pi

    def peer_ok(Qs, T):  # type: ignore[no-untyped-def]
        return len(Qs) > 0 and any(_success(robot, q, T) for q in Qs)

    if importlib.util.find_spec("eaik") is not None:
        try:
            import eaik.pybindings.EAIK as EAIK

            bot = EAIK.Robot(g.H.T, Pv.T, g.M[:3, :3], [], True)

            def eaik_solve(T):  # type: ignore[no-untyped-def]
                s = bot.calculate_IK(T)
                return [to_q(q) for q, ls in zip(s.Q, s.is_LS, strict=True) if not ls]

            rows.append((name, "EAIK closed form (all solutions)",
                         *_timed(eaik_solve, Ts, peer_ok, 3)))  # fmt: skip
        except Exception as exc:  # noqa: BLE001 - a peer's failure is reported, not fatal
            SKIPPED.append(f"eaik on {name} ({type(exc).__name__}: {exc})")
    if importlib.util.find_spec("ik_geo") is not None:
        try:
            from ik_geo import Robot as IGRobot

            R6T = g.M[:3, :3]
            make = (IGRobot.three_parallel_two_intersecting if cf.kind == L.KIND_THREE_PARALLEL
                    else IGRobot.spherical_two_parallel)  # fmt: skip
            igb = make(g.H.tolist(), Pv.tolist())

            def ig_solve(T):  # type: ignore[no-untyped-def]
                # ik-geo solves for the last joint frame: remove the tool rotation; it
                # reads the nested list column by column
                R = T[:3, :3] @ R6T.T
                sols = igb.get_ik_sorted(R.T.tolist(), T[:3, 3].tolist())
                return [to_q(q) for q, _err, ls in sols if not ls]

            rows.append((name, "ik-geo closed form (all solutions)",
                         *_timed(ig_solve, Ts, peer_ok, 3)))  # fmt: skip
        except Exception as exc:  # noqa: BLE001
            SKIPPED.append(f"ik_geo on {name} ({type(exc).__name__}: {exc})")
    return rows


def bench_rtb_ikine_a(n: int) -> list[Row]:
    import roboticstoolbox as rtb

    p = rtb.models.DH.Puma560()
    rng = np.random.default_rng(1)
    qs = p.qlim[0] + (p.qlim[1] - p.qlim[0]) * rng.random((n, 6))
    Ts = [p.fkine(q) for q in qs]

    def ok(sol, T):  # type: ignore[no-untyped-def]
        if not sol.success:
            return False
        E = p.fkine(sol.q).A
        inside = bool(((sol.q >= p.qlim[0]) & (sol.q <= p.qlim[1])).all())
        return inside and np.linalg.norm(E[:3, 3] - T.A[:3, 3]) <= TOL

    return [("puma560 (RTB's DH model)", "Robotics Toolbox ikine_a (one solution)",
             *_timed(lambda T: p.ikine_a(T), Ts, ok))]  # fmt: skip


# ------------------------------------------------------------------ numeric


def bench_numeric(name: str, n: int) -> list[Row]:
    robot = am.models.get(name)
    Ts = fk(robot, robot.random_q(n, seed=2))
    means: list[float] = []
    rows: list[Row] = [(name, "armature ik numeric (LM, limits, restarts)",
                        *_timed(lambda T: ik(robot, T, solver="numeric"), Ts,
                                lambda r, T: _success(robot, r.q, T), means=means))]  # fmt: skip
    ik(robot, Ts[:4], solver="numeric")
    dts = []
    for _ in range(3):
        t0 = time.perf_counter()
        B = ik(robot, Ts, solver="numeric")
        dts.append((time.perf_counter() - t0) / n * 1e6)
    ok = np.mean([_success(robot, B.q[i], Ts[i]) for i in range(n)])
    # a batch time is a mean over its targets (restarts included): compare it with the
    # single calls' mean, not their median
    label = (f"armature ik numeric batch (2 threads), mean per target; single calls' mean"
             f" {means[0]:.1f}")  # fmt: skip
    rows.append((name, label, float(ok), min(dts), max(dts)))
    return rows


RTB_MODELS = {"panda_urdf": "Panda", "iiwa14_urdf": "LBR", "ur5_urdf": "UR5"}


def peer_rtb_lm(name: str, n: int) -> list[Row]:
    import roboticstoolbox as rtb

    r = getattr(rtb.models, RTB_MODELS[name])()
    e = r.ets()
    rng = np.random.default_rng(2)
    qs = r.qlim[0] + (r.qlim[1] - r.qlim[0]) * rng.random((n, r.n))
    Ts = [e.eval(q) for q in qs]

    def ok(sol, T):  # type: ignore[no-untyped-def]
        q = np.asarray(sol.q)
        E = e.eval(q)
        inside = bool(((q >= r.qlim[0]) & (q <= r.qlim[1])).all())
        return (inside and np.linalg.norm(E[:3, 3] - T[:3, 3]) <= TOL
                and _rot_err(E[:3, :3], T[:3, :3]) <= TOL)  # fmt: skip

    label = f"Robotics Toolbox ik_LM (C++, joint_limits; model rtb.models.{RTB_MODELS[name]})"
    return [(name, label, *_timed(lambda T: e.ik_LM(T, tol=1e-14, joint_limits=True), Ts, ok))]


def peer_pinocchio(name: str, robot, Ts, path: str, tip: str) -> list[Row]:  # type: ignore[no-untyped-def]
    import pinocchio as pin

    model = pin.buildModelFromUrdf(path)
    data = model.createData()
    fid = model.getFrameId(tip)

    def solve(T):  # type: ignore[no-untyped-def]
        target = pin.SE3(T[:3, :3], T[:3, 3])
        q = pin.neutral(model)
        for _ in range(1000):  # the CLIK loop of Pinocchio's documentation
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacement(model, data, fid)
            iMd = data.oMf[fid].actInv(target)
            err = pin.log(iMd).vector
            if np.linalg.norm(err) < 1e-7:
                break
            J = pin.computeFrameJacobian(model, data, q, fid)
            J = -pin.Jlog6(iMd.inverse()) @ J
            v = -J.T @ np.linalg.solve(J @ J.T + 1e-12 * np.eye(6), err)
            q = pin.integrate(model, q, v * 0.1)
        return q

    return [(name, "Pinocchio CLIK loop (Python, no limits)",
             *_timed(solve, Ts, lambda q, T: _success(robot, q[: robot.dof], T)))]  # fmt: skip


def peer_ikpy(name: str, robot, Ts, path: str, tip: str) -> list[Row]:  # type: ignore[no-untyped-def]
    import warnings

    import ikpy.chain

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = ikpy.chain.Chain.from_urdf_file(path, last_link_vector=None)
    active = [i for i, link in enumerate(chain.links) if link.joint_type != "fixed"]
    mask = [link.joint_type != "fixed" for link in chain.links]
    chain.active_links_mask = np.array(mask)

    def solve(T):  # type: ignore[no-untyped-def]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            full = chain.inverse_kinematics_frame(T, orientation_mode="all")
        return np.asarray(full)[active]

    return [(name, "ikpy inverse_kinematics_frame (scipy)",
             *_timed(solve, Ts, lambda q, T: _success(robot, q, T)))]  # fmt: skip


SKIPPED: list[str] = []


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--n-slow", type=int, default=30, help="targets for the slow peers")
    ap.add_argument("--out", default="benchmarks/results/ik.md")
    args = ap.parse_args()
    have = {p: importlib.util.find_spec(p) is not None
            for p in ("roboticstoolbox", "pinocchio", "ikpy", "eaik", "ik_geo")}  # fmt: skip
    SKIPPED.extend(f"{p} (not installed)" for p, ok in have.items() if not ok)
    rows: list[Row] = []
    for name in ("puma560", "ur5", "ur5_urdf", "abb_irb2400"):
        rows += bench_closed(name, args.n)
    if have["roboticstoolbox"]:
        try:
            rows += bench_rtb_ikine_a(args.n_slow)
        except Exception as exc:  # noqa: BLE001
            SKIPPED.append(f"roboticstoolbox ikine_a ({type(exc).__name__}: {exc})")
    for name, tip in (("panda_urdf", "panda_link8"), ("ur5_urdf", "tool0"),
                      ("iiwa14_urdf", "tool0")):  # fmt: skip
        rows += bench_numeric(name, args.n)
        robot = am.models.get(name)
        Ts = fk(robot, robot.random_q(args.n_slow, seed=2))
        path = str(am.models.bundled_path(name))
        for peer, fn in (("roboticstoolbox", None), ("pinocchio", peer_pinocchio),
                         ("ikpy", peer_ikpy)):  # fmt: skip
            if not have[peer]:
                continue
            try:
                if fn is None:
                    rows += peer_rtb_lm(name, min(args.n, 300))
                else:
                    rows += fn(name, robot, Ts, path, tip)
            except Exception as exc:  # noqa: BLE001
                SKIPPED.append(f"{peer} on {name} ({type(exc).__name__}: {exc})")
    base: dict[tuple[str, bool], float] = {}
    for robot_name, solver, _sr, med, _p95 in rows:
        key = (robot_name, "numeric" in solver)
        if solver.startswith("armature") and key not in base:
            base[key] = med
    lines = ["# IK benchmark", ""]
    if environment is not None:
        lines += [markdown_env(environment(("roboticstoolbox-python", "pin", "ikpy", "eaik",
                                            "ik-geo"))), ""]  # fmt: skip
    lines += [
        f"{args.n} random reachable targets per robot (FK of random q inside the limits;"
        f" {args.n_slow} for Pinocchio, ikpy and ikine_a, up to 300 for ik_LM); warm-up"
        " excluded; closed-form rows take the minimum over 3 passes per target. Batch rows"
        " time whole batches (the per-target figure is a mean over the batch): their median"
        " and p95 columns are the median (closed form, 5 runs) or minimum (numeric, 3 runs)"
        " and the maximum over the runs.",
        "Success: FK within 1e-6 m and 1e-6 rad of the target and inside the joint limits"
        " (for ik_all: every returned solution). Ratio: median / armature's first row for"
        " that robot and kind (closed form or numeric); ikine_a is compared with the PUMA's"
        " ik_all.",
        "",
        "| robot | solver | success | median µs | p95 µs | ratio |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for robot_name, solver, sr, med, p95 in rows:
        key = (robot_name.split(" ")[0], "ik_LM" in solver or "CLIK" in solver
               or "ikpy" in solver or "numeric" in solver)  # fmt: skip
        ratio = med / base[key] if key in base else float("nan")
        lines.append(f"| {robot_name} | {solver} | {100 * sr:.1f}% | {med:.1f} | {p95:.1f} |"
                     f" {ratio:.2f} |")  # fmt: skip
    lines += ["", "Skipped: " + ("; ".join(sorted(set(SKIPPED))) or "none")]
    text = "\n".join(lines) + "\n"
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text, encoding="utf-8")
    print(text)


if __name__ == "__main__":
    main()
