"""A :class:`~armature.Robot` compiled into a MuJoCo model through MuJoCo's ``MjSpec`` API.

The model mirrors armature's own kinematic tree segment by segment: one MuJoCo body per
segment (the URDF joint's fixed origin as the body pose, its motion as a hinge or slide),
so a link's body pose in MuJoCo is the link pose of :func:`armature.kinematics.fk_all`.

It is built from the robot's parsed URDF (its description) rather than by MuJoCo's own
URDF importer (``MjSpec.from_string``), which fails on a mesh that is not on disk, fuses
links joined by fixed joints into their parents (so ``tool0`` and DH frames have no body),
ignores ``<mimic>``, and knows nothing of armature's base and tool transforms or of DH
tables.

* Only the robot's active joints (and mimic joints that follow them) get MuJoCo joints;
  every other joint is welded where armature holds it (0, a mimic at its offset).
* Mimic joints are equality constraints ``q_mimic = offset + multiplier · q_source``.
* Each active joint has a position servo (``kp``, ``kv``) and a motor for the feed-forward
  torque; the joint's actuator force range (URDF effort limit) clips their sum.
* Geometry: URDF primitives as they are; meshes when the file resolves and MuJoCo reads
  its format (STL, OBJ, MSH), otherwise capsules along the link (one ``URDFWarning``
  lists them); a mesh file MuJoCo refuses to compile (no faces, too many) is replaced the
  same way. Robot geoms do not collide with each other, only with scene objects.
* Joint limits: a URDF range of zero width (``lower == upper``, what a ``<limit>`` without
  bounds reads as) leaves the MuJoCo joint unlimited: MuJoCo refuses an empty range, and
  armature's own limits keep such a joint where it is.
* Inertia: a link's ``<inertial>`` when it has one. A description with no inertial at
  all (DH tables, most industrial URDFs) gets solid capsules along every link (radius 4 %
  of the arm's reach, density 1000 kg/m³, a sphere on zero-length links) so the physics is
  stable; a description with some inertials keeps links without one massless (frames
  such as ``tool0``), bounded below by 1e-6 kg so that MuJoCo accepts them.
* A site at the tool frame carries a force and a torque sensor.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Container, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from armature._errors import InputError, ModelError, URDFError, URDFWarning
from armature.model._compile import JointCode
from armature.model._description import Box, Capsule, Cylinder, Link, Mesh, Sphere

if TYPE_CHECKING:
    import mujoco

    from armature.model._robot import Robot

__all__ = ["MujocoModel", "build_spec", "compile_model"]

TOOL_SITE = "armature_tool"
PAYLOAD_BODY = "armature_payload"
_BOUND_MASS = 1e-6  # [kg] the compiler's floor on a body's mass (frames, the payload body)
_BOUND_INERTIA = 1e-10  # [kg·m²] and on its principal moments
FORCE_SENSOR = "armature_tool_force"
TORQUE_SENSOR = "armature_tool_torque"
_FF_PREFIX = "armature_ff:"
_MESH_FORMATS = (".stl", ".obj", ".msh")
_DENSITY = 1000.0  # kg/m³ of the derived link capsules: a hollow metal tube, roughly
_RADIUS_OF_REACH = 0.04
# Robot geoms: contype 2, conaffinity 1 -> no robot-robot pair passes MuJoCo's
# (contype_a & conaffinity_b) | (contype_b & conaffinity_a) test; default scene geoms (1, 1) do.
_ROBOT_CONTYPE, _ROBOT_CONAFFINITY = 2, 1


@dataclass(frozen=True, slots=True)
class MujocoModel:
    """A compiled MuJoCo model and where the robot's joints live in it.

    Attributes:
        model: The ``mujoco.MjModel``.
        spec: The ``mujoco.MjSpec`` it was compiled from (``spec.to_xml()`` is its MJCF).
        joint_names: The robot's active joint names, in q order (dof,).
        qpos_adr: ``qpos`` address of each active joint, shape (dof,).
        dof_adr: ``qvel`` / ``qfrc_*`` address of each active joint, shape (dof,).
        servo_ids: Position-servo actuator of each active joint, shape (dof,).
        ff_ids: Feed-forward motor actuator of each active joint, shape (dof,).
        mimic_qpos_adr: ``qpos`` address of each mimic joint, shape (n_mimic,).
        mimic_dof_adr: ``qvel`` address of each mimic joint, shape (n_mimic,).
        mimic_source: q index each mimic follows, shape (n_mimic,).
        mimic_mult: Multiplier of each mimic, shape (n_mimic,).
        mimic_offset: Offset of each mimic [rad | m], shape (n_mimic,).
        link_bodies: Link name -> MuJoCo body id.
        tool_site: Site id of the tool frame, or -1 when the robot has no tip.
        tool_bodies: Body ids on the tool side of the force/torque sensor (the tip link's
            body and every body welded below it), shape (k,).
        payload_body: The body welded at the tip link's frame that carries the payload
            (``MujocoDriver.set_payload``), or -1 when the robot has no tip.
        force_adr: ``sensordata`` address of the tool force sensor (3 values), or -1.
        torque_adr: ``sensordata`` address of the tool torque sensor (3 values), or -1.
        fallback_links: Links whose meshes were replaced by capsules.
    """

    model: Any
    spec: Any
    joint_names: tuple[str, ...]
    qpos_adr: NDArray[np.intp]
    dof_adr: NDArray[np.intp]
    servo_ids: NDArray[np.intp]
    ff_ids: NDArray[np.intp]
    mimic_qpos_adr: NDArray[np.intp]
    mimic_dof_adr: NDArray[np.intp]
    mimic_source: NDArray[np.intp]
    mimic_mult: NDArray[np.float64]
    mimic_offset: NDArray[np.float64]
    link_bodies: dict[str, int]
    tool_site: int
    tool_bodies: NDArray[np.intp]
    force_adr: int
    torque_adr: int
    fallback_links: tuple[str, ...]
    payload_body: int = -1


def _quat(R: NDArray[np.float64]) -> NDArray[np.float64]:
    import mujoco

    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=np.float64).ravel())
    return q


def _set_pose(el: Any, T: NDArray[np.float64]) -> None:
    el.pos = np.asarray(T[:3, 3], dtype=np.float64)
    el.quat = _quat(T[:3, :3])


def _link_segments(robot: Robot) -> dict[str, int]:
    """Link name -> index in ``robot.segments`` of the segment whose frame it is (-1: root)."""
    out = {robot.links[0]: -1}
    out.update({seg.link: i for i, seg in enumerate(robot.segments) if seg.link is not None})
    return out


def _reach(robot: Robot) -> float:
    """Sum of segment offsets on the robot's longest root-to-leaf path [m] (at least 0.1)."""
    segs = robot.segments
    depth = np.zeros(len(segs))
    for i, seg in enumerate(segs):
        p = seg.parent
        depth[i] = (depth[p] if p >= 0 else 0.0) + float(np.linalg.norm(seg.T_fixed[:3, 3]))
    return max(float(depth.max()) if depth.size else 0.0, 0.1)


def _bones(body: Any, child_offsets: list[NDArray[np.float64]], radius: float, **geom: Any) -> None:
    """Capsules from the body origin to each child joint origin (a sphere if none is long)."""
    import mujoco

    long = [p for p in child_offsets if np.linalg.norm(p) > 1e-6]
    if not long:
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0, 0], **geom)
        return
    for p in long:
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[0.0, 0.0, 0.0, *map(float, p)],
            size=[radius, 0, 0],
            **geom,
        )


class _Geometry:
    """Adds a link's URDF visuals and collisions to its body, loading meshes once."""

    def __init__(
        self,
        spec: Any,
        robot: Robot,
        package_roots: Sequence[str | Path],
        refused: Mapping[str, str] | None = None,
    ) -> None:
        self.spec = spec
        self.refused = dict(refused or {})  # mesh file -> why MuJoCo refused it
        self.files: dict[str, str] = {}  # MuJoCo mesh name -> file
        self.source = robot.description.source
        self.roots = tuple(package_roots)
        self.meshes: dict[tuple[str, tuple[float, ...]], str | None] = {}
        self.missing: list[tuple[str, str, str]] = []  # (link, uri, why)

    def mesh(self, link: str, m: Mesh) -> str | None:
        import mujoco

        from armature.model._resolve import resolve_uri

        key = (m.filename, tuple(m.scale))
        if key in self.meshes:
            name = self.meshes[key]
            if name is None:
                self.missing.append((link, m.filename, "as above"))
            return name
        try:
            path = resolve_uri(m.filename, urdf_path=self.source, package_roots=self.roots)
        except URDFError as exc:
            self.missing.append((link, m.filename, exc.reason))
            self.meshes[key] = None
            return None
        if path.suffix.lower() not in _MESH_FORMATS:
            self.missing.append((link, m.filename, f"MuJoCo does not read {path.suffix} files"))
            self.meshes[key] = None
            return None
        if str(path) in self.refused:
            self.missing.append((link, m.filename, self.refused[str(path)]))
            self.meshes[key] = None
            return None
        name = f"mesh{len(self.meshes)}"
        mesh = self.spec.add_mesh(name=name, file=str(path), scale=list(m.scale))
        # the geoms are massless (density 0): a shell inertia never fails on a flat or
        # open mesh ("mesh volume is too small"), and it is not used
        mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
        self.files[name] = str(path)
        self.meshes[key] = name
        return name

    def add(self, body: Any, link: Link, radius: float, bones: list[NDArray[np.float64]]) -> bool:
        """Add the link's geometry; True when a mesh had to be replaced by capsules."""
        import mujoco

        G = mujoco.mjtGeom
        replaced = False
        kinds = (
            (link.visuals, {"contype": 0, "conaffinity": 0, "group": 1}),
            (
                link.collisions,
                {"contype": _ROBOT_CONTYPE, "conaffinity": _ROBOT_CONAFFINITY, "group": 3},
            ),
        )
        for elements, flags in kinds:
            fell_back = False
            for el in elements:
                g = el.geometry
                # density 0: a link's inertia comes from its <inertial> or the derived capsules
                kw: dict[str, Any] = {"density": 0.0, **flags}
                if isinstance(g, Box):
                    kw.update(type=G.mjGEOM_BOX, size=[0.5 * v for v in g.size])
                elif isinstance(g, Cylinder):
                    kw.update(type=G.mjGEOM_CYLINDER, size=[g.radius, 0.5 * g.length, 0])
                elif isinstance(g, Capsule):
                    kw.update(type=G.mjGEOM_CAPSULE, size=[g.radius, 0.5 * g.length, 0])
                elif isinstance(g, Sphere):
                    kw.update(type=G.mjGEOM_SPHERE, size=[g.radius, 0, 0])
                elif isinstance(g, Mesh):
                    name = self.mesh(link.name, g)
                    if name is None:
                        fell_back = True
                        continue
                    kw.update(type=G.mjGEOM_MESH, meshname=name)
                else:  # pragma: no cover - the description's Geometry union is closed
                    continue
                geom = body.add_geom(**kw)
                _set_pose(geom, el.origin)
            if fell_back:
                _bones(body, bones, radius, density=0.0, **flags)
                replaced = True
        return replaced


def build_spec(
    robot: Robot,
    *,
    kp: NDArray[np.float64],
    kv: NDArray[np.float64],
    timestep: float,
    package_roots: Sequence[str | Path] = (),
    scene: Callable[[Any], object] | None = None,
    refused_meshes: Mapping[str, str] | None = None,
    mesh_files: dict[str, str] | None = None,
) -> tuple[mujoco.MjSpec, tuple[str, ...], dict[str, str]]:
    """The ``MjSpec`` of a robot with its servos, before compilation.

    Args:
        robot: The robot.
        kp: Position gain of each active joint [N·m/rad | N/m], shape (dof,).
        kv: Velocity gain of each active joint [N·m·s/rad | N·s/m], shape (dof,).
        timestep: Physics time step [s].
        package_roots: Folders to resolve ``package://`` mesh URIs in.
        scene: Called with the spec after the robot is added, to add scene bodies.
        refused_meshes: Mesh files (resolved paths) to replace by capsules, with why.
        mesh_files: Filled with the file of each MuJoCo mesh, by mesh name.

    Returns:
        The spec, the links whose meshes were replaced by capsules, and the MuJoCo body
        name of each link (a link named ``world`` is renamed: MuJoCo's world body owns it).

    Raises:
        ModelError: The robot has no joint MuJoCo can drive.
    """
    import mujoco

    segs = robot.segments
    desc = robot.description
    links = {lk.name: lk for lk in desc.links}
    by_name = {j.name: j for j in desc.joints}
    spec = mujoco.MjSpec()
    spec.modelname = robot.name or "robot"
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    # links without an inertial in a description that has some are frames: a floor on
    # mass/inertia lets MuJoCo accept them where they carry a joint (multi-DOF components)
    spec.compiler.boundmass = _BOUND_MASS
    spec.compiler.boundinertia = _BOUND_INERTIA
    # real URDFs (PR2, TIAGo) ship inertias that break the triangle inequality; the URDF
    # parser warns about them, MuJoCo would refuse them: let it make them physical
    spec.compiler.balanceinertia = True
    spec.option.timestep = float(timestep)
    # implicit in velocity: the servos' damping cannot destabilise the step
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST

    link_segment = _link_segments(robot)
    seg_link = {s: lk for lk, s in link_segment.items()}
    derive = not any(lk.inertial is not None and lk.inertial.mass > 0 for lk in desc.links)
    radius = float(np.clip(_RADIUS_OF_REACH * _reach(robot), 0.005, 0.1))
    child_offsets: dict[int, list[NDArray[np.float64]]] = {-1: []}
    for i, seg in enumerate(segs):
        child_offsets.setdefault(i, [])
        child_offsets[seg.parent].append(seg.T_fixed[:3, 3])

    geometry = _Geometry(spec, robot, package_roots, refused_meshes)
    if mesh_files is not None:
        geometry.files = mesh_files
    fallback: list[str] = []
    body_names: dict[str, str] = {}

    def dress(body: Any, s: int) -> None:
        link_name = seg_link.get(s)
        if link_name is None:
            return
        # MuJoCo's world body owns the name "world" (the UR5's root link has it too)
        body.name = link_name if link_name != "world" else _fresh("world_link", links)
        body_names[link_name] = body.name
        link = links[link_name]
        if geometry.add(body, link, radius, child_offsets[s]):
            fallback.append(link_name)
        if link.inertial is not None and link.inertial.mass > 0:
            body.explicitinertial = True
            body.mass = float(link.inertial.mass)
            _set_inertia(body, link.inertial.origin, link.inertial.inertia)
        elif derive:
            _bones(body, child_offsets[s], radius, density=_DENSITY, contype=0,
                   conaffinity=0, group=4)  # fmt: skip

    root = spec.worldbody.add_body()
    _set_pose(root, robot.root_pose)
    dress(root, -1)
    bodies: dict[int, Any] = {-1: root}
    joint_of_q: dict[int, str] = {}
    mimic_joints: list[tuple[str, int, float, float]] = []  # name, source q, mult, offset
    for s, seg in enumerate(segs):
        parent = bodies[seg.parent]
        T = np.array(seg.T_fixed)
        if seg.code != JointCode.FIXED and not seg.moves:
            # welded where armature holds it: at the segment's offset
            T = T @ seg.motion(seg.offset)
        body = parent.add_body(name=f"{seg.joint}/{seg.component}")
        _set_pose(body, T)
        bodies[s] = body
        if seg.moves:
            jtype = (
                mujoco.mjtJoint.mjJNT_HINGE
                if seg.code == JointCode.REVOLUTE
                else mujoco.mjtJoint.mjJNT_SLIDE
            )
            joint = body.add_joint(name=seg.name, type=jtype, axis=np.array(seg.axis))
            urdf_joint = by_name[seg.joint]
            if urdf_joint.dynamics is not None:
                joint.damping = [float(urdf_joint.dynamics.damping), 0.0, 0.0]
                joint.frictionloss = float(urdf_joint.dynamics.friction)
            if seg.mimic:
                mimic_joints.append((seg.name, seg.q_index, seg.multiplier, seg.offset))
            else:
                a = robot.active_joint(seg.q_index)
                if np.isfinite(a.lower) and np.isfinite(a.upper) and a.upper > a.lower:
                    joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
                    joint.range = [a.lower, a.upper]
                # effort="0" is how ROS-Industrial URDFs say "not given"
                if np.isfinite(a.effort) and a.effort > 0:
                    joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
                    joint.actfrcrange = [-a.effort, a.effort]
                joint_of_q[seg.q_index] = seg.name
        dress(body, s)

    if len(joint_of_q) != robot.dof:
        missing = [robot.joint_names[i] for i in range(robot.dof) if i not in joint_of_q]
        raise ModelError(f"robot {robot.name!r}: no MuJoCo joint for {missing}")
    for i in range(robot.dof):
        servo = spec.add_actuator(
            name=joint_of_q[i], target=joint_of_q[i], trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        servo.set_to_position(kp=float(kp[i]), kv=float(kv[i]))
        ff = spec.add_actuator(
            name=_FF_PREFIX + joint_of_q[i], target=joint_of_q[i], trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        ff.set_to_motor()
    for name, q, m, o in mimic_joints:
        eq = spec.add_equality(
            type=mujoco.mjtEq.mjEQ_JOINT,
            objtype=mujoco.mjtObj.mjOBJ_JOINT,
            name1=name,
            name2=joint_of_q[q],
        )
        coef = np.zeros(len(eq.data))  # polynomial q1 = c0 + c1 q2 + ...; the rest unused
        coef[0], coef[1] = o, m
        eq.data = coef

    if robot.tip_link is not None:
        tip = bodies[link_segment[robot.tip_link]]
        site = tip.add_site(name=TOOL_SITE, size=[0.5 * radius, 0, 0], group=4)
        _set_pose(site, robot.tool)
        # what the arm carries (set_payload): a body welded at the flange, on the sensed
        # side of the wrist sensor; 1 mg (the compiler's floor) until a payload is set
        payload = tip.add_body(name=PAYLOAD_BODY)
        payload.explicitinertial = True
        for name, kind in ((FORCE_SENSOR, mujoco.mjtSensor.mjSENS_FORCE),
                           (TORQUE_SENSOR, mujoco.mjtSensor.mjSENS_TORQUE)):  # fmt: skip
            spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE,
                            objname=TOOL_SITE)  # fmt: skip

    if geometry.missing:
        lk0, uri0, why0 = geometry.missing[0]
        n_links = len({lk for lk, _, _ in geometry.missing})
        warnings.warn(
            URDFWarning(
                URDFError(
                    f"{len(geometry.missing)} mesh(es) of {n_links} link(s) cannot be loaded "
                    f"by MuJoCo, e.g. {uri0!r} of link {lk0!r}: {why0}",
                    file=desc.source,
                    element="mesh",
                ),
                "meshes replaced by capsules along the link in the MuJoCo model of "
                + ", ".join(fallback),
            ),
            stacklevel=3,
        )
    if scene is not None:
        scene(spec)
    return spec, tuple(fallback), body_names


def _fresh(stem: str, taken: Container[str]) -> str:
    name, k = stem, 1
    while name in taken:
        name = f"{stem}_{k}"
        k += 1
    return name


def _set_inertia(body: Any, T_link_com: NDArray[np.float64], inertia: NDArray[np.float64]) -> None:
    """A body's inertial frame from the URDF's (any orientation, any symmetric tensor)."""
    R = T_link_com[:3, :3]
    I_link = R @ np.asarray(inertia) @ R.T  # the tensor in the link's axes, about the COM
    w, V = np.linalg.eigh(0.5 * (I_link + I_link.T))
    if np.linalg.det(V) < 0:
        V[:, 0] = -V[:, 0]
    body.ipos = np.asarray(T_link_com[:3, 3], dtype=np.float64)
    body.iquat = _quat(V)
    body.inertia = np.maximum(w, 1e-10)


def compile_model(
    robot: Robot,
    *,
    kp: NDArray[np.float64],
    kv: NDArray[np.float64],
    timestep: float,
    package_roots: Sequence[str | Path] = (),
    scene: Callable[[Any], object] | None = None,
) -> MujocoModel:
    """Compile a robot into a MuJoCo model and find its joints, actuators and sensors by name.

    Args: as :func:`build_spec`.

    Raises:
        ModelError: MuJoCo refuses the model (its message is kept).
        InputError: A gain or the time step is not positive and finite.
    """
    import mujoco

    for name, v in (("kp", kp), ("kv", kv)):
        if v.shape != (robot.dof,) or not np.all(np.isfinite(v)) or np.any(v <= 0):
            raise InputError(name, f"expected {robot.dof} positive finite gains, got {v}")
    refused: dict[str, str] = {}
    while True:
        files: dict[str, str] = {}
        # a rebuild warns again: only the warnings of the build that compiles are shown
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            spec, fallback, body_names = build_spec(
                robot,
                kp=kp,
                kv=kv,
                timestep=timestep,
                package_roots=package_roots,
                scene=scene,
                refused_meshes=refused,
                mesh_files=files,
            )
        try:
            model = spec.compile()
            for w in caught:
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
            break
        except ValueError as exc:
            bad = _refused_mesh(str(exc), files)
            if bad is None or bad in refused:
                raise ModelError(
                    f"MuJoCo refused the model of robot {robot.name!r}: {exc}"
                ) from None
            # a mesh file MuJoCo cannot read (no faces, too many): capsules instead
            refused[bad] = "MuJoCo refused it: " + str(exc).splitlines()[0]
    names = robot.joint_names
    # by name, never by position: qpos/qvel addresses and actuator ids from MuJoCo's tables
    jid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, _mj_name(robot, i)) for i in
           range(robot.dof)]  # fmt: skip
    servo = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, _mj_name(robot, i)) for i in
             range(robot.dof)]  # fmt: skip
    ff = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, _FF_PREFIX + _mj_name(robot, i))
          for i in range(robot.dof)]  # fmt: skip
    mim_adr, mim_dof, mim_src, mim_mult, mim_off = [], [], [], [], []
    for seg in robot.segments:
        if seg.mimic and seg.moves:
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, seg.name)
            mim_adr.append(int(model.jnt_qposadr[j]))
            mim_dof.append(int(model.jnt_dofadr[j]))
            mim_src.append(seg.q_index)
            mim_mult.append(seg.multiplier)
            mim_off.append(seg.offset)
    link_bodies = {
        lk: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body_names[lk]) for lk in robot.links
    }
    site = force = torque = payload = -1
    tool_bodies: list[int] = []
    if robot.tip_link is not None:
        site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, TOOL_SITE)
        payload = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, PAYLOAD_BODY)
        tip_body = link_bodies[robot.tip_link]
        # the sensed side: the tip body and the bodies welded below it (no joint between)
        tool_bodies = [tip_body]
        for b in range(tip_body + 1, model.nbody):
            if int(model.body_parentid[b]) in tool_bodies and model.body_jntnum[b] == 0:
                tool_bodies.append(b)
        fs = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, FORCE_SENSOR)
        ts = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, TORQUE_SENSOR)
        force, torque = int(model.sensor_adr[fs]), int(model.sensor_adr[ts])
    return MujocoModel(
        model=model,
        spec=spec,
        joint_names=names,
        qpos_adr=np.array([model.jnt_qposadr[j] for j in jid], dtype=np.intp),
        dof_adr=np.array([model.jnt_dofadr[j] for j in jid], dtype=np.intp),
        servo_ids=np.array(servo, dtype=np.intp),
        ff_ids=np.array(ff, dtype=np.intp),
        mimic_qpos_adr=np.array(mim_adr, dtype=np.intp),
        mimic_dof_adr=np.array(mim_dof, dtype=np.intp),
        mimic_source=np.array(mim_src, dtype=np.intp),
        mimic_mult=np.array(mim_mult),
        mimic_offset=np.array(mim_off),
        link_bodies=link_bodies,
        tool_site=site,
        tool_bodies=np.array(tool_bodies, dtype=np.intp),
        force_adr=force,
        torque_adr=torque,
        fallback_links=fallback,
        payload_body=payload,
    )


def set_body_inertial(
    model: Any,
    body: int,
    mass: float,
    com: NDArray[np.float64],
    inertia: NDArray[np.float64] | None,
) -> None:
    """Give a compiled model's body a new mass, centre of mass and inertia, in place.

    ``com`` [m] in the body's frame, ``inertia`` [kg·m²] about the COM in the body's
    axes (shape (3, 3), or ``None``: a point mass). Mass and principal moments keep the
    compiler's floors (``boundmass`` 1 mg, ``boundinertia`` 1e-10 kg·m², what the model's
    XML compiles back to: nothing carried is 1 mg). The constants MuJoCo derives from the
    masses (subtree masses, the inverse weights of the constraint solver) are recomputed
    by ``mj_setConst`` on a scratch ``MjData``: a running simulation's state is untouched.
    """
    import mujoco

    if inertia is None:
        w, q = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
    else:
        w, V = np.linalg.eigh(0.5 * (inertia + inertia.T))
        if np.linalg.det(V) < 0:
            V[:, 0] = -V[:, 0]
        q = _quat(V)
    w = np.maximum(w, _BOUND_INERTIA)
    model.body_mass[body] = max(float(mass), _BOUND_MASS)
    model.body_ipos[body] = com
    model.body_iquat[body] = q
    model.body_inertia[body] = w
    mujoco.mj_setConst(model, mujoco.MjData(model))


def _refused_mesh(message: str, files: Mapping[str, str]) -> str | None:
    """The mesh file a MuJoCo compile error names (by file or by mesh name), if any."""
    for name, path in files.items():
        if path in message or f"Element name '{name}'" in message:
            return path
    return None


def _mj_name(robot: Robot, i: int) -> str:
    """MuJoCo joint (and servo) name of entry i of q."""
    for seg in robot.segments:
        if seg.q_index == i and seg.moves and not seg.mimic:
            return seg.name
    raise ModelError(f"robot {robot.name!r}: no segment drives q[{i}]")
