"""``armature demo``: the main job on built-in defaults.

Loads a bundled robot, computes its kinematics, solves IK for a target 10 cm away and
plans a jerk-limited motion to it, then plays it back on the kinematic simulator of the
sampled trajectory (1 kHz), checking every limit and the final pose.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``demo``."""
    p = sub.add_parser("demo", help="a tour on a bundled robot (no files needed)")
    p.add_argument("--robot", default="panda_urdf", help="built-in model (default panda_urdf)")
    p.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz]")
    p.add_argument("--plot", default=None, metavar="PNG", help="save the trajectory plot")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the tour; exit code 0 when every check passes."""
    import armature as am
    from armature.ik import ik
    from armature.trajectory import plan_joint

    robot = am.models.get(args.robot)
    print(f"robot {robot.name}: {robot.dof} DOF, {robot.base_link} -> {robot.tip_link}")
    q0 = robot.named_positions.get("ready")
    if q0 is None:  # mid-range: away from the limits
        lo = np.where(np.isfinite(robot.lower), robot.lower, -1.0)
        hi = np.where(np.isfinite(robot.upper), robot.upper, 1.0)
        q0 = 0.5 * (lo + hi)
    T0 = robot.fk(q0)
    J = robot.jacobian(q0)
    print(
        f"fk(q0): xyz = {np.round(T0[:3, 3], 4)}   manipulability = {robot.manipulability(q0):.4g}"
    )
    print(f"jacobian: {J.shape}, condition number {robot.condition_number(q0):.3g}")

    target = T0.copy()
    target[:3, 3] += [0.10, -0.05, -0.05]
    t = time.perf_counter()
    sol = ik(robot, target, q0=q0)
    dt = time.perf_counter() - t
    print(f"ik: success={sol.success} solver={sol.solver} pos err={sol.position_error:.2e} m "
          f"rot err={sol.rotation_error:.2e} rad in {dt * 1e3:.2f} ms")  # fmt: skip
    if not sol.success:
        print(f"ik failed: {sol.reason}")
        return 1

    # URDFs rarely give acceleration/jerk limits; assume moderate ones where absent
    acc = robot.acceleration_limits
    jerk = robot.jerk_limits
    a_max = np.where(np.isfinite(acc), acc, 5.0)
    j_max = np.where(np.isfinite(jerk), jerk, 50.0)
    traj = plan_joint(robot, q0, sol.q, profile="jerk", a_max=a_max, j_max=j_max)
    ts, Q, Qd, Qdd = traj.at_rate(args.rate)
    v_ratio = np.max(np.abs(Qd) / robot.velocity_limits)
    inside = bool(np.all(robot.within_limits(Q, tol=1e-9)))
    err = float(np.abs(robot.fk(Q[-1]) - target).max())
    print(f"trajectory: jerk-limited, {traj.duration:.3f} s, {len(ts)} samples at {args.rate:g} Hz")
    print(f"playback: peak |qd|/vmax = {v_ratio:.3f}, inside joint limits: {inside}, "
          f"final pose error {err:.2e}")  # fmt: skip
    if args.plot:
        traj.plot(args.plot)
        print(f"plot written to {args.plot}")
    ok = inside and v_ratio <= 1 + 1e-9 and err < 1e-6
    print("all checks passed" if ok else "CHECK FAILED")
    return 0 if ok else 1
