"""One call of ruckig's offline ``calculate`` that never lets a ruckig error through.

ruckig (0.19.4) fails on some inputs that sit exactly on a boundary between its profile
cases: a rest-to-rest move of ``2·a³/j²`` (e.g. 2 cm under 1 m/s² and 10 m/s³, the default
Cartesian limits) raises ``RuckigError: error in step 1`` although a profile plainly exists.
A relative change of the limits far below any physical meaning (1e-9 … 1e-6) moves the input
off the boundary. :func:`calculate_safe` tries the input as given, then with the velocity,
acceleration and jerk limits lowered by those factors (lowered, so that the result is still
within the limits given), and raises :class:`~armature.LimitError` when nothing works.

Every ruckig ``calculate`` of the trajectory planners goes through this function (through
``_jerk.ruckig_plan``), so the boundary rule is written once; the control layer's own
ruckig calls are meant to use it too.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import ruckig

from armature._errors import LimitError

__all__ = ["NUDGES", "PRECISION", "calculate_safe", "ruckig_error"]

#: ruckig's absolute precision of a profile's end position, velocity and acceleration
#: (``p_precision``, ``v_precision``, ``a_precision`` of its ``Profile::check``): a
#: target within these counts as reached, so the end of a jerk-limited move is only known
#: to them (what ``check_trajectory`` allows the ``"jerk"`` profile at least).
PRECISION = (1e-8, 1e-8, 1e-10)

#: Relative reductions of the velocity, acceleration and jerk limits tried in turn after the
#: input as given fails.
NUDGES = (1e-9, 1e-8, 1e-7, 1e-6)

_OK = (ruckig.Result.Working, ruckig.Result.Finished)
_LIMIT_FIELDS = ("max_velocity", "max_acceleration", "max_jerk")
# ruckig raises RuckigError for invalid input and for a failed step; older bindings raised
# RuntimeError
_ERRORS = (ruckig.RuckigError, RuntimeError)


def calculate_safe(
    calc: ruckig.Ruckig,
    inp: ruckig.InputParameter,
    traj: ruckig.Trajectory,
    *,
    names: Sequence[str] = (),
) -> ruckig.Result:
    """``calc.calculate(inp, traj)``, retried off ruckig's numerical boundary cases.

    On a ruckig exception or an error result, the calculation is repeated with the
    velocity, acceleration and jerk limits of ``inp`` multiplied by ``1 - ε`` for each ε in
    :data:`NUDGES`. ``inp`` is left as it was given (its limits are restored), and ``traj``
    holds the first successful calculation.

    Args:
        calc: The ruckig calculator (``ruckig.Ruckig(dof)``; its control rate is unused).
        inp: The input: current and target states and limits. Only ``max_velocity``,
            ``max_acceleration`` and ``max_jerk`` are changed, and only during the call.
        traj: Output trajectory (``ruckig.Trajectory(dof)``).
        names: Degree-of-freedom names for the error message (joint names, or ``("path",)``).

    Returns:
        ruckig's result, ``Result.Working`` (or ``Result.Finished``).

    Raises:
        LimitError: No trajectory within the limits; the message carries ruckig's reason
            and names the joint ruckig reports, when it reports one.
    """
    text = _try(calc, inp, traj)
    if text is None:
        return ruckig.Result.Working
    saved = [list(getattr(inp, f)) for f in _LIMIT_FIELDS]
    try:
        for eps in NUDGES:
            f = 1.0 - eps
            for name, vals in zip(_LIMIT_FIELDS, saved, strict=True):
                setattr(inp, name, [x * f for x in vals])
            if _try(calc, inp, traj) is None:
                return ruckig.Result.Working
    finally:
        for name, vals in zip(_LIMIT_FIELDS, saved, strict=True):
            setattr(inp, name, vals)
    raise ruckig_error(text, names)


def _try(calc: ruckig.Ruckig, inp: ruckig.InputParameter, traj: ruckig.Trajectory) -> str | None:
    """``None`` on success, else ruckig's reason."""
    try:
        res = calc.calculate(inp, traj)
    except _ERRORS as exc:
        return str(exc)
    if res in _OK:
        return None
    return str(res)


def ruckig_error(text: str, names: Sequence[str]) -> LimitError:
    """The :class:`~armature.LimitError` for ruckig's failure ``text``.

    Args:
        text: ruckig's exception message or result name.
        names: Degree-of-freedom names, in ruckig's order.
    """
    # ruckig's message repeats the whole input after its first line: read only that
    reason = text.strip().splitlines()[0].strip() if text.strip() else "no result"
    reason = re.sub(r"\s*input:\s*$", "", reason)  # the input it would print next
    low = reason.lower()
    joint = None
    m = re.search(r"dof:? *(\d+)", low)
    if m is not None and int(m.group(1)) < len(names):
        joint = names[int(m.group(1))]
    quantity = None
    for q in ("position", "velocity", "acceleration", "jerk"):
        if q in low:
            quantity = q
            break
    where = f" for {joint!r}" if joint is not None else ""
    return LimitError(
        f"no jerk-limited trajectory within the limits{where} (ruckig: {reason})",
        joint=joint,
        quantity=quantity,
    )
