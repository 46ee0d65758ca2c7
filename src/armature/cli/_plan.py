"""``armature plan``: plan a joint motion from the command line."""

from __future__ import annotations

import argparse

from armature.cli._common import add_robot_args, load_robot

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``plan`` command to an ``argparse`` sub-parser set.

    Args:
        subparsers: The object ``ArgumentParser.add_subparsers()`` returned.

    Returns:
        The new parser (its ``func`` default is :func:`run`).
    """
    p = subparsers.add_parser(
        "plan",
        help="plan a joint motion and plot or export it",
        description="Plan a synchronised joint motion of ROBOT (a built-in model name or a"
        " URDF file) from one configuration to another, checked against every limit.",
    )
    add_robot_args(p)
    p.add_argument("--from", dest="q_from", type=float, nargs="+", required=True,
                   metavar="Q", help="start configuration [rad | m], dof values")  # fmt: skip
    p.add_argument("--to", dest="q_to", type=float, nargs="+", required=True, metavar="Q",
                   help="goal configuration [rad | m], dof values")  # fmt: skip
    p.add_argument("--via", type=float, nargs="+", action="append", default=[], metavar="Q",
                   help="a via point (repeatable), dof values")  # fmt: skip
    p.add_argument("--profile", default="jerk",
                   choices=["quintic", "cubic", "trapezoid", "jerk"])  # fmt: skip
    p.add_argument("--duration", type=float, default=None, help="duration [s]")
    p.add_argument("--speed-scale", type=float, default=1.0, help="global speed scale")
    p.add_argument("--v-max", type=float, default=None, help="velocity limit for every joint")
    p.add_argument("--a-max", type=float, default=None, help="acceleration limit, every joint")
    p.add_argument("--j-max", type=float, default=None, help="jerk limit for every joint")
    p.add_argument("--rate", type=float, default=100.0, help="export sample rate [Hz]")
    p.add_argument("--plot", metavar="PNG", default=None, help="save a plot")
    p.add_argument("--json", metavar="FILE", default=None, help="write samples as JSON")
    p.add_argument("--csv", metavar="FILE", default=None, help="write samples as CSV")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``armature plan``.

    Returns:
        0 on success. An armature error (bad input, a needed limit missing, no motion
        within the limits) propagates to :func:`armature.cli.main`, which prints one
        ``armature: error:`` line and exits 2.
    """
    import numpy as np

    from armature._errors import InputError
    from armature.trajectory import plan_joint

    robot = load_robot(args)
    pts = [args.q_from, *args.via, args.q_to]
    for k, q in enumerate(pts):
        if len(q) != robot.dof:
            what = "--from" if k == 0 else ("--to" if k == len(pts) - 1 else "--via")
            raise InputError(what, f"expected {robot.dof} values for {robot.name}"
                             f" ({', '.join(robot.joint_names)}), got {len(q)}")  # fmt: skip
    Q = np.array(pts, dtype=np.float64)
    kw = dict(duration=args.duration, v_max=args.v_max, a_max=args.a_max, j_max=args.j_max,
              speed_scale=args.speed_scale)  # fmt: skip
    if len(Q) == 2:
        traj = plan_joint(robot, Q[0], Q[1], args.profile, **kw)
    else:
        traj = plan_joint(robot, Q, profile=args.profile, **kw)
    if args.plot:
        traj.plot(args.plot)
    if args.json:
        traj.to_json(args.json, hz=args.rate)
    if args.csv:
        traj.to_csv(args.csv, hz=args.rate)
    print(f"{robot.name}: {traj.profile} trajectory, {traj.duration:.6g} s, {robot.dof} joints")
    return 0
