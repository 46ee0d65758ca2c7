"""MuJoCo settles on every robot we ship or test: ``movej`` + ``wait()`` to 1e-3 rad.

For each bundled model (``am.models.names()``), each URDF under ``tests/robots`` and, when
PyPI's example-robot-data is installed (or ``ARMATURE_EXAMPLE_ROBOT_DATA`` names its
``robots`` folder), each of its URDFs: a ``Controller(rate=500, clock="sim")`` with a
:class:`MujocoDriver` (default gains, gravity and friction compensation), two short
``movej`` moves about a pose inside the limits, each followed by ``wait()``; the measured
joints must be within the driver's settle tolerance of the target. A tree is cut at the
leaf with the longest chain (the controller drives chains).

What is skipped is skipped for a reason computed here, never by name: a file armature
refuses (the parser's tests cover it), a robot without a joint that can move within its
limits, or a URDF whose effort limits cannot hold its own links against gravity at any of
the start poses tried (0 inside the limits, then seeded poses; no servo can settle there:
the robot's description, not the driver).
``benchmarks/bench_mujoco.py`` reports the same runs per robot
(``benchmarks/results/mujoco.md``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import armature as am  # noqa: E402
from armature._errors import URDFError  # noqa: E402
from armature.drivers._mujoco import MujocoDriver  # noqa: E402
from armature.trajectory import resolve_limits  # noqa: E402
from tests._shared import example_robot_data_dir  # noqa: E402

ROBOTS = Path(__file__).resolve().parents[1] / "robots"
PERIOD = 0.002
STEP = 0.15  # [rad | m] of a move, at most; 10 % of a joint's range when that is less
GRAVITY_MARGIN = 0.95  # of the effort limit that holding the links against gravity may use
POSES = 25  # start poses tried, at most, for one whose gravity load the effort limits hold


def sources(erd: bool = True) -> list[tuple[str, str | Path]]:
    """(id, bundled model name or URDF path) of every robot of the sweep."""
    out: list[tuple[str, str | Path]] = [(n, n) for n in am.models.names()]
    out += [
        (str(p.relative_to(ROBOTS)), p)
        for p in sorted(ROBOTS.rglob("*.urdf"))
        if "invalid" not in p.parts  # urdfdom's malformed files: the parser's negatives
    ]
    root = example_robot_data_dir() if erd else None
    if root is not None:
        out += [(f"erd/{p.relative_to(root)}", p) for p in sorted(root.rglob("*.urdf"))]
    return out


@dataclass
class Case:
    """A robot cut to a chain, its start pose and targets, or why it is skipped."""

    robot: am.Robot | None = None
    q0: np.ndarray | None = None
    targets: list[np.ndarray] = field(default_factory=list)
    positions: dict[str, np.ndarray] = field(default_factory=dict)
    skip: str | None = None


def _load(src: str | Path) -> am.Robot:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # meshes not shipped, URDF defects the parser reports
        robot = am.models.get(src) if isinstance(src, str) else am.Robot.from_urdf(src)
        if robot.tip_link is None:
            desc = robot.description

            def chain_dof(leaf: str) -> int:
                return am.Robot.from_description(desc, tip=leaf).dof

            tip = max(sorted(robot.leaves), key=chain_dof)
            robot = am.Robot.from_description(desc, tip=tip)
    return robot


Load = tuple[float, str, float, float]  # |gravity torque| / effort, joint, torque, effort


class Gravity:
    """Gravity torques at rest on the driver's own MuJoCo model (mimic loads on their sources)."""

    def __init__(self, robot: am.Robot) -> None:
        self.robot = robot
        self.drv = MujocoDriver()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.drv.open(robot, np.clip(np.zeros(robot.dof), robot.lower, robot.upper), PERIOD)
        effort = np.asarray(robot.effort_limits, dtype=float)
        self.effort = np.where(np.isfinite(effort) & (effort > 0), effort, np.inf)

    def torque(self, q: np.ndarray) -> np.ndarray:
        m, d, mm = self.drv.model, self.drv.data, self.drv.mapping
        d.qpos[mm.qpos_adr] = q
        if mm.mimic_qpos_adr.size:
            d.qpos[mm.mimic_qpos_adr] = mm.mimic_offset + mm.mimic_mult * q[mm.mimic_source]
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        g = d.qfrc_bias[mm.dof_adr].copy()
        if mm.mimic_dof_adr.size:
            np.add.at(g, mm.mimic_source, mm.mimic_mult * d.qfrc_bias[mm.mimic_dof_adr])
        return g

    def load(self, poses: list[np.ndarray]) -> Load:
        """The worst ``|gravity torque| / effort limit`` over poses, and where."""
        worst: Load = (0.0, "", 0.0, np.inf)
        for q in poses:
            g = self.torque(q)
            ratio = np.abs(g) / self.effort
            i = int(np.argmax(ratio))
            if ratio[i] > worst[0]:
                worst = (float(ratio[i]), self.robot.joint_names[i], float(g[i]), self.effort[i])
        return worst


def gravity_load(robot: am.Robot, poses: list[np.ndarray]) -> Load:
    """:meth:`Gravity.load` of a robot over poses."""
    return Gravity(robot).load(poses)


def prepare(src: str | Path) -> Case:
    """The robot, a start pose inside its limits and two short moves about it."""
    try:
        robot = _load(src)
    except URDFError as exc:
        # the file by its name only: the reason reads the same from any checkout
        reason = str(exc).replace(str(src), Path(src).name) if isinstance(src, Path) else exc
        return Case(skip=f"armature refuses the file: {reason}")
    if robot.dof == 0:
        return Case(skip="no joint to move (the chain to every leaf is fixed)")
    lim = resolve_limits(robot)[0]  # the controller's limits: soft and mimic limits included
    lo = np.asarray(lim.lower, dtype=float)
    hi = np.asarray(lim.upper, dtype=float)
    span = np.where(np.isfinite(hi - lo), hi - lo, 2 * np.pi)
    movable = span > 1e-9
    if not movable.any():
        names = robot.joint_names
        bounds = ", ".join(f"{n} [{a:g}, {b:g}]" for n, a, b in zip(names, lo, hi, strict=True))
        return Case(skip=f"no joint can move within its limits ({bounds})")
    inner_lo = np.where(np.isfinite(lo), lo + 0.1 * span, -np.pi)
    inner_hi = np.where(np.isfinite(hi), hi - 0.1 * span, np.pi)
    fixed = np.clip(0.0, lo, hi)
    step = np.where(movable, np.minimum(STEP, 0.1 * span), 0.0)
    sign = np.where(np.arange(robot.dof) % 2 == 0, 1.0, -1.0)
    # the start: 0 inside the limits, else (when the effort limits cannot hold the links
    # against gravity there) the first of a few seeded poses where they can
    rng = np.random.default_rng(0)
    starts = [np.clip(0.0, inner_lo, inner_hi)]
    starts += [rng.uniform(inner_lo, inner_hi) for _ in range(POSES - 1)]
    grav = Gravity(robot)
    least: Load | None = None
    for start in starts:
        q0 = np.where(movable, start, fixed)
        targets = [q0 + sign * step, q0 - sign * step]
        load = grav.load([q0, *targets])
        if load[0] <= GRAVITY_MARGIN:
            break
        least = load if least is None or load[0] < least[0] else least
    else:
        assert least is not None
        ratio, joint, tau, effort = least
        grav.drv.close()
        return Case(
            robot=robot,
            skip=f"the URDF's effort limit of {joint!r} ({effort:g} N·m) cannot hold its links "
            f"against gravity at any of {POSES} poses tried (at the least loaded, "
            f"{abs(tau):.3g} N·m: {ratio:.0%} of the limit)",
        )
    grav.drv.close()
    # named positions outside the limits make attach refuse the robot: clip them (the
    # bundled Stanford arm's qz/qr put its prismatic joint at 0 m, below its 0.3048 m)
    positions = {
        k: np.clip(v, lo, hi)
        for k, v in robot.named_positions.items()
        if np.any((v < lo) | (v > hi))
    }
    return Case(robot=robot, q0=q0, targets=targets, positions=positions)


@dataclass
class Result:
    """Per move: the error when ``wait()`` returned and the time after the trajectory end."""

    errors: list[float]
    settle_times: list[float]
    tolerance: float
    tracking: float  # the largest |command - measured| of any cycle [rad | m]


def tracking_errors(log: am.control.Log) -> np.ndarray:
    """Per cycle ``max_i |command - measured|`` at the same instant, shape (N - 1,).

    A log row holds the command for the end of its cycle and the position measured at the
    cycle's start: row k's command is the instant of row k + 1's measurement.
    """
    return np.asarray(np.abs(log.q[:-1] - log.q_measured[1:]).max(axis=1))


def run(case: Case) -> Result:
    """movej + wait() to each target through the controller; the errors and settle times."""
    assert case.robot is not None and case.q0 is not None
    drv = MujocoDriver()
    errors, settle, ends = [], [], []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with am.Controller(rate=500, clock="sim") as ctl:
            arm = ctl.attach(case.robot, driver=drv, q0=case.q0, positions=case.positions)
            for q in case.targets:
                arm.movej(q)
                arm.wait()
                errors.append(float(np.abs(arm.q - q).max()))
                ends.append(ctl.time)
            log = arm.log()
    # the trajectory ends at the first cycle whose command is the target (to rounding)
    t = np.asarray(log.t)
    t_prev = -np.inf
    for q, t_wait in zip(case.targets, ends, strict=True):
        this = (t > t_prev + 1e-9) & (t <= t_wait + 1e-9)
        at = np.flatnonzero(this & (np.abs(log.q - q).max(axis=1) <= 1e-9))
        settle.append(float(t_wait - t[at[0]]) if at.size else float("nan"))
        t_prev = t_wait
    tracking = float(tracking_errors(log).max())
    return Result(errors, settle, drv.settle_tolerance, tracking)


@pytest.mark.parametrize("src", [s for _, s in sources()], ids=[i for i, _ in sources()])
def test_movej_settles_within_the_tolerance(src):
    case = prepare(src)
    if case.skip is not None:
        pytest.skip(case.skip)
    res = run(case)
    assert max(res.errors) <= res.tolerance, (res.errors, case.targets)


def test_a_robot_whose_effort_cannot_hold_gravity_is_found_so():
    """The skip reason is computed: the simple humanoid's waist (30 N·m) carries ~37 N·m."""
    case = prepare(ROBOTS / "simple_humanoid.urdf")
    assert case.skip is not None and "cannot hold its links against gravity" in case.skip
    assert case.robot is not None
    ratio, joint, _, _ = gravity_load(case.robot, [np.zeros(case.robot.dof)])
    assert joint == "WAIST_P" and ratio > 1.0
