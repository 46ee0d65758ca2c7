"""``armature check``: is a configuration in collision with its scene (or itself)?"""

from __future__ import annotations

import argparse
from typing import Any

from armature.cli._common import add_robot_args, emit_json, load_robot, parse_q

__all__ = ["add_scene_args", "load_cli_scene", "register", "run"]


def add_scene_args(p: argparse.ArgumentParser, *, required: bool) -> None:
    """--scene (a TOML scene file; without one, the robot against itself) and --srdf."""
    p.add_argument("--scene", metavar="TOML", default=None, required=required,
                   help="a scene file: obstacles, poses, allowed pairs (docs/collision.md);"
                        " without one, the robot is checked against itself")  # fmt: skip
    p.add_argument("--srdf", metavar="FILE", default=None,
                   help="an SRDF whose disable_collisions pairs are skipped")  # fmt: skip


def load_cli_scene(args: argparse.Namespace, robot: Any) -> Any:
    """The Scene of ``--scene`` for ``robot`` (``--srdf`` applied); the bare robot without."""
    if args.srdf is not None:
        robot = robot.with_srdf(args.srdf)
    if args.scene is None:
        from armature.collision import Scene

        return Scene(robot, package_roots=args.package_root)
    from armature.collision._scene_file import load_scene

    return load_scene(args.scene, robot, package_roots=args.package_root)


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``check`` command to an ``argparse`` sub-parser set.

    Args:
        subparsers: The object ``ArgumentParser.add_subparsers()`` returned.

    Returns:
        The new parser (its ``func`` default is :func:`run`).
    """
    p = subparsers.add_parser(
        "check",
        help="collision check: in collision or not, minimum distance, contacts",
        description="Check ROBOT at one configuration against its own collision geometry"
        " and the obstacles of a scene file. Exit status 0 when free, 1 in collision (or"
        " within --margin), 2 on bad input.",
    )
    add_robot_args(p)
    add_scene_args(p, required=False)
    p.add_argument("--q", type=float, nargs="+", default=None, metavar="Q",
                   help="joint positions [rad | m] (default: zeros)")  # fmt: skip
    p.add_argument("--deg", action="store_true", help="revolute --q values are in degrees")
    p.add_argument("--margin", type=float, default=0.0,
                   help="padding [m]: pairs closer than this count as colliding")  # fmt: skip
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``armature check``.

    Returns:
        0 when no checked pair is within ``--margin``, 1 otherwise. Bad input (an armature
        error: a malformed scene file, a wrong number of joint values) propagates to
        :func:`armature.cli.main`, which prints one ``armature: error:`` line and exits 2.
    """
    import numpy as np

    robot = load_robot(args)
    q = parse_q(robot, args.q, args.deg)
    scene = load_cli_scene(args, robot)
    hit = bool(scene.in_collision(q, args.margin))
    dist = float(scene.distance(q))
    contacts = scene.contacts(q, args.margin)
    if args.json:
        emit_json({
            "q": q, "in_collision": hit, "distance": dist, "margin": args.margin,
            "objects": list(scene.objects), "held": scene.held, "pairs_checked": len(scene.pairs),
            "contacts": [{"a": c.a, "b": c.b, "distance": c.distance, "point_a": c.point_a,
                          "point_b": c.point_b} for c in contacts],
        })  # fmt: skip
        return 1 if hit else 0
    within = "" if args.margin == 0 else f" (margin {args.margin:g} m)"
    state = "IN COLLISION" if hit else "collision-free"
    held = f", {len(scene.held)} held" if scene.held else ""
    print(f"{robot.name}: {state}{within}; {len(scene.objects)} objects{held},"
          f" {len(scene.pairs)} pairs checked")  # fmt: skip
    print(f"minimum distance {dist:.6g} m")
    if contacts:
        width = max(len(f"{c.a} - {c.b}") for c in contacts)
        print(f"contacts ({len(contacts)}):")
        with np.printoptions(precision=4, suppress=True):
            for c in contacts:
                pair = f"{c.a} - {c.b}".ljust(width)
                print(f"  {pair}  {c.distance: .6f} m  at {c.point_a} / {c.point_b}")
    return 1 if hit else 0
