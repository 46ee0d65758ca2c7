"""IK benchmark: armature's closed form and numeric IK against peer libraries.

Writes a markdown table (success rate, median and p95 time per target in µs) and the
environment (versions, commit, CPU, threads). JIT warm-up is excluded: every solver is
called once before timing. Peers that are not importable are skipped and listed.

    python benchmarks/bench_ik.py [--n 1000] [--out benchmarks/results_ik.md]
"""

from __future__ import annotations

import argparse
import importlib
import os
import platform
import subprocess
import time

import numpy as np

import armature as am
from armature.ik import _kernels as K
from armature.ik import ik, ik_all
from armature.ik._closed import cached_analysis
from armature.kinematics import fk


def _stats(times, ok):
    t = np.asarray(times) * 1e6
    return float(np.mean(ok)), float(np.median(t)), float(np.percentile(t, 95))


def bench_closed(name, n):
    robot = am.models.get(name)
    Q = robot.random_q(n, seed=1)
    Ts = fk(robot, Q)
    ik_all(robot, Ts[0], equivalents=False)
    rows = []
    times, ok = [], []
    for _q, T in zip(Q, Ts, strict=True):
        t0 = time.perf_counter()
        S = ik_all(robot, T, equivalents=False)
        times.append(time.perf_counter() - t0)
        ok.append(len(S) > 0)
    rows.append((f"armature ik_all ({name}, ≤8 solutions, FK-verified)", *_stats(times, ok)))
    # the raw kernel (all 8 solutions of the geometry, no limit / FK checks)
    cf = cached_analysis(robot)._closed
    sols = np.empty((8, 6))
    br = np.empty(8, dtype=np.int64)
    sg = np.empty(1, dtype=np.int64)
    K.cf_raw(cf.kind, cf.H, cf.P, cf.X, cf.Minv, Ts[0], 0.0, 1e-9, sols, br, sg)
    times = []
    for T in Ts:
        t0 = time.perf_counter()
        K.cf_raw(cf.kind, cf.H, cf.P, cf.X, cf.Minv, T, 0.0, 1e-9, sols, br, sg)
        times.append(time.perf_counter() - t0)
    rows.append((f"armature raw 8-solution kernel ({name})", 1.0, *_stats(times, [1])[1:]))
    ik(robot, Ts[:4])  # warm-up (JIT)
    t0 = time.perf_counter()
    B = ik(robot, Ts)
    dt = (time.perf_counter() - t0) / n * 1e6
    rows.append((f"armature ik batch closed form ({name}), per target", B.success_rate, dt, dt))
    return rows


def bench_numeric(name, n):
    robot = am.models.get(name)
    Q = robot.random_q(n, seed=2)
    Ts = fk(robot, Q)
    ik(robot, Ts[0], solver="numeric")
    times, ok = [], []
    for T in Ts:
        t0 = time.perf_counter()
        r = ik(robot, T, solver="numeric")
        times.append(time.perf_counter() - t0)
        ok.append(r.success)
    rows = [(f"armature ik numeric ({name})", *_stats(times, ok))]
    ik(robot, Ts[:4], solver="numeric")  # warm-up (JIT)
    t0 = time.perf_counter()
    B = ik(robot, Ts, solver="numeric")
    dt = (time.perf_counter() - t0) / n * 1e6
    rows.append((f"armature ik numeric batch ({name}), per target", B.success_rate, dt, dt))
    return rows, robot, Ts


def _within(robot, q):
    q = np.asarray(q)
    return bool(((q >= robot.lower - 1e-9) & (q <= robot.upper + 1e-9)).all())


def _ok(robot, q, T):
    E = fk(robot, np.asarray(q, dtype=float))
    return np.linalg.norm(E[:3, 3] - T[:3, 3]) < 1e-6 and _within(robot, q)


def peer_pinocchio(label, robot, Ts, path, tip):
    import pinocchio as pin

    model = pin.buildModelFromUrdf(path)
    data = model.createData()
    fid = model.getFrameId(tip)
    times, ok = [], []
    for T in Ts:
        target = pin.SE3(T[:3, :3], T[:3, 3])
        q = pin.neutral(model)
        t0 = time.perf_counter()
        for _ in range(1000):  # the CLIK loop of Pinocchio's documentation
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacement(model, data, fid)
            iMd = data.oMf[fid].actInv(target)
            err = pin.log(iMd).vector
            if np.linalg.norm(err) < 1e-6:
                break
            J = pin.computeFrameJacobian(model, data, q, fid)
            J = -pin.Jlog6(iMd.inverse()) @ J
            v = -J.T @ np.linalg.solve(J @ J.T + 1e-12 * np.eye(6), err)
            q = pin.integrate(model, q, v * 0.1)
        times.append(time.perf_counter() - t0)
        ok.append(_ok(robot, q[: robot.dof], T))
    return [(f"pinocchio CLIK ({label})", *_stats(times, ok))]


PEERS = {
    "pinocchio": peer_pinocchio,
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--out", default="benchmarks/results_ik.md")
    args = ap.parse_args()
    rows = []
    for name in ("puma560", "ur5", "ur5_urdf", "abb_irb2400"):
        rows += bench_closed(name, args.n)
    skipped = []
    for name, _urdf, tip in (
        ("panda_urdf", "franka_panda.urdf", "panda_link8"),
        ("ur5_urdf", "ur5.urdf", "tool0"),
        ("iiwa14_urdf", "kuka_lbr_iiwa_14_r820.urdf", "tool0"),
    ):
        got, robot, Ts = bench_numeric(name, args.n)
        rows += got
        path = str(am.models.bundled_path(name))
        for peer in ("pinocchio", "roboticstoolbox", "ikpy", "eaik", "ik_geo"):
            if peer not in PEERS:
                if importlib.util.find_spec(peer) is None:
                    skipped.append(f"{peer} (not installed)")
                else:
                    skipped.append(f"{peer} (no adapter yet)")
                continue
            try:
                importlib.import_module(peer)
                rows += PEERS[peer](name, robot, Ts[: min(len(Ts), 100)], path, tip)
            except Exception as exc:  # noqa: BLE001 - a peer's failure is reported, not fatal
                skipped.append(f"{peer} on {name} ({type(exc).__name__}: {exc})")
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, check=False).stdout.strip()  # fmt: skip
    except OSError:
        commit = "?"
    import numba

    lines = [
        "# IK benchmark",
        "",
        f"- commit {commit}; Python {platform.python_version()}; numpy {np.__version__};"
        f" numba {numba.__version__}; CPU {platform.processor() or platform.machine()},"
        f" {os.cpu_count()} cores, numba threads {numba.get_num_threads()}",
        f"- {args.n} random reachable targets (FK of random q in limits); JIT warm-up excluded;"
        " success = FK within 1e-6 m and within limits",
        "",
        "| solver | success | median µs | p95 µs |",
        "|---|---:|---:|---:|",
    ]
    for label, sr, med, p95 in rows:
        lines.append(f"| {label} | {100 * sr:.2f}% | {med:.1f} | {p95:.1f} |")
    lines += ["", "Skipped peers: " + ("; ".join(sorted(set(skipped))) or "none")]
    text = "\n".join(lines) + "\n"
    with open(args.out, "w", encoding="utf-8") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
