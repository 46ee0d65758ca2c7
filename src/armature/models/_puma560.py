"""The PUMA 560 after three sources, each followed exactly; choose one by name.

* ``"craig"`` — J. J. Craig, *Introduction to Robotics: Mechanics and Control*, 3rd ed.
  (Pearson, 2005), §3.7, the PUMA 560's link frames (Fig. 3.18) and modified-DH table
  (Fig. 3.21): a2 = 431.8, a3 = 20.32, d3 = 149.09, d4 = 433.07 mm. Base frame {0} on the
  shoulder (coincident with {1} at θ1 = 0), tool = frame {6}. The table gives no joint limits
  and no named positions, so the joints are continuous and ``named`` is empty.
* ``"rtb-matlab"`` — P. Corke, Robotics Toolbox for MATLAB 10.x, ``models/mdl_puma560.m``
  (github.com/petercorke/robotics-toolbox-matlab @ 0ed9a009; parameters of 8/95, from Corke &
  Armstrong-Hélouvry, ICRA 1994): standard DH, a2 = 431.8, a3 = 20.3, d3 = 150.05,
  d4 = 431.8 mm, no pedestal (base frame on the shoulder), no tool; limits (deg, from Wang &
  Chen 1991) ±160, −45…225, −225…45, −110…170, ±100, ±266; named ``qz``, ``qr``, ``qs``,
  ``qn`` (its ``qn`` has θ3 = +π, outside the toolbox's own θ3 limit; kept as published).
* ``"rtb-python"`` — Robotics Toolbox for Python 1.5.0, ``roboticstoolbox/models/DH/
  Puma560.py``: the MATLAB table plus the 26.45 in (0.67183 m) pedestal as d1, same limits;
  named ``qz``, ``qr``, ``qs``, ``qn`` (θ3 = −π).

No source gives joint speeds, accelerations or jerks (ARTE's PUMA 560 ``parameters.m``,
which RTB cites for its limits, marks the joint speeds "not available"; only a 0.5 m/s tool
speed is on the datasheet), so none is invented: the three models have unbounded velocity,
acceleration and jerk, and a planner or the controller that needs one is given it
(``plan_joint(..., v_max=, a_max=, j_max=)``, ``attach(..., limits=)``).

``"corke"`` is kept as another name for ``"rtb-matlab"`` (what it always meant).
The Craig and toolbox arms differ by up to 1.3 mm in their lengths, and their frames differ
(modified vs standard DH), so the same q gives different poses: compare like with like.
"""

from __future__ import annotations

import math

import numpy as np

from armature._errors import InputError
from armature.model._dh import DH, DHRow
from armature.model._robot import Robot

__all__ = ["PUMA560_SOURCES", "puma560", "puma560_dh"]

#: The sources :func:`puma560` follows (``"corke"`` is an alias of ``"rtb-matlab"``).
PUMA560_SOURCES = ("craig", "rtb-matlab", "rtb-python")
_ALIASES = {"corke": "rtb-matlab"}

_pi = math.pi
_deg = math.pi / 180.0
_inch = 0.0254


def _craig() -> DH:
    a2, a3, d3, d4 = 0.4318, 0.02032, 0.14909, 0.43307
    rows = [
        DHRow(alpha=0.0, a=0.0, d=0.0),
        DHRow(alpha=-_pi / 2, a=0.0, d=0.0),
        DHRow(alpha=0.0, a=a2, d=d3),
        DHRow(alpha=-_pi / 2, a=a3, d=d4),
        DHRow(alpha=_pi / 2, a=0.0, d=0.0),
        DHRow(alpha=-_pi / 2, a=0.0, d=0.0),
    ]
    return DH.modified(rows, name="puma560")


def _rtb(d1: float, qn3: float) -> DH:
    qlim = [(-160, 160), (-45, 225), (-225, 45), (-110, 170), (-100, 100), (-266, 266)]
    lim = [(lo * _deg, hi * _deg) for lo, hi in qlim]
    d = [d1, 0.0, 0.15005, 0.4318, 0.0, 0.0]
    a = [0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0]
    alpha = [_pi / 2, 0.0, -_pi / 2, _pi / 2, -_pi / 2, 0.0]
    rows = [DHRow(d=d[i], a=a[i], alpha=alpha[i], qlim=lim[i]) for i in range(6)]
    named = {
        "qz": np.zeros(6),
        "qr": np.array([0.0, _pi / 2, -_pi / 2, 0.0, 0.0, 0.0]),
        "qs": np.array([0.0, 0.0, -_pi / 2, 0.0, 0.0, 0.0]),
        "qn": np.array([0.0, _pi / 4, qn3, 0.0, _pi / 4, 0.0]),
    }
    return DH.standard(rows, name="puma560", named=named)


def puma560_dh(source: str = "craig") -> DH:
    """The PUMA 560's DH table as one source publishes it (see the module docstring).

    Args:
        source: ``"craig"`` (modified DH, Craig 3rd ed.), ``"rtb-matlab"`` (standard DH,
            Robotics Toolbox for MATLAB; alias ``"corke"``) or ``"rtb-python"`` (the same
            with the 0.67183 m pedestal, Robotics Toolbox for Python 1.5.0).

    Returns:
        The table, with the source's limits and named positions.

    Raises:
        InputError: An unknown source (the message lists the valid ones).
    """
    key = _ALIASES.get(source, source)
    if key == "craig":
        return _craig()
    if key == "rtb-matlab":
        return _rtb(0.0, _pi)
    if key == "rtb-python":
        return _rtb(26.45 * _inch, -_pi)
    valid = ", ".join(repr(s) for s in (*PUMA560_SOURCES, *_ALIASES))
    raise InputError("source", f"must be one of {valid}, not {source!r}")


def puma560(source: str = "craig") -> Robot:
    """The PUMA 560 as one source publishes it (see :func:`puma560_dh`).

    Raises:
        InputError: An unknown source.
    """
    return Robot.from_dh(puma560_dh(source))
