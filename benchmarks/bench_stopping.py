"""Stopping time and distance against speed: ``halt()`` and ``estop()`` at mid-motion.

Run: ``python benchmarks/bench_stopping.py [--out benchmarks/results/stopping.md]``

For the UR5, the Panda and the PUMA 560 (``am.models``), a ``movej`` at ``speed`` 0.1, 0.25,
0.5 and 1.0 under ``am.Controller(rate=500, clock="sim")`` is stopped by ``arm.halt()``, and
separately by ``arm.estop()`` (then ``arm.reset()``), at the time of its peak speed (the
middle of the motion, found by a first run of the same motion to the end). From
``arm.log()`` (the commanded state, every cycle):

* *speed at stop*: the largest joint speed |q̇| of the last command before the stop;
* *time to rest*: from the stop command to the first cycle with every q̇ = q̈ = 0;
* *distance*: the largest travel of any joint from the stop command to rest;
* *ideal*: the time-optimal jerk-limited stop of one joint from that speed at the arm's
  full limits (``_stopping.Stop1D``, the closed form the brake samples), for the joint
  whose own stop takes longest — the one the arm's straight-line stop follows; beside it
  the formula ``v²/(2a) + v·a/(2j)`` (reached when ``v ≥ a²/j``; below that the stop is
  ``v·√(v/j)``, with no constant-acceleration phase) and the jerk-free ``v²/(2a)``.

Every stop brakes at the arm's full acceleration and jerk limits, whatever the speed of the
motion it stops, so time and distance shrink with speed. The simulated clock makes every
figure exact to the cycle (2 ms) and the same on every run.

Limits: the Panda's model gives velocity, acceleration and jerk limits; the UR5's gives
velocity limits only and the PUMA 560's (a DH table) none, so the missing ones are passed
to ``attach(limits=...)`` (the control layer's defaults, named here so that the table does
not depend on them): UR5 4 rad/s², 40 rad/s³; PUMA 560 1 rad/s, 4 rad/s², 40 rad/s³.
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
from armature.control import EStopError  # noqa: E402
from armature.control._stopping import Stop1D, plan_stop  # noqa: E402

SPEEDS = (0.1, 0.25, 0.5, 1.0)
RATE = 500.0

# robot -> (model, limit overrides for what the model lacks, start, goal): long joint
# moves that reach the velocity limit at full speed, inside the position limits
ROBOTS = {
    "UR5": (
        am.models.ur5,
        {"acceleration": 4.0, "jerk": 40.0},
        [-2.0, -2.2, 1.2, -1.0, -1.0, 0.0],
        [2.0, -0.6, -0.4, -2.5, 1.0, 1.5],
    ),
    "Panda": (
        am.models.panda,
        {},
        [-2.4, -1.2, -2.0, -2.6, -2.0, 0.5, -2.0],
        [2.4, 1.2, 2.0, -0.5, 2.0, 3.2, 2.0],
    ),
    "PUMA 560": (
        am.models.puma560,
        {"velocity": 1.0, "acceleration": 4.0, "jerk": 40.0},
        [-1.5, -1.2, -0.5, -1.5, -1.0, -1.5],
        [1.5, 0.2, 1.0, 1.5, 1.0, 1.5],
    ),
}


def _peak_offset(ctl, arm, q_goal, speed):
    """Seconds from a movej call to the middle of its motion (a first run, to the end)."""
    t0 = ctl.time
    arm.movej(q_goal, speed=speed)
    arm.wait()
    log = arm.log()
    moving = (log.t > t0) & (np.abs(log.qd).max(axis=1) > 0)
    t = log.t[moving]
    return 0.5 * (t[0] + t[-1]) - t0


def _stop(ctl, arm, q_goal, speed, offset, how, lim):
    """Stop a movej ``offset`` s after its start; the figures of the stop, from the log."""
    arm.movej(q_goal, speed=speed)
    ctl.sleep(offset)
    t_stop = ctl.time
    if how == "halt":
        arm.halt()
        arm.wait()
    else:
        arm.estop()
        try:
            arm.wait()
        except EStopError:
            pass  # the wait of an e-stopped motion raises once the brake is at rest
        arm.reset()
    log = arm.log()
    before = np.flatnonzero(log.t <= t_stop + 1e-12)[-1]
    after = np.flatnonzero(log.t > t_stop + 1e-12)
    still = (np.abs(log.qd[after]).max(axis=1) == 0) & (np.abs(log.qdd[after]).max(axis=1) == 0)
    rest = after[np.argmax(still)]
    q0, qd0, qdd0 = log.q[before], log.qd[before], log.qdd[before]
    travel = np.abs(log.q[before : rest + 1] - q0).max(axis=0)
    V, A, J = (lim.velocity.tolist(), lim.acceleration.tolist(), lim.jerk.tolist())
    stops = [Stop1D(0.0, float(qd0[i]), float(qdd0[i]), A[i], J[i]) for i in range(len(qd0))]
    k = int(np.argmax([s.duration for s in stops]))  # the joint whose own stop is longest
    f = int(np.argmax(np.abs(qd0)))  # the fastest joint
    v, a, j = abs(float(qd0[f])), A[f], J[f]
    formula = v * v / (2 * a) + v * a / (2 * j) if v >= a * a / j else v * np.sqrt(v / j)
    plan = plan_stop(q0.tolist(), qd0.tolist(), qdd0.tolist(), V, A, J)
    plan_d = max(
        max(abs(lo - x), abs(hi - x)) for lo, hi, x in zip(plan.lo, plan.hi, q0, strict=True)
    )
    return {
        "f": f,
        "v": v,
        "k": k,
        "t_rest": float(log.t[rest] - t_stop),
        "d": float(travel.max()),
        "d_joint": int(np.argmax(travel)),
        "ideal_t": stops[k].duration,
        "plan_d": plan_d,
        "alone": abs(stops[f].p_end),
        "formula": formula,
        "plain": v * v / (2 * a),
        "a_ratio": float(np.abs(log.qdd[before + 1 : rest + 1, k]).max()) / A[k],
        "line": plan.line,
    }


def run_robot(name):
    model, overrides, qa, qb = ROBOTS[name]
    robot = model()
    rows = []
    with am.Controller(rate=RATE, clock="sim") as ctl:
        arm = ctl.attach(robot, name="arm", q0=qa, limits=overrides or None)
        lim = arm.limits
        for speed in SPEEDS:
            off = _peak_offset(ctl, arm, qb, speed)
            arm.movej(qa)
            arm.wait()
            r = {"robot": name, "speed": speed, "joints": robot.joint_names}
            for how in ("halt", "estop"):
                r[how] = _stop(ctl, arm, qb, speed, off, how, lim)
                arm.movej(qa)
                arm.wait()
            rows.append(r)
            print(_row(r), flush=True)
    return rows, lim


HEAD = (
    "| robot | speed | fastest joint: speed at stop | time to rest: halt / estop | ideal time "
    "| distance (max over joints): halt / estop | ideal, the arm on its line (`plan_stop`) "
    "| fastest joint alone (`Stop1D`) | v²/2a + va/2j | v²/2a | brake's peak \\|q̈\\| / a |"
)
SEP = "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"


def _row(r):
    jn, h, e = r["joints"], r["halt"], r["estop"]
    return (
        f"| {r['robot']} | {r['speed']:g} | {jn[h['f']]}: {h['v']:.3f} rad/s | "
        f"{h['t_rest'] * 1e3:.0f} / {e['t_rest'] * 1e3:.0f} ms | "
        f"{h['ideal_t'] * 1e3:.1f} ms ({jn[h['k']]}) | "
        f"{h['d'] * 1e3:.1f} / {e['d'] * 1e3:.1f} mrad ({jn[h['d_joint']]}) | "
        f"{h['plan_d'] * 1e3:.1f} mrad | {h['alone'] * 1e3:.1f} mrad | "
        f"{h['formula'] * 1e3:.1f} mrad | {h['plain'] * 1e3:.1f} mrad | {h['a_ratio']:.2f} |"
    )


def _limits_line(name, lim):
    def fmt(a):
        a = np.asarray(a)
        return f"{a[0]:g}" if np.all(a == a[0]) else "/".join(f"{x:g}" for x in a)

    over = ROBOTS[name][1]
    src = (
        "the model's"
        if not over
        else "the model's, and `limits=` " + ", ".join(f"{k}={v:g}" for k, v in over.items())
    )
    return (
        f"- **{name}** ({src}): velocity {fmt(lim.velocity)} rad/s, acceleration "
        f"{fmt(lim.acceleration)} rad/s², jerk {fmt(lim.jerk)} rad/s³"
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "stopping.md"))
    args = ap.parse_args()
    env = environment(packages=("ruckig", "cloudpickle"))
    date = time.strftime("%Y-%m-%d %H:%M %Z")
    print(HEAD, SEP, sep="\n", flush=True)
    rows, lims = [], []
    for name in ROBOTS:
        r, lim = run_robot(name)
        rows += r
        lims.append(_limits_line(name, lim))
    on_line = all(r[h]["line"] for r in rows for h in ("halt", "estop"))
    lines = [
        "# Stopping time and distance against speed",
        "",
        f"Generated by `benchmarks/bench_stopping.py` on {date}: "
        "`python benchmarks/bench_stopping.py` (the machine: see Environment; under the "
        "simulated clock the figures do not depend on it).",
        "",
        "A `movej` at each `speed` is stopped at its peak speed (the middle of the motion, "
        "from a first run of the same motion to the end) by `arm.halt()` and, separately, by "
        '`arm.estop()` (then `arm.reset()`), under `am.Controller(rate=500, clock="sim")`; '
        "the figures come from `arm.log()` (the commanded state, 2 ms cycles).",
        "",
        "- *time to rest*: from the stop command to the first cycle with q̇ = q̈ = 0 (a whole "
        "number of cycles); *ideal time*: the time-optimal jerk-limited stop of the joint "
        "whose own stop is longest (`_stopping.Stop1D`), which the whole arm follows, scaled, "
        "to stay on its joint-space line;",
        "- *distance*: the largest travel of any joint from the stop command to rest; "
        "*ideal, the arm on its line*: the same from `_stopping.plan_stop` (the closed form "
        "the brake samples and the gate checks); *fastest joint alone*: `Stop1D` of the "
        "fastest joint by itself, in closed form `v²/2a + va/2j` when v ≥ a²/j (below that "
        "the stop has no constant-deceleration phase: v·√(v/j)); `v²/2a` leaves out the jerk "
        "limit. Where the arm's distance exceeds the fastest joint's own, another joint "
        "needs longer to stop and the fastest one follows it to keep the path;",
        "- *brake's peak |q̈| / a*: the deceleration the brake reached on the joint whose "
        "stop is longest, against that joint's full limit (below 1 where the speed is under "
        "a²/j and the profile is a jerk ramp up and down).",
        "",
        "Every stop " + ("kept the joint-space line. " if on_line else "") + "Limits (the "
        "arm's full limits, which the brake uses whatever the motion's `speed`):",
        "",
        *lims,
        "",
        HEAD,
        SEP,
        *[_row(r) for r in rows],
        "",
        "Before the redesign (issue 17) a stop braked with the running segment's limits "
        "scaled by speed² and speed³: the Panda's `estop()` at `speed=0.1` took 1.87 s to "
        "reach rest, against 0.19 s at full speed. At the full limits it takes as long as "
        "the speed needs, and the slower motion stops sooner.",
        "",
        "## Environment",
        "",
        markdown_env(env),
        "",
    ]
    Path(args.out).write_text("\n".join(lines))
    print(f"written to {args.out}")


if __name__ == "__main__":
    main()
