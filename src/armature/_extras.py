"""Optional dependencies (the extras): imported on first use, with one message when missing."""

from __future__ import annotations

import sys
from types import ModuleType

from armature._errors import ArmatureError

__all__ = ["require"]


def require(module: str, extra: str, purpose: str) -> ModuleType:
    """Import ``module`` (dotted names too), or raise naming the extra that installs it.

    Args:
        module: The module to import, e.g. ``"viser"`` or ``"matplotlib.figure"``.
        extra: The armature extra that brings it, e.g. ``"viz"``.
        purpose: What needs it, starting the message (``"the web viewer"``).

    Raises:
        ArmatureError: ``"<purpose> needs <package>: pip install 'armature[<extra>]'"``.
    """
    try:
        # the builtin, not importlib: it is the one hook every import goes through
        __import__(module)
    except ImportError:
        package = module.partition(".")[0]
        raise ArmatureError(f"{purpose} needs {package}: pip install 'armature[{extra}]'") from None
    return sys.modules[module]
