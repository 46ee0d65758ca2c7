"""``armature plan``: plan a joint motion from the command line."""

from __future__ import annotations

import argparse
from typing import Any

from armature.cli._check import add_scene_args, load_cli_scene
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
        " URDF file) from one configuration to another, checked against every limit. With"
        " --scene the motion is checked against the scene's obstacles (exit 1 when it"
        " collides); with --avoid it is planned around them.",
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
    g = p.add_argument_group("collisions")
    add_scene_args(g, required=False)  # type: ignore[arg-type]
    g.add_argument("--avoid", action="store_true",
                   help="plan a collision-free motion around the scene (RRT-Connect)")  # fmt: skip
    g.add_argument("--timeout", type=float, default=1.0, help="--avoid: planning time [s]")
    g.add_argument("--seed", type=int, default=0, help="--avoid: random seed")
    g.add_argument("--resolution", type=float, default=0.01,
                   help="largest joint step between checked configurations [rad | m]")  # fmt: skip
    g.add_argument("--margin", type=float, default=0.0,
                   help="padding [m]: closer than this counts as colliding")  # fmt: skip
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``armature plan``.

    Returns:
        0 on success; 1 when the motion collides (``--scene``) or no collision-free path
        was found in time (``--avoid``). An armature error (bad input, a needed limit
        missing, no motion within the limits) propagates to :func:`armature.cli.main`,
        which prints one ``armature: error:`` line and exits 2.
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
    if args.avoid:
        return _run_avoid(args, robot, Q)
    kw = dict(duration=args.duration, v_max=args.v_max, a_max=args.a_max, j_max=args.j_max,
              speed_scale=args.speed_scale)  # fmt: skip
    if len(Q) == 2:
        traj = plan_joint(robot, Q[0], Q[1], args.profile, **kw)
    else:
        traj = plan_joint(robot, Q, profile=args.profile, **kw)
    if args.scene is not None or args.srdf is not None:
        hit = _collides(args, load_cli_scene(args, robot), traj)
        if hit is not None:
            a, b, fraction, t = hit
            print(f"{robot.name}: the motion collides: {a} - {b} at path fraction"
                  f" {fraction:.4f} (t = {t:.4g} s); plan around it with --avoid")  # fmt: skip
            return 1
    _export(args, traj)
    print(f"{robot.name}: {traj.profile} trajectory, {traj.duration:.6g} s, {robot.dof} joints")
    return 0


def _export(args: argparse.Namespace, traj: Any) -> None:
    if args.plot:
        traj.plot(args.plot)
    if args.json:
        traj.to_json(args.json, hz=args.rate)
    if args.csv:
        traj.to_csv(args.csv, hz=args.rate)


def _collides(
    args: argparse.Namespace, scene: Any, traj: Any
) -> tuple[str, str, float, float] | None:
    """(a, b, path fraction, t) of the first collision along the timed motion, or None.

    The motion is sampled in time at joint steps of at most ``--resolution``.
    """
    import numpy as np

    from armature.collision._scene import _margin, _resolution

    res, margin = _resolution(args.resolution), _margin(args.margin)
    t = np.linspace(0.0, traj.duration, 65)
    q, _, _ = traj.sample(t)
    worst = float(np.abs(np.diff(q, axis=0)).max()) if len(q) > 1 else 0.0
    t = np.linspace(0.0, traj.duration, max(65, int(np.ceil(64 * worst / res)) + 2))
    q, _, _ = traj.sample(t)
    hits = np.asarray(scene.in_collision(q, margin))
    if not hits.any():
        return None
    k = int(np.argmax(hits))
    c = scene.contacts(q[k], margin)
    a, b = (c[0].a, c[0].b) if c else ("", "")
    return a, b, float(t[k] / traj.duration) if traj.duration > 0 else 0.0, float(t[k])


def _run_avoid(args: argparse.Namespace, robot: Any, Q: Any) -> int:
    """``plan --avoid``: a collision-free path (plan_path), timed by plan_motion."""
    from armature._errors import InputError

    if len(Q) > 2:
        raise InputError("--via", "--avoid plans from --from to --to; it takes no --via")
    for flag, v in (("--duration", args.duration), ("--v-max", args.v_max),
                    ("--a-max", args.a_max), ("--j-max", args.j_max)):  # fmt: skip
        if v is not None:
            raise InputError(flag, "--avoid times the motion within the robot's own limits"
                                   " (use --speed-scale)")  # fmt: skip
    try:
        from armature.collision import plan_motion, plan_path
    except ImportError as exc:  # pragma: no cover - while the planner is being written
        raise InputError("--avoid", f"the collision planner is not available ({exc})") from None
    scene = load_cli_scene(args, robot)
    kw = dict(timeout=args.timeout, seed=args.seed, resolution=args.resolution,
              margin=args.margin)  # fmt: skip
    res = plan_path(scene, Q[0], Q[1], **kw)
    if not res.success:
        print(f"{robot.name}: no collision-free path ({res.reason}) after {res.time:.4g} s")
        return 1
    # the same seed plans the same path; plan_motion times it and re-checks the timed motion
    traj = plan_motion(scene, Q[0], Q[1], profile=args.profile,
                       speed_scale=args.speed_scale, **kw)  # fmt: skip
    _export(args, traj)
    print(f"{robot.name}: collision-free path, {len(res.q)} waypoints, planned in"
          f" {res.time * 1e3:.3g} ms; {traj.profile} trajectory, {traj.duration:.6g} s,"
          f" {robot.dof} joints")  # fmt: skip
    import numpy as np

    with np.printoptions(precision=4, suppress=True, linewidth=140):
        for k, q in enumerate(res.q):
            print(f"  waypoint {k}: {q}")
    return 0
