"""Trajectory planning benchmark: armature beside ruckig, toppra and the Robotics Toolbox.

Cases:

* **jerk 7-DOF** — plan a rest-to-rest jerk-limited Panda motion and sample it at 1 kHz
  (q, qd, qdd at every tick). ruckig directly: ``Ruckig.calculate`` + ``Trajectory.at_time``
  per tick (its Python API has no vectorised sampler), and ``calculate`` alone, with its
  ``Ruckig``, ``InputParameter`` and ``Trajectory`` built per plan and built once and
  reused (its fastest documented use). armature: ``plan_joint(profile="jerk")``, and beside
  ruckig's reused objects a ``JointPlanner`` (limits resolved once) — each plan
  includes checking the boundary states, merging the joints'
  pieces and the exact check of every piece against every limit and of the goal state —
  + ``at_rate(1000)``.
* **20-waypoint path** — TOPP-RA time-optimal parameterisation of a spline through 20
  random Panda configurations, sampled at 1 kHz. toppra directly: ``TOPPRA(...)
  .compute_trajectory`` + ``eval/evald/evaldd`` on the 1 kHz grid, with the same grid
  points armature uses. armature: ``plan_path`` (its own compiled TOPP-RA: the same stage
  constraints, each stage solved exactly) + ``at_rate(1000)``.
* **quintic** — ``rtb.jtraj`` (q, qd, qdd at n points) against armature's quintic plan
  sampled at the same n points, when ``roboticstoolbox`` imports; skipped otherwise.

Plan-only rows time the planning call alone (ruckig ``calculate``, toppra
``compute_trajectory``, armature ``plan_joint`` / ``plan_path``), the figure that counts for a
controller that replans every cycle; the other rows add 1 kHz sampling.

Every repeat times each library of a case back to back (interleaved), so load on this shared
machine hits them alike; each repeat is the mean of enough calls to last ~20 ms. The table
gives the min (least disturbed), the median and the run-to-run range (max / min) over the
repeats; ratios use the min. JIT warm-up is excluded (each statement runs before timing);
the compile time of the trajectory kernels on a clean numba cache is measured separately, in
a subprocess (``benchmarks/bench_startup.py`` measures whole first uses).

    python benchmarks/bench_trajectory.py                 # full, about a minute
    python benchmarks/bench_trajectory.py --quick         # smoke test, < 60 s
    python benchmarks/bench_trajectory.py --out benchmarks/results/trajectory.md
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import ruckig
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint

import armature as am
from armature.trajectory import JointPlanner, plan_joint, plan_path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _env import environment, markdown_env  # noqa: E402

PEERS = ("ruckig", "toppra", "roboticstoolbox-python", "spatialmath-python")
PANDA = am.models.panda()
Q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
Q1 = np.array([1.0, 0.1, 0.2, -1.6, 0.2, 2.2, 1.0])
V, A, J = PANDA.velocity_limits, PANDA.acceleration_limits, np.full(7, 200.0)
HZ = 1000.0


# ---------------------------------------------------------------------- jerk-limited
def ruckig_plan_only():
    inp = ruckig.InputParameter(7)
    inp.current_position, inp.target_position = Q0.tolist(), Q1.tolist()
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = V.tolist(), A.tolist(), J.tolist()
    tr = ruckig.Trajectory(7)
    ruckig.Ruckig(7).calculate(inp, tr)
    return tr


# ruckig's fastest documented use: one calculator, input and trajectory, built once and
# reused (its examples), with the new start and target set per plan
_OTG, _INP, _OUT = ruckig.Ruckig(7), ruckig.InputParameter(7), ruckig.Trajectory(7)
_INP.max_velocity, _INP.max_acceleration, _INP.max_jerk = V.tolist(), A.tolist(), J.tolist()


def ruckig_plan_reused():
    _INP.current_position, _INP.target_position = Q0.tolist(), Q1.tolist()
    _OTG.calculate(_INP, _OUT)
    return _OUT


def ruckig_plan_and_sample():
    tr = ruckig_plan_only()
    n = int(np.floor(tr.duration * HZ)) + 1
    out = np.empty((n, 3, 7))
    for k in range(n):
        out[k] = tr.at_time(k / HZ)
    return out


def armature_jerk_plan_only():
    return plan_joint(PANDA, Q0, Q1, "jerk", j_max=J)


# armature's counterpart of ruckig's reused objects: a planner with its limits resolved once
_PLANNER = JointPlanner(PANDA, "jerk", j_max=J)


def armature_jerk_planner():
    return _PLANNER.plan(Q0, Q1)


def armature_jerk():
    return plan_joint(PANDA, Q0, Q1, "jerk", j_max=J).at_rate(HZ)


def _check_jerk() -> str:
    out = ruckig_plan_and_sample()
    _, q, qd, qdd = armature_jerk()
    n = out.shape[0]
    d = max(np.abs(out[:, 0] - q[:n]).max(), np.abs(out[:, 1] - qd[:n]).max(),
            np.abs(out[:, 2] - qdd[:n]).max())  # fmt: skip
    return f"max diff q/qd/qdd {d:.1e}"


# ---------------------------------------------------------------------- TOPP-RA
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


def _toppra_traj():
    path = ta.SplineInterpolator(SS, WAY, bc_type="clamped")
    inst = algo.TOPPRA(
        [constraint.JointVelocityConstraint(np.column_stack([-V, V])),
         constraint.JointAccelerationConstraint(np.column_stack([-A, A]))],
        path, gridpoints=GP, parametrizer="ParametrizeConstAccel",
    )  # fmt: skip
    return inst.compute_trajectory(0, 0)


def toppra_direct():
    tr = _toppra_traj()
    t = np.arange(0.0, tr.duration, 1.0 / HZ)
    return tr(t), tr(t, 1), tr(t, 2)


def armature_path():
    return plan_path(PANDA, WAY).at_rate(HZ)


def armature_path_plan_only():
    return plan_path(PANDA, WAY)


def _check_toppra() -> str:
    ref = _toppra_traj().duration
    ours = plan_path(PANDA, WAY).duration
    return f"duration {ours:.6f} s vs {ref:.6f} s ({ours / ref - 1:+.2e} relative)"


# ---------------------------------------------------------------------- rtb
def _rtb_cases():
    try:
        import roboticstoolbox as rtb
    except Exception:  # noqa: BLE001 - any import failure means: skip
        return []
    T = 2.0  # a quintic needs longer than the jerk-limited optimum
    n = int(T * HZ) + 1

    def jtraj():
        tr = rtb.jtraj(Q0, Q1, n)
        return tr.q, tr.qd, tr.qdd

    def arm_quintic():
        return plan_joint(PANDA, Q0, Q1, "quintic", duration=T).at_rate(HZ)

    def check_jtraj() -> str:
        tr = rtb.jtraj(Q0, Q1, n)
        _, q, qd, qdd = arm_quintic()
        d = max(np.abs(tr.q - q).max(), np.abs(tr.qd / T - qd).max())  # rtb: per step
        return f"max diff q/qd {d:.1e} (rtb qd scaled by 1/T)"

    return [("quintic 7-DOF, 2 s at 1 kHz", "rtb.jtraj", jtraj, arm_quintic, check_jtraj)]


# ---------------------------------------------------------------------- timing
def _calls_for(fn, budget=0.02) -> int:
    t0 = time.perf_counter()
    fn()
    dt = max(time.perf_counter() - t0, 1e-7)
    return max(1, int(budget / dt))


def _interleaved(fns, repeat):
    """Per function, the per-call time of each repeat; the functions alternate."""
    for f in fns:
        f()  # warm-up (numba, imports, caches)
    numbers = [_calls_for(f) for f in fns]
    out: list[list[float]] = [[] for _ in fns]
    for _ in range(repeat):
        for k, (f, n) in enumerate(zip(fns, numbers, strict=True)):
            t0 = time.perf_counter()
            for _ in range(n):
                f()
            out[k].append((time.perf_counter() - t0) / n)
    return out


_COLD = {
    "import": "import armature.trajectory",
    "first jerk plan + 1 kHz sampling": (
        "import numpy as np, armature as am; from armature.trajectory import plan_joint;"
        " P = am.models.panda(); t = time.process_time();"
        f" plan_joint(P, np.array({Q0.tolist()!r}), np.array({Q1.tolist()!r}), 'jerk',"
        " j_max=200.0).at_rate(1000.0)"
    ),
    "every trajectory kernel": (
        "import armature.trajectory._kernels as k; t = time.process_time(); k.compile_all()"
    ),
}


def _compile_time() -> str:
    """CPU seconds, on an empty numba cache (a clean CI run), fresh process each.

    The kernels compile on first use (or load from numba's cache): the import, a first
    rest-to-rest jerk plan sampled at 1 kHz (what it compiles), and every trajectory kernel.
    """
    parts = []
    for what, stmt in _COLD.items():
        code = f"import time; t = time.process_time(); {stmt}; print(time.process_time() - t)"
        with tempfile.TemporaryDirectory() as d:
            env = dict(os.environ, NUMBA_CACHE_DIR=d)
            try:
                out = subprocess.run([sys.executable, "-c", code], env=env,
                                     capture_output=True, text=True, check=True)  # fmt: skip
            except subprocess.CalledProcessError as exc:
                return f"n/a ({what}: {exc.stderr.strip().splitlines()[-1]})"
            parts.append(f"{what} {float(out.stdout.strip()):.2f} s")
    return "; ".join(parts)


def _ms(x: float) -> str:
    return f"{x * 1e3:.3f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--quick", action="store_true", help="3 repeats, no compile-time run")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    if args.quick:
        args.repeat = 3
    started = time.perf_counter()
    env0 = environment(PEERS)
    cases = [
        ("jerk 7-DOF plan + 1 kHz sampling", "ruckig (calculate + at_time loop)",
         ruckig_plan_and_sample, armature_jerk, _check_jerk),
        ("jerk 7-DOF plan only", "ruckig calculate (new objects per plan)",
         ruckig_plan_only, armature_jerk_plan_only, None),
        ("jerk 7-DOF plan only (reused: ruckig's objects, armature's JointPlanner)",
         "ruckig calculate (objects reused)", ruckig_plan_reused, armature_jerk_planner, None),
        ("20-waypoint path, TOPP-RA + 1 kHz", "toppra (compute_trajectory + eval)",
         toppra_direct, armature_path, _check_toppra),
        ("20-waypoint path, TOPP-RA plan only", "toppra compute_trajectory", _toppra_traj,
         armature_path_plan_only, None),
        *_rtb_cases(),
    ]  # fmt: skip
    rows = []
    for name, peer, fp, fa, check in cases:
        fns = [fp] if fa is None else [fp, fa]
        times = _interleaved(fns, args.repeat)
        tp = times[0]
        ta_ = times[1] if fa is not None else [float("nan")]
        rows.append((name, peer, min(tp), statistics.median(tp), max(tp) / min(tp),
                     min(ta_), statistics.median(ta_), max(ta_) / min(ta_),
                     check() if check else ""))  # fmt: skip
    if not _rtb_cases():
        rows.append(("quintic", "roboticstoolbox not importable: skipped",
                     *[float("nan")] * 6, ""))  # fmt: skip
    compile_s = "not measured (--quick)" if args.quick else _compile_time()
    lines = [
        "# Trajectory benchmark: armature beside ruckig, toppra and the Robotics Toolbox",
        "",
        f"Generated by `benchmarks/bench_trajectory.py` on"
        f" {datetime.now(UTC):%Y-%m-%d %H:%M} UTC in {time.perf_counter() - started:.0f} s.",
        "",
        "**This machine is shared with other agents and their test runs, so timings are"
        " noisy.** The libraries of a case are interleaved within every repeat; each repeat"
        " is the mean of as many calls as fill ~20 ms. Ratios are *armature / peer* on the"
        f" min over {args.repeat} repeats (< 1: armature is faster). JIT warm-up is excluded.",
        "",
        f"- Trajectory kernels' cold compile, CPU time: {compile_s}.",
        f"- Load average (1/5/15 min) at the start: {env0['load average (1/5/15 min)']}.",
        "",
        "| case | peer | peer min [ms] | peer median [ms] | range | armature min [ms] |"
        " armature median [ms] | range | armature / peer | check |",
        "|---|---|--:|--:|--:|--:|--:|--:|--:|---|",
    ]
    for name, peer, pmin, pmed, prng, amin, amed, arng, chk in rows:
        ratio = amin / pmin if np.isfinite(pmin) and np.isfinite(amin) else float("nan")
        lines.append(f"| {name} | {peer} | {_ms(pmin)} | {_ms(pmed)} | {prng:.2f} |"
                     f" {_ms(amin)} | {_ms(amed)} | {arng:.2f} | {ratio:.2f} |"
                     f" {chk} |")  # fmt: skip
    faster = [f"{name} vs {peer} ({amin / pmin:.2f}×)" for name, peer, pmin, _, _, amin, *_ in rows
              if np.isfinite(pmin) and np.isfinite(amin) and amin > pmin]  # fmt: skip
    lines += [
        "",
        "**Where the peer is still faster:** " + ("; ".join(faster) if faster else "nowhere") + ".",
        "",
        "Targets (issue 19): jerk plan-only ≤ 1.5× ruckig; TOPP-RA plan-only ≤ 1.2× toppra;"
        " quintic ≤ 1.0× rtb.jtraj. armature's plans include resolving the limits, checking"
        " the boundary states and the exact check of every piece against every limit (and"
        " the goal state); a rest-to-rest jerk plan is ruckig's time-synchronised profile in"
        " closed form, in one compiled call that also checks it; its TOPP-RA plan is"
        " toppra's algorithm in one compiled call (each stage's linear program solved"
        " exactly), composed into exact polynomial pieces and slowed where the limits are"
        " exceeded between grid points (hence a longer duration than toppra's own"
        " trajectory, which exceeds them there). Sampling is vectorised (a compiled Horner"
        " sampler)."
        " ruckig's plan-only figures are its C++ calculation behind one Python call, with"
        " its objects built per plan or built once and reused (its fastest documented use:"
        " the ratio that counts).",
        "",
        "## Environment",
        "",
        markdown_env(environment(PEERS)),
    ]
    text = "\n".join(lines) + "\n"
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
    print(text)


if __name__ == "__main__":
    main()
