"""MuJoCo driver: tracking errors of real physics, per robot.

For each robot (bundled URDFs of the Panda, UR5 and PUMA 560, and the DH tables of the
same three, whose inertias are derived from link lengths), with the driver's defaults
(gains from each joint's reflected inertia and damping at the start, 10 Hz bandwidth;
inverse-dynamics feed-forward, the URDF's joint damping and friction compensated; MuJoCo
time step 2 ms, gravity on):

* **jerk** — a rest-to-rest ``plan_joint(..., profile="jerk")`` from the ready pose by
  ``linspace(0.5, -0.3, dof)`` rad under v ≤ 1 rad/s, a ≤ 4 rad/s², j ≤ 40 rad/s³,
  sampled at 500 Hz and fed through ``write``/``advance`` (sample k is the setpoint for the
  end of cycle k); the largest joint error during the motion, the error when the
  trajectory ends, and the time until it is under the settle tolerance (1e-3 rad) holding
  the goal.
* **step** — a 0.1 rad step on every joint: time to settle under 1e-3 rad, overshoot.
* **no gravity compensation** — the static sag at the goal with the feed-forward off.
* **wall per sim s** — wall-clock seconds the jerk run took per simulated second (this
  machine is shared: noisy, for scale only).
* **controller** — the same start and goal as a ``movej`` through
  ``am.Controller(rate=500, clock="sim")`` with ``driver="mujoco"`` (the controller's own
  jerk-limited profile and limits), then ``wait()``: from ``arm.log()``, the largest
  |commanded − measured| while moving and at the end.
* **RCCL program** — the ported RCCL sample program of ``armature demo`` (movej park,
  Cartesian move to ``P·T``, stop 1 s, movej park, stop 1 s) on the DH PUMA 560, UR5 and
  Panda with ``driver="mujoco"``: tracking errors from its log, and the errors at the goal
  [m] and at park [rad].
* **settle sweep** — every robot of ``tests/drivers/test_mujoco_settle.py``: the bundled
  models, the URDFs under ``tests/robots`` and, when installed (or
  ``ARMATURE_EXAMPLE_ROBOT_DATA`` names its ``robots`` folder), example-robot-data's; two
  short ``movej`` moves about a pose inside the limits, each with ``wait()``: the worst
  joint error when ``wait()`` returned and the longest time from the trajectory's end to
  that return; robots the test skips, with its reason.

    .venv/bin/python benchmarks/bench_mujoco.py --out benchmarks/results/mujoco.md
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

import armature as am
from armature._errors import URDFWarning
from armature.drivers._mujoco import MujocoDriver

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _env import environment, markdown_env  # noqa: E402

from tests.drivers import test_mujoco_settle as settle  # noqa: E402

PERIOD = 0.002
READY = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
ROBOTS = ["panda_urdf", "ur5_urdf", "puma560_urdf", "panda", "ur5", "puma560"]


def _open(robot, q0, **kw):
    drv = MujocoDriver(**kw)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)  # bundled meshes are not shipped
        drv.open(robot, q0, PERIOD)
    return drv


def _hold_until_settled(drv, q, limit=5.0):
    zero = np.zeros_like(q)
    t0 = drv.read().time
    while np.abs(drv.read().q - q).max() >= drv.settle_tolerance:
        if drv.read().time - t0 > limit:
            return float("nan")
        drv.write(q, zero, zero)
        drv.advance(PERIOD)
    return drv.read().time - t0


def jerk_case(robot, q0):
    n = robot.dof
    q1 = q0 + np.linspace(0.5, -0.3, n)
    traj = am.plan_joint(
        robot, q0, q1, profile="jerk", v_max=np.full(n, 1.0), a_max=np.full(n, 4.0),
        j_max=np.full(n, 40.0),
    )  # fmt: skip
    drv = _open(robot, q0)
    t = np.arange(1, int(np.ceil(traj.duration / PERIOD)) + 1) * PERIOD
    Q, V, A = traj.sample(np.minimum(t, traj.duration))
    err = 0.0
    tau_ratio = 0.0
    effort = robot.effort_limits
    effort = np.where(np.isfinite(effort) & (effort > 0), effort, np.inf)
    w0 = time.perf_counter()
    for k in range(len(Q)):
        drv.write(Q[k], V[k], A[k])
        drv.advance(PERIOD)
        st = drv.read()
        err = max(err, float(np.abs(st.q - Q[k]).max()))
        tau_ratio = max(tau_ratio, float(np.max(np.abs(st.tau) / effort)))
    wall = time.perf_counter() - w0
    end_err = float(np.abs(drv.read().q - q1).max())
    settle = _hold_until_settled(drv, q1)
    return {
        "duration": traj.duration,
        "max_err": err,
        "end_err": end_err,
        "settle": settle,
        "tau_ratio": tau_ratio,
        "wall_per_sim_s": wall / (len(Q) * PERIOD),
    }


def step_case(robot, q0):
    drv = _open(robot, q0)
    target = q0 + 0.1
    zero = np.zeros(robot.dof)
    overshoot = 0.0
    settle = float("nan")
    for k in range(2500):
        drv.write(target, zero, zero)
        drv.advance(PERIOD)
        q = drv.read().q
        overshoot = max(overshoot, float(np.max(q - target)))
        if np.isnan(settle) and np.abs(q - target).max() < drv.settle_tolerance:
            settle = (k + 1) * PERIOD
    return {"settle": settle, "overshoot": overshoot}


def sag_case(robot, q0):
    drv = _open(robot, q0, gravity_compensation=False)
    zero = np.zeros(robot.dof)
    for _ in range(2500):
        drv.write(q0, zero, zero)
        drv.advance(PERIOD)
    return float(np.abs(drv.read().q - q0).max())


def controller_case(robot, q0):
    q1 = q0 + np.linspace(0.5, -0.3, robot.dof)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        with am.Controller(rate=500, clock="sim") as ctl:
            arm = ctl.attach(robot, driver="mujoco", q0=q0)
            t0 = ctl.time
            arm.movej(q1)
            arm.wait()
            duration = ctl.time - t0
            log = arm.log()
    err = settle.tracking_errors(log)
    return {"duration": duration, "max_err": float(err.max()), "end_err": float(err[-1])}


def rccl_case(name):
    from armature.cli._demo import rccl_program

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        out = rccl_program(name, driver="mujoco", say=lambda line: None)
    log = out["log"]
    err = settle.tracking_errors(log)
    return {
        "duration": float(log.t[-1] - log.t[0]),
        "max_err": float(err.max()),
        "end_err": float(err[-1]),
        "goal": out["goal_error"],
        "park": out["park_error"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="markdown file to write")
    args = ap.parse_args()
    started = time.perf_counter()
    env = environment(["mujoco"])
    rows = []
    for name in ROBOTS:
        robot = am.models.get(name)
        q0 = np.array(READY if robot.dof == 7 else np.zeros(robot.dof))
        if robot.dof == 6 and "ur5" in name:
            q0 = np.array([0.0, -1.2, 1.2, -1.5, -1.5, 0.0])  # arm out, under gravity
        if robot.dof == 6 and "puma" in name:
            q0 = np.array([0.0, 0.4, -0.6, 0.0, 0.5, 0.0])
        jr = jerk_case(robot, q0)
        sr = step_case(robot, q0)
        sag = sag_case(robot, q0)
        cr = controller_case(robot, q0)
        rows.append((name, robot, jr, sr, sag, cr))
        print(name, jr, sr, sag, cr, flush=True)

    sweep = []
    for rid, src in settle.sources():
        case = settle.prepare(src)
        res = None if case.skip is not None else settle.run(case)
        sweep.append((rid, case, res))
        shown = case.skip if res is None else (max(res.errors), max(res.settle_times))
        print(rid, shown, flush=True)

    programs = {}
    for name in ("puma560", "ur5", "panda"):
        programs[name] = rccl_case(name)
        print(name, programs[name], flush=True)

    lines = [
        "# MuJoCo driver: tracking errors with real physics",
        "",
        f"Generated by `benchmarks/bench_mujoco.py` on {datetime.now(UTC):%Y-%m-%d %H:%M} UTC "
        f"in {time.perf_counter() - started:.0f} s.",
        "",
        "Driver defaults: MuJoCo time step 2 ms (one substep per 500 Hz cycle), gravity on, "
        "gains kp = ω (M_i ω + b_i), kv = 2 M_i ω with ω = 2π·10 Hz, M_i the joint's reflected "
        "inertia at the start pose and b_i its URDF damping (critically damped when b_i = 0), "
        "inverse-dynamics feed-forward (MuJoCo's bias forces + M·qdd), the URDF's joint "
        "damping and dry friction fed forward. "
        "Joint errors are max over joints of |setpoint − measured| [rad]; the setpoint of "
        "cycle k is the trajectory sample at the end of cycle k. DH robots have no inertias: "
        "the driver derives them from link lengths (solid capsules). Effort limits (URDF) "
        "clip the joint torque; `tau / effort` is the largest ratio seen (DH PUMA: none given).",
        "",
        "| robot | jerk move [s] | max error in motion [rad] | error at trajectory end [rad] "
        "| settle after end [s] | max tau / effort | step settle [s] | step overshoot [rad] "
        "| sag without gravity comp. [rad] | wall per sim s |",
        "|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|",
    ]
    for name, _robot, jr, sr, sag, _cr in rows:
        lines.append(
            f"| {name} | {jr['duration']:.3f} | {jr['max_err']:.2e} | {jr['end_err']:.2e} "
            f"| {jr['settle']:.3f} | {jr['tau_ratio']:.2f} | {sr['settle']:.3f} "
            f"| {sr['overshoot']:.1e} | {sag:.2e} | {jr['wall_per_sim_s']:.3f} |"
        )
    lines += [
        "",
        "Settle after end 0.000: the error was already under 1e-3 rad when the trajectory "
        "ended. The residual tracking error is the servo's response to what the feed-forward "
        "does not cancel: the zero-order hold of the setpoint within a time step, the "
        "integrator's discretisation, joint damping and friction from the URDF. The 0.1 rad "
        "step asks for kp·0.1 — far beyond the effort limits — so the servos saturate and "
        "overshoot; a trajectory (the jerk rows) never does.",
        "",
        "### Through the Controller (movej, same start and goal, controller limits)",
        "",
        "Errors from `arm.log()`: row k holds the command for the end of cycle k and the "
        "position measured at its start (at time t_k − period), so the command of row k is "
        "compared with the measurement of row k + 1, the same instant (compared row by row, "
        "a joint at 1 rad/s shows a 2e-3 rad error that is only the 2 ms between them).",
        "",
        "| robot | movej + settle [s] | max error in motion [rad] | final error [rad] |",
        "|---|--:|--:|--:|",
    ]
    for name, _robot, _jr, _sr, _sag, cr in rows:
        lines.append(
            f"| {name} | {cr['duration']:.3f} | {cr['max_err']:.2e} | {cr['end_err']:.2e} |"
        )
    lines += [
        "",
        "### The ported RCCL program (`armature demo --driver mujoco`), DH models",
        "",
        "| robot | program [s] | max error in motion [rad] | final error [rad] "
        "| tool at goal [m] | at park [rad] |",
        "|---|--:|--:|--:|--:|--:|",
    ]
    for name, pr in programs.items():
        lines.append(
            f"| {name} | {pr['duration']:.3f} | {pr['max_err']:.2e} | {pr['end_err']:.2e} "
            f"| {pr['goal']:.1e} | {pr['park']:.1e} |"
        )
    lines += [
        "",
        "The program ends each target with `stop(1.0)`: the servos settle well below the "
        "tolerance in that second, hence goal and park errors at rounding level.",
        "",
        "### Settle sweep: movej + wait() on every robot we ship or test",
        "",
        "`tests/drivers/test_mujoco_settle.py`, one row per robot: a tree is cut at the leaf "
        "with the longest chain (named in brackets); start at 0 clipped into the inner 80 % "
        "of each joint's range (the controller's limits, soft and mimic limits included), two "
        f"moves of ±min({settle.STEP} rad, 10 % of the range) (alternating signs along the "
        "chain), each followed by `wait()`, driver defaults. Worst error: the largest "
        "|target − measured| over joints and moves when `wait()` returned (the test asserts "
        "≤ 1e-3 rad). Settle: the longest time from the cycle whose command reached the "
        "target to `wait()`'s return (0.000: under the tolerance in that very cycle). Max "
        "tracking error: the largest |command − measured| of any cycle, moving or not, at the "
        "same instant (as above).",
        "",
        "| robot | dof | worst settle error [rad] | settle after trajectory end [s] "
        "| max tracking error [rad] |",
        "|---|--:|--:|--:|--:|",
    ]
    skipped = []
    for rid, case, res in sweep:
        if res is None:
            skipped.append((rid, case))
            continue
        assert case.robot is not None
        tip = f" [{case.robot.tip_link}]" if case.robot.tip_link else ""
        lines.append(
            f"| {rid}{tip} | {case.robot.dof} | {max(res.errors):.2e} "
            f"| {max(res.settle_times):.3f} | {res.tracking:.2e} |"
        )
    lines += [
        "",
        f"{len(sweep) - len(skipped)} robots settle; skipped by the test, with the reason it "
        "computes:",
        "",
        "| robot | why |",
        "|---|---|",
    ]
    for rid, case in skipped:
        lines.append(f"| {rid} | {(case.skip or '').replace('|', '/')} |")
    lines += [
        "",
        "Why the skipped ones cannot settle, from their files: the simple humanoid's waist "
        "joints (30 N·m) carry its whole upper body, 37 N·m of gravity upright on `WAIST_P`; "
        "the Robotiq 2F-85 gives its mimic `left_inner_finger_joint` (multiplier −1) the "
        "range [0, 0.8757], so its source `finger_joint` may only be at 0; the double "
        "pendulums' `<limit>` has no bounds, which URDF reads as [0, 0]; `ur3.urdf` (and its "
        "copy `ur3_no_links.urdf`) is a xacro macro file without links; the rest have no "
        "movable joint on any chain. The PR2 and Baxter hold their arms only away from the "
        "zero pose (at 0 the PR2's shoulder lift, 30 N·m, needs 51 N·m; Baxter's `left_s1`, "
        "50 N·m, needs 56 N·m): the test starts them at the first of its seeded poses where the "
        "effort limits hold.",
        "",
        "The largest tracking error, iCub's, is an effort limit saturating, not the gains: "
        "`l_wrist_prosup` has 0.45 N·m of effort against 1 N·m·s/rad of URDF damping, so above "
        "0.45 rad/s it cannot follow (the move peaks at 0.9 rad/s) and catches up after the "
        "trajectory ends. TIAGo Pro's gripper and the Allegro hand also lag by 1-3e-2 rad "
        "while moving (not analysed here; both settle). "
        'The xArm7 (`<dynamics damping friction="1">` on every joint) '
        "never settled with gains kp = M ω², kv = 2 M ω and nothing fed forward for friction: "
        "its last joint (reflected inertia 1e-4 kg·m²) gets 0.4 N·m/rad against 1 N·m of dry "
        "friction (on this test's moves: 0.039 rad off after 5 s). With the friction fed "
        "forward it settles even with those gains; the derived kp = ω (M ω + b) is "
        "126 N·m/rad there.",
        "",
        "## Environment",
        "",
        markdown_env(env),
        "",
    ]
    text = "\n".join(lines)
    if args.out is not None:
        args.out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
