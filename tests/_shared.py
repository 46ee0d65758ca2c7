"""Test helpers: where the real robot files are, and the stress-test size."""

from __future__ import annotations

import contextlib
import dataclasses
import os
import signal
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


# A verbatim copy of the project's shared robot files (sources and licences in
# tests/robots/SOURCES.md), so that a clean clone tests itself; ARMATURE_ROBOTS overrides.
ROBOTS = Path(os.environ.get("ARMATURE_ROBOTS", ROOT / "tests" / "robots"))
PANDA_SRDF = ROBOTS / "packages/example-robot-data/robots/panda_description/srdf/panda.srdf"
# the Panda's "ready" configuration [rad]: the hand at (0.31, 0, 0.59) m, pointing down
PANDA_READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
PANDA_READY.flags.writeable = False


def panda_hand():
    """The Panda from its URDF and SRDF, the 7-joint chain to ``panda_hand``."""
    import armature as am

    return am.Robot.from_urdf(
        ROBOTS / "franka_panda.urdf",
        tip="panda_hand",
        srdf=PANDA_SRDF,
        package_roots=[ROBOTS / "packages"],
    )


def example_robot_data_dir() -> Path | None:
    """example-robot-data's ``robots`` folder: $ARMATURE_EXAMPLE_ROBOT_DATA, else installed."""
    env = os.environ.get("ARMATURE_EXAMPLE_ROBOT_DATA")
    if env:
        return Path(env)
    try:
        import example_robot_data.robots_loader as loader  # type: ignore[import-not-found]
    except ImportError:
        return None
    found = getattr(loader, "EXAMPLE_ROBOT_DATA_MODEL_DIR", None)
    return Path(found) if found and Path(found).is_dir() else None


def stress_n(default: int) -> int:
    """Stress-test case count: ``ARMATURE_STRESS_N`` when set, else ``default``."""
    return int(os.environ.get("ARMATURE_STRESS_N", default))


def assert_same(a, b, path="desc"):
    """Field-by-field equality; arrays numerically; ``line``, ``source`` and
    ``package_roots`` (where a file was read from) ignored."""
    if dataclasses.is_dataclass(a):
        assert type(a) is type(b), path
        for f in dataclasses.fields(a):
            if f.name not in ("line", "source", "package_roots"):
                assert_same(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")
    elif isinstance(a, np.ndarray):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12, err_msg=path)
    elif isinstance(a, tuple | list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{path}[{i}]")
    else:
        assert a == b, (path, a, b)


class Hang(Exception):
    """Raised by :func:`hang_guard` when its block outlives the guard."""


@contextlib.contextmanager
def hang_guard(seconds: float = 30.0):
    """Fail a block that runs past ``seconds`` of wall clock: a guard against hangs only.

    The bound is deliberately far above any real run on a loaded two-core machine; what a
    test measures is counted (bytes, operations), never timed.
    """

    def _fire(signum, frame):
        raise Hang(f"still running after {seconds} s: a hang, not a slow run")

    old = signal.signal(signal.SIGALRM, _fire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@contextlib.contextmanager
def peak_memory():
    """Measure the peak of Python allocations inside the block: ``with peak_memory() as m``,
    then ``m.peak`` in bytes."""

    class _M:
        peak = 0

    m = _M()
    tracemalloc.start()
    try:
        yield m
    finally:
        m.peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()


EPS = float(np.finfo(np.float64).eps)


def fk_tol(robot) -> float:
    """Forward-error bound of a computed pose of ``robot`` [m and unitless rotation entries].

    A pose is a product of n rigid transforms (fixed parts, joint motions, base, tool). Each
    4×4 product adds at most ~4 eps relative error to the rotation entries and to every
    lever arm carried through it; sin/cos add one ulp each. So any entry is off by at most
    ~5 n eps (1 + L), with L the total length of the chain's offsets (and prismatic
    travel). Two independent implementations may each be off by that, hence the factor 16.
    This depends only on the robot, never on the CPU that ran it.
    """
    n = 2  # base and tool
    L = float(np.linalg.norm(robot.base[:3, 3]) + np.linalg.norm(robot.tool[:3, 3]))
    for j in robot.description.joints:
        n += 2 if j.movable else 1
        L += float(np.linalg.norm(j.origin[:3, 3]))
        if j.type == "prismatic" and j.limits is not None:
            L += max(abs(j.limits.lower), abs(j.limits.upper))
    return 16 * n * EPS * (1.0 + L)


def jac_tol(robot) -> float:
    """Bound for a geometric Jacobian entry: each column is a cross product of a joint axis
    with a lever arm, both carried with :func:`fk_tol`'s error, so a few times it."""
    return 4 * fk_tol(robot)


def fd_tol(robot, h: float) -> float:
    """Bound for a central-difference Jacobian with step h: truncation h²/6 · |p'''| (at most
    (1 + L) for rotations by ≤ 1 rad per unit step) plus rounding 2 · fk_tol / (2h)."""
    L = fk_tol(robot) / (16 * EPS)  # n (1 + L): the scale fk_tol is built from
    return 4 * (h * h / 6 * L + fk_tol(robot) / h)


def sigint_default() -> None:
    """``preexec_fn`` for a child that a test interrupts with SIGINT (Ctrl-C).

    A terminal's program starts with SIGINT at its default; a job a non-interactive shell
    puts in the background (a CI runner may) inherits it ignored, and Python then leaves
    it ignored: Ctrl-C would never reach the program under test.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)
