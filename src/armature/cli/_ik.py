"""``armature ik``: solve inverse kinematics from the command line."""

from __future__ import annotations

import argparse
import json
import sys

from armature.cli._common import add_robot_args, load_robot

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``ik`` command to an ``argparse`` sub-parser set.

    Args:
        subparsers: The object ``ArgumentParser.add_subparsers()`` returned.

    Returns:
        The new parser (its ``func`` default is :func:`run`).
    """
    p = subparsers.add_parser(
        "ik",
        help="solve inverse kinematics for a pose",
        description="Joint positions of ROBOT (a built-in model name or a URDF file) that put"
        " its tool at a pose: the closed-form solution nearest --q0 (or all of them with"
        " --all) when the geometry has one, else the numeric solver. Exit code 0 when"
        " solved, 1 when not, 2 on bad input.",
    )
    add_robot_args(p)
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--pose", type=float, nargs=6, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
                   help="position [m] and URDF rpy angles [rad]")  # fmt: skip
    g.add_argument("--matrix", type=float, nargs=16, metavar="T",
                   help="the 4x4 pose, 16 numbers row by row")  # fmt: skip
    p.add_argument("--q0", type=float, nargs="+", default=None, metavar="Q",
                   help="start / reference configuration [rad | m]")  # fmt: skip
    p.add_argument("--all", action="store_true", help="every closed-form solution")
    p.add_argument(
        "--config", default=None, help='closed-form configuration, e.g. "right,above,down"'
    )
    p.add_argument("--numeric", action="store_true", help="force the numeric solver")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)
    return p


def _target(args: argparse.Namespace):  # type: ignore[no-untyped-def]
    import numpy as np

    from armature.spatial import rpy_to_rotation

    if args.matrix is not None:
        return np.array(args.matrix, dtype=float).reshape(4, 4)
    T = np.eye(4)
    T[:3, :3] = rpy_to_rotation(np.array(args.pose[3:]))
    T[:3, 3] = args.pose[:3]
    return T


def run(args: argparse.Namespace) -> int:
    """Run ``armature ik``; armature errors print one line.

    Returns:
        0 when a solution was found, 1 when none, 2 on bad input.
    """
    from armature._errors import ArmatureError, UnreachableError
    from armature.ik import IKResult, ik, ik_all

    try:
        robot = load_robot(args)
        T = _target(args)
        if args.all:
            S = ik_all(robot, T, args.q0)
            if args.json:
                print(json.dumps({
                    "robot": robot.name, "joints": list(robot.joint_names),
                    "solver": S.solver, "singular": S.singular, "reason": S.reason,
                    "solutions": [{"q": list(map(float, q)), "config": list(c)}
                                  for q, c in zip(S.q, S.config, strict=True)],
                }))  # fmt: skip
            else:
                print(f"{len(S)} solution(s) [{S.solver}]" + (f": {S.reason}" if S.reason else ""))
                for q, c in zip(S.q, S.config, strict=True):
                    print(" ".join(f"{v: .6f}" for v in q), " ", ",".join(c))
            return 0 if len(S) else 1
        r = ik(robot, T, args.q0, config=args.config,
               solver="numeric" if args.numeric else "auto")  # fmt: skip
        if not isinstance(r, IKResult):  # one (4, 4) target gives one result
            raise ArmatureError("expected a single IK result")
        if args.json:
            print(json.dumps({
                "robot": robot.name, "joints": list(robot.joint_names),
                "q": list(map(float, r.q)), "success": r.success, "solver": r.solver,
                "status": r.status.value, "reason": r.reason, "position_error": r.position_error,
                "rotation_error": r.rotation_error, "iterations": r.iterations,
                "config": list(r.config) if r.config else None,
            }))  # fmt: skip
        else:
            print(" ".join(f"{v: .6f}" for v in r.q))
            print(f"{'solved' if r.success else 'NOT solved'} [{r.solver}] {r.reason};"
                  f" error {r.position_error:.2e} m, {r.rotation_error:.2e} rad")  # fmt: skip
        return 0 if r.success else 1
    except UnreachableError as exc:
        # a failed solve, not bad input: exit 1 (other armature errors reach main: 2)
        print(f"armature: error: {exc}", file=sys.stderr)
        return 1
