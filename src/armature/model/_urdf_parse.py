"""URDF reader: text (or a ``.urdf`` / ``.xacro`` file) to a :class:`Description`.

The format is the one the ROS wiki defines (``robot``, ``link``, ``joint``, ``material``,
``transmission``, ``gazebo``), versions 1.0 to 1.2: 1.1 adds ``quat_xyzw`` origins and
``<capsule>``, 1.2 adds ``acceleration`` and ``jerk`` on ``<limit>``. A feature newer than the
document's declared version is an error rather than silently ignored, since ignoring a
``quat_xyzw`` would give a wrong kinematic model.

Every failure is a :class:`~armature.URDFError` whose ``element`` / ``name`` are the
top-level element at fault (``joint`` ``'j1'``), whose ``attribute`` is a path below it
(``limit/@effort``, ``inertial/mass``) and whose ``line`` is the line of the innermost
element involved. Parsing never touches the file system beyond reading the file itself:
meshes are only resolved on request (:func:`armature.model._resolve.resolve_uri`).

What is an error and what is only a warning follows one rule: kinematics never refuses a
robot for data that does not change the kinematics. The tree, joint types, origins, axes,
position limits and mimic couplings are errors when wrong. Inertials, geometry, materials,
effort / velocity / acceleration / jerk limits, dynamics, calibration, safety controllers,
the robot's name, sensors and transmissions are warnings: the defective piece is dropped
(or kept as written, for physically implausible inertias), a :class:`~armature.URDFWarning`
naming file, line and element is emitted and kept in ``Description.warnings``, and
``strict=True`` raises the same message as a ``URDFError`` instead. The README lists them.
"""

from __future__ import annotations

import math
import os
import re
import sys
import warnings
from collections.abc import Callable, Sequence
from dataclasses import replace
from functools import partial
from pathlib import Path
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from armature._errors import URDFError, URDFWarning
from armature.model._description import (
    JOINT_TYPES,
    Box,
    Calibration,
    Capsule,
    Collision,
    Cylinder,
    Description,
    Dynamics,
    Geometry,
    Inertial,
    Joint,
    JointLimits,
    Link,
    Material,
    Mesh,
    Mimic,
    SafetyController,
    Sphere,
    Visual,
    readonly,
)
from armature.model._model_state import ModelState, parse_model_state
from armature.model._sensors import Sensor, parse_sensor
from armature.model._transmissions import Transmission, parse_transmission
from armature.model._urdf_read import NUMBER as _NUM  # noqa: F401 - _srdf reads it here
from armature.model._urdf_read import Reader
from armature.model._urdf_rotation import quat_to_matrix, rpy_to_matrix
from armature.model._xacro import expand_xacro
from armature.model._xml import Node, parse_xml, serialize

__all__ = ["load_urdf", "parse_urdf"]

_T = TypeVar("_T")
_PACKAGE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

_VERSIONS = {(1, 0), (1, 1), (1, 2)}
_EYE4 = readonly(np.eye(4))
_X = readonly([1.0, 0.0, 0.0])
# Relative tolerance of the inertia checks (positive semi-definite, triangle inequality):
# CAD exports print 4-6 significant digits, so exact checks would reject real robots.
_INERTIA_RTOL = 1e-4


def _unit(v: NDArray[np.float64], tiny: float) -> NDArray[np.float64] | None:
    """``v / |v|``, or ``None`` when ``|v| < tiny`` (scaled first: 1e308 must not overflow)."""
    m = float(np.max(np.abs(v)))
    if m < tiny:
        return None
    w = v / m
    return w / float(np.linalg.norm(w))


class _Parser(Reader):
    """One parse of a URDF document: each element to its :class:`Description` part."""

    # -- compound elements -------------------------------------------------------------
    def origin(self, parent: Node) -> NDArray[np.float64]:
        node = self.single(parent, "origin")
        if node is None:
            return _EYE4
        xyz = self.vec(node, "xyz", 3, (0.0, 0.0, 0.0))
        has_rpy = node.get("rpy") is not None
        if node.get("quat_xyzw") is not None:
            self.need("'quat_xyzw'", node, "quat_xyzw", (1, 1))
            if has_rpy:
                raise self.err(node, "give either 'rpy' or 'quat_xyzw', not both", "quat_xyzw")
            q = np.array(self.vec(node, "quat_xyzw", 4))
            unit = _unit(q, 1e-12)
            if unit is None:
                raise self.err(node, "quaternion has zero norm", "quat_xyzw")
            R = quat_to_matrix(*unit)
        else:
            R = rpy_to_matrix(*self.vec(node, "rpy", 3, (0.0, 0.0, 0.0)))
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = xyz
        return readonly(T)

    def material(self, node: Node, registry: dict[str, Material], glob: bool) -> Material:
        name = node.get("name")
        if glob:
            name = self.text_attr(node, "name", nonempty=False)
        color = None
        c = self.single(node, "color")
        if c is not None:
            color = self.soft(lambda: self.rgba(c), "the colour is ignored")
        texture = None
        t = self.single(node, "texture")
        if t is not None:
            texture = self.soft(lambda: self.text_attr(t, "filename"), "the texture is ignored")
        if not glob and name and name in registry:
            # urdfdom: a material that names a known one is that one.
            return registry[name]
        if color is None and texture is None:
            # urdfdom and Pinocchio load these (TALOS, iCub, Romeo ship them): the
            # material is a bare name, as a renderer that knows it by name would use it.
            if glob or not name:
                self.warn(
                    self.err(node, "material has neither <color> nor <texture>"),
                    "kept as a bare name",
                )
            else:
                e = self.err(node, f"undefined material '{name}'", "name")
                self.warn(e, "kept as a bare name")
            return Material(name=name)
        mat = Material(name=name, color=color, texture=texture)
        if name and name not in registry:
            registry[name] = mat
        return mat

    def rgba(self, c: Node) -> tuple[float, float, float, float]:
        color = self.vec(c, "rgba", 4)
        for v in color:
            if not 0.0 <= v <= 1.0:
                raise self.err(c, f"rgba components must lie in [0, 1], got {v!r}", "rgba")
        return color  # type: ignore[return-value]

    def geometry(self, parent: Node) -> Geometry:
        g = self.req(parent, "geometry")
        if not g.children:
            raise self.err(g, "<geometry> has no shape")
        if len(g.children) > 1:
            raise self.err(g.children[1], "<geometry> has more than one shape")
        s = g.children[0]
        if s.tag == "box":
            size = self.vec(s, "size", 3)
            for v in size:
                self.nonneg(s, "size", v)
            return Box(size=size)
        if s.tag in ("cylinder", "capsule"):
            if s.tag == "capsule" and self.version < (1, 1):
                # a shape, not kinematics: read it whatever the declared version
                self.warn(self.err(s, self.too_old("<capsule>", (1, 1))), "read anyway")
            r = self.nonneg(s, "radius", self.num(s, "radius"))
            length = self.nonneg(s, "length", self.num(s, "length"))
            return Cylinder(r, length) if s.tag == "cylinder" else Capsule(r, length)
        if s.tag == "sphere":
            return Sphere(self.nonneg(s, "radius", self.num(s, "radius")))
        if s.tag == "mesh":
            fn = self.text_attr(s, "filename")
            scale = self.vec(s, "scale", 3, (1.0, 1.0, 1.0))
            return Mesh(filename=fn, scale=scale)
        raise self.err(s, f"unknown geometry <{s.tag}>")

    def inertial(self, node: Node) -> Inertial:
        """Read an ``<inertial>``; implausible values are kept as written, with a warning."""
        origin = self.origin(node)
        m = self.req(node, "mass")
        mass = self.num(m, "value")
        i = self.req(node, "inertia")
        ixx, ixy, ixz, iyy, iyz, izz = (
            self.num(i, k) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        )
        inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        with np.errstate(all="ignore"):  # 1e308 entries overflow; caught just below
            ev = np.linalg.eigvalsh(inertia)  # ascending
            tol = _INERTIA_RTOL * float(np.abs(ev).sum())
        if not (np.all(np.isfinite(ev)) and math.isfinite(tol)):
            raise self.err(i, "inertia entries too large to check")
        # Real robots ship all of these (TIAGo's 1 ug antenna, PR2's sensor_mount_link),
        # and urdfdom / Pinocchio load them: kinematics must too.
        kept = "kept as written"
        if mass < 0:
            self.warn(self.err(m, f"negative mass {mass!r}", "value"), kept)
        elif mass == 0 and float(np.abs(inertia).max()) > 0:
            self.warn(self.err(m, "zero mass on a link that carries inertia", "value"), kept)
        if ev[0] < -tol:
            self.warn(
                self.err(i, f"inertia is not positive semi-definite (eigenvalues {ev.tolist()})"),
                kept,
            )
        elif ev[0] + ev[1] < ev[2] - tol:
            self.warn(
                self.err(
                    i,
                    "inertia breaks the triangle inequality of principal moments"
                    f" ({ev.tolist()}): no rigid body has it",
                ),
                kept,
            )
        return Inertial(mass=mass, origin=origin, inertia=readonly(inertia))

    def link(self, node: Node, registry: dict[str, Material]) -> Link:
        name = self.text_attr(node, "name")
        self.owner, self.owner_name = node, name
        inertial = None
        inodes = node.find_all("inertial")
        if len(inodes) > 1:
            self.warn(self.err(inodes[1], "more than one <inertial>"), "only the first is read")
        if inodes:
            inertial = self.soft(lambda: self.inertial(inodes[0]), "the inertial is ignored")
        visuals = []
        for v in node.find_all("visual"):
            vis = self.soft(partial(self.visual, v, registry), "the visual is ignored")
            if vis is not None:
                visuals.append(vis)
        collisions = []
        for c in node.find_all("collision"):
            col = self.soft(partial(self.collision, c), "the collision is ignored")
            if col is not None:
                collisions.append(col)
        return Link(name, inertial, tuple(visuals), tuple(collisions), node.line)

    def collision(self, c: Node) -> Collision:
        return Collision(self.geometry(c), self.origin(c), c.get("name"))

    def visual(self, v: Node, registry: dict[str, Material]) -> Visual:
        geom = self.geometry(v)
        origin = self.origin(v)
        mat = None
        mnode = self.single(v, "material")
        if mnode is not None:
            mat = self.soft(
                lambda: self.material(mnode, registry, glob=False), "the material is ignored"
            )
        return Visual(geom, origin, mat, v.get("name"))

    def limits(self, node: Node, jtype: str) -> JointLimits:
        lo = self.num(node, "lower", 0.0, allow_inf=True)
        hi = self.num(node, "upper", 0.0, allow_inf=True)

        def given(k: str) -> float | None:
            # not kinematics: a bad or missing value is unbounded, with a warning
            return self.soft(
                lambda: self.nonneg(node, k, self.num(node, k, allow_inf=True)),
                "taken as unbounded",
            )

        def rate(k: str) -> float:
            # 0 is how URDF files say "not known" (effort and velocity are required): the
            # one reading of it is "no limit", for the planners and the controller alike
            got = given(k)
            return math.inf if not got else got

        effort, velocity = given("effort"), given("velocity")
        if velocity == 0.0 and effort not in (0.0, None):
            # a 0 velocity beside a real effort (the ROS wiki's PUMA 560) may be meant or a
            # slip: say how it is read, at load; never an error under strict (the file is
            # legitimate). Both 0 state no rate at all (how the writer says unbounded).
            self.warnings.append(URDFWarning(
                self.err(node, "velocity limit 0", "velocity"),
                "read as unspecified (no velocity limit; a planner that needs one asks for it)",
            ))  # fmt: skip
        effort = math.inf if not effort else effort
        velocity = math.inf if not velocity else velocity
        extra = {}
        for k in ("acceleration", "jerk"):
            if node.get(k) is not None:
                if self.version < (1, 2):
                    self.warn(self.err(node, self.too_old(f"'{k}'", (1, 2)), k), "read anyway")
                extra[k] = rate(k)
        if jtype == "continuous":
            lo, hi = -math.inf, math.inf  # position bounds mean nothing on a continuous joint
        elif lo > hi:
            raise self.err(node, f"lower limit {lo!r} > upper limit {hi!r}", "lower")
        return JointLimits(lo, hi, effort, velocity, **extra)

    def joint(self, node: Node) -> Joint:
        name = self.text_attr(node, "name")
        self.owner, self.owner_name = node, name
        jtype = self.text_attr(node, "type")
        if jtype not in JOINT_TYPES:
            raise self.err(
                node, f"unknown joint type {jtype[:40]!r}; valid: {', '.join(JOINT_TYPES)}", "type"
            )
        ends = []
        for tag in ("parent", "child"):
            ends.append(self.text_attr(self.req(node, tag), "link"))
        origin = self.origin(node)
        axis = _X
        a = self.single(node, "axis")
        if a is not None:
            xyz = np.array(self.vec(a, "xyz", 3))
            unit = _unit(xyz, 1e-9)
            if jtype in ("fixed", "floating"):
                # The axis means nothing here; iiwa's fixed tool joint has xyz="0 0 0".
                axis = _X if jtype == "floating" or unit is None else readonly(unit)
            elif unit is None:
                raise self.err(a, f"zero axis on a {jtype} joint", "xyz")
            else:
                axis = readonly(unit)
        lim = None
        ln = self.single(node, "limit")
        if ln is not None:
            lim = self.limits(ln, jtype)
        elif jtype in ("revolute", "prismatic"):
            raise self.err(node, f"a {jtype} joint needs a <limit>", "limit")
        dyn = self.soft(lambda: self.dynamics(node), "the dynamics are ignored")
        cal = self.soft(lambda: self.calibration(node), "the calibration is ignored")
        mim = None
        m = self.single(node, "mimic")
        if m is not None:
            mim = Mimic(
                self.text_attr(m, "joint"),
                self.num(m, "multiplier", 1.0),
                self.num(m, "offset", 0.0),
            )
        saf = self.soft(lambda: self.safety(node), "the safety controller is ignored")
        return Joint(
            name, jtype, ends[0], ends[1], origin, axis, lim, mim, dyn, cal, saf, node.line
        )

    def dynamics(self, node: Node) -> Dynamics | None:
        d = self.single(node, "dynamics")
        if d is None:
            return None
        if d.get("damping") is None and d.get("friction") is None:
            raise self.err(d, "<dynamics> needs 'damping' or 'friction'")
        return Dynamics(self.num(d, "damping", 0.0), self.num(d, "friction", 0.0))

    def calibration(self, node: Node) -> Calibration | None:
        c = self.single(node, "calibration")
        if c is None:
            return None
        return Calibration(self.num(c, "rising", None), self.num(c, "falling", None))

    def safety(self, node: Node) -> SafetyController | None:
        s = self.single(node, "safety_controller")
        if s is None:
            return None
        return SafetyController(
            self.num(s, "k_velocity"),
            self.num(s, "k_position", 0.0),
            self.num(s, "soft_lower_limit", 0.0),
            self.num(s, "soft_upper_limit", 0.0),
        )

    # -- the document ------------------------------------------------------------------
    def robot(self, root: Node) -> Description:
        if root.tag != "robot":
            raise self.err(root, f"root element is <{root.qname[:40]}>, not <robot>")
        name = root.get("name") or ""
        if not name.strip():
            name = Path(self.file).stem.partition(".")[0] if self.file else "robot"
            self.warn(self.err(root, "missing or empty robot 'name'", "name"), f"named {name!r}")
        vs = root.get("version")
        version = "1.0"
        if vs is not None:
            mv = re.fullmatch(r"\s*(\d{1,4})\.(\d{1,4})\s*", vs, re.ASCII)
            if mv is None:
                raise self.err(root, f"malformed version {vs[:40]!r} (want e.g. '1.0')", "version")
            self.version = (int(mv[1]), int(mv[2]))
            if self.version not in _VERSIONS:
                raise self.err(
                    root, f"unsupported version {vs.strip()!r}; supported: 1.0, 1.1, 1.2", "version"
                )
            version = f"{self.version[0]}.{self.version[1]}"

        registry: dict[str, Material] = {}
        materials: list[Material] = []
        link_nodes, joint_nodes, extras = [], [], []
        sensor_nodes, trans_nodes, state_nodes = [], [], []
        for child in root.children:
            if child.tag == "material":
                self.owner, self.owner_name = child, child.get("name")
                mat = self.soft(
                    partial(self.global_material, child, registry), "the material is ignored"
                )
                if mat is not None:
                    materials.append(mat)
            elif child.tag == "link":
                link_nodes.append(child)
            elif child.tag == "joint":
                joint_nodes.append(child)
            elif child.tag == "sensor":
                sensor_nodes.append(child)
            elif child.tag == "transmission":
                trans_nodes.append(child)
            elif child.tag == "model_state":
                state_nodes.append(child)
            else:  # <gazebo> (with its own <sensor> format), anything unknown: verbatim
                extras.append(serialize(child))
        self.owner = None

        links = [self.link(n, registry) for n in link_nodes]
        joints = [self.joint(n) for n in joint_nodes]
        self.owner = None
        self.check_tree(root, link_nodes, links, joint_nodes, joints)
        child_of = {j.name: j.child for j in joints}
        sensors = self.sensors(sensor_nodes, {lk.name for lk in links}, child_of, extras)
        joint_names = {j.name for j in joints}
        transmissions = self.transmissions(trans_nodes, joint_names, extras)
        states = self.model_states(state_nodes, joint_names, extras)
        return Description(
            name=name,
            links=tuple(links),
            joints=tuple(joints),
            materials=tuple(materials),
            transmissions=tuple(transmissions),
            extras=tuple(extras),
            version=version,
            sensors=tuple(sensors),
            model_states=tuple(states),
            warnings=tuple(self.warnings),
        )

    def global_material(self, child: Node, registry: dict[str, Material]) -> Material | None:
        mname = self.text_attr(child, "name", nonempty=False)
        if mname in registry:
            raise self.err(child, f"duplicate material '{mname}'", "name")
        return self.material(child, registry, glob=True)

    def typed(
        self, node: Node, parse: Callable[[_Parser, Node], _T], extras: list[str]
    ) -> _T | None:
        """``parse(self, node)``; on a defect, a warning and the raw XML kept in extras."""
        self.owner = None
        item = self.soft(lambda: parse(self, node), "kept verbatim in extras")
        if item is None:
            extras.append(serialize(node))
        return item

    def sensors(
        self, nodes: list[Node], links: set[str], child_of: dict[str, str], extras: list[str]
    ) -> list[Sensor]:
        out = []
        for node in nodes:
            s = self.typed(node, parse_sensor, extras)
            if s is None:
                continue
            if s.parent_joint is not None and s.parent_joint in child_of:
                s = replace(s, parent=child_of[s.parent_joint])
            if s.parent not in links:
                self.owner, self.owner_name = node, s.name
                pn = node.find_all("parent")[0]
                if s.parent_joint is not None:
                    e = self.err(pn, f"unknown joint '{s.parent_joint}'", "joint")
                else:
                    e = self.err(pn, f"unknown link '{s.parent}'", "link")
                self.warn(e, "kept verbatim in extras")
                extras.append(serialize(node))
                continue
            out.append(s)
        return out

    def transmissions(
        self, nodes: list[Node], joints: set[str], extras: list[str]
    ) -> list[Transmission]:
        out = []
        for node in nodes:
            t = self.typed(node, parse_transmission, extras)
            if t is None:
                continue
            for tj in t.joints:
                if tj.name not in joints:
                    # reduced models (fewer joints) keep the full robot's transmissions
                    e = URDFError(
                        f"unknown joint '{tj.name}'",
                        file=self.file,
                        line=tj.line,
                        element="transmission",
                        name=t.name,
                        attribute="joint/@name",
                    )
                    self.warn(e, "kept as written")
            out.append(t)
        return out

    def model_states(
        self, nodes: list[Node], joints: set[str], extras: list[str]
    ) -> list[ModelState]:
        out = []
        for node in nodes:
            m = self.typed(node, parse_model_state, extras)
            if m is None:
                continue
            for js in m.joint_states:
                if js.joint not in joints:
                    # a configuration without one of its joints is another configuration
                    raise URDFError(
                        f"unknown joint '{js.joint}'",
                        file=self.file,
                        line=js.line,
                        element="model_state",
                        name=m.name,
                        attribute="joint_state/@joint",
                    )
            out.append(m)
        return out

    def check_tree(self, root, link_nodes, links, joint_nodes, joints) -> None:
        if not links:
            raise self.err(root, "robot has no links", "link")
        by_link: dict[str, int] = {}
        for n, lk in zip(link_nodes, links, strict=True):
            if lk.name in by_link:
                raise self.err(n, f"duplicate link name '{lk.name}'", "name")
            by_link[lk.name] = 0
        by_joint: dict[str, Joint] = {}
        parent_of: dict[str, Joint] = {}
        children: dict[str, list[str]] = {k: [] for k in by_link}
        for n, j in zip(joint_nodes, joints, strict=True):
            self.owner, self.owner_name = n, j.name
            if j.name in by_joint:
                raise self.err(n, f"duplicate joint name '{j.name}'", "name")
            by_joint[j.name] = j
            for tag, ln in (("parent", j.parent), ("child", j.child)):
                if ln not in by_link:
                    raise self.err(n.find_all(tag)[0], f"unknown {tag} link '{ln}'", "link")
            if j.parent == j.child:
                raise self.err(n, f"joint connects link '{j.child}' to itself", "child")
            if j.child in parent_of:
                raise self.err(
                    n.find_all("child")[0],
                    f"link '{j.child}' has two parents (joints '{parent_of[j.child].name}'"
                    f" and '{j.name}')",
                    "link",
                )
            parent_of[j.child] = j
            children[j.parent].append(j.child)
        roots = [i for i, lk in enumerate(links) if lk.name not in parent_of]
        if len(roots) > 1:
            names = ", ".join(repr(links[i].name) for i in roots[:10])
            self.owner = None
            raise self.err(
                link_nodes[roots[1]], f"more than one root link ({names}); connect them by joints"
            )
        seen = set()
        if roots:
            todo = [links[roots[0]].name]
            while todo:
                ln = todo.pop()
                seen.add(ln)
                todo.extend(children[ln])
        for lk in links:
            if lk.name not in seen:  # every link has <= 1 parent, so unreachable = on a loop
                j = parent_of[lk.name]
                n = joint_nodes[joints.index(j)]
                self.owner, self.owner_name = n, j.name
                raise self.err(n, f"kinematic loop through link '{lk.name}'", "child")
        mimics = []
        for i, (n, j) in enumerate(zip(joint_nodes, joints, strict=True)):
            if j.mimic is None:
                continue
            self.owner, self.owner_name = n, j.name
            mn = n.find_all("mimic")[0]
            if j.mimic.joint == j.name:
                raise self.err(mn, "joint mimics itself", "joint")
            if j.mimic.joint not in by_joint:
                # urdfdom and Pinocchio load such files (Alex's hands): the joint is
                # then an ordinary one, as they read it
                self.warn(
                    self.err(mn, f"mimic of unknown joint '{j.mimic.joint}'", "joint"),
                    "the joint moves on its own",
                )
                joints[i] = by_joint[j.name] = replace(j, mimic=None)
                continue
            mimics.append((n, j))
        for n, j in mimics:
            self.owner, self.owner_name = n, j.name
            chain, cur = [j.name], j
            while cur.mimic is not None:
                cur = by_joint[cur.mimic.joint]
                chain.append(cur.name)
                if cur.name == j.name:
                    mn = n.find_all("mimic")[0]
                    raise self.err(mn, "mimic cycle: " + " -> ".join(chain), "joint")
                if len(chain) > len(mimics) + 1:
                    break  # a loop not through j: reported at one of its own joints


def parse_urdf(
    text: str | bytes,
    *,
    file: str | None = None,
    max_bytes: int = 10_000_000,
    max_depth: int = 64,
    strict: bool = False,
) -> Description:
    """Parse a URDF document.

    Args:
        text: The URDF XML, as text or bytes.
        file: A file name for error messages (``URDFError.file``), or ``None``.
        max_bytes: Largest accepted document [bytes]; checked before any parsing.
        max_depth: Deepest accepted element nesting (``<robot>`` is depth 1).
        strict: Raise a ``URDFError`` for every defect that is otherwise a warning
            (implausible inertias, bad geometry or materials, bad effort / velocity
            limits ...; the README lists them).

    Returns:
        The description, its ``warnings`` the defects let through (each also emitted
        as a :class:`~armature.URDFWarning`). Meshes are not resolved or opened.

    Raises:
        URDFError: The document is unsafe (DTD, entities, too large, too deep), not
            well-formed, or not a valid URDF. Nothing else is ever raised.
    """
    d = _parse(text, file, max_bytes, max_depth, strict)
    _emit(d.warnings)
    return d


def _emit(found: Sequence[URDFWarning]) -> None:
    """Emit each warning at the first caller outside armature (the user's own line)."""
    level, f = 1, sys._getframe(0)
    while f is not None and f.f_code.co_filename.startswith(_PACKAGE):
        f, level = f.f_back, level + 1  # type: ignore[assignment]
    for w in found:
        warnings.warn(w, stacklevel=level)


def _parse(
    text: str | bytes, file: str | None, max_bytes: int, max_depth: int, strict: bool
) -> Description:
    try:
        root = parse_xml(text, file=file, max_bytes=max_bytes, max_depth=max_depth)
        return _Parser(file, strict).robot(root)
    except URDFError:
        raise
    except (RecursionError, MemoryError) as e:
        raise URDFError(f"parser ran out of resources ({type(e).__name__})", file=file) from None
    except Exception as e:  # a bug must still surface as a URDF error, with context
        raise URDFError(f"internal parser error: {type(e).__name__}: {e}", file=file) from e


def load_urdf(
    path: str | os.PathLike[str],
    *,
    package_roots: Sequence[str | Path] = (),
    xacro_args: dict[str, str] | None = None,
    max_bytes: int = 10_000_000,
    max_depth: int = 64,
    strict: bool = False,
) -> Description:
    """Read a ``.urdf`` file, or expand a ``.xacro`` / ``.urdf.xacro`` file, and parse it.

    Args:
        path: The file.
        package_roots: Folders that hold ROS packages (or are one), for xacro's
            ``$(find pkg)``.
        xacro_args: ``<xacro:arg>`` values, for ``.xacro`` files.
        max_bytes: Largest accepted document [bytes] (the expanded one for xacro).
        max_depth: Deepest accepted element nesting.
        strict: Raise for every defect that is otherwise a warning (see :func:`parse_urdf`).

    Returns:
        The description, with ``source`` set to the path.

    Raises:
        URDFError: The file cannot be read, xacro fails, or the URDF is invalid.
    """
    p = Path(path)
    name = str(p)
    try:
        if p.name.endswith(".xacro"):
            text: str | bytes = expand_xacro(p, package_roots, xacro_args, max_bytes, max_depth)
        else:
            size = p.stat().st_size
            if size > max_bytes:
                raise URDFError(
                    f"document too large: {size} bytes > max_bytes={max_bytes}", file=name
                )
            with open(p, "rb") as f:
                text = f.read(max_bytes + 1)
    except OSError as e:
        raise URDFError(f"cannot read file: {e.strerror or e}", file=name) from None
    roots = tuple(str(Path(r)) for r in package_roots)
    d = replace(_parse(text, name, max_bytes, max_depth, strict), source=name, package_roots=roots)
    _emit(d.warnings)
    return d
