"""``armature warmup [ROBOT]``: compile ahead of time the kernels a robot needs.

Every kernel compiles on its first use (numba, once per machine and armature version,
then loaded from the on-disk cache); this runs those first uses now, two processes at a
time where there are two CPUs, so that the first real call answers at once.
"""

from __future__ import annotations

import argparse
import time

from armature.cli._common import add_robot_args, load_robot

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``warmup``."""
    p = sub.add_parser(
        "warmup",
        help="compile a robot's kernels ahead of time (once per machine and version)",
    )
    add_robot_args(p, default="puma560")  # the demo's robot
    p.add_argument("--batch", action="store_true", help="also the batch IK kernels")
    p.add_argument("--serial", action="store_true", help="one process (no helper on a second CPU)")
    p.add_argument(
        "--no-control",
        action="store_true",
        help="not the control loop's kernels (compiled by default: a controller's first start)",
    )
    p.add_argument(
        "--collision",
        action="store_true",
        help="also the collision checks and the planner (a scene of the robot's geometry)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Compile, and say what and how long."""
    from armature.ik._warmup import warmup

    robot = load_robot(args)
    t0 = time.perf_counter()
    parts = warmup(robot, batch=args.batch, parallel=not args.serial, control=not args.no_control)
    if args.collision:
        from armature.collision._warmup import warm

        parts += warm(robot)
    print(f"warmup: {robot.name}: {', '.join(parts)} ready in {time.perf_counter() - t0:.1f} s")
    return 0
