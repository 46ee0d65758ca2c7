"""Safe motion as properties over whole logs (issue 17).

Hypothesis writes short programs — joint moves to random targets (some exactly at a
limit), Cartesian moves by small offsets (some out of reach), goals that run away at
1 m/s or circle, halts, emergency stops, preemption, resets — and injects driver faults
(a ``write`` that raises, a NaN or 1 rad jump in a reading, a servo that stops
following, a driver call that hangs). Whatever happens, every logged command of every arm
is checked:

* finite, inside the position limits, ``|q̇| ≤ v``, ``|q̈| ≤ a``;
* each cycle's step one the limits allow: ``|Δq| ≤ v·dt``, ``|Δq̇| ≤ a·dt``,
  ``|Δq̈| ≤ j·dt``;
* the arm at rest when the program is done; a healthy ``movej`` at its goal exactly;
* a fault surfaces as its own error from ``wait()``, latches until ``reset()`` (after which
  motions work again) and leaves the other arms moving;
* a stop takes the arm's full limits: its time to rest is the time-optimal one (Ruckig
  at the full limits, independently), does not grow when the motion was slower, and a
  joint move brakes on its own joint-space line.

Tolerances are the rounding of float64 profiles: relative ``1e-9`` on values and ``1e-6``
on one-cycle differences of nearly equal numbers (as the safety gate's), absolute floors
far below one cycle's change at the limits. A real miss is of the motion's size.
"""

from __future__ import annotations

import functools
import itertools
import math
import warnings
from dataclasses import dataclass

import numpy as np
import pytest
import ruckig
from hypothesis import HealthCheck, Phase, event, example, given, settings
from hypothesis import strategies as st

import armature as am
from armature.control import (
    ArmState,
    ControlError,
    ControlTimeoutError,
    DriverError,
    EStopError,
    Position,
    Transform,
)
from armature.spatial import transl
from tests._shared import ROBOTS
from tests.control._faulty import FaultPlan, FaultyDriver, stalled_stream

RATE = 500.0
DT = 1.0 / RATE
RESPONSE = 5.0
REL = 1e-9  # a value against its limit
STEP_REL = 1e-6  # a one-cycle difference against limit x dt
FOLLOW = 0.05  # [rad] following-error bound of the rig's arms (a healthy sim has none)
SET = functools.partial(
    settings,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


# ---------------------------------------------------------------------------- robots
def _iiwa() -> am.Robot:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", am.URDFWarning)  # zero efforts, inertias
        return am.Robot.from_urdf(ROBOTS / "kuka_lbr_iiwa_14_r820.urdf", tip="tool0")


@dataclass(frozen=True)
class Spec:
    name: str
    make: object
    home: tuple[float, ...]  # a pose with room to move
    edge: tuple[float, ...]  # a pose close to some limits
    tool: tuple[float, float, float]
    inline: bool  # False: the driver runs in its worker thread


SPECS = (
    Spec(
        "ur5",
        am.models.ur5,
        (0.0, -1.57, 1.57, -1.57, -1.57, 0.0),
        (0.0, -1.57, 2.75, -1.57, -1.57, 0.0),  # elbow 0.39 from its limit
        (0.0, 0.0, 0.1),
        True,
    ),
    Spec(
        "panda",
        am.models.panda,
        (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
        (0.0, -0.785, 0.0, -0.45, 0.0, 1.571, 0.785),  # joint 4 0.38 below its limit
        (0.0, 0.0, 0.1),
        True,
    ),
    Spec(
        "iiwa",
        _iiwa,
        (0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0),
        (0.0, 0.5, 0.0, -1.75, 0.0, 1.7, 0.0),  # joint 4 0.34 from its limit
        (0.0, 0.0, 0.05),
        False,
    ),
)


@dataclass
class Rigged:
    spec: Spec
    arm: am.control.Manipulator
    plan: FaultPlan
    lo: np.ndarray
    hi: np.ndarray


class Rig:
    """One controller with the three arms, reused by every example (a start costs ~1 s)."""

    def __init__(self, tmp) -> None:
        self.ctl = am.Controller(rate=RATE, clock="sim", response_timeout=RESPONSE)
        self.ctl.start()
        self.arms: list[Rigged] = []
        for s in SPECS:
            robot = s.make()
            plan = FaultPlan(tmp / f"{s.name}.plan", robot.dof)
            arm = self.ctl.attach(
                robot,
                name=s.name,
                driver=FaultyDriver(plan.path, inline=s.inline),
                q0=s.home,
                tool=transl(*s.tool),
                following_error=FOLLOW,
                log_seconds=30.0,  # an example is a few seconds; a log() sends all of it
            )
            lim = arm.limits
            self.arms.append(Rigged(s, arm, plan, np.asarray(lim.lower), np.asarray(lim.upper)))

    def restore(self) -> None:
        """Every arm healthy, idle and at rest (after an example that failed half-way)."""
        for r in self.arms:
            r.plan.recover()
            for call in (r.arm.halt, r.arm.wait, r.arm.reset):
                try:
                    call()
                except ControlError:
                    pass
        if any(r.plan.mode for r in self.arms):
            self.ctl.sleep(0.6)  # a lagging servo catches up
        self.ctl.speed = 1.0
        for r in self.arms:
            r.arm.speed_override = 1.0
            r.arm.reset()
            assert r.arm.state == ArmState.IDLE, r.spec.name


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    r = Rig(tmp_path_factory.mktemp("plans"))
    yield r
    r.ctl.close()


# ---------------------------------------------------------------------------- checks
def check_commands(q, qd, qdd, lim, lo, hi, what: str) -> None:
    """The whole stream of commands: finite, within the limits, steps the limits allow."""
    assert np.isfinite(q).all() and np.isfinite(qd).all() and np.isfinite(qdd).all(), what
    v, a, j = (np.asarray(x, np.float64) for x in (lim.velocity, lim.acceleration, lim.jerk))
    span = 1.0 + np.abs(q)
    _assert_le(lo - REL * span, q, f"{what}: below the lower position limit")
    _assert_le(q, hi + REL * span, f"{what}: above the upper position limit")
    _assert_le(np.abs(qd), v * (1 + REL) + 1e-12, f"{what}: velocity")
    _assert_le(np.abs(qdd), a * (1 + REL) + 1e-12, f"{what}: acceleration")
    if len(q) > 1:
        _assert_le(
            np.abs(np.diff(q, axis=0)), v * DT * (1 + STEP_REL) + 1e-12 * span[1:], f"{what}: Δq"
        )
        _assert_le(np.abs(np.diff(qd, axis=0)), a * DT * (1 + STEP_REL) + 1e-9, f"{what}: Δq̇")
        _assert_le(np.abs(np.diff(qdd, axis=0)), j * DT * (1 + STEP_REL) + 1e-6, f"{what}: Δq̈")


def _assert_le(x, bound, what: str) -> None:
    bad = x > bound
    if bad.any():
        row, col = np.argwhere(bad)[0] if np.ndim(bad) == 2 else (int(np.argmax(bad)), 0)
        xb = np.broadcast_to(x, bad.shape)[row, col] if np.ndim(bad) == 2 else x
        bb = np.broadcast_to(bound, bad.shape)[row, col] if np.ndim(bad) == 2 else bound
        raise AssertionError(f"{what}: sample {row}, joint {col}: {xb!r} > {bb!r}")


def check_log(r: Rigged, t_from: float) -> am.control.Log:
    """Check every row of the arm's log from controller time ``t_from`` on (one row before)."""
    log = r.arm.log()
    i = max(int(np.searchsorted(log.t, t_from)) - 1, 0)
    t = log.t[i:]
    assert np.allclose(np.diff(t), DT, rtol=0, atol=1e-9), "the log has a gap"
    check_commands(
        log.q[i:], log.qd[i:], log.qdd[i:], r.arm.limits, r.lo, r.hi, f"{r.spec.name} log"
    )
    assert set(np.unique(log.state[i:])) <= {int(s) for s in ArmState}
    return log


def at_rest(r: Rigged) -> None:
    log = r.arm.log()
    assert np.all(log.qd[-1] == 0.0) and np.all(log.qdd[-1] == 0.0), f"{r.spec.name} moving"


def still(qd, qdd, lim, rel: float = 1e-12) -> bool:
    """At rest: zero velocity and acceleration, to the rounding of a profile's last sample."""
    v, a = np.asarray(lim.velocity), np.asarray(lim.acceleration)
    return bool(np.all(np.abs(qd) <= rel * v) and np.all(np.abs(qdd) <= rel * a))


def reached(r: Rigged, target: np.ndarray) -> None:
    """A healthy movej ends exactly at its goal (rounding of the last sample only)."""
    q = r.arm.q_commanded
    np.testing.assert_allclose(q, target, rtol=0, atol=1e-12 * (1 + np.abs(target)).max())
    assert still(r.arm.qd, 0.0, r.arm.limits)


def clip_target(r: Rigged, q: np.ndarray) -> np.ndarray:
    """``q`` clipped into the limits: a target past one lands exactly on it."""
    return np.clip(q, r.lo, r.hi)


def fault_target(r: Rigged, q: np.ndarray, d: float = 0.3) -> np.ndarray:
    """A target every joint moves ``d`` toward, inside the limits."""
    up = q + d <= r.hi
    return np.where(up, q + d, q - d)


# ---------------------------------------------------------------------------- programs
delta = st.lists(st.floats(-0.5, 0.5), min_size=7, max_size=7).map(np.array)
speed = st.floats(0.2, 1.0)
offset = st.one_of(
    st.lists(st.floats(-0.08, 0.08), min_size=3, max_size=3),
    st.just([2.0, 0.0, 0.0]),  # far out of reach
)
STEPS = st.one_of(
    st.tuples(st.just("movej"), delta, speed),
    st.tuples(st.just("cart"), offset, speed, st.sampled_from(["cartesian", "joint"])),
    st.tuples(st.just("runaway"), st.integers(0, 5), st.sampled_from(["cartesian", "joint"])),
    st.tuples(st.just("circle"), st.floats(0.005, 0.03), st.sampled_from(["cartesian", "joint"])),
    st.tuples(st.sampled_from(["halt", "estop", "replace"]), delta, speed, st.floats(0.0, 0.4)),
    # issue 21: blended transitions, a servo stream that stalls, jogs, the speed slider,
    # a trajectory played back (from wherever the arm is)
    st.tuples(st.just("blend"), delta, delta, st.floats(0.0, 0.3), speed),
    st.tuples(st.just("servo"), delta, st.integers(2, 40), st.sampled_from([1, 2, 5, 20])),
    st.tuples(
        st.just("jog"), delta, st.floats(0.0, 1.5), st.sampled_from(["halt", "zero", "next"])
    ),
    st.tuples(st.just("speed"), delta, st.floats(0.1, 1.0), st.floats(0.0, 0.5), speed),
    # played at speed s, the slider moved to f `after` seconds in (the time scale follows)
    st.tuples(st.just("play"), delta, delta, speed, st.floats(0.1, 1.0), st.floats(0.0, 0.5)),
)
FAULT_KINDS = ["raise", "nan", "jump", "lag"]
FAULT = st.one_of(
    st.tuples(
        st.just("fault"), st.sampled_from(FAULT_KINDS), st.integers(1, 40), st.floats(0.5, 1.0)
    ),
    # the fault while the arm streams: a servo stream or a jog
    st.tuples(
        st.just("fault"),
        st.sampled_from(FAULT_KINDS),
        st.integers(1, 40),
        st.floats(0.5, 1.0),
        st.sampled_from(["servo", "jog"]),
    ),
)
AXES = [np.array(v, float) for v in itertools.product((1, -1), (0,), (0,))]
AXES += [np.array(v, float) for v in ((0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))]


def expect(call, *errors):
    """Run ``call``; return the error among ``errors`` it raised, or None."""
    try:
        call()
    except errors as exc:
        return exc
    return None


def run_step(rig: Rig, r: Rigged, other: Rigged, step) -> None:
    ctl, arm = rig.ctl, r.arm
    kind = step[0]
    event(f"step {kind} on {r.spec.name}")
    q = arm.q_commanded
    if kind == "movej":
        target = clip_target(r, q + step[1][: len(q)])
        arm.movej(target, speed=step[2])
        arm.wait()
        reached(r, target)
    elif kind == "cart":
        goal = transl(*step[1]) @ arm.pose
        pos = Position("offset", lhs=[arm.T6], rhs=[Transform.const("goal", goal)])
        arm.move(pos, mode=step[3], speed=step[2])
        err = expect(arm.wait, am.UnreachableError, am.LimitError)
        event(f"cart {step[3]}: {type(err).__name__}")
        if err is None:
            np.testing.assert_allclose(arm.pose, goal, atol=1e-6)
    elif kind in ("runaway", "circle"):
        t0 = ctl.time
        g0 = arm.pose
        if kind == "runaway":  # the runaway: the goal leaves at 1 m/s
            ax = AXES[step[1]]

            def f(t, ax=ax, g0=g0, t0=t0):
                return transl(*(ax * (t - t0))) @ g0
        else:
            rad = step[1]

            def f(t, rad=rad, g0=g0, t0=t0):
                w = 2.0 * (t - t0)
                return transl(rad * (math.cos(w) - 1), rad * math.sin(w), 0.0) @ g0

        pos = Position(kind, lhs=[arm.T6], rhs=[Transform.func(kind, f)])
        arm.move(pos, mode=step[2])
        err = expect(
            lambda: arm.wait(timeout=1.0),
            am.UnreachableError,
            am.LimitError,
            ControlTimeoutError,
        )
        ctl.sleep(0.05)  # riding the goal, or braking
        arm.halt()
        # a segment's fault is reported once its brake is at rest: maybe only now
        late = expect(arm.wait, am.UnreachableError, am.LimitError)
        event(f"{kind} {step[2]}: {type(err).__name__}, then {type(late).__name__}")
    elif kind in ("halt", "estop", "replace"):
        _, d, s, after = step
        target = clip_target(r, q + d[: len(q)])
        arm.movej(target, speed=s)
        ctl.sleep(after)
        if kind == "halt":
            arm.halt()
            arm.wait()
            assert arm.state == ArmState.IDLE
        elif kind == "estop":
            arm.estop()
            assert arm.state == ArmState.ESTOPPED
            assert isinstance(expect(arm.wait, EStopError), EStopError)
            with pytest.raises(EStopError):
                arm.movej(target)
            assert arm.state == ArmState.ESTOPPED
            arm.reset()
            assert arm.state == ArmState.IDLE
        else:
            back = clip_target(r, q - 0.5 * d[: len(q)])
            arm.movej(back, speed=s, replace=True)
            arm.wait()
            reached(r, back)
    elif kind == "blend":
        _, d1, d2, b, s = step
        via = clip_target(r, q + d1[: len(q)])
        goal = clip_target(r, q + d2[: len(q)])
        t0 = ctl.time
        arm.movej(via, speed=s, blend=b)
        arm.movej(goal, speed=s)
        arm.wait()
        reached(r, goal)
        log = arm.log()
        i = max(int(np.searchsorted(log.t, t0)) - 1, 0)
        # it passed within the blend zone of the via target (or stopped there)
        assert np.abs(log.q[i:] - via).max(axis=1).min() <= b + 1e-12
    elif kind == "servo":
        _, d, n, every = step
        goal = clip_target(r, q + d[: len(q)])
        stalled_stream(ctl, arm, q, goal, n, every * DT)
        assert arm.state == ArmState.IDLE  # the deadman stopped it, under control
        assert still(arm.qd, 0.0, arm.limits)
    elif kind == "jog":
        _, d, hold, end = step
        v = np.asarray(arm.limits.velocity)
        arm.jog(qd=np.clip(d[: len(q)], -1, 1) * v)  # up to the limits: it may hit one
        ctl.sleep(hold)
        if end == "halt":
            arm.halt()
        elif end == "zero":
            arm.jog()
        else:  # a queued motion takes over from the moving state
            back = clip_target(r, q - 0.3 * d[: len(q)])
            arm.movej(back)
            arm.wait()
            reached(r, back)
        arm.wait()
        assert arm.state == ArmState.IDLE
    elif kind == "speed":
        _, d, f, after, s = step
        target = clip_target(r, q + d[: len(q)])
        arm.movej(target, speed=s)
        ctl.sleep(after)
        arm.speed_override = f
        back = clip_target(r, q - 0.5 * d[: len(q)])
        arm.movej(back, speed=s)  # queued: planned at the slider's speed
        ctl.sleep(after)
        arm.speed_override = 1.0
        arm.wait()
        reached(r, back)
    elif kind == "play":
        _, d1, d2, s, f, after = step
        a = clip_target(r, q + 0.5 * d1[: len(q)])
        b = clip_target(r, a + d2[: len(q)])
        lim = arm.limits  # a model without acceleration limits: the arm's
        try:  # a goal on a hard limit may be outside the planner's soft limits
            traj = am.plan_joint(arm.robot, a, b, profile="jerk", v_max=lim.velocity,
                                 a_max=lim.acceleration, j_max=lim.jerk)  # fmt: skip
        except am.LimitError:
            event("play: not planned")
            return
        arm.play(traj, speed=s)  # an approach to a first, then the trajectory
        ctl.sleep(after)
        arm.speed_override = f  # while it plays (or after): on its path, within the limits
        err = expect(arm.wait, am.LimitError)
        arm.speed_override = 1.0
        event(f"play: {type(err).__name__}")
        if err is None:
            reached(r, traj.position(traj.duration))
    elif kind == "fault":
        _, fk, after, s, *how = step
        target = fault_target(r, q)
        wq = other.arm.q_commanded
        witness = fault_target(other, wq, 0.2)
        r.plan.arm(fk, after)
        other.arm.movej(witness)
        if how == ["servo"]:
            # the stream goes on until the latched fault refuses it
            expect(lambda: stalled_stream(ctl, arm, q, target, 60, 5 * DT, wait=False), DriverError)
        elif how == ["jog"]:
            # a jog that moves (a zero velocity is "stop jogging": nothing to fault)
            way = np.where(target != q, np.sign(target - q), 1.0)
            arm.jog(qd=0.5 * s * way * np.asarray(arm.limits.velocity))
        else:
            arm.movej(target, speed=s)
        err = expect(arm.wait, DriverError)
        assert err is not None, f"{fk} fault not reported"
        event(f"fault {fk}")
        assert r.plan.fired >= 1
        message = {
            "raise": "write() raised RuntimeError",
            "nan": "as q = nan",
            "jump": "jumping",
            "lag": "following error",
        }[fk]
        assert message in str(err)
        if fk == "raise":
            assert isinstance(err.__cause__, RuntimeError)
        # latched: FAULTED, motions refused, wait() says why again
        assert arm.state == ArmState.FAULTED
        with pytest.raises(DriverError):
            arm.movej(q)
        with pytest.raises(DriverError):
            arm.wait()
        # the other arm went on, to its goal
        other.arm.wait()
        reached(other, witness)
        r.plan.recover()
        if fk == "lag":
            ctl.sleep(0.6)  # the servo catches up at half speed
            assert r.plan.mode == 0, "the lagging servo did not catch up"
        arm.reset()
        assert arm.state == ArmState.IDLE
        # motions work again
        back = clip_target(r, arm.q_commanded - 0.1)
        arm.movej(back)
        arm.wait()
        reached(r, back)
    else:  # pragma: no cover
        raise AssertionError(kind)


def _d(*x):
    return np.array(x + (0.0,) * (7 - len(x)))


@SET(max_examples=30)
# one of each fault on each robot, in a program that also preempts, halts and estops
@example(
    0,
    True,
    [("movej", _d(0.5, -0.3, 0.4), 1.0), ("estop", _d(0.4, 0.4), 0.7, 0.1)],
    ("fault", "raise", 30, 1.0),
    1,
)
@example(
    1,
    True,
    [("halt", _d(0.3, -0.3, 0.2, 0.5), 1.0, 0.1), ("movej", _d(-0.2), 0.5)],
    ("fault", "nan", 12, 0.7),
    0,
)
@example(
    2,
    False,
    [("replace", _d(0.5, 0.5, -0.5, 0.5), 0.9, 0.15), ("runaway", 2, "cartesian")],
    ("fault", "jump", 25, 1.0),
    1,
)
@example(
    0,
    False,
    [("cart", [0.05, -0.03, 0.02], 1.0, "cartesian"), ("circle", 0.02, "joint")],
    ("fault", "lag", 5, 0.8),
    2,
)
# a servo stream onto a position limit (iiwa joint 6): it stops before it, no fault
@example(2, True, [("movej", _d(), 1.0), ("servo", _d(0, 0, 0, 0, 0, 0.25), 26, 5)], None, 0)
@example(1, False, [("runaway", 0, "joint"), ("cart", [2.0, 0.0, 0.0], 0.5, "joint")],
         ("fault", "lag", 20, 1.0), 0)  # fmt: skip
@given(
    st.integers(0, len(SPECS) - 1),
    st.booleans(),
    st.lists(STEPS, min_size=1, max_size=4),
    st.one_of(st.none(), FAULT),
    st.integers(0, 4),
)
def test_programs_with_faults_never_leave_the_limits(rig, which, edge, steps, fault, at):
    if fault is not None:
        steps = [*steps[:at], fault, *steps[at:]]
    rig.restore()
    r = rig.arms[which]
    other = rig.arms[(which + 1) % len(rig.arms)]
    t0 = rig.ctl.time
    start = np.array(r.spec.edge if edge else r.spec.home)
    r.arm.movej(start)
    r.arm.wait()
    reached(r, start)
    try:
        for step in steps:
            run_step(rig, r, other, step)
        r.arm.halt()
        r.arm.wait()
        assert r.arm.state == ArmState.IDLE
    finally:
        for x in (r, other):  # whatever failed, the logs are checked
            check_log(x, t0)
    for x in (r, other):
        at_rest(x)


# ---------------------------------------------------------------------------- stops
def ruckig_stop_time(qd, qdd, lim) -> float:
    """The time-optimal stop from (q̇, q̈) at the full limits, by Ruckig (no synchronisation)."""
    n = len(qd)
    inp = ruckig.InputParameter(n)
    inp.control_interface = ruckig.ControlInterface.Velocity
    inp.synchronization = ruckig.Synchronization.No
    inp.current_position = [0.0] * n
    inp.current_velocity = list(qd)
    inp.current_acceleration = list(qdd)
    inp.target_velocity = [0.0] * n
    inp.target_acceleration = [0.0] * n
    inp.max_velocity = list(lim.velocity)
    inp.max_acceleration = list(lim.acceleration)
    inp.max_jerk = list(lim.jerk)
    traj = ruckig.Trajectory(n)
    res = ruckig.Ruckig(n).calculate(inp, traj)
    assert res in (ruckig.Result.Working, ruckig.Result.Finished)
    return float(traj.duration)


def movej_duration(q0, q1, lim, s) -> float:
    """The duration of a jerk-limited joint move from rest at ``speed=s`` (Ruckig)."""
    n = len(q0)
    inp = ruckig.InputParameter(n)
    inp.current_position, inp.target_position = list(q0), list(q1)
    inp.max_velocity = list(np.asarray(lim.velocity) * s)
    inp.max_acceleration = list(np.asarray(lim.acceleration) * s**2)
    inp.max_jerk = list(np.asarray(lim.jerk) * s**3)
    traj = ruckig.Trajectory(n)
    ruckig.Ruckig(n).calculate(inp, traj)
    return float(traj.duration)


def braked(r: Rigged, rig: Rig, start, target, s, frac, how):
    """Move toward ``target`` at ``speed=s``, stop at ``frac`` of its duration; the rows."""
    arm = r.arm
    arm.movej(start)
    arm.wait()
    t0 = rig.ctl.time
    arm.movej(target, speed=s)
    rig.ctl.sleep(frac * movej_duration(start, target, arm.limits, s))
    getattr(arm, how)()
    expect(arm.wait, EStopError)
    if how == "estop":
        arm.reset()
    log = check_log(r, t0)
    i = int(np.searchsorted(log.t, t0))
    q, qd, qdd, state = log.q[i:], log.qd[i:], log.qdd[i:], log.state[i:]
    stopping = np.isin(state, (ArmState.STOPPING, ArmState.ESTOPPED))
    assert stopping.any(), "no stop in the log"
    h = int(np.argmax(stopping))  # the first braking row
    still = np.flatnonzero((np.abs(qd[h:]).max(1) == 0) & (np.abs(qdd[h:]).max(1) == 0))
    assert still.size, "the brake never reached rest"
    rest = h + int(still[0])
    return q[: rest + 1], h, qd[h - 1], qdd[h - 1], (rest - h + 1) * DT


def line_offset(q, start, target):
    """Each row's distance [rad] from the joint-space line through ``start`` and ``target``."""
    u = (target - start) / np.linalg.norm(target - start)
    e = q - start
    return np.abs(e - np.outer(e @ u, u)).max(axis=1)


LINE_TOL = 1e-9  # [rad]: rounding of a profile scaled along the line


@SET(max_examples=8)
@given(
    st.integers(0, len(SPECS) - 1),
    st.lists(st.floats(0.15, 0.5), min_size=7, max_size=7),
    st.lists(st.booleans(), min_size=7, max_size=7),
    st.floats(0.1, 0.8),
    st.floats(0.1, 0.5),
    st.sampled_from(["halt", "estop"]),
)
def test_a_stop_takes_the_full_limits_and_keeps_the_path(rig, which, mag, sign, slow, frac, how):
    rig.restore()
    r = rig.arms[which]
    start = np.array(r.spec.home)
    d = np.where(sign, 1.0, -1.0)[: len(start)] * np.array(mag)[: len(start)]
    target = clip_target(r, start + d)
    lim = r.arm.limits
    times = {}
    for s in (1.0, slow):
        q, h, qd_h, qdd_h, t_stop = braked(r, rig, start, target, s, frac, how)
        # time-optimal at the full limits: no longer than Ruckig's stop from the same state
        # (plus the cycle that saw the command)
        assert t_stop <= ruckig_stop_time(qd_h, qdd_h, lim) + 2 * DT, (s, t_stop)
        # a brake from a state on the move's joint line stays on it (the path is kept)
        off = line_offset(q, start, target)
        if off[:h].max() <= LINE_TOL * (1 + np.abs(q).max()):
            assert off[h:].max() <= LINE_TOL * (1 + np.abs(q).max()), "the brake left the line"
        times[s] = t_stop
    # the same point of the same path, slower: it stops no later (2 cycles: the sampling)
    assert times[slow] <= times[1.0] + 2 * DT, times


# the case hypothesis found: the Panda from its home, every joint -0.5 but joint 2 -0.375
PANDA_OFF_LINE = (1, [0.5, 0.375, 0.5, 0.5, 0.5, 0.5, 0.5], [False] * 7, 1.0)


@SET(max_examples=6, phases=[Phase.explicit, Phase.generate])
@example(*PANDA_OFF_LINE)
@given(
    st.integers(0, len(SPECS) - 1),
    st.lists(st.floats(0.15, 0.5), min_size=7, max_size=7),
    st.lists(st.booleans(), min_size=7, max_size=7),
    st.floats(0.2, 1.0),
)
def test_a_movej_keeps_its_joint_line(rig, which, mag, sign, s):
    rig.restore()
    r = rig.arms[which]
    start = np.array(r.spec.home)
    d = np.where(sign, 1.0, -1.0)[: len(start)] * np.array(mag)[: len(start)]
    target = clip_target(r, start + d)
    r.arm.movej(start)
    r.arm.wait()
    t0 = rig.ctl.time
    r.arm.movej(target, speed=s)
    r.arm.wait()
    log = check_log(r, t0)
    q = log.q[int(np.searchsorted(log.t, t0)) :]
    assert line_offset(q, start, target).max() <= LINE_TOL * (1 + np.abs(q).max())


# ---------------------------------------------------------------------------- hangs
def test_a_hung_driver_faults_its_arm_alone(tmp_path):
    """A driver call that does not return: that arm brakes and faults, the others move on."""
    s_hung, s_other = SPECS[0], SPECS[2]
    plan = FaultPlan(tmp_path / "hang.plan", 6)
    with am.Controller(rate=RATE, clock="sim", response_timeout=RESPONSE) as ctl:
        hung = ctl.attach(
            s_hung.make(),
            name="hung",
            driver=FaultyDriver(plan.path, inline=False, watchdog_timeout=0.1),
            q0=s_hung.home,
        )
        other = ctl.attach(s_other.make(), name="other", q0=s_other.home)
        plan.arm("hang", 60, hang=0.4)  # mid-acceleration
        q = hung.q_commanded
        hung.movej(q + 0.4)
        goal = np.array(s_other.home) + 0.3
        other.movej(goal)
        with pytest.raises(DriverError, match="did not return within its watchdog_timeout"):
            hung.wait()
        assert plan.fired == 1
        other.wait()  # it kept its motion, to the goal
        np.testing.assert_allclose(other.q_commanded, goal, rtol=0, atol=1e-12)
        assert hung.state == ArmState.FAULTED
        with pytest.raises(DriverError, match="cannot be reset"):
            hung.reset()
        with pytest.raises(DriverError):
            hung.movej(q)
        for arm in (hung, other):
            lim, lg = arm.limits, arm.log()
            check_commands(lg.q, lg.qd, lg.qdd, lim, lim.lower, lim.upper, arm.name)
            assert still(lg.qd[-1], lg.qdd[-1], lim), arm.name
        # it braked from where it was moving, not at once
        lg = hung.log()
        assert np.abs(lg.qd).max() > 0.1
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", am.ArmatureWarning)  # "its driver hung; not closed"
            ctl.close()


# ---------------------------------------------------------------------------- exits
class Died(Exception):
    pass


@SET(max_examples=3)
@given(
    st.lists(st.floats(0.15, 0.5), min_size=7, max_size=7),
    st.floats(0.3, 1.0),
    st.floats(0.02, 0.3),
    st.sampled_from(["exception", "no wait"]),
)
def test_leaving_the_block_brakes_every_arm_within_the_limits(tmp_path_factory, mag, s, after, how):
    """The user's program dies (or forgets ``wait()``) mid-motion: what the drivers got."""
    tmp = tmp_path_factory.mktemp("exit")
    arms = []
    try:
        with am.Controller(rate=RATE, clock="sim", response_timeout=RESPONSE) as ctl:
            for spec in SPECS:
                robot = spec.make()
                plan = FaultPlan(tmp / f"{spec.name}.plan", robot.dof)
                arm = ctl.attach(
                    robot, name=spec.name, driver=FaultyDriver(plan.path, inline=spec.inline),
                    q0=spec.home,
                )  # fmt: skip
                arms.append((arm.limits, plan, np.array(spec.home)))
                arm.movej(np.array(spec.home) + np.array(mag)[: robot.dof] * 0.5, speed=s)
            ctl.sleep(after)
            if how == "exception":
                raise Died
    except Died:
        pass
    for lim, plan, home in arms:
        q, qd, qdd = plan.commands()
        assert len(q) > 0
        # what reached the driver: the limits, the steps, and rest at the end
        check_commands(q, qd, qdd, lim, lim.lower, lim.upper, "sent")
        assert np.all(qd[-1] == 0.0) and np.all(qdd[-1] == 0.0), "left moving"
        assert np.abs(q[-1] - home).max() > 0.0  # it had moved
        assert plan.holds >= 1 and plan.closes == 1
