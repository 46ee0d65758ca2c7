"""Control loop benchmarks: real-time jitter, missed cycles, and the per-cycle cost.

Run: ``python benchmarks/bench_control.py [--seconds 10] [--out benchmarks/results/control.md]``

* Real clock (the loop in its own process, absolute deadlines, sleep then spin): for 500 Hz
  and 1 kHz with 1, 2 and 4 robots moving all the time, the mean period (error against the
  nominal), the jitter |wake-up − deadline| p50 / p99 / max, the share of cycles that woke
  more than half a period late (a late cycle starts beyond 1.5 periods after the previous
  deadline) and the cycles skipped; at 500 Hz with 2 robots also while the user's program
  runs a CPU-heavy Python thread, and after an injected 50 ms stall (a driver that blocks
  once): the loop must skip the missed cycles, not run them as a burst.
* Per-cycle cost (simulated clock, so only computation is timed): µs per robot per cycle for
  joint moves, Cartesian moves, and tracking a conveyor (a functional transform evaluated,
  the position equation solved and IK run every cycle), Ruckig's online step included. A
  fixed-goal segment's start (its planning, IK, the Cartesian path check) is built between
  cycles, as the real clock's planner thread prepares it off the cycle, and reported apart
  (the last column); a moving goal's start is still built in its first cycle (in the mean
  and the p99).
* Per-cycle collision check (``--only collision``): the Panda (URDF collision meshes, SRDF
  pairs) with a 5-object scene; the check the loop runs on each accepted command
  (``control._collide.ArmCollision.breach``) timed in one process over the configurations
  of a motion, and the loop's per-cycle cost of the same motions with and without the scene.

JIT warm-up is excluded: every kernel is warmed in the loop's process before its first cycle.
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _env import environment, markdown_env  # noqa: E402

import armature as am  # noqa: E402
from armature.drivers import SimDriver  # noqa: E402
from armature.spatial import transl  # noqa: E402

_COST = "## Per-cycle cost"
_COLL = "## Per-cycle collision check"
ROBOTS = Path(__file__).resolve().parent.parent / "tests" / "robots"
PARK = np.array([0.0, -np.pi / 4, -np.pi / 4, 0.0, np.pi / 4, 0.0])


class _StallOnce(SimDriver):
    """A driver whose read() blocks for 50 ms once, 2 s into the run."""

    def read(self):
        st = super().read()
        if not getattr(self, "_stalled", False) and st.time > 2.0:
            self._stalled = True
            time.sleep(0.05)
        return st


def _keep_moving(arm, n=400):
    for k in range(n):
        arm.movej(PARK + (0.25 if k % 2 == 0 else -0.25))


def real_clock(rate, n_arms, seconds, *, cpu_hog=False, stall=False):
    with am.Controller(rate=rate, clock="real", response_timeout=5.0) as ctl:
        arms = []
        for i in range(n_arms):
            drv = _StallOnce() if (stall and i == 0) else "sim"
            arms.append(ctl.attach(am.models.puma560(), name=f"p{i}", q0=PARK, driver=drv,
                                   base=transl(2.0 * i, 0, 0)))  # fmt: skip
        for arm in arms:
            _keep_moving(arm)
        hog_stop = threading.Event()
        if cpu_hog:

            def hog():
                x = 0
                while not hog_stop.is_set():
                    x += sum(i * i for i in range(1000))

            threading.Thread(target=hog, daemon=True).start()
        ctl.timing(reset=True)  # attaching warms kernels in the loop: measure from here
        time.sleep(seconds)
        tm = ctl.timing()
        hog_stop.set()
        for arm in arms:
            arm.halt()
    return tm, tm.cycles


def cost(kind, n_arms=1):
    """Mean and p99 computation time per robot per cycle [µs] (simulated clock)."""
    with am.Controller(rate=500, clock="sim", response_timeout=30.0) as ctl:
        arms = [ctl.attach(am.models.puma560(), name=f"p{i}", q0=PARK, base=transl(2.0 * i, 0, 0))
                for i in range(n_arms)]  # fmt: skip
        for arm in arms:
            T0 = arm.pose
            if kind == "joint":
                for k in range(6):
                    arm.movej(PARK + (0.3 if k % 2 == 0 else -0.3))
            elif kind == "cartesian":
                for k in range(6):
                    G = am.Transform.const(
                        "G", transl(0.0, 0.08 if k % 2 == 0 else -0.08, 0.0) @ T0
                    )
                    arm.move(am.Position("g", lhs=[arm.T6], rhs=[G]), mode="cartesian")
            else:  # conveyor: a functional transform and IK every cycle

                def belt(t, T0=T0):
                    # a user's transform runs every cycle: plain NumPy, no validating helpers
                    T = T0.copy()
                    T[0, 3] -= 0.05 * t
                    T[2, 3] -= 0.03
                    return T

                part = am.Transform.func("part", belt)
                arm.move(am.Position("grasp", lhs=[arm.T6], rhs=[part]), mode="cartesian")
                arm.stop(4.0)
        ctl.wait_all()
        tm = ctl.timing()
    us = 1e6 / n_arms
    starts = (tm.starts_prepared, tm.start_prep_p50 * 1e6, tm.start_prep_max * 1e6)
    return tm.cost_mean * us, tm.cost_p50 * us, tm.cost_p99 * us, tm.cycles, starts


def _panda_scene():
    erd = ROBOTS / "packages" / "example-robot-data" / "robots" / "panda_description"
    robot = am.Robot.from_urdf(ROBOTS / "franka_panda.urdf", tip="panda_hand",
                               srdf=erd / "srdf" / "panda.srdf",
                               package_roots=[ROBOTS / "packages"])  # fmt: skip
    scene = am.Scene(robot)
    scene.add_box("table", size=(1.2, 1.2, 0.04), pose=transl(0.3, 0.0, -0.03))
    scene.add_box("wall", size=(0.04, 1.2, 1.0), pose=transl(-0.45, 0.0, 0.5))
    scene.add_sphere("ball", radius=0.06, pose=transl(0.55, 0.45, 0.3))
    scene.add_cylinder("post", radius=0.04, length=0.9, pose=transl(0.5, -0.5, 0.45))
    scene.add_box("shelf", size=(0.3, 0.3, 0.02), pose=transl(0.65, 0.0, 1.05))
    q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    return robot, scene, q


def collision_cost(n_arms=1):
    """The per-cycle check [µs]: in one process, and the loop's cycle with and without it."""
    from types import SimpleNamespace

    from armature.control._collide import ArmCollision

    robot, scene, q0 = _panda_scene()
    goals = [q0 + d for d in (np.array([0.6, 0.2, 0.3, 0.3, 0.2, -0.3, 0.4]),
                              np.array([-0.6, -0.1, -0.3, 0.2, -0.2, 0.2, -0.4]))]  # fmt: skip
    loop_cost = {}
    for with_scene in (False, True):
        with am.Controller(rate=500, clock="sim", response_timeout=30.0) as ctl:
            arms = [ctl.attach(robot, name=f"panda{i}", q0=q0, base=transl(0, 1.5 * i, 0),
                               scene=scene if with_scene else None)
                    for i in range(n_arms)]  # fmt: skip
            for arm in arms:
                for k in range(6):
                    arm.movej(goals[k % 2] if k % 3 else q0)
            ctl.timing(reset=True)
            ctl.wait_all()
            tm = ctl.timing()
            Q = arms[0].log().q
        loop_cost[with_scene] = (tm.cost_p50 * 1e6 / n_arms, tm.cost_mean * 1e6 / n_arms)
    arm = SimpleNamespace(name="panda", Z=np.eye(4), q=q0)
    col = ArmCollision(arm, scene, 0.0, [])  # type: ignore[arg-type]
    Q = np.ascontiguousarray(Q)
    for q in Q[:200]:
        col.breach(q)  # warm
    ts = []
    for q in Q:
        t0 = time.perf_counter()
        col.breach(q)
        ts.append(time.perf_counter() - t0)
    ts = np.array(ts) * 1e6
    return (float(np.median(ts)), float(np.mean(ts)), float(np.percentile(ts, 99)), len(ts),
            loop_cost, len(scene._checked()))  # fmt: skip


def collision_section(env):
    lines = [_COLL, "",
             "The Panda (`tests/robots/franka_panda.urdf`, collision meshes as convex hulls, "
             "SRDF pairs skipped) with a table, a wall, a ball, a post and a shelf; joint "
             "moves among them, clear of contact. *check*: `ArmCollision.breach(q)` on each "
             "logged command in one process (pose by FK, cull, GJK); *loop*: the loop's "
             "per-cycle cost per arm under the simulated clock without and with the scene.",
             "", f"load average {env.get('load average (1/5/15 min)', '?')}, armature "
             f"commit {env.get('armature commit', '?')}.", "",
             "| arms | pairs | check median | check mean | check p99 | loop median without / "
             "with | loop mean without / with |",
             "|---:|---:|---:|---:|---:|---:|---:|"]  # fmt: skip
    for n in (1, 2):
        p50, mean, p99, _, loop, pairs = collision_cost(n)
        lines.append(
            f"| {n} | {pairs} | {p50:.1f} µs | {mean:.1f} µs | {p99:.1f} µs | "
            f"{loop[False][0]:.0f} / {loop[True][0]:.0f} µs | "
            f"{loop[False][1]:.0f} / {loop[True][1]:.0f} µs |"
        )
        print(lines[-1], flush=True)
    return lines


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "control.md"))
    ap.add_argument("--only", choices=("all", "cost", "collision"), default="all",
                    help="cost: the per-cycle cost rows alone (no real-clock rows)")  # fmt: skip
    args = ap.parse_args()
    env = environment(packages=("ruckig", "cloudpickle"))
    if args.only == "collision":
        out = Path(args.out)
        text = out.read_text() if out.exists() else "# Control loop\n"
        head = text.split(_COLL)[0].rstrip("\n")
        out.write_text(head + "\n\n" + "\n".join(collision_section(env)) + "\n")
        print(f"written to {args.out}")
        return
    lines = ["# Control loop", "", "Generated by `benchmarks/bench_control.py`.", "",
             "## Environment", "", markdown_env(env), ""]  # fmt: skip
    real = ["## Real clock", "",
              f"{args.seconds:g} s per row, robots moving all the time (PUMA 560, kinematic "
              "sim driver). Jitter is |wake-up − deadline|; *late*: woke > ½ period late "
              "(started > 1.5 periods after the previous deadline).", "",
              "| rate | robots | condition | mean period error | jitter p50 | p99 | max | "
              "late | missed | scheduler |",
              "|---:|---:|---|---:|---:|---:|---:|---:|---:|---|"]  # fmt: skip
    rows = [(500, 1, ""), (500, 2, ""), (500, 4, ""), (1000, 1, ""), (1000, 2, ""),
            (1000, 4, ""), (500, 2, "cpu"), (500, 2, "stall")]  # fmt: skip
    if args.only == "all":
        lines += real
    for rate, n, cond in rows if args.only == "all" else ():
        tm, cycles = real_clock(rate, n, args.seconds, cpu_hog=cond == "cpu", stall=cond == "stall")
        err = (tm.period_mean - tm.period) / tm.period * 100
        label = {"": "idle program", "cpu": "CPU-heavy user thread",
                 "stall": "one 50 ms driver stall"}[cond]  # fmt: skip
        late = tm.late / max(tm.cycles, 1) * 100
        lines.append(
            f"| {rate} Hz | {n} | {label} | {err:+.3f}% | {tm.jitter_p50 * 1e6:.0f} µs | "
            f"{tm.jitter_p99 * 1e6:.0f} µs | {tm.jitter_max * 1e6:.0f} µs | {late:.2f}% | "
            f"{tm.missed} | {tm.realtime} |"
        )
        print(lines[-1], flush=True)
    if args.only == "all":
        lines += ["", "After the 50 ms stall the loop skips the cycles it missed (the *missed* "
                  "column: 25 at 500 Hz) instead of running them back to back; the mean period "
                  "counts wall time between wake-ups, skipped cycles included.", ""]  # fmt: skip
    lines += [_COST, "",
              "Computation per robot per cycle under the simulated clock (PUMA 560, 500 Hz): "
              "read, generate (Ruckig online step, position equation, IK), gate, write, log, "
              "publish.", "",
              "The median is the steady cycle; the mean and the p99 also carry preemption by "
              "other processes (the machine's load average is given) and the starts built "
              "in a cycle (a moving goal's). A fixed-goal segment's start (planning, IK, "
              "the Cartesian path check) is built between cycles, as the real clock's "
              "planner thread prepares it off the cycle: *starts* gives how many cycles "
              "began such segments and the median and longest time of that preparation "
              "(the arms starting in that cycle together, not per robot).", "",
              "| motion | robots | median | mean | p99 | cycles | starts: n, median, max |",
              "|---|---:|---:|---:|---:|---:|---:|"]  # fmt: skip
    for kind in ("joint", "cartesian", "conveyor"):
        for n in (1, 2):
            mean, p50, p99, cyc, (ns, s50, smax) = cost(kind, n)
            lines.append(f"| {kind} | {n} | {p50:.0f} µs | {mean:.0f} µs | {p99:.0f} µs | {cyc} "
                         f"| {ns}, {s50 / 1e3:.2f} ms, {smax / 1e3:.2f} ms |")  # fmt: skip
            print(lines[-1], flush=True)
    out = Path(args.out)
    if args.only == "cost" and out.exists() and _COST in out.read_text():
        # keep the other sections of the last full run; this section says its own run
        head, _, rest = out.read_text().partition(_COST)
        nxt = rest.find("\n## ")
        tail = rest[nxt:].strip("\n") if nxt >= 0 else ""
        cost_lines = lines[lines.index(_COST) :]
        load = env.get("load average (1/5/15 min)", "?")
        commit = env.get("armature commit", "?")
        cost_lines[1:1] = ["", f"Rerun alone (`--only cost`): armature commit {commit}, "
                           f"load average {load}."]  # fmt: skip
        lines = [head.rstrip("\n"), "", *cost_lines]
        if tail:
            lines += ["", tail]
    out.write_text("\n".join(lines) + "\n")
    print(f"written to {args.out}")


if __name__ == "__main__":
    main()
