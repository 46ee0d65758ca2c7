"""URDF writer: a :class:`Description` back to URDF XML text.

Floats are written with ``repr`` (the shortest text that reads back to the same double), so
``parse_urdf(write_urdf(d))`` equals ``d``: scalars exactly, origins to rounding (an origin
is written as ``xyz`` + ``rpy`` and rebuilt from them). Sensors, transmissions (each in its own
format) and model states are written from their typed form; extras are raw XML, verbatim.

The version written is the description's, raised where a feature needs it (``capsule`` and
nothing else needs 1.1; finite ``acceleration`` / ``jerk`` limits need 1.2). A revolute or
prismatic joint without limits gets an unbounded ``<limit>`` (``±inf``, which the reader
accepts), since URDF requires the element. An unbounded (infinite) ``effort`` or
``velocity``, which URDF requires, is written ``0`` — how URDF says "not given", and how the
reader (and ROS tools) read it back — and an unbounded ``acceleration`` or ``jerk`` is left
out, so a round trip keeps "no limit" with no stand-in number (float max) that other readers
would take for a real limit.
"""

from __future__ import annotations

import math

import numpy as np

from armature._errors import URDFError
from armature.model._description import (
    Box,
    Capsule,
    Cylinder,
    Description,
    Geometry,
    Joint,
    Link,
    Material,
    Mesh,
    Sphere,
)
from armature.model._model_state import write_model_state
from armature.model._sensors import write_sensor
from armature.model._transmissions import write_transmission
from armature.model._urdf_format import fmt_attr as _a
from armature.model._urdf_format import fmt_float as _f
from armature.model._urdf_format import fmt_floats as _fs
from armature.model._urdf_format import fmt_origin as _origin
from armature.model._urdf_format import matrix_to_rpy

__all__ = ["matrix_to_rpy", "write_urdf"]


def _geometry(g: Geometry, ind: str) -> str:
    if isinstance(g, Box):
        s = f'<box size="{_fs(g.size)}"/>'
    elif isinstance(g, Cylinder):
        s = f'<cylinder radius="{_f(g.radius)}" length="{_f(g.length)}"/>'
    elif isinstance(g, Capsule):
        s = f'<capsule radius="{_f(g.radius)}" length="{_f(g.length)}"/>'
    elif isinstance(g, Sphere):
        s = f'<sphere radius="{_f(g.radius)}"/>'
    elif isinstance(g, Mesh):
        scale = "" if tuple(g.scale) == (1.0, 1.0, 1.0) else f' scale="{_fs(g.scale)}"'
        s = f'<mesh filename="{_a(g.filename)}"{scale}/>'
    else:
        raise URDFError(f"cannot write geometry of type {type(g).__name__}")
    return f"{ind}<geometry>\n{ind}  {s}\n{ind}</geometry>\n"


def _material(m: Material, ind: str, globals_: dict[str, Material]) -> str:
    name = "" if m.name is None else f' name="{_a(m.name)}"'
    if m.name and globals_.get(m.name) == m:
        return f"{ind}<material{name}/>\n"  # a reference to the robot-level one
    body = ""
    if m.color is not None:
        body += f'{ind}  <color rgba="{_fs(m.color)}"/>\n'
    if m.texture is not None:
        body += f'{ind}  <texture filename="{_a(m.texture)}"/>\n'
    return f"{ind}<material{name}>\n{body}{ind}</material>\n"


def _link(lk: Link, globals_: dict[str, Material]) -> str:
    out = [f'  <link name="{_a(lk.name)}">\n']
    if lk.inertial is not None:
        i = np.asarray(lk.inertial.inertia)
        out.append("    <inertial>\n")
        out.append(_origin(lk.inertial.origin, "      "))
        out.append(f'      <mass value="{_f(lk.inertial.mass)}"/>\n')
        out.append(
            f'      <inertia ixx="{_f(i[0, 0])}" ixy="{_f(i[0, 1])}" ixz="{_f(i[0, 2])}"'
            f' iyy="{_f(i[1, 1])}" iyz="{_f(i[1, 2])}" izz="{_f(i[2, 2])}"/>\n'
        )
        out.append("    </inertial>\n")
    for v in lk.visuals:
        name = "" if v.name is None else f' name="{_a(v.name)}"'
        out.append(f"    <visual{name}>\n")
        out.append(_origin(v.origin, "      "))
        out.append(_geometry(v.geometry, "      "))
        if v.material is not None:
            out.append(_material(v.material, "      ", globals_))
        out.append("    </visual>\n")
    for c in lk.collisions:
        name = "" if c.name is None else f' name="{_a(c.name)}"'
        out.append(f"    <collision{name}>\n")
        out.append(_origin(c.origin, "      "))
        out.append(_geometry(c.geometry, "      "))
        out.append("    </collision>\n")
    if len(out) == 1:
        return f'  <link name="{_a(lk.name)}"/>\n'
    out.append("  </link>\n")
    return "".join(out)


def _joint(j: Joint) -> str:
    out = [f'  <joint name="{_a(j.name)}" type="{_a(j.type)}">\n']
    out.append(f'    <parent link="{_a(j.parent)}"/>\n')
    out.append(f'    <child link="{_a(j.child)}"/>\n')
    out.append(_origin(j.origin, "    "))
    axis = np.asarray(j.axis, dtype=np.float64)
    if j.type != "floating" and not np.array_equal(axis, [1.0, 0.0, 0.0]):
        out.append(f'    <axis xyz="{_fs(axis)}"/>\n')
    lim = j.limits
    if lim is None and j.type in ("revolute", "prismatic"):
        out.append('    <limit lower="-inf" upper="inf" effort="0" velocity="0"/>\n')
    elif lim is not None:
        s = "    <limit"
        if j.type != "continuous":
            s += f' lower="{_f(lim.lower)}" upper="{_f(lim.upper)}"'
        # URDF requires effort and velocity and says "not given" with 0 (as ROS tools
        # and armature read it); the optional acceleration and jerk are left out
        for k in ("effort", "velocity"):
            v = getattr(lim, k)
            s += f' {k}="{"0" if math.isinf(v) else _f(v)}"'
        for k in ("acceleration", "jerk"):
            v = getattr(lim, k)
            if not math.isinf(v):
                s += f' {k}="{_f(v)}"'
        out.append(s + "/>\n")
    if j.dynamics is not None:
        d = j.dynamics
        out.append(f'    <dynamics damping="{_f(d.damping)}" friction="{_f(d.friction)}"/>\n')
    if j.calibration is not None:
        c = j.calibration
        s = "    <calibration"
        if c.rising is not None:
            s += f' rising="{_f(c.rising)}"'
        if c.falling is not None:
            s += f' falling="{_f(c.falling)}"'
        out.append(s + "/>\n")
    if j.mimic is not None:
        m = j.mimic
        out.append(
            f'    <mimic joint="{_a(m.joint)}" multiplier="{_f(m.multiplier)}"'
            f' offset="{_f(m.offset)}"/>\n'
        )
    if j.safety is not None:
        s_ = j.safety
        out.append(
            f'    <safety_controller k_velocity="{_f(s_.k_velocity)}"'
            f' k_position="{_f(s_.k_position)}" soft_lower_limit="{_f(s_.soft_lower_limit)}"'
            f' soft_upper_limit="{_f(s_.soft_upper_limit)}"/>\n'
        )
    out.append("  </joint>\n")
    return "".join(out)


def _needed_version(desc: Description) -> str:
    need = (1, 0)
    for lk in desc.links:
        for g in [v.geometry for v in lk.visuals] + [c.geometry for c in lk.collisions]:
            if isinstance(g, Capsule):
                need = max(need, (1, 1))
    for j in desc.joints:
        if j.limits is not None and not (
            math.isinf(j.limits.acceleration) and math.isinf(j.limits.jerk)
        ):
            need = max(need, (1, 2))
    try:
        major, minor = (int(p) for p in desc.version.split("."))
    except ValueError:
        raise URDFError(f"bad description version {desc.version!r}") from None
    have = max((major, minor), need)
    return f"{have[0]}.{have[1]}"


def write_urdf(desc: Description) -> str:
    """Write a description as URDF XML text.

    Args:
        desc: The description (from :func:`parse_urdf`, the DH builder, ...).

    Returns:
        The URDF document. ``parse_urdf`` of it equals ``desc`` (line numbers and
        ``source`` aside; origins to floating-point rounding).

    Raises:
        URDFError: The description holds something URDF cannot say (an unknown geometry
            type, a non-finite origin, a malformed version string).
    """
    globals_ = {m.name: m for m in desc.materials if m.name is not None}
    version = _needed_version(desc)
    out = ['<?xml version="1.0"?>\n', f'<robot name="{_a(desc.name)}" version="{version}">\n']
    for m in desc.materials:
        out.append(_material(m, "  ", {}))
    out.extend(_link(lk, globals_) for lk in desc.links)
    out.extend(_joint(j) for j in desc.joints)
    out.extend(write_transmission(t) for t in desc.transmissions)
    out.extend(write_sensor(sn) for sn in desc.sensors)
    out.extend(write_model_state(m) for m in desc.model_states)
    out.extend(f"  {raw}\n" for raw in desc.extras)
    out.append("</robot>\n")
    return "".join(out)
