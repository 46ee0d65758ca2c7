"""Trajectory planning benchmark: armature beside ruckig, toppra and the Robotics Toolbox.

Cases:

* **jerk 7-DOF** — plan a rest-to-rest jerk-limited Panda motion and sample it at 1 kHz
  (q, qd, qdd at every tick). ruckig directly: ``Ruckig.calculate`` + ``Trajectory.at_time``
  per tick (its Python API has no vectorised sampler), and ``calculate`` alone (the floor
  for our planning). armature: ``plan_joint(profile="jerk")`` (includes the exact limit
  check) + ``at_rate(1000)``.
* **20-waypoint path** — TOPP-RA time-optimal parameterisation of a spline through 20
  random Panda configurations, sampled at 1 kHz. toppra directly: ``TOPPRA(...)
  .compute_trajectory`` + ``eval/evald/evaldd`` on the 1 kHz grid, with the same grid
  points armature uses. armature: ``plan_path`` + ``at_rate(1000)``.
* **rtb** — ``jtraj`` (quintic) and ``ctraj`` when ``roboticstoolbox`` imports (run this
  file with /work/venv-bench/bin/python for them); skipped otherwise.

JIT warm-up is excluded (each case runs once before timing); the figure is the median of
``--repeat`` runs. Writes a markdown table (``--out``, default stdout) with the environment.

    python benchmarks/bench_trajectory.py --repeat 30 --out benchmarks/results_trajectory.md
"""

from __future__ import annotations

import argparse
import importlib.metadata as md
import os
import platform
import statistics
import subprocess
import time

import numpy as np
import ruckig
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint

import armature as am
from armature.trajectory import plan_joint, plan_path

PANDA = am.models.panda()
Q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
Q1 = np.array([1.0, 0.1, 0.2, -1.6, 0.2, 2.2, 1.0])
V, A, J = PANDA.velocity_limits, PANDA.acceleration_limits, np.full(7, 200.0)
HZ = 1000.0


def _median(fn, repeat):
    fn()  # warm-up (numba, imports, caches)
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def ruckig_plan_and_sample():
    inp = ruckig.InputParameter(7)
    inp.current_position, inp.target_position = Q0.tolist(), Q1.tolist()
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = V.tolist(), A.tolist(), J.tolist()
    tr = ruckig.Trajectory(7)
    ruckig.Ruckig(7).calculate(inp, tr)
    n = int(np.floor(tr.duration * HZ)) + 1
    out = np.empty((n, 3, 7))
    for k in range(n):
        out[k] = tr.at_time(k / HZ)
    return out


def ruckig_plan_only():
    inp = ruckig.InputParameter(7)
    inp.current_position, inp.target_position = Q0.tolist(), Q1.tolist()
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = V.tolist(), A.tolist(), J.tolist()
    tr = ruckig.Trajectory(7)
    ruckig.Ruckig(7).calculate(inp, tr)
    return tr


def armature_jerk():
    tr = plan_joint(PANDA, Q0, Q1, "jerk", j_max=J)
    return tr.at_rate(HZ)


def armature_jerk_plan_only():
    return plan_joint(PANDA, Q0, Q1, "jerk", j_max=J)


WAY = np.random.default_rng(7).uniform(PANDA.lower + 0.3, PANDA.upper - 0.3, (20, 7))


def _toppra_grid():
    chord = np.linalg.norm(np.diff(WAY, axis=0), axis=1)
    ss = np.concatenate([[0.0], np.cumsum(chord)]) / chord.sum()
    ss[-1] = 1.0
    n = max(300, 15 * len(WAY))
    gp = np.unique(np.concatenate([np.linspace(0.0, 1.0, n), ss]))
    gp = gp[np.concatenate([[True], np.diff(gp) > 1e-12])]
    gp[-1] = 1.0
    return ss, gp


SS, GP = _toppra_grid()


def toppra_direct():
    path = ta.SplineInterpolator(SS, WAY, bc_type="clamped")
    inst = algo.TOPPRA(
        [constraint.JointVelocityConstraint(np.column_stack([-V, V])),
         constraint.JointAccelerationConstraint(np.column_stack([-A, A]))],
        path, gridpoints=GP, parametrizer="ParametrizeConstAccel",
    )  # fmt: skip
    tr = inst.compute_trajectory(0, 0)
    t = np.arange(0.0, tr.duration, 1.0 / HZ)
    return tr(t), tr(t, 1), tr(t, 2)


def armature_path():
    tr = plan_path(PANDA, WAY)
    return tr.at_rate(HZ)


def _rtb_cases():
    try:
        import roboticstoolbox as rtb
        from spatialmath import SE3
    except Exception:  # noqa: BLE001 - any import failure means: skip
        return None
    T = 2.0  # a quintic needs longer than the jerk-limited optimum
    n = int(T * HZ) + 1
    T0, T1 = PANDA.fk(Q0), PANDA.fk(Q1)

    def jtraj():
        tr = rtb.jtraj(Q0, Q1, n)
        return tr.q, tr.qd, tr.qdd

    def ctraj():
        return rtb.ctraj(SE3(T0, check=False), SE3(T1, check=False), n)

    def arm_quintic():
        return plan_joint(PANDA, Q0, Q1, "quintic", duration=T).at_rate(HZ)

    return [
        ("quintic 7-DOF, 1 kHz", "rtb.jtraj", jtraj, arm_quintic),
        ("Cartesian line poses, 1 kHz", "rtb.ctraj (poses only, no IK)", ctraj, None),
    ]


def _env():
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, check=False).stdout.strip()  # fmt: skip
    except OSError:
        commit = "?"
    vers = []
    for p in ("numpy", "numba", "ruckig", "toppra", "roboticstoolbox-python"):
        try:
            vers.append(f"{p} {md.version(p)}")
        except md.PackageNotFoundError:
            pass
    return (
        f"- CPU: {cpu}, {os.cpu_count()} logical cores; threads: "
        f"NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS', 'default')}\n"
        f"- Python {platform.python_version()}, armature {am.__version__} (commit {commit})\n"
        f"- {', '.join(vers)}\n"
        "- JIT warm-up excluded; median of the repeats"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    r = args.repeat
    rows = []
    t_rk = _median(ruckig_plan_and_sample, r)
    t_rk_plan = _median(ruckig_plan_only, r)
    t_am = _median(armature_jerk, r)
    t_am_plan = _median(armature_jerk_plan_only, r)
    rows.append(("jerk 7-DOF plan + 1 kHz sampling", "ruckig (calculate + at_time loop)",
                 t_rk, t_am))  # fmt: skip
    rows.append(("jerk 7-DOF plan only", "ruckig calculate", t_rk_plan, t_am_plan))
    t_tp = _median(toppra_direct, max(r // 3, 3))
    t_ap = _median(armature_path, max(r // 3, 3))
    rows.append(("20-waypoint path, TOPP-RA + 1 kHz", "toppra (compute_trajectory + eval)",
                 t_tp, t_ap))  # fmt: skip
    rtb = _rtb_cases()
    if rtb is None:
        rows.append(("quintic / Cartesian line", "roboticstoolbox not importable: skipped",
                     float("nan"), float("nan")))  # fmt: skip
    else:
        for name, peer, fn, ours in rtb:
            tp = _median(fn, r)
            ta_ = _median(ours, r) if ours is not None else float("nan")
            rows.append((name, peer, tp, ta_))
    lines = ["# Trajectory benchmark", "", _env(), "",
             "| case | peer | peer [ms] | armature [ms] | armature / peer |",
             "|---|---|---:|---:|---:|"]  # fmt: skip
    for name, peer, tp, tam in rows:
        ratio = tam / tp if np.isfinite(tp) and np.isfinite(tam) else float("nan")
        lines.append(f"| {name} | {peer} | {tp * 1e3:.3f} | {tam * 1e3:.3f} | {ratio:.2f} |")
    lines += ["", "Overhead = armature / peer - 1 (the target is <= 20 % where armature wraps"
              " the peer: the jerk and TOPP-RA rows). armature's plan includes the exact limit"
              " check of every piece; its sampling is vectorised."]  # fmt: skip
    text = "\n".join(lines) + "\n"
    if args.out:
        with open(args.out, "w", encoding="utf-8") as fh:
            fh.write(text)
    print(text)


if __name__ == "__main__":
    main()
