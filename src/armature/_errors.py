"""The armature exception tree.

Every error armature raises on purpose is an :class:`ArmatureError`; each subclass keeps the
facts of the failure as attributes and builds its message from them::

    ArmatureError
    ├── ModelError              a robot description is wrong
    │   ├── URDFError           file, line, element, attribute
    │   ├── DHError             row, column
    │   └── ConfigError         robot config files (TOML)
    ├── InputError              an argument has the wrong shape, type or value
    │   └── FrameError          an unknown link / frame name (lists the valid ones)
    ├── LimitError              a joint, velocity, acceleration or jerk limit is broken
    │   └── JointLimitError     one joint position outside its range
    ├── UnreachableError        no IK solution / a target outside the workspace
    ├── SingularityError        a motion passes through or too near a singular configuration
    ├── CollisionError          a motion would bring two bodies into contact
    └── BagError                a ROS 2 bag cannot be read as asked: bag, topic, field

Warnings (Python's :mod:`warnings`, never raised unless asked)::

    ArmatureWarning (UserWarning)
    ├── URDFWarning             a URDF defect that does not change the kinematics;
    │                           ``strict=True`` turns it into the same URDFError
    └── GeometryWarning         a visual / collision the viewer or an export cannot draw
                                (a missing or unreadable mesh); the rest is drawn

Errors of the other layers are in this tree too, defined beside their code and exported
from ``armature`` (loaded on first use): ``ControlError`` (``EStopError``,
``ControlTimeoutError``, ``DriverError``) and ``TransformError`` (an ``InputError``) in
:mod:`armature.control`, ``ClusterError`` and ``MapFileError`` in :mod:`armature.reach`.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import partial
from typing import Any

__all__ = [
    "ArmatureError",
    "ArmatureWarning",
    "BagError",
    "CollisionError",
    "ConfigError",
    "DHError",
    "FrameError",
    "GeometryWarning",
    "InputError",
    "JointLimitError",
    "LimitError",
    "ModelError",
    "SingularityError",
    "URDFError",
    "URDFWarning",
    "UnreachableError",
]


class ArmatureError(Exception):
    """Root of every exception armature raises on purpose."""


class ModelError(ArmatureError):
    """A robot description (URDF, DH table, config) is invalid."""


class URDFError(ModelError):
    """A URDF document is malformed or unsafe.

    Attributes:
        reason: What is wrong, in words.
        file: Path of the file, or ``None`` for a string.
        line: 1-based line of the offending element, or ``None`` when unknown.
        element: Tag of the offending element, e.g. ``"joint"``.
        name: The element's ``name`` attribute, when it has one.
        attribute: The offending attribute or child element, when there is one.
    """

    def __init__(
        self,
        reason: str,
        *,
        file: str | None = None,
        line: int | None = None,
        element: str | None = None,
        name: str | None = None,
        attribute: str | None = None,
    ) -> None:
        self.reason = reason
        self.file = file
        self.line = line
        self.element = element
        self.name = name
        self.attribute = attribute
        super().__init__(self._message())

    def __reduce__(self) -> tuple[Any, tuple[()]]:
        # rebuilt from its fields (the default would pass the message as the reason), so
        # a Description's warnings and errors cross process boundaries intact
        return (
            partial(
                URDFError,
                self.reason,
                file=self.file,
                line=self.line,
                element=self.element,
                name=self.name,
                attribute=self.attribute,
            ),
            (),
        )

    def _message(self) -> str:
        where = self.file if self.file is not None else "<string>"
        if self.line is not None:
            where += f":{self.line}"
        parts = [where]
        if self.element is not None:
            el = f"<{self.element}"
            if self.name is not None:
                el += f" name='{self.name}'"
            el += ">"
            parts.append(el)
        if self.attribute is not None:
            parts.append(f"'{self.attribute}'")
        return f"{': '.join(parts)}: {self.reason}"


class ArmatureWarning(UserWarning):
    """Root of every warning armature emits."""


class URDFWarning(ArmatureWarning):
    """A URDF defect that kinematics can live with (bad inertia, geometry, material ...).

    Its message is that of the :class:`URDFError` that ``strict=True`` raises instead,
    followed by what was loaded (``"; kept as written"``, ``"; the visual is ignored"``).

    Attributes:
        reason: What is wrong, in words.
        consequence: What was loaded instead.
        file: Path of the file, or ``None`` for a string.
        line: 1-based line of the offending element, or ``None`` when unknown.
        element: Tag of the top-level element at fault, e.g. ``"link"``.
        name: That element's ``name`` attribute, when it has one.
        attribute: The offending attribute or child element, when there is one.
    """

    def __init__(self, error: URDFError, consequence: str) -> None:
        self.reason = error.reason
        self.consequence = consequence
        self.file = error.file
        self.line = error.line
        self.element = error.element
        self.name = error.name
        self.attribute = error.attribute
        super().__init__(f"{error}; {consequence}")

    def __reduce__(self) -> tuple[Any, tuple[URDFError, str]]:
        return (URDFWarning, (self.as_error(), self.consequence))

    def as_error(self) -> URDFError:
        """The :class:`URDFError` that ``strict=True`` raises for this defect."""
        return URDFError(
            self.reason,
            file=self.file,
            line=self.line,
            element=self.element,
            name=self.name,
            attribute=self.attribute,
        )


class DHError(ModelError):
    """A Denavit-Hartenberg table has a bad entry.

    Attributes:
        reason: What is wrong.
        row: 0-based row (joint) index, or ``None``.
        column: Column name (``"a"``, ``"alpha"``, ``"d"``, ``"theta"``, ``"qlim"``, ...)
            or ``None``.
    """

    def __init__(self, reason: str, *, row: int | None = None, column: str | None = None) -> None:
        self.reason = reason
        self.row = row
        self.column = column
        loc = []
        if row is not None:
            loc.append(f"row {row}")
        if column is not None:
            loc.append(f"column '{column}'")
        prefix = "DH table " + ", ".join(loc) + ": " if loc else "DH table: "
        super().__init__(prefix + reason)


class ConfigError(ModelError):
    """A robot configuration file is invalid.

    Attributes:
        reason: What is wrong.
        file: The file, when known.
        key: The dotted key at fault, when known.
    """

    def __init__(self, reason: str, *, file: str | None = None, key: str | None = None) -> None:
        self.reason = reason
        self.file = file
        self.key = key
        where = file or "<config>"
        if key:
            where += f": '{key}'"
        super().__init__(f"{where}: {reason}")


class InputError(ArmatureError):
    """An argument has the wrong shape, type or value.

    Attributes:
        argument: The parameter name at fault.
        reason: What is wrong.
    """

    def __init__(self, argument: str, reason: str) -> None:
        self.argument = argument
        self.reason = reason
        super().__init__(f"{argument}: {reason}")


class FrameError(InputError):
    """A link or frame name that the robot does not have.

    Attributes:
        frame: The unknown name.
        valid: The names that would have been accepted.
    """

    def __init__(
        self, frame: str, valid: Iterable[str], *, argument: str = "frame", what: str = "link"
    ) -> None:
        self.frame = frame
        self.valid = tuple(valid)
        shown = ", ".join(repr(v) for v in self.valid[:30]) or "none"
        if len(self.valid) > 30:
            shown += f", ... ({len(self.valid)} in all)"
        super().__init__(argument, f"unknown {what} {frame!r}; valid: {shown}")


class LimitError(ArmatureError):
    """A joint, velocity, acceleration or jerk limit would be broken.

    Attributes:
        joint: The joint at fault (or ``None`` when the limit is not per joint).
        quantity: ``"position"``, ``"velocity"``, ``"acceleration"``, ``"jerk"``, ...
        value: The offending value.
        limit: The bound that was broken (a float or a ``(lower, upper)`` pair).
    """

    def __init__(
        self,
        reason: str,
        *,
        joint: str | None = None,
        quantity: str | None = None,
        value: float | None = None,
        limit: object = None,
    ) -> None:
        self.reason = reason
        self.joint = joint
        self.quantity = quantity
        self.value = value
        self.limit = limit
        super().__init__(reason)


class JointLimitError(LimitError):
    """One joint position outside its range.

    Example: ``joint 'panda_joint4' = 0.31 rad outside [-3.07, -0.07]``.
    """

    def __init__(self, *, joint: str, value: float, lower: float, upper: float, unit: str = "rad"):
        self.lower = lower
        self.upper = upper
        super().__init__(
            f"joint '{joint}' = {value:.6g} {unit} outside [{lower:.6g}, {upper:.6g}]",
            joint=joint,
            quantity="position",
            value=value,
            limit=(lower, upper),
        )


class UnreachableError(ArmatureError):
    """No solution exists (or none was found) for a target.

    Attributes:
        reason: Why, in words (``"too far"``, ``"did not converge"`` ...).
        result: The solver's post-mortem data (e.g. an ``IKResult``), when there is one.
        fraction: Path fraction in [0, 1] where a planned motion leaves the workspace.
    """

    def __init__(
        self, reason: str, *, result: object = None, fraction: float | None = None
    ) -> None:
        self.reason = reason
        self.result = result
        self.fraction = fraction
        msg = reason if fraction is None else f"{reason} (at path fraction {fraction:.4f})"
        super().__init__(msg)


class SingularityError(ArmatureError):
    """A motion passes through or too near a singular configuration.

    Attributes:
        reason: What was detected.
        fraction: Path fraction in [0, 1] where it happens, when known.
    """

    def __init__(self, reason: str, *, fraction: float | None = None) -> None:
        self.reason = reason
        self.fraction = fraction
        msg = reason if fraction is None else f"{reason} (at path fraction {fraction:.4f})"
        super().__init__(msg)


class CollisionError(ArmatureError):
    """A motion would bring two bodies into contact (or inside a protective clearance).

    Attributes:
        a, b: The pair: two links, or a link and a scene object (``"<arm>/<link>"`` for
            another arm's link).
        fraction: Path fraction in [0, 1] where it first happens, when known.
        q: The first colliding configuration (dof,), when known.
        reason: What was detected, in words.
    """

    def __init__(
        self,
        reason: str,
        *,
        a: str,
        b: str,
        fraction: float | None = None,
        q: Any = None,
    ) -> None:
        self.reason = reason
        self.a = a
        self.b = b
        self.fraction = fraction
        self.q = q
        where = "" if fraction is None else f" at path fraction {fraction:.4f}"
        pair = f": {a} - {b}" if a or b else ""  # a plan that timed out names no pair
        super().__init__(f"{reason}{pair}{where}")

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild_collision, (self.reason, self.a, self.b, self.fraction, self.q))


def _rebuild_collision(reason: str, a: str, b: str, fraction: Any, q: Any) -> CollisionError:
    return CollisionError(reason, a=a, b=b, fraction=fraction, q=q)


class BagError(ArmatureError):
    """A ROS 2 bag cannot be read (or written) as asked (:mod:`armature.ros`).

    Attributes:
        bag: The bag's folder or file.
        reason: What is wrong, in words.
        topic: The topic at fault, when there is one.
        field: The message field at fault (``"joint_names"``, ``"points"``), when there is one.
    """

    def __init__(
        self, bag: str, reason: str, *, topic: str | None = None, field: str | None = None
    ) -> None:
        self.bag = str(bag)
        self.reason = reason
        self.topic = topic
        self.field = field
        where = self.bag
        if topic is not None:
            where += f": topic {topic!r}"
        if field is not None:
            where += f", field {field!r}"
        super().__init__(f"{where}: {reason}")

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild_bag, (self.bag, self.reason, self.topic, self.field))


def _rebuild_bag(bag: str, reason: str, topic: str | None, field: str | None) -> BagError:
    return BagError(bag, reason, topic=topic, field=field)


class GeometryWarning(ArmatureWarning):
    """A piece of geometry could not be drawn; the rest of the robot still is.

    Attributes:
        reason: What is wrong, in words.
        file: The URDF file, or ``None`` for a robot parsed from a string.
        link: The link the geometry belongs to.
        uri: The mesh URI as written in the URDF, when a mesh is at fault.
        consequence: What is drawn instead.
    """

    def __init__(
        self,
        reason: str,
        *,
        file: str | None,
        link: str,
        uri: str | None = None,
        consequence: str = "left out",
    ) -> None:
        self.reason = reason
        self.file = file
        self.link = link
        self.uri = uri
        self.consequence = consequence
        where = file if file is not None else "<string>"
        what = f"link '{link}'" + ("" if uri is None else f" mesh {uri!r}")
        super().__init__(f"{where}: {what}: {reason}; {consequence}")

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild_warning, (self.reason, self.file, self.link, self.uri, self.consequence))


def _rebuild_warning(
    reason: str, file: str | None, link: str, uri: str | None, consequence: str
) -> GeometryWarning:
    return GeometryWarning(reason, file=file, link=link, uri=uri, consequence=consequence)
