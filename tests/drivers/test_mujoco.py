"""The MuJoCo driver: model compilation, joint mapping, servo physics, watchdog, errors."""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import armature as am  # noqa: E402
from armature._errors import ConfigError, InputError, URDFWarning  # noqa: E402
from armature.drivers._mujoco import MujocoDriver  # noqa: E402
from armature.drivers._mujoco_model import _reach, compile_model  # noqa: E402
from tests._shared import ROBOTS  # noqa: E402

PERIOD = 0.002  # 500 Hz
READY = {
    "panda_urdf": [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
    "panda": [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
}
BUNDLED = ["panda_urdf", "ur5_urdf", "puma560_urdf", "iiwa14_urdf", "kuka_kr6", "abb_irb2400"]
DH = ["puma560", "ur5", "panda"]


# every joint type armature has, split into MuJoCo hinges and slides (floating: 6, planar: 3)
MIXED_URDF = """<robot name="mixed">
 <link name="base"/><link name="cart"/><link name="a"/><link name="b"/><link name="c"/>
 <joint name="fly" type="floating"><parent link="base"/><child link="cart"/>
  <origin xyz="0.1 0 0.2" rpy="0.1 0.2 0.3"/></joint>
 <joint name="flat" type="planar"><parent link="cart"/><child link="a"/>
  <origin xyz="0 0.1 0"/><axis xyz="0 1 1"/></joint>
 <joint name="r" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0.3 0 0"/>
  <axis xyz="1 1 0"/><limit lower="-1" upper="1" effort="5" velocity="1"/></joint>
 <joint name="p" type="prismatic"><parent link="b"/><child link="c"/><origin xyz="0 0 0.2"/>
  <axis xyz="0 0 1"/><limit lower="0" upper="0.5" effort="5" velocity="1"/></joint>
</robot>"""


def _robot(name):
    if name == "mixed":
        return am.Robot.from_urdf_string(MIXED_URDF, tip="c")
    if name == "pr2":  # a tree with mimic joints and inertias MuJoCo must balance
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", URDFWarning)
            return am.Robot.from_urdf(ROBOTS / "pr2.urdf")
    return am.models.get(name)


def _open(robot, q0=None, **kw):
    drv = MujocoDriver(**kw)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)  # the bundled URDFs' meshes are absent
        drv.open(robot, np.zeros(robot.dof) if q0 is None else np.asarray(q0, float), PERIOD)
    return drv


def _pose(xpos, xmat):
    T = np.eye(4)
    T[:3, :3] = np.asarray(xmat).reshape(3, 3)
    T[:3, 3] = xpos
    return T


# ---------------------------------------------------------------------- the model
@pytest.mark.parametrize("name", [*BUNDLED, *DH, "mixed", "pr2"])
def test_model_bodies_match_fk_all_at_random_q(name):
    """Joint mapping by name: every link body and the tool site are where armature puts them."""
    robot = _robot(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        mm = compile_model(robot, kp=np.ones(robot.dof), kv=np.ones(robot.dof), timestep=PERIOD)
    m = mm.model
    d = mujoco.MjData(m)
    # pure kinematics: products of ~20 rotations of unit-norm factors, rounding ~1e-15 each,
    # scaled by the arm's size
    tol = 1e-9 * _reach(robot)
    for q in robot.random_q(5, seed=7):
        d.qpos[mm.qpos_adr] = q
        d.qpos[mm.mimic_qpos_adr] = mm.mimic_offset + mm.mimic_mult * q[mm.mimic_source]
        mujoco.mj_kinematics(m, d)
        F = robot.fk_all(q)
        for link, b in mm.link_bodies.items():
            np.testing.assert_allclose(
                _pose(d.xpos[b], d.xmat[b]), F[link], atol=tol, err_msg=f"{name}: {link}"
            )
        if robot.tip_link is not None:
            T_tool = _pose(d.site_xpos[mm.tool_site], d.site_xmat[mm.tool_site])
            np.testing.assert_allclose(T_tool, robot.fk(q), atol=tol)
    # the q order is the robot's, whatever order MuJoCo stores the joints in
    for i, jn in enumerate(robot.joint_names):
        assert m.jnt_qposadr[m.joint(jn).id] == mm.qpos_adr[i]
        assert m.actuator(jn).trnid[0] == m.joint(jn).id
    assert m.nu == 2 * robot.dof  # a servo and a feed-forward motor per active joint
    assert m.opt.timestep == PERIOD and np.allclose(m.opt.gravity, [0, 0, -9.81])


def test_effort_limits_clip_the_joint_torque():
    robot = _robot("panda_urdf")
    drv = _open(robot, READY["panda_urdf"])
    m = drv.model
    for i, jn in enumerate(robot.joint_names):
        j = m.joint(jn).id
        assert m.jnt_actfrclimited[j]
        np.testing.assert_array_equal(
            m.jnt_actfrcrange[j], np.array([-1, 1]) * robot.effort_limits[i]
        )
    # a command far away saturates the servos; the measured torque stays inside the limits
    q = drv.read().q + 1.0
    for _ in range(20):
        drv.write(q, np.zeros(7), np.zeros(7))
        drv.advance(PERIOD)
    tau = drv.read().tau
    assert np.all(np.abs(tau) <= robot.effort_limits * (1 + 1e-12))
    assert np.any(np.isclose(np.abs(tau), robot.effort_limits, rtol=1e-9))


def test_dh_robot_gets_derived_inertias():
    """A DH table has no inertials: every moving body gets mass from capsules along it."""
    robot = _robot("puma560")
    mm = compile_model(robot, kp=np.ones(6), kv=np.ones(6), timestep=PERIOD)
    m = mm.model
    moving = [b for b in range(1, m.nbody) if m.body_dofnum[b] > 0]
    assert len(moving) == 6
    assert all(m.body_mass[b] > 0.1 for b in moving)
    # the inertia is a solid's: triangle inequality on the principal moments
    for b in moving:
        i1, i2, i3 = sorted(m.body_inertia[b])
        assert i1 + i2 >= i3 * (1 - 1e-9)


def test_mimic_joint_follows_its_source_in_physics():
    """The Panda as a tree (both fingers): finger 2 mimics finger 1 by an equality constraint."""
    robot = am.Robot.from_urdf(ROBOTS / "franka_panda.urdf")
    assert robot.tip_link is None and len(robot.mimic_joints) == 1
    q0 = np.array([*READY["panda_urdf"], 0.01])
    drv = _open(robot, q0)
    mm = drv.mapping
    assert mm.mimic_qpos_adr.size == 1 and drv.read().wrench is None  # no tip, no tool sensor
    q1 = q0.copy()
    q1[-1] = 0.03
    for _ in range(500):
        drv.write(q1, np.zeros(8), np.zeros(8))
        drv.advance(PERIOD)
    d = drv.data
    src = d.qpos[mm.qpos_adr[-1]]
    mim = d.qpos[mm.mimic_qpos_adr[0]]
    assert abs(src - 0.03) < 1e-3
    # the equality is a soft constraint (MuJoCo's default solref/solimp): at rest it holds
    # to a small fraction of the 30 mm stroke (0.1 mm bound)
    assert abs(mim - (mm.mimic_offset[0] + mm.mimic_mult[0] * src)) < 1e-4


def test_feedforward_is_inverse_dynamics_with_mimic_loads_on_their_source():
    """ff = M qdd + bias at the active dofs, each mimic's share added to its source (× mult)."""
    robot = am.Robot.from_urdf(ROBOTS / "franka_panda.urdf")  # finger 2 mimics finger 1
    q0 = np.array([*READY["panda_urdf"], 0.02])
    drv = _open(robot, q0)
    m, d, mm = drv.model, drv.data, drv.mapping
    rng = np.random.default_rng(3)
    qd, qdd = rng.normal(size=8), rng.normal(size=8)
    d.qvel[mm.dof_adr] = qd
    d.qvel[mm.mimic_dof_adr] = mm.mimic_mult * qd[mm.mimic_source]
    drv.write(q0, qd, qdd)
    mujoco.mj_forward(m, d)
    ff = drv._feedforward().copy()
    # independent: recursive Newton-Euler with the coupled accelerations
    d.qacc[:] = 0.0
    d.qacc[mm.dof_adr] = qdd
    d.qacc[mm.mimic_dof_adr] = mm.mimic_mult * qdd[mm.mimic_source]
    tau = np.zeros(m.nv)
    mujoco.mj_rne(m, d, 1, tau)
    expected = tau[mm.dof_adr]
    expected[mm.mimic_source] += mm.mimic_mult * tau[mm.mimic_dof_adr]
    scale = np.abs(tau).max()
    np.testing.assert_allclose(ff, expected, atol=1e-12 * scale)


# ---------------------------------------------------------------------- meshes
def test_missing_meshes_fall_back_to_capsules_with_a_warning():
    robot = _robot("ur5_urdf")
    with pytest.warns(URDFWarning, match="meshes replaced by capsules") as rec:
        mm = compile_model(robot, kp=np.ones(6), kv=np.ones(6), timestep=PERIOD)
    assert len(rec) == 1  # one warning listing them, not one per mesh
    m = mm.model
    assert m.nmesh == 0
    assert "shoulder_link" in mm.fallback_links
    capsules = m.geom_type == mujoco.mjtGeom.mjGEOM_CAPSULE
    body = m.body("shoulder_link").id
    assert np.any(capsules & (m.geom_bodyid == body))


def test_meshes_on_disk_are_used():
    """r2d2 (a tree) ships STL meshes next to its URDF: MuJoCo loads them, no warning."""
    robot = am.Robot.from_urdf(ROBOTS / "r2d2_pybullet" / "r2d2.urdf")
    with warnings.catch_warnings():
        warnings.simplefilter("error", URDFWarning)
        mm = compile_model(robot, kp=np.ones(robot.dof), kv=np.ones(robot.dof), timestep=PERIOD)
    m = mm.model
    assert m.nmesh == 2 and np.sum(m.geom_type == mujoco.mjtGeom.mjGEOM_MESH) >= 2
    assert mm.fallback_links == ()


# ---------------------------------------------------------------------- physics
def _track(drv, Q, V, A):
    """Feed samples through write/advance; the largest error after each advance."""
    err = 0.0
    for k in range(len(Q)):
        drv.write(Q[k], V[k], A[k])
        drv.advance(PERIOD)
        err = max(err, float(np.abs(drv.read().q - Q[k]).max()))
    return err


def _settle(drv, q, timeout):
    """Hold q until the error is under the settle tolerance; the time it took, or None."""
    zero = np.zeros_like(q)
    t0 = drv.read().time
    while np.abs(drv.read().q - q).max() >= drv.settle_tolerance:
        if drv.read().time - t0 > timeout:
            return None
        drv.write(q, zero, zero)
        drv.advance(PERIOD)
    return drv.read().time - t0


ARMS = ["panda_urdf", "ur5_urdf", "puma560_urdf"]


@pytest.mark.parametrize("name", ARMS)
def test_step_response_settles_with_gravity(name):
    robot = _robot(name)
    q0 = np.array(READY.get(name, np.zeros(robot.dof)))
    drv = _open(robot, q0)
    target = q0 + 0.1
    t = _settle(drv, target, drv.settle_timeout)
    assert t is not None and t > 0.01  # a servo of finite bandwidth needs time
    # and it stays there
    for _ in range(100):
        drv.write(target, np.zeros(robot.dof), np.zeros(robot.dof))
        drv.advance(PERIOD)
    assert np.abs(drv.read().q - target).max() < drv.settle_tolerance
    assert np.abs(drv.read().qd).max() < 1e-2


@pytest.mark.parametrize(
    ("name", "timestep"),
    [*((n, PERIOD) for n in ARMS), ("puma560", PERIOD), ("panda_urdf", PERIOD / 4)],
)
def test_jerk_limited_trajectory_tracks_and_settles(name, timestep):
    robot = _robot(name)
    q0 = np.array(READY.get(name, np.zeros(robot.dof)))
    q1 = q0 + np.linspace(0.5, -0.3, robot.dof)
    n = robot.dof
    traj = am.plan_joint(
        robot, q0, q1, profile="jerk", v_max=np.full(n, 1.0), a_max=np.full(n, 4.0),
        j_max=np.full(n, 40.0),
    )  # fmt: skip
    drv = _open(robot, q0, timestep=timestep)
    t = np.arange(1, int(np.ceil(traj.duration / PERIOD)) + 1) * PERIOD
    Q, V, A = traj.sample(np.minimum(t, traj.duration))
    err = _track(drv, Q, V, A)
    # real physics: a discrete-time servo never tracks a moving setpoint exactly
    assert err > 1e-7
    assert drv.tracking_error > 0
    assert _settle(drv, q1, drv.settle_timeout) is not None


def test_gravity_is_real_without_compensation():
    """Without the feed-forward, a servo sags by gravity torque / kp (static equilibrium)."""
    robot = _robot("ur5_urdf")
    q = np.array([0.0, -1.0, 1.0, 0.0, 0.5, 0.0])
    drv = _open(robot, q, kp=2000.0, kv=200.0, gravity_compensation=False)
    for _ in range(1500):
        drv.write(q, np.zeros(6), np.zeros(6))
        drv.advance(PERIOD)
    sag = q - drv.read().q
    assert np.abs(sag).max() > drv.settle_tolerance
    # kp·sag balances gravity at the sagged pose: compare with MuJoCo's bias force there
    d, mm = drv.data, drv.mapping
    mujoco.mj_forward(drv.model, d)
    g = d.qfrc_bias[mm.dof_adr]
    np.testing.assert_allclose(2000.0 * sag, g, atol=1e-3 * np.abs(g).max())


def test_read_maps_state_by_joint_name_and_reports_time():
    robot = _robot("ur5_urdf")
    q0 = np.array([0.1, -1.2, 1.1, -0.3, 0.4, 0.5])
    drv = _open(robot, q0)
    st = drv.read()
    np.testing.assert_array_equal(st.q, q0)
    assert st.time == 0.0 and drv.read() is st  # one object, refilled
    drv.write(q0, np.zeros(6), np.zeros(6))
    drv.advance(5 * PERIOD)
    assert drv.read().time == pytest.approx(5 * PERIOD, abs=1e-12)
    for i, jn in enumerate(robot.joint_names):
        assert st.q[i] == drv.data.qpos[drv.model.joint(jn).qposadr[0]]
        assert st.qd[i] == drv.data.qvel[drv.model.joint(jn).dofadr[0]]


def test_wrench_is_the_external_force_on_the_tool_in_base_axes():
    robot = _robot("panda_urdf").with_base(
        np.array([[0.0, -1, 0, 0.2], [1, 0, 0, 0], [0, 0, 1, 0.5], [0, 0, 0, 1]])
    )
    q0 = np.array(READY["panda_urdf"])
    drv = _open(robot, q0)
    for _ in range(10):
        drv.write(q0, np.zeros(7), np.zeros(7))
        drv.advance(PERIOD)
    np.testing.assert_allclose(drv.read().wrench, 0.0, atol=1e-9)  # no contact, no push
    raw0 = drv.sensor_wrench()
    d, mm = drv.data, drv.mapping
    f_world = np.array([3.0, -2.0, 5.0])
    tool = d.site_xpos[mm.tool_site].copy()
    body = mm.tool_bodies[0]
    # a pure force at the tool point: applied to the tip body about its COM, with the moment
    d.xfrc_applied[body, :3] = f_world
    d.xfrc_applied[body, 3:] = np.cross(tool - d.xipos[body], f_world)
    drv.write(q0, np.zeros(7), np.zeros(7))
    drv.advance(PERIOD)
    w = drv.read().wrench
    R_wb = robot.base[:3, :3]
    np.testing.assert_allclose(w[:3], R_wb.T @ f_world, atol=1e-9)
    np.testing.assert_allclose(w[3:], 0.0, atol=1e-9)  # about the tool point itself
    # the raw wrist sensor, once the servos hold against the push again, reads it too (as
    # the force the tool side exerts on the arm, in the sensor's axes) on top of the tool's
    # weight, which the stiff servos leave within a fraction of a degree of where it was
    for _ in range(500):
        drv.write(q0, np.zeros(7), np.zeros(7))
        drv.advance(PERIOD)
    R_ws = d.site_xmat[mm.tool_site].reshape(3, 3)
    np.testing.assert_allclose(
        drv.sensor_wrench()[:3] - raw0[:3], -(R_ws.T @ f_world), atol=0.02 * np.linalg.norm(f_world)
    )


def test_watchdog_holds_a_starved_driver():
    robot = _robot("ur5_urdf")
    q0 = np.zeros(6)
    drv = _open(robot, q0, watchdog_timeout=0.05)
    v = np.full(6, 0.5)
    q = q0.copy()
    for _ in range(100):  # moving at 0.5 rad/s
        q = q + v * PERIOD
        drv.write(q, v, np.zeros(6))
        drv.advance(PERIOD)
    assert not drv.held
    q_starved = drv.read().q.copy()
    for _ in range(24):  # 48 ms without a write: not yet
        drv.advance(PERIOD)
    assert not drv.held and drv.watchdog_trips == 0
    for _ in range(300):
        drv.advance(PERIOD)
    assert drv.held and drv.watchdog_trips == 1
    st = drv.read()
    assert np.abs(st.qd).max() < 1e-3  # stopped...
    # ...near where it was when the watchdog fired (0.5 rad/s for ~50 ms, then braking)
    assert np.abs(st.q - q_starved).max() < 0.5 * 0.05 * 2 + drv.settle_tolerance
    drv.write(q, np.zeros(6), np.zeros(6))  # a write resumes control
    assert not drv.held


def test_hold_servos_to_the_measured_position():
    robot = _robot("puma560_urdf")
    drv = _open(robot)
    drv.write(np.full(6, 0.3), np.zeros(6), np.zeros(6))
    drv.advance(20 * PERIOD)
    drv.hold()
    np.testing.assert_array_equal(drv.command, drv.read().q)
    for _ in range(500):
        drv.advance(PERIOD)
    assert np.abs(drv.read().qd).max() < 1e-3


# ---------------------------------------------------------------------- settings and errors
@pytest.mark.parametrize(
    ("kw", "argument"),
    [
        ({"kp": -1.0}, "kp"),
        ({"kp": [100.0] * 5}, "kp"),
        ({"kp": {"shoulder_pan_joint": 10.0}}, "kp"),
        ({"kp": {"nope": 1.0, "*": 2.0}}, "kp"),
        ({"kv": float("nan")}, "kv"),
        ({"kp": "stiff"}, "kp"),
        ({"kv": [1.0, 2.0, -3.0, 1.0, 1.0, 1.0]}, "kv[2]"),
        ({"kp": {"*": 0.0}}, "kp"),
    ],
)
def test_bad_gains_raise_input_error(kw, argument):
    # values at construction, the per-joint shape and names at open (they need the robot)
    with pytest.raises(InputError) as exc:
        MujocoDriver(**kw).open(_robot("ur5_urdf"), np.zeros(6), PERIOD)
    assert exc.value.argument.startswith(argument)


@pytest.mark.parametrize(
    "kw",
    [{"timestep": 0.0}, {"timestep": -0.001}, {"settle_tolerance": 0.0}, {"watchdog_timeout": -1},
     {"gravity_compensation": "yes"}],
)  # fmt: skip
def test_bad_settings_raise_input_error(kw):
    with pytest.raises(InputError):
        MujocoDriver(**kw)


def test_bad_commands_raise_and_a_non_finite_one_holds():
    robot = _robot("ur5_urdf")
    q0 = np.array([0.1, -1.2, 1.1, -0.3, 0.4, 0.5])
    drv = _open(robot, q0)
    z = np.zeros(6)
    with pytest.raises(InputError, match="shape") as exc:
        drv.write(np.array([0.2]), z, z)  # would broadcast to every joint
    assert exc.value.argument == "q"
    with pytest.raises(InputError) as exc:
        drv.write(q0, z, np.zeros(7))
    assert exc.value.argument == "qdd"
    bad = q0.copy()
    bad[3] = np.nan
    with pytest.raises(InputError, match="NaN"):
        drv.write(bad, z, z)
    assert drv.held
    np.testing.assert_array_equal(drv.command, drv.read().q)
    drv.advance(PERIOD)
    assert np.all(np.isfinite(drv.read().q))


def test_missing_mujoco_package_is_named(monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "mujoco" else real(name, *a)
    )
    with pytest.raises(InputError, match=r"armature\[mujoco\]"):
        MujocoDriver()


def test_period_must_be_a_multiple_of_the_timestep():
    robot = _robot("ur5_urdf")
    with pytest.raises(InputError, match="whole multiple") as exc:
        MujocoDriver(timestep=0.002).open(robot, np.zeros(6), 0.003)
    assert exc.value.argument == "period"
    drv = _open(robot, timestep=0.001)  # 2 substeps a period
    drv.advance(PERIOD)
    assert drv.read().time == pytest.approx(PERIOD, abs=1e-12)
    with pytest.raises(InputError) as exc:
        drv.advance(0.0015)
    assert exc.value.argument == "dt"
    # without an explicit step, the default 2 ms gives way to one that divides the period
    for period, step in ((0.001, 0.001), (0.005, 0.005 / 3), (0.004, 0.002)):
        drv = MujocoDriver()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", URDFWarning)
            drv.open(robot, np.zeros(6), period)
        assert drv.timestep == pytest.approx(step, rel=1e-12)
        assert drv.model.opt.timestep == drv.timestep


def test_gains_by_joint_name_and_derived_defaults():
    robot = _robot("ur5_urdf")
    auto = _open(robot)  # kp = M_ii ω², kv = 2 M_ii ω
    M = np.zeros((auto.model.nv, auto.model.nv))
    mujoco.mj_fullM(auto.model, auto.data, M)
    Mii = np.diag(M)[auto.mapping.dof_adr]
    w = 2 * np.pi * auto.bandwidth
    np.testing.assert_allclose(auto.kp, Mii * w**2, rtol=1e-12)
    np.testing.assert_allclose(auto.kv, 2 * Mii * w, rtol=1e-12)
    # kp by name, kv derived from it: critical damping 2 sqrt(kp M_ii)
    drv = _open(robot, kp={"*": 300.0, "wrist_3_joint": 50.0})
    assert drv.kp[-1] == 50.0 and np.all(drv.kp[:-1] == 300.0)
    np.testing.assert_allclose(drv.kv, 2 * np.sqrt(drv.kp * Mii), rtol=1e-12)
    m, ids = drv.model, drv.mapping.servo_ids
    np.testing.assert_array_equal(m.actuator_gainprm[ids, 0], drv.kp)
    np.testing.assert_array_equal(m.actuator_biasprm[ids, 1], -drv.kp)
    np.testing.assert_array_equal(m.actuator_biasprm[ids, 2], -drv.kv)


def test_to_xml_is_the_model_in_use():
    drv = _open(_robot("ur5_urdf"), kp=800.0)
    m2 = mujoco.MjModel.from_xml_string(drv.to_xml())
    m = drv.model
    assert (m2.nbody, m2.njnt, m2.nu, m2.nsensor) == (m.nbody, m.njnt, m.nu, m.nsensor)
    # MuJoCo's XML writer keeps 6 significant digits
    np.testing.assert_allclose(m2.actuator_gainprm[:, 0], m.actuator_gainprm[:, 0], rtol=1e-5)
    np.testing.assert_allclose(m2.actuator_biasprm[:, :3], m.actuator_biasprm[:, :3], rtol=1e-5)
    np.testing.assert_allclose(m2.body_mass, m.body_mass, rtol=1e-5)


def test_selected_by_name_through_the_drivers_package():
    from armature.drivers import Driver, make_driver
    from armature.drivers import MujocoDriver as Lazy

    assert Lazy is MujocoDriver and issubclass(MujocoDriver, Driver)
    drv = make_driver("mujoco", kp=250.0, settle_tolerance=2e-3)
    assert isinstance(drv, MujocoDriver) and drv.name == "mujoco"
    assert drv.settle_tolerance == 2e-3 and drv.settle_timeout == 5.0
    assert drv.watchdog_timeout == 0.1 and drv.timestep == 0.002


def test_settings_from_a_config_file(tmp_path):
    cfg = tmp_path / "ur5.toml"
    urdf = am.models.bundled_path("ur5_urdf")
    cfg.write_text(
        f"[robot]\nurdf = '{urdf}'\ntip = 'tool0'\n\n[driver.mujoco]\nkp = 800.0\n"
        "kv = [40, 40, 40, 10, 10, 10]\ntimestep = 0.001\nsettle_tolerance = 2e-3\n"
    )
    drv = MujocoDriver.from_config(cfg, settle_timeout=3.0)
    assert drv.timestep == 0.001 and drv.settle_tolerance == 2e-3 and drv.settle_timeout == 3.0
    robot = am.Robot.from_config(cfg)  # the robot's loader leaves the driver table alone
    assert robot.joint_names == _robot("ur5_urdf").joint_names
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        drv.open(robot, np.zeros(6), PERIOD)
    np.testing.assert_array_equal(drv.kp, 800.0)
    np.testing.assert_array_equal(drv.kv, [40, 40, 40, 10, 10, 10])
    # explicit arguments win over the file
    assert MujocoDriver(config=cfg, timestep=0.002).timestep == 0.002

    bad = tmp_path / "bad.toml"
    bad.write_text("[driver.mujoco]\nkpp = 3\n")
    with pytest.raises(ConfigError, match="driver.mujoco.kpp"):
        MujocoDriver(config=bad)
    short = tmp_path / "short.toml"
    short.write_text("[driver.mujoco]\nkp = [1, 2]\n")
    with pytest.raises(ConfigError, match="driver.mujoco.kp"):
        MujocoDriver(config=short).open(robot, np.zeros(6), PERIOD)


def test_driver_pickles_before_and_after_open():
    """The loop's process gets the settings; no MuJoCo object travels."""
    drv = MujocoDriver(kp=500.0, scene=None)
    clone = pickle.loads(pickle.dumps(drv))
    assert clone.timestep == drv.timestep and clone._kp_arg == 500.0
    _ = _open(_robot("ur5_urdf"))
    opened = _open(_robot("ur5_urdf"), kp=500.0)
    again = pickle.loads(pickle.dumps(opened))
    with pytest.raises(InputError, match="not open"):
        again.read()


def test_scene_objects_collide_with_the_robot():
    """A scene adds a probe on the tool and a table under it: pressing gives an upward wrench."""
    robot = _robot("ur5_urdf")
    q = np.array([0.0, -1.2, 1.6, -1.97, -1.571, 0.0])
    T = robot.fk(q)
    assert T[2, 2] < -0.99  # the tool points down

    def scene(spec):
        # a probe 8 cm down the tool axis, a table 1 cm below it (clear of the wrist capsules)
        spec.body(robot.tip_link).add_geom(
            type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.02, 0, 0], pos=[0, 0, 0.08]
        )
        table = spec.worldbody.add_body(name="table", pos=[T[0, 3], T[1, 3], T[2, 3] - 0.12])
        table.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.1, 0.01])

    drv = _open(robot, q, scene=scene)
    drv.write(q, np.zeros(6), np.zeros(6))
    drv.advance(PERIOD)
    assert drv.data.ncon == 0 and np.all(drv.read().wrench == 0.0)
    # command the tool 4 cm down: the probe would sink 3 cm into the table
    dq = np.linalg.lstsq(robot.jacobian(q)[:3], np.array([0, 0, -0.04]), rcond=None)[0]
    for _ in range(500):
        drv.write(q + dq, np.zeros(6), np.zeros(6))
        drv.advance(PERIOD)
    w = drv.read().wrench
    assert w[2] > 1.0  # pushed up by the table
    assert abs(w[2]) > 10 * np.abs(w[:2]).max()  # a frictional contact straight down


def _arm_urdf(joint_extra: str = "", geometry: str = "", limit: str = 'lower="-1" upper="1"'):
    """One revolute joint carrying a 0.3 m, 1 kg link (its inertia about the joint ~0.09)."""
    return f"""<robot name="one">
 <link name="base"/>
 <link name="arm"><inertial><origin xyz="0.3 0 0"/><mass value="1"/>
  <inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>{geometry}</link>
 <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
  <limit {limit} effort="50" velocity="2"/>{joint_extra}</joint>
</robot>"""


def test_a_zero_width_urdf_range_compiles_unlimited():
    """A <limit> without bounds reads as [0, 0]: MuJoCo refuses that range, so none is set."""
    robot = am.Robot.from_urdf_string(_arm_urdf(limit=""), tip="arm")
    assert robot.lower[0] == robot.upper[0] == 0.0
    drv = _open(robot)
    j = drv.model.joint("j")
    assert not drv.model.jnt_limited[j.id]


def test_a_mesh_mujoco_refuses_falls_back_to_capsules(tmp_path):
    """An STL without faces: MuJoCo refuses it at compile; capsules replace it, with a warning."""
    (tmp_path / "empty.stl").write_bytes(b"\0" * 80 + (0).to_bytes(4, "little"))
    text = _arm_urdf(geometry='<visual><geometry><mesh filename="empty.stl"/></geometry></visual>')
    (tmp_path / "one.urdf").write_text(text)
    robot = am.Robot.from_urdf(tmp_path / "one.urdf", tip="arm")
    drv = MujocoDriver()
    with pytest.warns(URDFWarning, match="MuJoCo refused it"):
        drv.open(robot, [0.0], PERIOD)
    assert drv.mapping.fallback_links == ("arm",)


@pytest.mark.parametrize("compensate", [True, False])
def test_dry_friction_is_compensated(compensate):
    """URDF friction 2 N·m on a light joint: compensated, a step settles fast and holds."""
    robot = am.Robot.from_urdf_string(
        _arm_urdf(joint_extra='<dynamics damping="0.5" friction="2"/>'), tip="arm"
    )
    drv = _open(robot, [0.0], friction_compensation=compensate)
    assert drv.model.dof_frictionloss[0] == 2.0
    traj = am.plan_joint(robot, [0.0], [0.3], profile="jerk", v_max=[1.0], a_max=[4.0],
                         j_max=[40.0])  # fmt: skip
    t = np.arange(1, int(np.ceil(traj.duration / PERIOD)) + 51) * PERIOD  # then 0.1 s at rest
    Q, V, A = traj.sample(np.minimum(t, traj.duration))
    for k in range(len(t)):
        drv.write(Q[k], V[k], A[k])
        drv.advance(PERIOD)
    err = abs(float(drv.read().q[0]) - 0.3)
    if compensate:
        assert err <= drv.settle_tolerance
    else:  # the servo must build 2 N·m from position error alone: kp is ~400 N·m/rad
        assert err > drv.settle_tolerance
