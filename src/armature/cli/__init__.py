"""The ``armature`` command: a thin face over the public API.

Subcommands: ``info``, ``fk``, ``jacobian``, ``ik``, ``analyze``, ``plan``, ``demo``,
``view``, ``reach``. Armature errors print one line (``armature: error: ...``) and exit
with status 2; a failed solve (or no closed form, for ``analyze``) exits 1.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    from armature import __version__
    from armature.cli import _analyze, _demo, _ik, _info, _kin, _plan, _reach, _run, _view

    p = argparse.ArgumentParser(
        prog="armature",
        description="Robot kinematics and motion from a DH table or a URDF file.",
    )
    p.add_argument("--version", action="version", version=f"armature {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for mod in (_info, _kin, _ik, _analyze, _plan, _demo, _run, _view, _reach):
        mod.register(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    from armature import ArmatureWarning

    args = _parser().parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("default", ArmatureWarning)
        shown = warnings.showwarning

        def one_line(message, category, filename, lineno, file=None, line=None):  # type: ignore[no-untyped-def]
            # our warnings name their own file and line; the Python frame that raised
            # them would only add noise (``<frozen runpy>:88``)
            if issubclass(category, ArmatureWarning):
                print(f"armature: warning: {message}", file=sys.stderr)
            else:
                shown(message, category, filename, lineno, file, line)

        warnings.showwarning = one_line
        return _dispatch(args)


def _dispatch(args: argparse.Namespace) -> int:
    from armature import ArmatureError

    try:
        return int(args.func(args) or 0)
    except ArmatureError as exc:
        print(f"armature: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"armature: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
