"""The MuJoCo driver: real rigid-body physics behind the driver interface.

The robot is compiled into a MuJoCo model (:mod:`armature.drivers._mujoco_model`); every
control period :meth:`MujocoDriver.advance` steps the physics ``period / timestep`` times.
Each joint is a position servo with velocity feed-forward plus a feed-forward torque from
MuJoCo's own dynamics (gravity, Coriolis and the commanded acceleration through the mass
matrix), as a real arm's joint controller does; the URDF effort limit clips the sum. The
measured state comes from the simulation, so tracking error is real.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import ConfigError, InputError
from armature.drivers._base import (
    Driver,
    DriverFault,
    DriverState,
    check_payload,
    take_command,
)
from armature.drivers._mujoco_config import (
    Gains,
    check_values,
    joint_values,
    positive,
    read_table,
)

if TYPE_CHECKING:
    from armature.drivers._mujoco_model import MujocoModel
    from armature.model import Robot

__all__ = ["MujocoDriver"]

FloatArray = NDArray[np.float64]
_RATIO_TOL = 1e-9  # relative slack when checking that a period is a multiple of the step


def _substeps(dt: float, timestep: float, argument: str) -> int:
    """``dt / timestep`` as an integer ≥ 1, or an InputError naming ``argument``."""
    ratio = float(dt) / timestep
    if not np.isfinite(ratio) or not _divides(float(dt), timestep):
        raise InputError(
            argument,
            f"{dt!r} s is not a whole multiple of the MuJoCo time step {timestep} s "
            f"(choose a rate whose period is k × {timestep} s, or another timestep)",
        )
    return round(ratio)


def _mj_servo_name(mm: MujocoModel, i: int) -> str:
    return str(mm.model.actuator(int(mm.servo_ids[i])).name)


def _divides(dt: float, timestep: float) -> bool:
    ratio = dt / timestep
    return round(ratio) >= 1 and abs(ratio - round(ratio)) <= _RATIO_TOL * max(ratio, 1.0)


class MujocoDriver(Driver):
    """A robot simulated by MuJoCo, driven by joint position servos.

    Per substep of length ``timestep``, joint i receives the torque::

        kp_i (q_ref - q) + kv_i (qd_ref - qd) + [qfrc_bias + M(q) qdd_ref]_i
            + b_i qd_ref_i + f_i clip((q_ref - q)_i / ε + qd_ref_i / (ε ω), -1, 1)

    clipped to the joint's URDF effort limit, where ``(q_ref, qd_ref, qdd_ref)`` is the
    written command extrapolated back to the substep's start (the command of
    :meth:`write` is the setpoint for the end of the next :meth:`advance`, as with the
    kinematic simulator), and the bracket is the feed-forward of MuJoCo's own inverse
    dynamics (with ``gravity_compensation=False``, only ``M qdd_ref``). The last two terms
    (``friction_compensation``) cancel the URDF's ``<dynamics damping friction>``, which
    the model carries as MuJoCo joint damping ``b_i`` and dry friction (``frictionloss``)
    ``f_i``: the full friction force while the joint moves or is more than
    ``ε = settle_tolerance / 4`` from its setpoint, proportionally less inside that band
    (where dry friction holds the joint anyway). Without it the servo must build ``f_i``
    from position error alone (``f_i / kp_i``: 8 mrad on the xArm7's last joint, f = 1 N·m,
    kp ≈ 126 N·m/rad) and gets under the tolerance only as fast as MuJoCo's soft friction
    constraint lets the joint creep.

    Gains: the arguments, else the ``[driver.mujoco]`` table of ``config`` (a robot config
    file), else derived at :meth:`open` from each joint's reflected inertia ``M_i`` at
    ``q0`` (``e_i^T M e_i``, its mimic joints moving with it, MuJoCo's armature included)
    and its joint damping ``b_i``: ``kp_i = ω (M_i ω + b_i)``, ``kv_i = 2 M_i ω`` with
    ``ω = 2π · bandwidth``, which puts both poles of every joint at or beyond ``-ω``
    however heavy its damping (``M_i ω²``, ``2 M_i ω`` without damping: critically damped
    at the same bandwidth). The effort limit clips the servo's torque; a URDF whose effort
    limit is below the torque that gravity takes at a pose cannot hold that pose, with
    any gains.

    The model (:mod:`armature.drivers._mujoco_model`): gravity on, MuJoCo's implicit-fast
    integrator, one body per link, URDF inertias, meshes when their files are on disk and
    capsules along the links otherwise (with a warning). Robots without any inertia (DH
    tables, most ROS-Industrial URDFs) get solid capsules along each link, radius 4 % of
    the reach, 1000 kg/m³: plausible, not the real robot's. Robot geoms collide only with
    ``scene`` objects, never with each other. The tool frame carries MuJoCo force and
    torque sensors (:meth:`sensor_wrench`); ``read().wrench`` is the external part of what
    they measure (contacts and pushes on the tool side, not its weight).

    Nothing of MuJoCo is created before :meth:`open` (the driver is pickled to the loop's
    process first).

    Args:
        kp: Position gains [N·m/rad | N/m]: a number, shape (dof,), or a mapping by joint
            name (``"*"`` for the rest).
        kv: Velocity gains [N·m·s/rad | N·s/m], same forms; default ``2 sqrt(kp M_ii)``
            when only kp is given.
        timestep: Physics step [s]; the control period must be a whole multiple of it.
            Default 2 ms, or, when the period is not a multiple of 2 ms, the period
            divided by the fewest substeps that make the step at most 2 ms.
        gravity_compensation: Feed MuJoCo's bias forces (gravity, Coriolis) forward.
        settle_tolerance: Joint error [rad | m] under which a motion has arrived.
        settle_timeout: Time [s] after a trajectory ends before ``wait()`` gives up.
        watchdog_timeout: Driver time [s] without :meth:`write` after which the driver
            holds the measured position by itself.
        bandwidth: Servo bandwidth [Hz] of derived gains.
        friction_compensation: Feed the URDF's joint damping and dry friction forward.
        config: A robot config file whose ``[driver.mujoco]`` table gives defaults.
        package_roots: Folders to resolve ``package://`` mesh URIs in.
        scene: Called with the ``mujoco.MjSpec`` after the robot is added (obstacles, a
            table, a probe on ``spec.body(tip_link)``), in the robot's world frame (its
            base transform applied); it must be picklable (cloudpickle takes lambdas).

    Raises:
        InputError: A gain, time or tolerance is not positive and finite, or the
            ``mujoco`` package is not installed.
        ConfigError: ``config`` cannot be read or its table is malformed.
    """

    name = "mujoco"
    inline = True  # in-process physics: no worker thread
    settle_tolerance: float
    gravity_compensation: bool
    friction_compensation: bool

    def __init__(
        self,
        kp: Gains = None,
        kv: Gains = None,
        timestep: float | None = None,
        gravity_compensation: bool | None = None,
        settle_tolerance: float | None = None,
        settle_timeout: float | None = None,
        watchdog_timeout: float | None = None,
        *,
        bandwidth: float | None = None,
        friction_compensation: bool | None = None,
        config: str | Path | None = None,
        package_roots: Sequence[str | Path] = (),
        scene: Callable[[Any], object] | None = None,
    ) -> None:
        if importlib.util.find_spec("mujoco") is None:  # checked here, in the user's process
            raise InputError(
                "driver",
                "the MuJoCo driver needs the mujoco package: pip install 'armature[mujoco]'",
            )
        table = read_table(config) if config is not None else {}
        self._config = None if config is None else str(config)
        given = {
            "timestep": timestep,
            "settle_tolerance": settle_tolerance,
            "settle_timeout": settle_timeout,
            "watchdog_timeout": watchdog_timeout,
            "bandwidth": bandwidth,
        }
        defaults = {
            "timestep": 0.002,
            "settle_tolerance": 1e-3,
            "settle_timeout": 5.0,
            "watchdog_timeout": 0.1,
            "bandwidth": 10.0,
        }
        vals = {k: v if v is not None else table.get(k, defaults[k]) for k, v in given.items()}
        for k, v in vals.items():
            vals[k] = positive(v, k)
        self.timestep: float = vals["timestep"]
        self._timestep_given = timestep is not None or "timestep" in table
        self.settle_tolerance = vals["settle_tolerance"]
        self.settle_timeout = vals["settle_timeout"]
        self.watchdog_timeout = vals["watchdog_timeout"]
        self.bandwidth: float = vals["bandwidth"]
        for key, flag in (("gravity_compensation", gravity_compensation),
                          ("friction_compensation", friction_compensation)):  # fmt: skip
            if flag is None:
                flag = table.get(key, True)
            if not isinstance(flag, bool | np.bool_):
                raise InputError(key, f"expected True or False, got {flag!r}")
            setattr(self, key, bool(flag))
        self._kp_arg: Any = kp if kp is not None else table.get("kp")
        self._kv_arg: Any = kv if kv is not None else table.get("kv")
        self._kp_from_config = kp is None and "kp" in table
        self._kv_from_config = kv is None and "kv" in table
        # what needs no robot is checked now, the per-joint shape at open()
        for name, value, from_config in (("kp", self._kp_arg, self._kp_from_config),
                                         ("kv", self._kv_arg, self._kv_from_config)):  # fmt: skip
            try:
                check_values(value, name)
            except InputError as exc:
                if from_config:
                    raise ConfigError(
                        exc.reason, file=self._config, key=f"driver.mujoco.{name}"
                    ) from None
                raise
        self._package_roots = tuple(package_roots)
        self._scene = scene
        self.watchdog_trips = 0
        #: The payload carried: ``(mass [kg], com [m] (3,), inertia (3, 3) or None)``.
        self.payload: tuple[float, FloatArray, FloatArray | None] = (0.0, np.zeros(3), None)
        self._mm: MujocoModel | None = None
        self._data: Any = None
        self._fault: DriverFault | None = None

    @classmethod
    def from_config(cls, path: str | Path, **overrides: Any) -> MujocoDriver:
        """A driver with the defaults of a robot config file's ``[driver.mujoco]`` table."""
        return cls(config=path, **overrides)

    # ------------------------------------------------------------------ properties
    @property
    def model(self) -> Any:
        """The ``mujoco.MjModel`` (after :meth:`open`)."""
        return self._opened().model

    @property
    def data(self) -> Any:
        """The ``mujoco.MjData`` (after :meth:`open`); poke ``xfrc_applied`` to push the robot."""
        self._opened()
        return self._data

    @property
    def mapping(self) -> MujocoModel:
        """Where the robot's joints, actuators, links and sensors live in the model."""
        return self._opened()

    @property
    def kp(self) -> FloatArray:
        """Position gains in use [N·m/rad | N/m], shape (dof,) (after :meth:`open`)."""
        self._opened()
        return self._kp.copy()

    @property
    def kv(self) -> FloatArray:
        """Velocity gains in use [N·m·s/rad | N·s/m], shape (dof,) (after :meth:`open`)."""
        self._opened()
        return self._kv.copy()

    @property
    def command(self) -> FloatArray:
        """The position the servos aim at by the end of this period [rad | m], shape (dof,)."""
        self._opened()
        return self._cmd_q.copy()

    @property
    def tracking_error(self) -> float:
        """``max_i |command_i - q_i|`` [rad | m] at the latest physics state."""
        mm = self._opened()
        return float(np.max(np.abs(self._cmd_q - self._data.qpos[mm.qpos_adr])))

    @property
    def held(self) -> bool:
        """Whether the driver is holding (by :meth:`hold` or its watchdog) until a write."""
        return self._held

    def sensor_wrench(self) -> FloatArray:
        """The tool force/torque sensor's raw reading ``[f; m]`` in the sensor's axes, (6,).

        As a real wrist sensor, it reads what the tool side exerts on the arm (its weight
        and inertia as well as contact); ``read().wrench`` is the external part alone.

        Raises:
            InputError: The robot has no tip (a tree), so no tool sensor.
        """
        mm = self._opened()
        if mm.tool_site < 0:
            raise InputError("robot", "a tree robot has no tool sensor (give it a tip)")
        d = self._data.sensordata
        return np.concatenate(
            [d[mm.force_adr : mm.force_adr + 3], d[mm.torque_adr : mm.torque_adr + 3]]
        )

    def to_xml(self) -> str:
        """The model in use as MJCF text (gains included), e.g. for ``python -m mujoco.viewer``.

        Mesh files are referred to by their absolute paths.

        Raises:
            InputError: The driver is not open.
        """
        return str(self._opened().spec.to_xml())

    def _opened(self) -> MujocoModel:
        if self._mm is None:
            raise InputError("driver", "the MuJoCo driver is not open (call open() first)")
        return self._mm

    # ------------------------------------------------------------------ the interface
    def open(self, robot: Robot, q0: ArrayLike, period: float) -> None:
        """Build the model, start at ``q0`` at rest, derive or check the gains.

        Args:
            robot: The robot.
            q0: Initial joint positions [rad | m], shape (dof,).
            period: Control period [s], a whole multiple of ``timestep``.

        Raises:
            InputError: ``q0`` has the wrong shape, ``period`` is not a multiple of the time
                step, or a gain is malformed.
            ConfigError: A gain of the config file is malformed (names file and key).
            ModelError: MuJoCo refuses the model.
        """
        import mujoco

        from armature.drivers._mujoco_model import compile_model

        dof = robot.dof
        q_start = np.array(q0, dtype=np.float64)
        if q_start.shape != (dof,) or not np.all(np.isfinite(q_start)):
            raise InputError("q0", f"expected {dof} finite joint positions, got {q_start!r}")
        period = positive(period, "period")
        if not self._timestep_given and not _divides(period, self.timestep):
            self.timestep = period / np.ceil(period / self.timestep - _RATIO_TOL)
        self._period_steps = _substeps(period, self.timestep, "period")
        kp = self._gains(self._kp_arg, robot, "kp", self._kp_from_config)
        kv = self._gains(self._kv_arg, robot, "kv", self._kv_from_config)
        ones = np.ones(dof)
        mm = compile_model(
            robot,
            kp=ones,
            kv=ones,
            timestep=self.timestep,
            package_roots=self._package_roots,
            scene=self._scene,
        )
        m = mm.model
        d = mujoco.MjData(m)
        self._mm = self._map = mm
        self._data = d
        self._set_qpos(q_start)
        mujoco.mj_forward(m, d)
        # each active joint as MuJoCo sees it, its mimics moving with it through the
        # coupling (E: dof x nv): the reflected inertia e^T M e at q0 (dof_armature
        # included), the joint damping sum(e^2 b) and the dry friction sum(|e| f)
        E = np.zeros((dof, m.nv))
        E[np.arange(dof), mm.dof_adr] = 1.0
        for k, src in enumerate(mm.mimic_source):
            E[src, mm.mimic_dof_adr[k]] += mm.mimic_mult[k]
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        M_ref = np.einsum("iv,vw,iw->i", E, M, E)
        self._inertia = M_ref
        self._damping = (E * E) @ m.dof_damping
        self._friction = np.abs(E) @ m.dof_frictionloss
        omega = 2.0 * np.pi * self.bandwidth
        if kp is None:
            # M s² + (2Mω + b) s + ω(Mω + b) = (s + ω)(M s + Mω + b): both poles at or
            # beyond -ω however heavy the joint damping b (without b: M ω², 2 M ω)
            kp = omega * (M_ref * omega + self._damping)
            if kv is None:
                kv = 2.0 * M_ref * omega
        if kv is None:
            kv = 2.0 * np.sqrt(kp * M_ref)
        self._kp, self._kv = kp, kv
        # a position servo is force = kp·ctrl - kp·q - kv·qd; feeding ctrl = q_ref + (kv/kp)·qd_ref
        # makes it kp (q_ref - q) + kv (qd_ref - qd): the velocity feed-forward for free
        m.actuator_gainprm[mm.servo_ids, 0] = kp
        m.actuator_biasprm[mm.servo_ids, 1] = -kp
        m.actuator_biasprm[mm.servo_ids, 2] = -kv
        for i in range(dof):  # the spec too, so that to_xml() has them
            mm.spec.actuator(_mj_servo_name(mm, i)).set_to_position(
                kp=float(kp[i]), kv=float(kv[i])
            )
        self._kv_over_kp = kv / kp

        # preallocated per-cycle arrays
        self._state = DriverState(dof, tau=True, wrench=mm.tool_site >= 0)
        self._cmd_q = q_start.copy()
        self._cmd_qd = np.zeros(dof)
        self._cmd_qdd = np.zeros(dof)
        self._q_ref = np.zeros(dof)
        self._qd_ref = np.zeros(dof)
        self._tmp = np.zeros(dof)
        self._acc_full = np.zeros(m.nv)
        self._Macc = np.zeros(m.nv)
        self._ff = np.zeros(dof)
        self._q_now = np.zeros(dof)
        self._fric = np.zeros(dof)
        self._fric_v = np.zeros(dof)
        # the dry-friction feed-forward f·clip(e/ε + qd_ref/v_ε, ±1): full while moving or
        # off target by more than ε, proportional inside (where friction holds the joint)
        self._fric_band = 0.25 * self.settle_tolerance
        self._fric_speed = self._fric_band * omega
        self._mimic_dof = mm.mimic_dof_adr  # in the order of mimic_source and mimic_mult
        self._R_base_world = robot.base[:3, :3].T.copy()
        self._ext = np.zeros(6)
        self._r = np.zeros(3)
        self._tool_root = int(m.body_rootid[mm.tool_bodies[0]]) if mm.tool_bodies.size else 0
        self._scratch = (np.zeros(dof), np.zeros(dof), np.zeros(dof))
        W = mujoco.mjtWarning
        self._divergence_warnings = (
            int(W.mjWARN_BADQACC),
            int(W.mjWARN_BADQVEL),
            int(W.mjWARN_BADQPOS),
        )
        self._divergence_count = sum(int(d.warning[k].number) for k in self._divergence_warnings)
        self._fault = None
        self._last_time = float(d.time)
        self._last_write = float(d.time)
        self._held = False
        self.read()

    def read(self) -> DriverState:
        """The state after the last physics step (the same object every call).

        Raises:
            InputError: The driver is not open.
            DriverFault: The driver has faulted (the physics diverged, a non-finite state).

        ``q``, ``qd`` come from ``qpos``/``qvel`` by joint name; ``tau`` is the total
        actuator torque of the last step (servo plus feed-forward, after the effort
        clip); ``wrench`` is the external force and moment ``[f; m]`` [N; N·m] on the tool
        side of the wrist sensor (contacts, applied forces), about the tool point, in base
        axes; ``time`` is MuJoCo's.
        """
        mm = self._opened()
        self._raise_fault()
        d, st = self._data, self._state
        # (index-assign: cheaper than np.take(..., out=) on arrays this small)
        st.q[:] = d.qpos[mm.qpos_adr]
        st.qd[:] = d.qvel[mm.dof_adr]
        # a sum is finite only if every entry is: never hand out a NaN
        if not math.isfinite(float(np.add.reduce(st.q)) + float(np.add.reduce(st.qd))):
            self._fault = DriverFault(self.name, "non-finite joint state", float(d.time))
            self._raise_fault()
        if st.tau is not None:
            st.tau[:] = d.qfrc_actuator[mm.dof_adr]
        if st.wrench is not None:
            self._external_wrench(st.wrench)
        st.time = float(d.time)
        return st

    def _external_wrench(self, out: FloatArray) -> None:
        """External wrench on the tool side, summed from MuJoCo's per-body ``cfrc_ext``."""
        mm, d = self._map, self._data
        ext, r = self._ext, self._r
        # cfrc_ext: [torque about c; force] in world axes, c the subtree COM of the tree's root
        np.add.reduce(d.cfrc_ext[mm.tool_bodies], axis=0, out=ext)
        np.subtract(d.subtree_com[self._tool_root], d.site_xpos[mm.tool_site], out=r)
        f = ext[3:]
        # moment about the tool point: m_c + (c - p) x f
        ext[0] += r[1] * f[2] - r[2] * f[1]
        ext[1] += r[2] * f[0] - r[0] * f[2]
        ext[2] += r[0] * f[1] - r[1] * f[0]
        np.dot(self._R_base_world, f, out=out[:3])
        np.dot(self._R_base_world, ext[:3], out=out[3:])

    def write(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> None:
        """Take the setpoint for the end of the next :meth:`advance`.

        Args:
            q: Commanded positions [rad | m], shape (dof,).
            qd: Velocity feed-forward [rad/s | m/s], shape (dof,).
            qdd: Acceleration feed-forward [rad/s² | m/s²], shape (dof,).

        Raises:
            InputError: A command of the wrong shape, or a NaN or infinite entry: the
                command is refused whole and the driver holds the measured position; or
                the driver is not open.
            DriverFault: The driver has faulted (see :meth:`advance`).
        """
        self._opened()
        self._raise_fault()
        refused = take_command(q, qd, qdd, self._scratch)
        if refused is not None:
            self.hold()
            raise refused
        self._cmd_q[:] = self._scratch[0]
        self._cmd_qd[:] = self._scratch[1]
        self._cmd_qdd[:] = self._scratch[2]
        self._last_write = float(self._data.time)
        self._held = False

    def advance(self, dt: float) -> None:
        """Step the physics by ``dt`` [s] (``dt / timestep`` substeps).

        Raises:
            InputError: ``dt`` is not a whole multiple of ``timestep``, or the driver is
                not open.
            DriverFault: The physics diverged: MuJoCo found a NaN, infinite or huge
                acceleration and reset its state (the fault latches until :meth:`open`).
        """
        import mujoco

        mm = self._opened()
        self._raise_fault()
        m, d = mm.model, self._data
        n = (
            self._period_steps
            if dt == self._period_steps * self.timestep
            else _substeps(dt, self.timestep, "dt")
        )
        h = self.timestep
        for k in range(1, n + 1):
            if not self._held and d.time - self._last_write > self.watchdog_timeout + 0.5 * h:
                self.watchdog_trips += 1
                self.hold()
            mujoco.mj_step1(m, d)
            # the setpoint at this substep's start, the time of the state the servo sees;
            # the command is the setpoint at the end of the advance (dt_ref = 0 there)
            dt_ref = (k - 1 - n) * h
            np.multiply(self._cmd_qd, dt_ref, out=self._qd_ref)
            np.multiply(self._cmd_qdd, 0.5 * dt_ref * dt_ref, out=self._tmp)
            np.add(self._cmd_q, self._qd_ref, out=self._q_ref)
            self._q_ref += self._tmp
            np.multiply(self._cmd_qdd, dt_ref, out=self._qd_ref)
            self._qd_ref += self._cmd_qd
            np.multiply(self._qd_ref, self._kv_over_kp, out=self._tmp)
            self._tmp += self._q_ref
            d.ctrl[mm.servo_ids] = self._tmp
            d.ctrl[mm.ff_ids] = self._feedforward()
            mujoco.mj_step2(m, d)
        self._check_physics()

    def _feedforward(self) -> FloatArray:
        """``[qfrc_bias + M qdd_ref]`` at the active joints, mimic loads moved to their sources."""
        import mujoco

        mm, m, d = self._map, self._map.model, self._data
        acc = self._acc_full
        acc[mm.dof_adr] = self._cmd_qdd
        if self._mimic_dof.size:
            acc[self._mimic_dof] = mm.mimic_mult * self._cmd_qdd[mm.mimic_source]
        mujoco.mj_mulM(m, d, self._Macc, acc)
        if self.gravity_compensation:
            self._Macc += d.qfrc_bias
        ff = self._ff
        ff[:] = self._Macc[mm.dof_adr]
        if self._mimic_dof.size:
            # a mimic's load reaches its source through the coupling (virtual work: × mult)
            np.add.at(ff, mm.mimic_source, mm.mimic_mult * self._Macc[self._mimic_dof])
        if self.friction_compensation:
            # the model's own joint damping at the reference velocity...
            np.multiply(self._damping, self._qd_ref, out=self._fric)
            ff += self._fric
            # ...and its dry friction (MuJoCo frictionloss): the servo alone would stall
            # f / kp from the target, far beyond the settle tolerance on a light joint
            np.take(d.qpos, mm.qpos_adr, out=self._q_now)
            np.subtract(self._q_ref, self._q_now, out=self._fric)
            self._fric /= self._fric_band
            np.divide(self._qd_ref, self._fric_speed, out=self._fric_v)
            self._fric += self._fric_v
            np.clip(self._fric, -1.0, 1.0, out=self._fric)
            self._fric *= self._friction
            ff += self._fric
        return ff

    def hold(self) -> None:
        """Servo to the current measured position at zero velocity until the next write.

        Safe in any state and any number of times: before :meth:`open`, after
        :meth:`close`, after a refused write or a fault (nothing to hold then).
        """
        mm = self._mm
        if mm is None or self._fault is not None:
            return
        np.take(self._data.qpos, mm.qpos_adr, out=self._cmd_q)
        self._cmd_qd[:] = 0.0
        self._cmd_qdd[:] = 0.0
        self._held = True

    def set_payload(self, mass: float, com: ArrayLike, inertia: ArrayLike | None) -> None:
        """Carry a payload at the flange from the next physics step, mid-motion included.

        The model's payload body (welded at the tip link's frame, on the tool side of the
        wrist sensor) takes the mass, centre of mass and inertia; MuJoCo's bias forces and
        mass matrix, and so the gravity and acceleration feed-forward, follow at once (the
        gains stay: a real arm's do). The simulated arm is the declared one: what the
        program says it carries is what it carries.

        Args:
            mass: Mass [kg], >= 0.
            com: Centre of mass [m] in the tip link's frame, shape (3,).
            inertia: Inertia about the centre of mass [kg·m²] in the tip link's axes,
                shape (3, 3), or ``None`` for a point mass.

        Raises:
            InputError: The driver is not open, or the robot has no tip (a tree).
            DriverFault: The driver has faulted.
        """
        from armature.drivers._mujoco_model import PAYLOAD_BODY, set_body_inertial

        mm = self._opened()
        self._raise_fault()
        if mm.payload_body < 0:
            raise InputError("payload", "a tree robot has no flange to carry it (give it a tip)")
        m, c, I_com = check_payload(mass, com, inertia)
        set_body_inertial(mm.model, mm.payload_body, m, c, I_com)
        b = mm.spec.body(PAYLOAD_BODY)  # the spec too, so that to_xml() has it
        b.mass = float(mm.model.body_mass[mm.payload_body])
        b.ipos = mm.model.body_ipos[mm.payload_body].copy()
        b.iquat = mm.model.body_iquat[mm.payload_body].copy()
        b.inertia = mm.model.body_inertia[mm.payload_body].copy()
        self.payload = (m, c, I_com)

    def close(self) -> None:
        """Drop the model and data (safe in any state, any number of times)."""
        self._mm = None
        self._data = None
        self._fault = None

    # ------------------------------------------------------------------ faults
    def _check_physics(self) -> None:
        """Latch a fault when MuJoCo found the state diverged (it then resets the data)."""
        w = self._data.warning
        n = sum(int(w[k].number) for k in self._divergence_warnings)
        if n != self._divergence_count:
            self._divergence_count = n
            self._fault = DriverFault(
                self.name,
                "the physics diverged (MuJoCo found NaN, infinite or huge accelerations "
                "and reset the simulation); a smaller timestep or lower gains may help",
                self._last_time,
            )
            self._raise_fault()
        self._last_time = float(self._data.time)

    def _raise_fault(self) -> None:
        f = self._fault
        if f is not None:
            raise DriverFault(f.driver, f.reason, f.time)

    # ------------------------------------------------------------------ helpers
    def _set_qpos(self, q: FloatArray) -> None:
        mm, d = self._map, self._data
        d.qpos[mm.qpos_adr] = q
        if mm.mimic_qpos_adr.size:
            d.qpos[mm.mimic_qpos_adr] = mm.mimic_offset + mm.mimic_mult * q[mm.mimic_source]
        d.qvel[:] = 0.0

    def _gains(self, value: Any, robot: Robot, name: str, from_config: bool) -> FloatArray | None:
        try:
            return joint_values(value, robot, name)
        except InputError as exc:
            if from_config:
                raise ConfigError(
                    exc.reason, file=self._config, key=f"driver.mujoco.{name}"
                ) from None
            raise

    def __getstate__(self) -> dict[str, Any]:
        # only settings travel to the loop's process; an open model stays where it is
        state = dict(self.__dict__)
        for k in list(state):
            if k not in _SETTINGS:
                del state[k]
        state["_mm"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)


_SETTINGS = {
    "timestep",
    "_timestep_given",
    "settle_tolerance",
    "settle_timeout",
    "watchdog_timeout",
    "bandwidth",
    "gravity_compensation",
    "friction_compensation",
    "_kp_arg",
    "_kv_arg",
    "_kp_from_config",
    "_kv_from_config",
    "_package_roots",
    "_scene",
    "_config",
    "watchdog_trips",
    "_mm",
}
