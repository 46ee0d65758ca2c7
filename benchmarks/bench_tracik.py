"""Numeric IK beside TRAC-IK (its own C++ solver through the ``pytracik`` binding).

For each robot, N targets are the FK of N random configurations within the limits; both
solvers start every target from the middle of the joint ranges and solve the full pose
(position and orientation) within the joint limits:

* armature: ``robot.ik(T, q0, solver="numeric")`` (damped least squares with limits and
  restarts, to its default tolerance, far tighter than TRAC-IK's);
* TRAC-IK: ``pytracik.ik`` with TRAC-IK's defaults (``Speed``, a 5 ms timeout, ``eps``
  1e-5), its joint limits set to the robot's.

The calls are interleaved target by target (alternating which goes first), so load on this
shared machine hits both alike; each call is timed alone, with nothing else inside its
timing. One success rule for both, checked afterwards by armature's FK (which matches
TRAC-IK's KDL FK to 1e-15 on these URDFs, checked here): the answer is within the joint
limits (1e-9 rad) and its pose within 1e-5 m and 1e-5 rad of the target (TRAC-IK's own
``eps``). Ratios are armature / TRAC-IK (< 1: armature is faster). TRAC-IK's time is
capped by its timeout: where it fails it spends the whole 5 ms.

    python benchmarks/bench_tracik.py                 # 1,000 targets per robot
    python benchmarks/bench_tracik.py --n 200 --out /tmp/tracik.md
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

import armature as am

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _env import environment, markdown_env  # noqa: E402

ROBOTS = Path(__file__).resolve().parent.parent / "src" / "armature" / "models" / "data"
CASES = (  # label, URDF, base link, tip link
    ("Panda (7R)", "franka_panda.urdf", "panda_link0", "panda_link8"),
    ("iiwa 14 (7R)", "kuka_lbr_iiwa_14_r820.urdf", "base_link", "tool0"),
    ("UR5 (6R)", "ur5.urdf", "base_link", "tool0"),
)
TOL = 1e-5  # m and rad: TRAC-IK's eps, the one success rule


@contextlib.contextmanager
def _quiet_stderr():
    # KDL prints a warning per solver about the root link's inertia (on fd 2)
    fd = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
            yield
    finally:
        os.dup2(fd, 2)
        os.close(fd)


def _quat_xyzw(R: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_quat()  # (x, y, z, w), TRAC-IK's order


def _ok(robot: am.Robot, q: np.ndarray | None, T: np.ndarray) -> bool:
    if q is None or not np.all(np.isfinite(q)):
        return False
    if np.any(q < robot.lower - 1e-9) or np.any(q > robot.upper + 1e-9):
        return False
    F = robot.fk(q)
    dp = float(np.linalg.norm(F[:3, 3] - T[:3, 3]))
    c = (np.trace(F[:3, :3].T @ T[:3, :3]) - 1.0) / 2.0
    dr = float(np.arccos(np.clip(c, -1.0, 1.0)))
    return dp <= TOL and dr <= TOL


def run_case(label: str, fname: str, base: str, tip: str, n: int, seed: int) -> dict:
    import pytracik

    path = ROBOTS / fname
    robot = am.Robot.from_urdf(path, tip=tip)
    with _quiet_stderr():
        solver = pytracik.TRAC_IK(base, tip, path.read_text(), 0.005, 1e-5,
                                  pytracik.SolveType.Speed)  # fmt: skip
    pytracik.set_joint_limits(solver, robot.lower.tolist(), robot.upper.tolist())
    Q = robot.random_q(n, seed=seed)
    Ts = robot.fk(Q)
    quats = _quat_xyzw(Ts[:, :3, :3])
    q0 = np.ascontiguousarray(0.5 * (robot.lower + robot.upper))
    # FK agreement (the success rule uses armature's FK for both)
    fk_diff = max(float(np.abs(pytracik.fk(solver, q) - robot.fk(q)).max()) for q in Q[:20])
    robot.ik(Ts[0], q0, solver="numeric")  # compile / load before timing
    pytracik.ik(solver, q0, *Ts[0][:3, 3], *quats[0])

    def ours(k: int) -> tuple[float, np.ndarray | None]:
        t0 = time.perf_counter()
        res = robot.ik(Ts[k], q0, solver="numeric")
        dt = time.perf_counter() - t0
        return dt, (res.q if res.success else None)

    def theirs(k: int) -> tuple[float, np.ndarray | None]:
        T, qu = Ts[k], quats[k]
        t0 = time.perf_counter()
        sol = pytracik.ik(solver, q0, T[0, 3], T[1, 3], T[2, 3], qu[0], qu[1], qu[2], qu[3])
        dt = time.perf_counter() - t0
        return dt, (np.asarray(sol[1:]) if sol[0] >= 0 else None)

    t_a, t_t, ok_a, ok_t = [], [], 0, 0
    for k in range(n):
        order = (ours, theirs) if k % 2 == 0 else (theirs, ours)
        for f in order:
            dt, q = f(k)
            good = _ok(robot, q, Ts[k])
            if f is ours:
                t_a.append(dt)
                ok_a += good
            else:
                t_t.append(dt)
                ok_t += good
    a, t = np.array(t_a) * 1e6, np.array(t_t) * 1e6
    return {
        "label": label, "n": n, "fk_diff": fk_diff,
        "a_med": float(np.median(a)), "a_p95": float(np.percentile(a, 95)),
        "a_mean": float(a.mean()), "a_ok": ok_a / n,
        "t_med": float(np.median(t)), "t_p95": float(np.percentile(t, 95)),
        "t_mean": float(t.mean()), "t_ok": ok_t / n,
    }  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000, help="targets per robot")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "tracik.md"))
    args = ap.parse_args()
    started = time.perf_counter()
    env0 = environment(("pytracik",))
    rows = []
    for case in CASES:
        r = run_case(*case, n=args.n, seed=args.seed)
        rows.append(r)
        print(r, flush=True)
    lines = [
        "# Numeric IK: armature beside TRAC-IK",
        "",
        f"Generated by `benchmarks/bench_tracik.py` on "
        f"{datetime.now(UTC).strftime('%Y-%m-%d %H:%M')} UTC in "
        f"{time.perf_counter() - started:.0f} s; {args.n} targets per robot. See the "
        "script's docstring for the rules (one success rule: within the limits, pose within "
        "1e-5 m and 1e-5 rad, checked by FK; calls interleaved target by target).",
        "",
        f"- Load average (1/5/15 min) at the start: {env0['load average (1/5/15 min)']}.",
        "",
        "| robot | solver | success | median µs | p95 µs | mean µs | armature / TRAC-IK "
        "(median, p95) | FK agreement |",
        "|---|---|--:|--:|--:|--:|--:|--:|",
    ]
    for r in rows:
        lines.append(f"| {r['label']} | armature `ik(solver='numeric')` | {100 * r['a_ok']:.1f}% "
                     f"| {r['a_med']:.1f} | {r['a_p95']:.1f} | {r['a_mean']:.1f} | "
                     f"**{r['a_med'] / r['t_med']:.3f}×**, **{r['a_p95'] / r['t_p95']:.3f}×** "
                     f"| {r['fk_diff']:.1e} |")  # fmt: skip
        lines.append(f"| {r['label']} | TRAC-IK (Speed, 5 ms, eps 1e-5) | "
                     f"{100 * r['t_ok']:.1f}% | {r['t_med']:.1f} | {r['t_p95']:.1f} | "
                     f"{r['t_mean']:.1f} | | |")  # fmt: skip
    lines += [
        "",
        "The issue's arms also include an xArm7, a Kinova Gen3 and a UR10, whose URDFs are not "
        "in this repository; the 7R arms here are the Panda and the iiwa 14.",
        "",
        "## Environment",
        "",
        markdown_env(environment(("pytracik",))),
        "",
    ]
    Path(args.out).write_text("\n".join(lines))
    print(f"written to {args.out}")


if __name__ == "__main__":
    main()
