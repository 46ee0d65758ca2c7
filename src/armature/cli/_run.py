"""``armature run [--record BAG] PROGRAM.py [ARGS...]``: run a motion program.

The program runs as ``__main__`` with ``sys.argv = [PROGRAM, *ARGS]``; armature errors it
raises print one line and exit 2, as every armature command does.
"""

from __future__ import annotations

import argparse
import runpy
import sys
from pathlib import Path

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``run``."""
    p = sub.add_parser("run", help="run a motion program (a Python file using am.Controller)")
    p.add_argument(
        "--record",
        metavar="BAG",
        help="record every controller's run as a ROS 2 bag folder (the second BAG_2, ...)",
    )
    p.add_argument("program", help="the program file")
    p.add_argument("args", nargs=argparse.REMAINDER, help="arguments for the program")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the program; its exit status (0 when it returns normally)."""
    from armature import InputError

    path = Path(args.program)
    if not path.is_file():
        raise InputError("program", f"no such file: {path}")
    record = getattr(args, "record", None)
    if record is not None:
        from armature.ros._recorder import check_path, set_default

        set_default(check_path(record))
    saved = sys.argv
    sys.argv = [str(path), *args.args]
    sys.path.insert(0, str(path.resolve().parent))
    try:
        runpy.run_path(str(path), run_name="__main__")
    except SystemExit as exc:
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    finally:
        if record is not None:
            set_default(None)
        sys.argv = saved
        sys.path.remove(str(path.resolve().parent))
    return 0
