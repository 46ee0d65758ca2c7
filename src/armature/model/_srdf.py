"""SRDF files (MoveIt's semantic robot description): the named joint configurations.

Real robots ship their ``home`` / ``ready`` poses as SRDF ``group_state`` elements::

    <robot name="panda">
      <virtual_joint name="fixed_base" type="fixed" parent_frame="world" child_link="panda_link0"/>
      <group_state name="ready" group="arm">
        <joint name="panda_joint1" value="0"/>
        <joint name="panda_joint4" value="-2.356"/>
      </group_state>
    </robot>

``group_state`` (and ``virtual_joint``, whose names a state may use) and
``disable_collisions`` (the pairs a collision scene skips) are read; groups and end
effectors are MoveIt's business. The file is read with the same safe,
bounded XML parser as URDF files. A joint that neither the URDF nor a ``virtual_joint`` has
is an error naming the SRDF file and line.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from armature._errors import URDFError
from armature.model._description import Description, readonly
from armature.model._xml import parse_xml

__all__ = ["SRDF", "GroupState", "load_srdf", "parse_srdf"]

_MAX_BYTES = 10_000_000


@dataclass(frozen=True, slots=True)
class GroupState:
    """One ``group_state``: joint values [rad | m] (read-only, one entry per DOF) by joint.

    Attributes:
        name: The configuration's name (``"home"``, ``"ready"`` ...).
        group: The planning group it is for.
        joints: ``(joint name, values)`` pairs in file order.
        lines: The line of each joint's element, in the same order.
        line: The line of the ``group_state`` element.
    """

    name: str
    group: str
    joints: tuple[tuple[str, NDArray[np.float64]], ...]
    lines: tuple[int, ...] = ()
    line: int | None = None


@dataclass(frozen=True, slots=True)
class SRDF:
    """The parts of an SRDF file armature uses.

    Attributes:
        name: The robot name it declares.
        group_states: Its ``group_state`` elements, in file order.
        virtual_joints: Names of its ``virtual_joint`` elements (not in the URDF).
        source: The file, or ``None`` for a string.
    """

    name: str
    group_states: tuple[GroupState, ...] = ()
    virtual_joints: tuple[str, ...] = ()
    source: str | None = None
    disabled_collisions: tuple[tuple[str, str, str, int], ...] = ()

    def check_links(self, desc: Description) -> None:
        """Check that every ``disable_collisions`` link is a link of ``desc``.

        Raises:
            URDFError: A pair names an unknown link (names the SRDF file and line).
        """
        known = {lk.name for lk in desc.links}
        for a, b, _, line in self.disabled_collisions:
            for attr, name in (("link1", a), ("link2", b)):
                if name not in known:
                    raise URDFError(
                        f"unknown link '{name}': robot '{desc.name}' has no such link",
                        file=self.source,
                        line=line,
                        element="disable_collisions",
                        attribute=attr,
                    )

    def check_joints(self, desc: Description) -> None:
        """Check that every joint a state names is in ``desc`` (or is a virtual joint).

        Raises:
            URDFError: A state names an unknown joint (names the SRDF file and line).
        """
        known = {j.name for j in desc.joints} | set(self.virtual_joints)
        for gs in self.group_states:
            for (jn, _), line in zip(gs.joints, gs.lines, strict=True):
                if jn not in known:
                    raise URDFError(
                        f"unknown joint '{jn}': neither robot '{desc.name}' nor a"
                        " <virtual_joint> of this file has it",
                        file=self.source,
                        line=line,
                        element="group_state",
                        name=gs.name,
                        attribute="joint/@name",
                    )


def _number_list(text: str, file: str | None, line: int, where: str) -> NDArray[np.float64]:
    from armature.model._urdf_parse import _NUM

    toks = text.split()
    if not toks or not all(_NUM.fullmatch(t) for t in toks):
        raise URDFError(
            f"'value' must be one or more numbers, got {text[:40]!r}",
            file=file,
            line=line,
            element="group_state",
            name=where,
            attribute="joint/@value",
        )
    vals = readonly([float(t) for t in toks])
    if not np.all(np.isfinite(vals)):
        raise URDFError(
            "'value' overflows a float",
            file=file,
            line=line,
            element="group_state",
            name=where,
            attribute="joint/@value",
        )
    return vals


def parse_srdf(text: str | bytes, *, file: str | None = None) -> SRDF:
    """Parse SRDF text.

    Args:
        text: The SRDF XML, as text or bytes.
        file: A file name for error messages, or ``None``.

    Returns:
        Its group states and virtual joint names.

    Raises:
        URDFError: The XML is unsafe or malformed, or a ``group_state`` lacks a name, a
            joint name or a numeric value, or gives one joint twice.
    """
    root = parse_xml(text, file=file, max_bytes=_MAX_BYTES, max_depth=32)
    if root.tag != "robot":
        raise URDFError(f"root element is <{root.qname[:40]}>, not <robot>", file=file, line=1)
    states = []
    virtual = []
    disabled: list[tuple[str, str, str, int]] = []
    for c in root.children:
        if c.tag == "virtual_joint" and c.get("name"):
            virtual.append(c.get("name") or "")
        if c.tag == "disable_collisions":
            a, b = c.get("link1"), c.get("link2")
            if not a or not b:
                raise URDFError(
                    f"<disable_collisions> needs '{'link1' if not a else 'link2'}'",
                    file=file,
                    line=c.line,
                    element="disable_collisions",
                )
            disabled.append((a, b, c.get("reason") or "", c.line))
        if c.tag != "group_state":
            continue
        name = c.get("name")
        if not name:
            raise URDFError(
                "group_state without a 'name'", file=file, line=c.line, element="group_state"
            )
        joints: list[tuple[str, NDArray[np.float64]]] = []
        lines: list[int] = []
        for j in c.find_all("joint"):
            jn, value = j.get("name"), j.get("value")
            if not jn or value is None:
                missing = "name" if not jn else "value"
                raise URDFError(
                    f"<joint> needs '{missing}'",
                    file=file,
                    line=j.line,
                    element="group_state",
                    name=name,
                    attribute=f"joint/@{missing}",
                )
            if jn in (k for k, _ in joints):
                raise URDFError(
                    f"joint '{jn}' given twice",
                    file=file,
                    line=j.line,
                    element="group_state",
                    name=name,
                    attribute="joint/@name",
                )
            joints.append((jn, _number_list(value, file, j.line, name)))
            lines.append(j.line)
        states.append(GroupState(name, c.get("group") or "", tuple(joints), tuple(lines), c.line))
    return SRDF(root.get("name") or "", tuple(states), tuple(virtual), file, tuple(disabled))


def load_srdf(path: str | os.PathLike[str]) -> SRDF:
    """Read and parse an SRDF file (see :func:`parse_srdf`).

    Raises:
        URDFError: The file cannot be read, is too large, or is malformed.
    """
    p = Path(path)
    try:
        if p.stat().st_size > _MAX_BYTES:
            raise URDFError(f"document too large: > max_bytes={_MAX_BYTES}", file=str(p))
        data = p.read_bytes()
    except OSError as e:
        raise URDFError(f"cannot read file: {e.strerror or e}", file=str(p)) from None
    return parse_srdf(data, file=str(p))
