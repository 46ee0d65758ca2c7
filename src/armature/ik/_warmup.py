"""Compile ahead: the kernels a robot needs, in two processes where there are two cores.

Every kernel is compiled (or loaded from numba's on-disk cache) on its first use, for its
one signature (:func:`armature.kinematics._kernels.ready`). The kernels depend on a
robot only through its closed-form family, so a *part* names a group of kernels without
any robot data, and a helper process can compile one while this process compiles another:

* ``"kinematics"``: single-pose FK and Jacobian; ``"fk-batch"``: batch FK (serial and
  parallel);
* ``"numeric"``: the damped-least-squares solver; ``"numeric-batch"``: its parallel batch;
* ``"cf:<kind>:<which>"``: closed-form family ``kind`` (``armature.ik._layout.KIND_*``),
  ``which`` one of ``nearest`` (``ik``), ``solve`` (``ik_all``), ``batch``, ``raw``;
  ``"cf-verify"``: the FK verification and polish every family's ``nearest`` links.

Two processes compiling the same kernel do not both compile it: the second waits on the
kernel's lock and loads the first one's result (:class:`~armature.kinematics._kernels._sig.
compiling`). The helper runs as ``python -m armature.ik._warmup PART ...``.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

from armature.model._robot import Robot

__all__ = ["background", "compile_parts", "parts_for", "warmup"]

_ENV_BACKGROUND = "ARMATURE_JIT_BACKGROUND"  # "0": never start a helper process on a cold cache
_started: set[str] = set()


def parts_for(robot: Robot, *, batch: bool = False) -> list[str]:
    """The parts ``robot`` uses: FK and Jacobian, its closed form if any, the numeric solver.

    ``batch`` adds the batch IK kernels of the robot's solvers.
    """
    from armature.ik._closed import closed_form

    parts = ["kinematics", "fk-batch"]  # batch FK: plots, logs, reach maps
    sv = closed_form(robot).solver if robot.dof == 6 else None
    if sv is not None:
        parts += ["cf-verify", f"cf:{sv.kind}:nearest", f"cf:{sv.kind}:solve"]
    parts.append("numeric")  # the closed form's fallback, and every other robot's solver
    if batch:
        parts.append("numeric-batch")
        if sv is not None:
            parts.append(f"cf:{sv.kind}:batch")
    return parts


def compile_parts(parts: Sequence[str]) -> None:
    """Compile (or load from the cache) the kernels of ``parts``, in this process."""
    from armature.ik import _cf_kernels as CK
    from armature.ik import _kernels as K
    from armature.kinematics import _kernels as FK

    for part in parts:
        if part == "kinematics":
            for k in (FK.fk_single, FK.jac_only, FK.jac_single):
                FK.ready(k)
        elif part == "fk-batch":
            for k in (FK.fk_batch_serial, FK.fk_batch):
                FK.ready(k)
        elif part == "numeric":
            FK.ready(K.lm_solve)
        elif part == "numeric-batch":
            FK.ready(K.lm_batch)
        elif part == "cf-verify":  # the closed forms' FK check and polish, any family
            FK.ready(CK._nearest_of)
        elif part.startswith("cf:"):
            _, kind, which = part.split(":")
            CK.kernels(int(kind), which)
        else:
            raise ValueError(f"unknown warm-up part {part!r}")  # noqa: TRY003 - internal


def _helper(parts: Sequence[str], *, quiet: bool) -> subprocess.Popen[bytes]:
    """Start ``python -m armature.ik._warmup parts`` (same interpreter, path and cache)."""
    env = dict(os.environ)
    src = str(Path(__file__).resolve().parents[2])  # the folder that holds ``armature``
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH")) if p)
    env[_ENV_BACKGROUND] = "0"
    out = subprocess.DEVNULL if quiet else None
    return subprocess.Popen(  # noqa: S603 - our own module, our own interpreter
        [sys.executable, "-m", "armature.ik._warmup", *parts],
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=out,
        stderr=out,
    )


def warmup(robot: Robot, *, batch: bool = False, parallel: bool = True) -> list[str]:
    """Compile every kernel ``robot`` uses now, so that no later call compiles.

    With ``parallel`` and two or more CPUs, the numeric solver and the closed forms' FK
    verification compile in a helper process while this one compiles the rest (nearly
    half the wall time on two idle cores).

    Args:
        robot: The robot.
        batch: Also the batch IK kernels.
        parallel: Use a helper process where there is a second CPU.

    Returns:
        The parts compiled (see the module docstring).
    """
    parts = parts_for(robot, batch=batch)
    # the helper: what does not wait for the family's lanes (compiled here meanwhile)
    helper_parts = [p for p in parts if p.startswith("numeric") or p == "cf-verify"]
    here = [p for p in parts if p not in helper_parts]
    proc = None
    if parallel and (os.cpu_count() or 1) >= 2 and helper_parts:
        proc = _helper(helper_parts, quiet=True)
    else:
        here += helper_parts
    compile_parts(here)
    if proc is not None:
        proc.wait()
        # whatever the helper did, this process now has them too (from the cache, or
        # compiled here if the helper failed)
        compile_parts(helper_parts)
    return parts


def background(parts: Sequence[str]) -> None:
    """On a cold cache: compile ``parts`` in a helper process while this one goes on.

    Called by the first closed-form ``ik`` of a family that found nothing cached: the
    numeric solver (its fallback) and ``ik_all``'s kernel are what such a program asks for
    next (the controller warms both). Once per part and process; never with one CPU, in a
    helper, or with ``ARMATURE_JIT_BACKGROUND=0``. A part this process needs before the
    helper is done is waited for, not compiled twice.
    """
    todo = [p for p in parts if p not in _started]
    if not todo or os.environ.get(_ENV_BACKGROUND, "1") == "0" or (os.cpu_count() or 1) < 2:
        return
    _started.update(todo)
    try:
        _helper(todo, quiet=True)
    except OSError:  # no interpreter to start: this process compiles them when asked
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """The helper process: compile the parts named on the command line."""
    compile_parts(list(sys.argv[1:] if argv is None else argv))
    return 0


if __name__ == "__main__":  # pragma: no cover - run as the helper process
    sys.exit(main())
