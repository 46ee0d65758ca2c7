"""Motion programming benchmarks (issue 21): blended transitions and servo streaming.

Run: ``python benchmarks/bench_motion.py [--out benchmarks/results/motion.md]``

Simulated clock (500 Hz), so every figure is exact and the same on every run:

* Blends: a UR5 sequence of joint moves (0.3 rad on every joint each, the issue's
  program) with stops against ``blend=`` 0.01-0.1 rad: total time, the saving, the
  closest approach to each via target, and the whole log held to the limits.
* Servo: the UR5 streaming ``servo(q)`` targets of a 0.25 Hz sine (0.2 rad on every joint,
  peak 0.31 rad/s, 0.49 rad/s²) at 10-500 Hz: the tracking error against the true signal,
  median and maximum once settled (after 1 s), and against the latest target sent.
* Replay under the slider: a recorded UR5 program (blended, or with a rest between its
  moves) played with ``ctl.speed`` set before ``play`` or moved while it plays (taken at
  the trajectory's next rest): the time it took against the recording's, the largest
  distance of a played command from the recorded path, the whole log held to the limits.
* Payload (MuJoCo, when installed): a Panda's three ``movej`` with 0 and 2 kg declared by
  ``set_payload``: the largest joint error when ``wait()`` returned and the time it took
  to settle after the trajectory ended.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _env import environment, markdown_env  # noqa: E402

import armature as am  # noqa: E402

HOME = np.array([0.0, -1.57, 1.57, -1.57, -1.57, 0.0])
RATE = 500.0


def _within(log, lim) -> bool:
    dt = 1.0 / RATE
    v, a, j = (np.asarray(x) for x in (lim.velocity, lim.acceleration, lim.jerk))
    ok = np.all(np.abs(log.qd) <= v * (1 + 1e-9)) and np.all(np.abs(log.qdd) <= a * (1 + 1e-9))
    ok &= np.all(np.abs(np.diff(log.qdd, axis=0)) <= j * dt * (1 + 1e-6) + 1e-6)
    return bool(ok)


def blend_row(blend: float, n: int = 3) -> tuple[float, list[float], bool]:
    with am.Controller(rate=RATE, clock="sim", response_timeout=30.0) as ctl:
        arm = ctl.attach(am.models.ur5(), name="ur5", q0=HOME)
        t0 = ctl.time
        for k in range(1, n + 1):
            arm.movej(HOME + 0.3 * k, blend=blend if k < n else 0.0)
        arm.wait()
        T = ctl.time - t0
        log = arm.log()
        near = [float(np.abs(log.q - (HOME + 0.3 * k)).max(axis=1).min()) for k in range(1, n)]
        return T, near, _within(log, arm.limits)


def servo_row(hz: float, seconds: float = 4.0) -> tuple[float, float, float, bool]:
    amp, w = 0.2, 2 * np.pi * 0.25
    with am.Controller(rate=RATE, clock="sim", response_timeout=30.0) as ctl:
        arm = ctl.attach(am.models.ur5(), name="ur5", q0=HOME)
        t0 = ctl.time
        every = 1.0 / hz
        sent_t, sent_q = [], []
        for k in range(int(round(seconds * hz))):
            t = k * every
            q = HOME + amp * np.sin(w * t)
            arm.servo(q=q, servo_timeout=max(0.1, 2 * every))
            sent_t.append(t)
            sent_q.append(q)
            ctl.sleep(every)
        log = arm.log()
        arm.halt()
        i = int(np.searchsorted(log.t, t0 + 1.0))
        t = log.t[i:] - t0
        err = np.abs(log.q[i:] - (HOME + amp * np.sin(w * t[:, None]))).max(axis=1)
        k = np.searchsorted(np.array(sent_t), t - 1e-12, side="right") - 1
        last = np.abs(log.q[i:] - np.array(sent_q)[k]).max(axis=1)
        return float(np.median(err)), float(err.max()), float(last.max()), _within(log, arm.limits)


def _record(arm, ctl, rest: bool):
    t0 = ctl.time
    if rest:
        arm.movej(HOME + 0.3)
        arm.stop(0.4)
    else:
        arm.movej(HOME + 0.3, blend=0.05)
    arm.movej(HOME - 0.2)
    arm.wait()
    log = arm.log()
    i = max(int(np.searchsorted(log.t, t0)) - 1, 0)
    rec = am.control.Log(log.t[i:], log.q[i:], log.qd[i:], log.qdd[i:], log.q_measured[i:],
                         log.state[i:], log.joint_names)  # fmt: skip
    return am.Trajectory.from_log(rec), rec


def _off_path(traj, q) -> float:
    t = np.linspace(0.0, traj.duration, int(traj.duration / 2e-5) + 1)
    P = traj.sample(t)[0]
    worst = 0.0
    for row in q:
        k = int(np.argmin(np.abs(P - row).max(axis=1)))
        best = np.inf
        for a, b in ((max(k - 1, 0), k), (k, min(k + 1, len(P) - 1))):
            d = P[b] - P[a]
            u = 0.0 if not d.any() else float(np.clip((row - P[a]) @ d / (d @ d), 0, 1))
            best = min(best, float(np.abs(row - P[a] - u * d).max()))
        worst = max(worst, best)
    return worst


def replay_row(rest: bool, before: float, change) -> tuple[float, float, float, bool]:
    with am.Controller(rate=RATE, clock="sim", response_timeout=30.0) as ctl:
        arm = ctl.attach(am.models.ur5(), name="ur5", q0=HOME)
        traj, rec = _record(arm, ctl, rest)
        arm.movej(rec.q[0])
        arm.wait()
        ctl.speed = before
        t0 = ctl.time
        arm.play(traj)
        if change is not None:
            ctl.sleep(change[0])
            ctl.speed = change[1]
        arm.wait()
        log = arm.log()
        i = max(int(np.searchsorted(log.t, t0)) - 1, 0)
        start = int(np.flatnonzero((log.q[i:] == rec.q[0]).all(axis=1))[-1]) + i
        played = float(log.t[-1] - log.t[start])
        return traj.duration, played, _off_path(traj, log.q[start:]), _within(log, arm.limits)


def payload_row(mass: float) -> tuple[float, float] | None:
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return None
    import warnings

    ready = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    step = np.array([0.2, 0.15, -0.2, 0.2, 0.2, -0.15, 0.2])
    errs, settle = [], []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with am.Controller(rate=RATE, clock="sim", response_timeout=30.0) as ctl:
            arm = ctl.attach(am.models.get("panda_urdf"), driver="mujoco", q0=ready)
            arm.set_payload(mass, [0.0, 0.0, 0.05], np.diag([0.004, 0.004, 0.002]))
            for k in (1, 2, 3):
                goal = ready + k * step
                t0 = ctl.time
                arm.movej(goal)
                arm.wait()
                errs.append(float(np.abs(arm.q - goal).max()))
                log = arm.log()
                at = np.flatnonzero((log.t > t0) & (np.abs(log.q - goal).max(axis=1) == 0))
                settle.append(float(ctl.time - log.t[at[0]]))
    return max(errs), max(settle)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "motion.md"))
    args = ap.parse_args()
    env = environment(packages=("ruckig",))
    lines = ["# Motion programming", "", "Generated by `benchmarks/bench_motion.py` "
             "(simulated clock, 500 Hz: exact, the same on every run).", "",
             "## Environment", "", markdown_env(env), "",
             "## Blended transitions", "",
             "UR5, `movej` to home + 0.3, + 0.6, + 0.9 rad (every joint), the first two with "
             "`blend=`; *closest* is the largest joint error at the closest approach to each "
             "via target (0: it stopped there).", "",
             "| blend [rad] | total time | saved | closest to via 1, 2 [rad] | within limits |",
             "|---:|---:|---:|---|---|"]  # fmt: skip
    base = None
    for b in (0.0, 0.01, 0.03, 0.05, 0.1):
        T, near, ok = blend_row(b)
        base = T if base is None else base
        saved = f"{base - T:.3f} s ({(base - T) / base * 100:.0f}%)"
        lines.append(f"| {b:g} | {T:.3f} s | {saved} | {', '.join(f'{x:.4f}' for x in near)} | "
                     f"{'yes' if ok else 'NO'} |")  # fmt: skip
        print(lines[-1], flush=True)
    lines += ["", "## Servo tracking error against the stream rate", "",
              "UR5, `servo(q)` of a 0.25 Hz sine, 0.2 rad amplitude on every joint (peak "
              "0.31 rad/s, 0.49 rad/s²; the UR5's limits 3.15 rad/s, 4 rad/s²), 4 s; error = "
              "largest joint error of the command, after 1 s. *vs latest target*: against the "
              "last target sent (what a stream without look-ahead can know).", "",
              "| stream rate | error median | error max | vs latest target, max | within limits |",
              "|---:|---:|---:|---:|---|"]  # fmt: skip
    for hz in (10, 25, 50, 100, 250, 500):
        med, mx, last, ok = servo_row(hz)
        lines.append(f"| {hz} Hz | {med:.2e} rad | {mx:.2e} rad | {last:.2e} rad | "
                     f"{'yes' if ok else 'NO'} |")  # fmt: skip
        print(lines[-1], flush=True)
    lines += ["", "## Replay under the speed slider", "",
              "UR5, a recorded program at full speed (`movej` to home + 0.3 rad, then to home "
              "− 0.2 rad: *blended* with `blend=0.05`, or with a *rest* of `stop(0.4)` "
              "between), `Trajectory.from_log`, then `play` from its start with `ctl.speed` "
              "*before* `play` and, where given, moved to a new value that many seconds into "
              "it. The slider is taken at the start and at each rest of the trajectory (a "
              "trajectory at its limits has no room to be re-timed mid-motion). *Played*: "
              "from the end of the approach to the end; *off path*: the largest distance of "
              "a played command from the recorded path.", "",
              "| program | slider | recorded | played | ratio | off path | within limits |",
              "|---|---|---:|---:|---:|---:|---|"]  # fmt: skip
    cases = [(False, 0.5, None), (False, 1.0, (0.3, 0.4)), (True, 1.0, None),
             (True, 1.0, (0.3, 0.5)), (True, 0.3, (0.5, 1.0))]  # fmt: skip
    for rest, before, change in cases:
        T, played, off, ok = replay_row(rest, before, change)
        slider = f"{before:g}" + ("" if change is None else f" → {change[1]:g} at {change[0]:g} s")
        lines.append(f"| {'rest' if rest else 'blended'} | {slider} | {T:.3f} s | "
                     f"{played:.3f} s | {played / T:.2f} | {off:.1e} rad | "
                     f"{'yes' if ok else 'NO'} |")  # fmt: skip
        print(lines[-1], flush=True)
    rows = [(m, payload_row(m)) for m in (0.0, 2.0)]
    if all(r is not None for _, r in rows):
        lines += ["", "## Payload (MuJoCo)", "",
                  "Panda (MuJoCo driver, default gains, gravity feed-forward), `set_payload(m, "
                  "com=[0, 0, 0.05], box inertia)`, three `movej` of 0.15-0.6 rad per joint; "
                  "the settle tolerance is 1e-3 rad.", "",
                  "| payload | largest error at wait() | settle time after the trajectory |",
                  "|---:|---:|---:|"]  # fmt: skip
        for m, r in rows:
            assert r is not None
            lines.append(f"| {m:g} kg | {r[0]:.2e} rad | {r[1] * 1000:.0f} ms |")
            print(lines[-1], flush=True)
    Path(args.out).write_text("\n".join(lines) + "\n")
    print(f"written to {args.out}")


if __name__ == "__main__":
    main()
