"""``armature view``: show a robot in a local web page, or export a picture or a page."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import webbrowser
from typing import Any

from armature.cli._common import add_robot_args, load_robot, parse_q

__all__ = ["has_display", "register", "run"]


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``view`` command to an ``argparse`` sub-parser set.

    Args:
        subparsers: The object ``ArgumentParser.add_subparsers()`` returned.

    Returns:
        The new parser (its ``func`` default is :func:`run`).
    """
    p = subparsers.add_parser(
        "view",
        help="show a robot in a web page (sliders, drag-to-solve IK, playback)",
        description="Serve a web page showing ROBOT (a built-in model name or a URDF file)"
        " until interrupted (Ctrl-C), or, with --png / --html, write a picture or a"
        " self-contained page and exit.",
    )
    add_robot_args(p)
    p.add_argument("--q", type=float, nargs="+", default=None, metavar="Q",
                   help="joint positions [rad | m] (default: zeros within the limits)")  # fmt: skip
    p.add_argument("--deg", action="store_true", help="--q revolute values are in degrees")
    p.add_argument("--traj", metavar="FILE.json", default=None,
                   help="play a trajectory (the JSON armature plan --json writes)")  # fmt: skip
    p.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=8080, help="TCP port (0: any free port)")
    p.add_argument("--collision", action="store_true", help="show the collision geometry")
    p.add_argument("--frames", action="store_true", help="show link frames and joint axes")
    p.add_argument("--png", metavar="OUT.png", default=None,
                   help="render a picture (no browser) and exit")  # fmt: skip
    p.add_argument("--html", metavar="OUT.html", default=None,
                   help="write a self-contained HTML page and exit")  # fmt: skip
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")
    p.set_defaults(func=run)
    return p


def has_display() -> bool:
    """Whether a browser window can be opened here (a desktop session)."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _traj(args: argparse.Namespace, robot: Any) -> Any:
    from armature import InputError
    from armature.viz import Samples, read_trajectory_json

    if args.traj is None:
        return None
    s = read_trajectory_json(args.traj)
    if s.q.shape[1] != robot.dof:
        joints = ", ".join(robot.joint_names)
        raise InputError(
            args.traj,
            f"{s.q.shape[1]} joint values per sample, but {robot.name} has {robot.dof} ({joints})",
        )
    if s.joint_names is None:
        s = Samples(s.t, s.q, tuple(robot.joint_names))
    elif tuple(s.joint_names) != robot.joint_names:
        raise InputError(args.traj, f"its joints {list(s.joint_names)} are not {robot.name}'s"
                                    f" {list(robot.joint_names)}")  # fmt: skip
    return s


def run(args: argparse.Namespace) -> int:
    """Run ``armature view``.

    Returns:
        0 after an export or when serving ends with Ctrl-C (armature errors exit 2 through
        the command's dispatcher).
    """
    robot = load_robot(args)
    q = None if args.q is None else parse_q(robot, args.q, args.deg)
    traj = _traj(args, robot)
    roots = tuple(args.package_root)
    if args.png or args.html:
        from armature.viz import export_html, render_png

        kind = "collision" if args.collision else "visual"
        if args.png:
            out = render_png(robot, q, args.png, kind=kind, frames=args.frames, traj=traj,
                             package_roots=roots)  # fmt: skip
            print(f"wrote {out}")
        if args.html:
            out = export_html(robot, q, args.html, kind=kind, traj=traj, frames=args.frames,
                              package_roots=roots)  # fmt: skip
            print(f"wrote {out}")
        return 0
    return _serve(args, robot, q, traj, roots)


def _interrupt(_signum: int, _frame: Any) -> None:
    raise KeyboardInterrupt


def _serve(args: argparse.Namespace, robot: Any, q: Any, traj: Any, roots: tuple[str, ...]) -> int:
    from armature.viz import Viewer

    viewer = Viewer(robot, host=args.host, port=args.port, collision=args.collision,
                    frames=args.frames, q=q, package_roots=roots)  # fmt: skip
    try:
        if traj is not None:
            viewer.play(traj, loop=True)
        print(f"armature view: {robot.name} at {viewer.url} (Ctrl-C to stop)", flush=True)
        if has_display() and not args.no_browser:
            webbrowser.open(viewer.url)
        if threading.current_thread() is threading.main_thread():
            # a service manager's SIGTERM ends the serving as Ctrl-C does: server stopped
            signal.signal(signal.SIGTERM, _interrupt)
        # the server runs in its own threads; this one only waits for Ctrl-C
        threading.Event().wait()
    except KeyboardInterrupt:
        pass
    finally:
        viewer.close()
    return 0
