"""ruckig's boundary cases and the boundary-state check (issue 18).

ruckig 0.19.4 fails (``RuckigError: error in step 1``) on rest-to-rest moves that sit on a
boundary between its profile cases: a Cartesian move of 2 cm under the default 1 m/s² and
10 m/s³ is ``2·a³/j²``, and from a start that is not 0 the distance is that to the last bit,
which fails for most starts. Every ruckig call in the planners goes through
``_ruckig_safe.calculate_safe``, which moves the input off the boundary; these tests plan
the boundary distances of every default limit set, from many starts.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import ruckig

import armature as am
from armature.control._limits import _PRISMATIC, _REVOLUTE
from armature.control._limits import Limits as ControlLimits
from armature.trajectory import CartesianLimits, Trajectory, check_trajectory, plan_joint
from armature.trajectory._limits import resolve_limits
from armature.trajectory._ruckig_safe import NUDGES, PRECISION, calculate_safe, ruckig_error


def _default_sets() -> dict[str, tuple[float, float, float]]:
    c = CartesianLimits()
    lim = ControlLimits(velocity=np.ones(1), acceleration=np.ones(1), jerk=np.ones(1))
    return {"joint revolute": _REVOLUTE, "joint prismatic": _PRISMATIC,
            "control linear": tuple(lim.linear), "control angular": tuple(lim.angular),
            "cartesian": (c.v_max, c.a_max, c.j_max)}  # fmt: skip


def boundary_distances(v: float, a: float, j: float) -> list[float]:
    """Rest-to-rest distances where ruckig's seven-segment profile changes case."""
    d = [2 * a**3 / j**2]  # the acceleration limit just reached, no cruise
    if v >= a * a / j:  # the velocity limit reached after a full acceleration phase
        d.append(v * v / a + v * a / j)
    else:  # the velocity limit reached before the acceleration limit
        d.append(2 * v * math.sqrt(v / j))
    return d


SETS = _default_sets()
CASES = [(name, d) for name, lim in SETS.items() for d in boundary_distances(*lim)]


def _one_dof(x0: float, x1: float, v: float, a: float, j: float):
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.target_position = [x0], [x1]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    return inp


@pytest.mark.parametrize(("name", "D"), CASES, ids=[f"{n}-{d:.4g}" for n, d in CASES])
def test_calculate_safe_plans_every_boundary_distance(name, D):
    v, a, j = SETS[name]
    rng = np.random.default_rng(42)
    for x0 in [0.0, *rng.uniform(-1.0, 1.0, 300)]:
        x1 = x0 + D
        inp = _one_dof(x0, x1, v, a, j)
        traj = ruckig.Trajectory(1)
        calculate_safe(ruckig.Ruckig(1), inp, traj, names=("x",))
        # the input is left as given, and the result meets it within the given limits
        assert (inp.max_velocity, inp.max_acceleration, inp.max_jerk) == ([v], [a], [j])
        p, pv, pa = traj.at_time(traj.duration)
        assert abs(p[0] - x1) <= 1e-12 * (1 + abs(x1)) and abs(pv[0]) <= 1e-12 * v
        T_min = float(am.trajectory.min_time_jerk(D, v, a, j))
        # the nudge lowers limits by at most max(NUDGES): the duration grows by no more
        assert traj.duration == pytest.approx(T_min, rel=10 * max(NUDGES))


@pytest.mark.parametrize(("name", "D"), CASES, ids=[f"{n}-{d:.4g}" for n, d in CASES])
def test_plan_joint_at_boundary_distances(make_chain, name, D):
    v, a, j = SETS[name]
    r = make_chain(3)
    rng = np.random.default_rng(7)
    for _ in range(40):
        q0 = rng.uniform(-1.0, 1.0, 3)
        q1 = q0 + np.array([D, -D, 0.5 * D])
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            tr = plan_joint(r, q0, q1, "jerk", v_max=v, a_max=a, j_max=j)
        np.testing.assert_allclose(tr.position(tr.duration), q1, rtol=0, atol=1e-12)


def test_cartesian_move_of_exactly_2cm(make_chain):
    """The issue's move: 2 cm with the default 1 m/s², 10 m/s³, on the built-in PUMA."""
    robot = am.models.puma560()
    q0 = np.array([0.1, -0.6, 0.4, 0.2, 0.5, -0.1])
    T0 = robot.fk(q0)
    for step in ([0.02, 0, 0], [0, 0.02, 0], [0, 0, -0.02]):
        T1 = T0.copy()
        T1[:3, 3] += step
        c = CartesianLimits()
        tr = am.trajectory.plan_cartesian(robot, T0, T1, q0, v_max=c.v_max, a_max=c.a_max,
                                          j_max=c.j_max, profile="jerk")  # fmt: skip
        np.testing.assert_allclose(robot.fk(tr.position(tr.duration))[:3, 3], T1[:3, 3],
                                   atol=1e-6)  # fmt: skip


def test_a_ruckig_failure_is_a_limit_error_naming_the_joint():
    # a target velocity beyond its limit: ruckig refuses; never a raw RuckigError
    inp = ruckig.InputParameter(2)
    inp.current_position, inp.target_position, inp.target_velocity = [0, 0], [1, 1], [0, 5]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [1, 1], [1, 1], [10, 10]
    with pytest.raises(am.LimitError) as ei:
        calculate_safe(ruckig.Ruckig(2), inp, ruckig.Trajectory(2), names=("shoulder", "elbow"))
    assert ei.value.joint == "elbow" and ei.value.quantity == "velocity"
    assert "ruckig" in str(ei.value) and "\n" not in str(ei.value)
    assert inp.max_velocity == [1, 1]  # the nudged limits were put back


# -- check_trajectory: the boundary states -------------------------------------------------


def _traj(names, breaks, coefs) -> Trajectory:
    return Trajectory(np.asarray(breaks, float), np.asarray(coefs, float), names)


def test_check_refuses_a_motion_that_never_moves(make_chain):
    """The regression: a profile that stays at q0 respects every limit, and misses the goal."""
    r = make_chain(2)
    lim, mim = resolve_limits(r, a_max=2.0)
    q0, q1 = np.zeros(2), np.array([0.5, -0.3])
    hold = _traj(r.joint_names, [0.0, 0.2], q0[None, None, :])
    check_trajectory(hold, lim, mim)  # every limit is respected ...
    with pytest.raises(am.LimitError) as ei:  # ... but not the goal
        check_trajectory(hold, lim, mim, q_start=q0, q_goal=q1)
    assert ei.value.quantity == "goal position" and ei.value.joint == "j0"


def test_check_refuses_wrong_end_velocity_and_start(make_chain):
    r = make_chain(1)
    lim, mim = resolve_limits(r, a_max=10.0)
    # q(t) = 0.1 + 0.5 t over 1 s: ends at 0.6 with velocity 0.5
    line = _traj(r.joint_names, [0.0, 1.0], [[[0.1], [0.5]]])
    check_trajectory(line, lim, mim, q_start=[0.1], q_goal=[0.6], v_start=[0.5], v_goal=[0.5])
    with pytest.raises(am.LimitError) as ei:
        check_trajectory(line, lim, mim, q_start=[0.1], q_goal=[0.6], v_goal=[0.0])
    assert ei.value.quantity == "goal velocity"
    with pytest.raises(am.LimitError) as ei:
        check_trajectory(line, lim, mim, q_start=[0.0])
    assert ei.value.quantity == "start position"
    # the tolerance follows the motion's scale: an error far below it passes
    check_trajectory(line, lim, mim, q_goal=[0.6 * (1 + 1e-13)])


def test_check_refuses_a_missed_via_point(make_chain):
    r = make_chain(1)
    lim, mim = resolve_limits(r, a_max=10.0)
    line = _traj(r.joint_names, [0.0, 1.0], [[[0.0], [0.5]]])
    check_trajectory(line, lim, mim, via=[[0.25]])
    with pytest.raises(am.LimitError) as ei:
        check_trajectory(line, lim, mim, via=[[0.7]])
    assert ei.value.quantity == "via point 0"


CONTINUOUS = (
    '<robot name="c"><link name="a"/><link name="b"/><link name="c"/>'
    '<joint name="j1" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
    '<limit effort="1" velocity="2"/></joint>'
    '<joint name="j2" type="continuous"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/>'
    '<limit effort="1" velocity="2"/></joint></robot>'
)


@pytest.mark.parametrize("D", [1e-9, 1e-8, 1e-7, 3e-7, 1e-6])
def test_tiny_rest_to_rest_moves_end_exactly(D):
    """ruckig reaches a time-synchronised joint's target only to its ~1e-8 precision: from
    rest to rest the planner makes the end exact (to rounding), within every limit."""
    r = am.Robot.from_urdf_string(CONTINUOUS)
    q0 = np.full(2, 0.01)
    q1 = q0 + np.array([D, -D / 2])
    tr = plan_joint(r, q0, q1, "jerk", a_max=5.0, j_max=50.0)
    np.testing.assert_allclose(tr.position(tr.duration), q1, rtol=0, atol=4e-16 * np.abs(q1).max())
    np.testing.assert_allclose(tr.velocity(tr.duration), 0.0, atol=1e-15)
    t = np.linspace(0, tr.duration, 501)
    assert np.all(np.abs(tr.velocity(t)) <= 2.0) and np.all(np.abs(tr.acceleration(t)) <= 5.0)


@pytest.mark.parametrize("D", [1e-8, 1e-7, 1e-6])
def test_tiny_moves_with_boundary_velocities_are_planned(D):
    """Not refused by the boundary check: ruckig's own precision is allowed for "jerk"."""
    r = am.Robot.from_urdf_string(CONTINUOUS)
    q0 = np.full(2, 0.01)
    q1 = q0 + np.array([D, -D / 2])
    tr = plan_joint(r, q0, q1, "jerk", a_max=5.0, j_max=50.0, v_start=[1e-6, 0], v_goal=[0, 1e-6])
    assert np.abs(tr.position(tr.duration) - q1).max() <= PRECISION[0]


def test_via_chain_under_infinite_jerk_reaches_its_goal():
    """The issue's via case: chains under an infinite jerk limit ended 2.7 rad off."""
    r = am.models.get("ur5")
    Q = np.array([np.zeros(6), np.full(6, 0.8), np.full(6, -0.4), np.full(6, 1.2)])
    tr = plan_joint(r, Q, profile="jerk", a_max=10.0)
    np.testing.assert_allclose(tr.position(tr.duration), Q[-1], atol=1e-9)
    at_breaks = tr.position(tr.breaks)
    for p in Q[1:-1]:  # passed exactly, at a segment join
        assert np.min(np.max(np.abs(at_breaks - p), axis=1)) <= 1e-9


def test_calculate_safe_on_the_controllers_cartesian_input():
    """The control layer's Cartesian segment: 6 dof (xyz, rotation), phase-synchronised,
    its default linear and angular limits, a 2 cm step from poses that are not 0 (raw
    ruckig 0.19.4 fails about three in four of these)."""
    lim = ControlLimits(velocity=np.ones(1), acceleration=np.ones(1), jerk=np.ones(1))
    (lv, la, lj), (av, aa, aj) = lim.linear, lim.angular
    rng = np.random.default_rng(42)
    for _ in range(300):
        x0 = rng.uniform(-1, 1, 6)
        x1 = x0.copy()
        x1[rng.integers(0, 3)] += 0.02 * rng.choice([-1.0, 1.0])
        inp = ruckig.InputParameter(6)
        inp.current_position, inp.target_position = list(x0), list(x1)
        inp.max_velocity = [lv] * 3 + [av] * 3
        inp.max_acceleration = [la] * 3 + [aa] * 3
        inp.max_jerk = [lj] * 3 + [aj] * 3
        inp.synchronization = ruckig.Synchronization.Phase
        traj = ruckig.Trajectory(6)
        calculate_safe(ruckig.Ruckig(6), inp, traj, names=("x", "y", "z", "rx", "ry", "rz"))
        end = np.array(traj.at_time(traj.duration)[0])
        assert np.abs(end - x1).max() <= PRECISION[0]


def test_ruckig_error_message_is_one_line_naming_the_joint():
    text = "[ruckig] error in step 1, dof: 1 input: \ninp.current_position = [0, 1]\n"
    exc = ruckig_error(text, ("shoulder", "elbow"))
    assert exc.joint == "elbow"
    assert str(exc) == (
        "no jerk-limited trajectory within the limits for 'elbow'"
        " (ruckig: [ruckig] error in step 1, dof: 1)"
    )
