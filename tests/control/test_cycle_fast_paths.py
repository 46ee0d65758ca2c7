"""The control cycle's compiled fast paths against the reference computations, bit for bit.

Each fast path of the cycle (``CartTracker._solve``'s kernels, the Jacobian into a buffer)
must give exactly the numbers of the code it replaced (``_scalar.exp_pose``,
``Arm.ik_list``, ``_tracking.joint_rates``): the commands, and so every log, stay the same.
The loop runs here in this process (no controller) so that the trackers can be checked
from inside, cycle by cycle.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armature as am
from armature import spatial
from armature.control import _commands as C
from armature.control import _shm as S
from armature.control import _tracking
from armature.control._limits import default_following_error, resolve_control_limits
from armature.control._loop import Loop
from armature.control._rates_kernel import pose_of, unwrap_shift
from armature.control._scalar import exp_pose, unwrap
from armature.control._segments import Segment
from armature.control._transform import Position, Transform, _t6
from armature.drivers import SimDriver
from armature.spatial import transl

PARK = np.array([0.0, -np.pi / 4, -np.pi / 4, 0.0, np.pi / 4, 0.0])


class _Replies:
    def __init__(self) -> None:
        self.sent: list[bytes] = []

    def send_bytes(self, b: bytes) -> None:
        self.sent.append(b)


def in_process_loop(robot: Any, q0: np.ndarray = PARK) -> Loop:
    """A sim-clock loop in this process with one arm attached (rid 0)."""
    state = np.zeros((1 + S.MAX_ARMS, S.ROW))
    vars_ = np.zeros((S.MAX_VARS, 17))
    loop = Loop(500.0, "sim", state, vars_, _Replies())
    lim = resolve_control_limits(robot)
    ferr = default_following_error(robot, lim, None)
    cmd = C.Attach(0, "p0", robot, SimDriver(), np.eye(4), np.eye(4), q0.copy(), lim, None,
                   10.0, ferr)  # fmt: skip
    loop._on_attach(0, cmd)
    return loop


def run_until_done(loop: Loop, limit: int = 20000) -> None:
    arm = loop.arms[0]
    for _ in range(limit):
        loop.run_cycle()
        if arm.done() and loop.cycle > 2:
            return
    raise AssertionError("the motion did not end")


# ----------------------------------------------------------------------------- kernels
_f = st.floats(-4.0, 4.0, allow_nan=False)
_tiny = st.floats(-1e-6, 1e-6, allow_nan=False)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.lists(_f, min_size=3, max_size=3), st.one_of(st.lists(_f, min_size=3, max_size=3),
       st.lists(_tiny, min_size=3, max_size=3)), st.integers(0, 2**31 - 1))  # fmt: skip
def test_pose_of_is_exp_pose_bit_for_bit(p, r, seed):
    R0 = np.ascontiguousarray(spatial.so3_exp(np.random.default_rng(seed).normal(size=3)))
    x = [*p, *r]
    ref = exp_pose(R0.tolist(), x, np.eye(4))
    s = np.array(x + [0.0] * 12)
    got = np.eye(4)
    pose_of(R0, s, got)
    np.testing.assert_array_equal(got, ref)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.integers(1, 8), st.integers(0, 2**31 - 1))
def test_unwrap_shift_is_unwrap_plus_delta_bit_for_bit(n, seed):
    rng = np.random.default_rng(seed)
    q0 = rng.uniform(-4.0, 4.0, n)
    q = q0 + rng.choice([0.0, 1.0, -1.0, 2 * np.pi, -2 * np.pi, 7.0], n) + rng.normal(0, 0.5, n)
    revolute = rng.random(n) < 0.7
    lower = rng.uniform(-7.0, 0.0, n)
    upper = rng.uniform(0.0, 7.0, n)
    delta = rng.normal(0, 1e-7, n)
    ref = unwrap(q.tolist(), q0.tolist(), revolute.tolist(), lower.tolist(), upper.tolist())
    ref = [a + b for a, b in zip(ref, delta.tolist(), strict=True)]
    buf = np.concatenate([q, rng.normal(size=3)])  # the IK buffer's extra outputs after q
    out = np.empty(n)
    unwrap_shift(buf, q0, revolute.astype(np.float64), lower, upper, delta, out)
    np.testing.assert_array_equal(out, np.array(ref))


@pytest.mark.parametrize("name", ["puma560", "panda"])
def test_jacobian_into_is_robot_jacobian_bit_for_bit(name):
    robot = am.models.get(name)
    rng = np.random.default_rng(3)
    J = np.empty((6, robot.dof))
    for _ in range(50):
        q = rng.uniform(-2.0, 2.0, robot.dof)
        np.testing.assert_array_equal(_tracking._jacobian_into(robot, q, J), robot.jacobian(q))
    with pytest.raises(am.InputError):
        _tracking._jacobian_into(robot, np.full(robot.dof, np.nan), J)


# ----------------------------------------------------------------------------- trackers
def _reference_solve(tr: Any, q: list[float], x: list[float], xd: list[float],
                     xdd: list[float]) -> tuple[list[float], list[float], list[float]]:  # fmt: skip
    """The Cartesian cycle as it was computed before the compiled path."""
    arm = tr.arm
    T = exp_pose(tr.R0_rows, x, np.eye(4))
    q_new = arm.ik_list(T, np.array(q), "the Cartesian path")
    q_new = [a + b for a, b in zip(q_new, tr.delta_l, strict=True)]
    qd, qdd = _tracking.joint_rates(arm.robot, np.array(q_new), tr.R0, x, xd, xdd)
    return q_new, qd, qdd


def _checked_solve(monkeypatch: Any) -> list[int]:
    calls = [0]
    fast = _tracking.CartTracker._solve

    def solve(self, q, x, xd, xdd, done, state=None):  # type: ignore[no-untyped-def]
        if state is not None:  # a moving goal's block: the same doubles as the lists
            assert state.tolist() == x + xd + xdd
        out = fast(self, q, x, xd, xdd, done, state)
        ref = _reference_solve(self, q, x, xd, xdd)
        assert out.q == ref[0] and out.qd == ref[1] and out.qdd == ref[2], calls[0]
        calls[0] += 1
        return out

    monkeypatch.setattr(_tracking.CartTracker, "_solve", solve)
    return calls


def test_cartesian_cycle_equals_the_reference_path(monkeypatch):
    calls = _checked_solve(monkeypatch)
    robot = am.models.puma560()
    loop = in_process_loop(robot)
    arm = loop.arms[0]
    T0 = arm.world_pose(arm.q)
    for k, d in enumerate((0.08, -0.08, 0.05)):
        G = Transform.const("G", transl(0.0, d, 0.02 * k) @ T0 @ spatial.trotx(0.3 * d))
        pos = Position("g", lhs=[_t6("p0.T6", 0)], rhs=[G])
        arm.push(Segment("move", mode="cartesian", position=pos, label=f"g{k}"), False)
    # a blend into the next Cartesian motion starts it moving
    G = Transform.const("G2", transl(0.05, 0.0, 0.0) @ T0)
    arm.push(Segment("move", mode="cartesian", position=Position(
        "g2", lhs=[_t6("p0.T6", 0)], rhs=[G]), blend=0.01), False)  # fmt: skip
    arm.push(Segment("move", mode="cartesian", position=Position(
        "g3", lhs=[_t6("p0.T6", 0)], rhs=[Transform.const("G3", T0)])), False)  # fmt: skip
    run_until_done(loop)
    assert arm.error is None
    assert calls[0] > 500


def test_moving_goal_cycle_equals_the_reference_path(monkeypatch):
    calls = _checked_solve(monkeypatch)
    robot = am.models.puma560()
    loop = in_process_loop(robot)
    arm = loop.arms[0]
    T0 = arm.world_pose(arm.q)

    def belt(t: float) -> np.ndarray:
        T = T0.copy()
        T[0, 3] -= 0.05 * t
        T[2, 3] -= 0.03
        return T

    pos = Position("grasp", lhs=[_t6("p0.T6", 0)], rhs=[Transform.func("part", belt)])
    arm.push(Segment("move", mode="cartesian", position=pos), False)
    arm.push(Segment("stop", duration=2.0), False)
    run_until_done(loop)
    assert arm.error is None
    assert calls[0] > 900


def test_cartesian_cycle_falls_back_to_ik_where_the_closed_form_does_not_answer(monkeypatch):
    # the closed form does not answer: the solution comes from robot.ik (ik_list), the
    # same as before
    import armature.control._arm as arm_module

    calls = _checked_solve(monkeypatch)
    monkeypatch.setattr(_tracking, "_nearest", lambda robot: None)
    monkeypatch.setattr(_tracking, "ik_into", lambda *a: False)
    monkeypatch.setattr(arm_module, "ik_into", lambda *a: False)
    robot = am.models.puma560()
    loop = in_process_loop(robot)
    arm = loop.arms[0]
    T0 = arm.world_pose(arm.q)
    G = Transform.const("G", transl(0.0, 0.05, 0.0) @ T0)
    arm.push(Segment("move", mode="cartesian",
                     position=Position("g", lhs=[_t6("p0.T6", 0)], rhs=[G])), False)  # fmt: skip
    run_until_done(loop)
    assert arm.error is None
    assert calls[0] > 50
    assert math.isfinite(arm.q.sum())


def test_joint_line_cycle_equals_the_reference_lists(monkeypatch):
    # the joint line's command (line_point into a block) against the lists it replaced
    fast = _tracking.JointTracker.step
    calls = [0]

    def step(self, t, x, xd, xdd):  # type: ignore[no-untyped-def]
        out = fast(self, t, x, xd, xdd)
        if self.line is not None and not out.finished:
            _, _, o, q0, d, _ = self.line
            sp, sv, sa = o.new_position[0], o.new_velocity[0], o.new_acceleration[0]
            assert out.q == [a + b * sp for a, b in zip(q0, d, strict=True)]
            assert out.qd == [b * sv for b in d]
            assert out.qdd == [b * sa for b in d]
            np.testing.assert_array_equal(out.block, np.array(out.q + out.qd + out.qdd))
            calls[0] += 1
        return out

    monkeypatch.setattr(_tracking.JointTracker, "step", step)
    loop = in_process_loop(am.models.puma560())
    arm = loop.arms[0]
    for k in range(4):
        arm.push(Segment("movej", q=PARK + (0.3 if k % 2 == 0 else -0.2), speed=0.7), False)
    run_until_done(loop)
    assert arm.error is None
    assert calls[0] > 500


def test_cartesian_block_is_its_lists(monkeypatch):
    fast = _tracking.CartTracker._solve
    calls = [0]

    def solve(self, q, x, xd, xdd, done):  # type: ignore[no-untyped-def]
        out = fast(self, q, x, xd, xdd, done)
        np.testing.assert_array_equal(out.block, np.array(out.q + out.qd + out.qdd))
        calls[0] += 1
        return out

    monkeypatch.setattr(_tracking.CartTracker, "_solve", solve)
    loop = in_process_loop(am.models.puma560())
    arm = loop.arms[0]
    G = Transform.const("G", transl(0.0, 0.05, 0.0) @ arm.world_pose(arm.q))
    arm.push(Segment("move", mode="cartesian",
                     position=Position("g", lhs=[_t6("p0.T6", 0)], rhs=[G])), False)  # fmt: skip
    run_until_done(loop)
    assert calls[0] > 50


def test_the_commands_lists_are_its_arrays_every_cycle(monkeypatch):
    """The arm keeps a tracker's lists as the command's: always the arrays' doubles."""
    from armature.control._arm import Arm

    command = Arm.command
    calls = [0]

    def checked(self, t):  # type: ignore[no-untyped-def]
        command(self, t)
        assert self._cur == self._lists()
        assert all(type(x) is float for lst in self._cur for x in lst)
        calls[0] += 1

    monkeypatch.setattr(Arm, "command", checked)
    loop = in_process_loop(am.models.puma560())
    arm = loop.arms[0]
    T0 = arm.world_pose(arm.q)
    t6 = _t6("p0.T6", 0)
    arm.push(Segment("movej", q=PARK + 0.2), False)  # a joint line
    G = Transform.const("G", transl(0.0, 0.04, 0.0) @ T0)
    arm.push(Segment("move", mode="cartesian", position=Position("g", lhs=[t6], rhs=[G])), False)

    def belt(t: float) -> np.ndarray:
        T = T0.copy()
        T[0, 3] -= 0.05 * t
        return T

    part = Transform.func("part", belt)  # a moving goal, Cartesian then joint
    arm.push(Segment("move", mode="cartesian", position=Position("p", lhs=[t6], rhs=[part])),
             False)  # fmt: skip
    arm.push(Segment("stop", duration=0.3), False)
    arm.push(Segment("move", mode="joint", position=Position("j", lhs=[t6], rhs=[part])), False)
    arm.push(Segment("stop", duration=0.3), False)
    arm.push(Segment("movej", q=PARK), False)
    run_until_done(loop)
    assert arm.error is None and calls[0] > 500


def _follow_reference(g1, prev, vlim, vmax, x, xd, dt):  # type: ignore[no-untyped-def]
    """``_Follower.follow``'s inputs as the list code computed them."""
    vg1 = [min(max((g - p) / dt, -lim), lim) for g, p, lim in zip(g1, prev, vlim, strict=True)]
    pos = [a - p for a, p in zip(x, prev, strict=True)]
    vel = [a - v for a, v in zip(xd, vg1, strict=True)]
    vm = [max(m - abs(v), 0.05 * m) for m, v in zip(vmax, vg1, strict=True)]
    return vg1 + pos + vel + vm


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.integers(1, 7), st.integers(0, 2**31 - 1), st.booleans())
def test_follow_pre_is_the_list_code_bit_for_bit(n, seed, nan):
    rng = np.random.default_rng(seed)
    g1, prev, x, xd = (rng.normal(0, 1, n).tolist() for _ in range(4))
    prev = [p + d for p, d in zip(prev, rng.choice([0.0, 1e-4, 1.0], n), strict=True)]
    vlim = rng.uniform(0.01, 2.0, n).tolist()
    vmax = [v / 0.9 for v in vlim]
    if nan:
        g1[int(rng.integers(n))] = math.nan
    from armature.control._rates_kernel import follow_pre

    out = np.empty(4 * n)
    follow_pre(np.array(g1 + prev + vlim + vmax + x + xd), 0.002, out)
    ref = np.array(_follow_reference(g1, prev, vlim, vmax, x, xd, 0.002))
    np.testing.assert_array_equal(out, ref)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.integers(1, 7), st.integers(0, 2**31 - 1), st.sampled_from([None, 0, 1, 2]),
       st.sampled_from([1.0, 1e-7, 1e-5]))  # fmt: skip
def test_follow_post_is_the_list_code_bit_for_bit(n, seed, nan, scale):
    """The state after Ruckig's step and the reach test, as the list code had them."""
    from armature.control._rates_kernel import follow_post

    rng = np.random.default_rng(seed)
    g1, vg1 = rng.normal(0, 1, n).tolist(), rng.normal(0, 1, n).tolist()
    e, ed, ea = (rng.normal(0, scale, n).tolist() for _ in range(3))
    if nan is not None:  # a NaN first, or later in the list: Python's max keeps its order
        (e if nan < 2 else ed)[0 if nan == 0 else n - 1] = math.nan
    x1 = [a + b for a, b in zip(g1, e, strict=True)]
    xd1 = [a + b for a, b in zip(vg1, ed, strict=True)]
    near = max(map(abs, e)) < 1e-6 and max(map(abs, ed)) < 1e-4
    v = np.array(g1 + [0.0] * 5 * n)
    pre = np.array(vg1 + [0.0] * 3 * n)
    blk = np.empty(3 * n)
    got = follow_post(v, pre, np.array(e + ed + ea), 1e-6, 1e-4, blk)
    np.testing.assert_array_equal(blk, np.array(x1 + xd1 + ea))
    assert got == int(near)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.integers(0, 2**31 - 1), st.sampled_from([1e-12, 1e-9, 1e-4, 0.5, 2.0, 3.0, 3.1]))
def test_goal_coords_is_log_rel_bit_for_bit(seed, angle):
    from armature.control._rates_kernel import goal_coords
    from armature.control._scalar import log_rel

    rng = np.random.default_rng(seed)
    R0 = np.ascontiguousarray(spatial.so3_exp(rng.normal(size=3)))
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    G = np.eye(4)
    G[:3, :3] = R0 @ spatial.so3_exp(angle * axis)
    G[:3, 3] = rng.normal(size=3)
    g = np.empty(6)
    ok = goal_coords(R0, G, g)
    ref = log_rel(R0.tolist(), G)
    if ok:
        assert g.tolist() == ref
    else:  # near π: the caller takes log_rel
        assert angle > 3.0
    assert ok or angle >= 3.0


# ----------------------------------------------------------------------------- segment starts
def _program(loop: Loop, unreachable: bool) -> None:
    arm = loop.arms[0]
    T0 = arm.world_pose(arm.q)
    t6 = _t6("p0.T6", 0)
    for k in range(3):
        arm.push(Segment("movej", q=PARK + (0.2 if k % 2 == 0 else -0.1)), False)
        G = Transform.const(f"G{k}", transl(0.0, 0.04 * (k - 1), 0.0) @ T0)
        arm.push(Segment("move", mode="cartesian", position=Position(f"g{k}", lhs=[t6], rhs=[G])),
                 False)  # fmt: skip
        J = Transform.const(f"J{k}", transl(0.0, 0.0, 0.03) @ G._T)
        arm.push(Segment("move", mode="joint", position=Position(f"j{k}", lhs=[t6], rhs=[J])),
                 False)  # fmt: skip
    if unreachable:
        far = Transform.const("far", transl(5.0, 0.0, 0.0) @ T0)
        arm.push(Segment("move", mode="cartesian", position=Position("far", lhs=[t6], rhs=[far])),
                 False)  # fmt: skip
        arm.push(Segment("movej", q=PARK), False)


def _run(prepare: bool, unreachable: bool) -> tuple[np.ndarray, str, int]:
    loop = in_process_loop(am.models.puma560())
    arm = loop.arms[0]
    _program(loop, unreachable)
    prepared = 0
    for _ in range(20000):
        if prepare:
            prepared += loop.prepare_starts()
        loop.run_cycle()
        if arm.done() and loop.cycle > 2:
            break
    err = "" if arm.error is None else f"{type(arm.error).__name__}: {arm.error}"
    return arm.log_rows(), err, prepared


@pytest.mark.parametrize("unreachable", [False, True])
def test_segment_starts_prepared_between_cycles_change_nothing(unreachable):
    # the simulated loop builds a segment's tracker before the cycle that begins it: the
    # log, and an error raised in the cycle where the segment would have begun, the same
    ref, ref_err, _ = _run(False, unreachable)
    got, err, prepared = _run(True, unreachable)
    np.testing.assert_array_equal(got, ref)
    assert err == ref_err
    assert prepared >= 9
    assert ("UnreachableError" in err) == unreachable


def test_a_prepared_start_is_dropped_when_what_it_was_built_from_changed():
    loop = in_process_loop(am.models.puma560())
    arm = loop.arms[0]
    arm.push(Segment("movej", q=PARK + 0.2), False)
    assert loop.prepare_starts()
    arm.set_override(0.5)  # between the preparation and the cycle
    loop.run_cycle()
    ref_loop = in_process_loop(am.models.puma560())
    ref_arm = ref_loop.arms[0]
    ref_arm.push(Segment("movej", q=PARK + 0.2), False)
    ref_arm.set_override(0.5)
    ref_loop.run_cycle()
    assert arm.tracker is not None and arm.tracker.vmax == ref_arm.tracker.vmax
    np.testing.assert_array_equal(arm.log_rows(), ref_arm.log_rows())


def test_packer_writes_the_doubles_numpy_assignment_writes():
    vals = [0.1, -0.0, 0.0, math.inf, -math.inf, 1e-310, 3, 2**60 + 1, np.float64(1 / 3),
            np.float32(0.1), True, 5e300]  # fmt: skip
    ref = np.empty(len(vals))
    ref[:] = vals
    got = np.empty(len(vals))
    _tracking._packer(len(vals))(got, 0, *vals)
    assert got.tobytes() == ref.tobytes()
    nan = np.empty(1)
    _tracking._packer(1)(nan, 0, math.nan)
    assert math.isnan(nan[0])


@settings(max_examples=400, deadline=None, derandomize=True)
@given(st.integers(0, 2**31 - 1), st.sampled_from([0.0, 1e-9, 5e-7, 1e-6, 2e-6, 1e-3]),
       st.sampled_from(["none", "nan", "inf", "row", "flip", "huge"]))  # fmt: skip
def test_is_pose_gives_the_pose_rules_verdict(seed, noise, bad):
    from armature._checks import _is_pose
    from armature.control._gate_kernel import is_pose

    rng = np.random.default_rng(seed)
    A = np.eye(4)
    A[:3, :3] = spatial.so3_exp(rng.normal(size=3))
    A[:3, 3] = rng.normal(size=3)
    A += noise * rng.normal(size=(4, 4))
    i, j = int(rng.integers(4)), int(rng.integers(4))
    if bad == "nan":
        A[i, j] = math.nan
    elif bad == "inf":
        A[i, j] = math.inf * rng.choice([-1.0, 1.0])
    elif bad == "row":
        A[3, j] += 1e-6 * rng.choice([0.5, 1.0, 2.0])
    elif bad == "flip":
        A[:3, 0] *= -1.0
    elif bad == "huge":
        A[i, j] = 1e200 * rng.choice([-1.0, 1.0])
    assert bool(is_pose(np.ascontiguousarray(A))) == _is_pose(A)


def test_the_bound_nearest_call_answers_as_ik_into():
    from armature.ik._into import _EPS, _TOL, ik_buffer, ik_into

    robot = am.models.puma560()
    f, blob = _tracking._nearest(robot)
    rng = np.random.default_rng(5)
    b1, b2 = ik_buffer(robot), ik_buffer(robot)
    for _ in range(200):
        q = rng.uniform(-2.5, 2.5, 6)
        T = robot.fk(q)
        if rng.random() < 0.3:
            T[:3, 3] *= rng.choice([1.0 + 1e-7, 3.0])
        q0 = q + rng.normal(0, 0.2, 6)
        want = ik_into(robot, T, q0, b1)
        res = f(blob, T, q0, _EPS, b2)
        got = res[3] > 0 and res[0] <= _TOL and res[1] <= _TOL
        assert got == want
        if want:
            np.testing.assert_array_equal(b2[:6], b1[:6])
    assert _tracking._nearest(am.models.panda()) is None
