"""The robot description: links and joints as a URDF holds them, whatever the source.

A :class:`Description` is what the URDF parser returns, what the DH builder produces and
what the URDF writer consumes. It is plain data (frozen dataclasses, read-only arrays); the
compiled form that the kernels use is built from it by ``armature.model._compile``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:  # the typed elements import ``readonly`` from here
    from armature._errors import URDFWarning
    from armature.model._model_state import ModelState
    from armature.model._sensors import Sensor
    from armature.model._transmissions import Transmission

__all__ = [
    "Box",
    "Calibration",
    "Capsule",
    "Collision",
    "Cylinder",
    "Description",
    "Dynamics",
    "Geometry",
    "Inertial",
    "Joint",
    "JointLimits",
    "Link",
    "Material",
    "Mesh",
    "Mimic",
    "SafetyController",
    "Sphere",
    "Visual",
    "readonly",
]

JointType = Literal["revolute", "continuous", "prismatic", "fixed", "floating", "planar"]
JOINT_TYPES: tuple[str, ...] = (
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
)

_EYE4 = np.eye(4)
_EYE4.setflags(write=False)
_X = np.array([1.0, 0.0, 0.0])
_X.setflags(write=False)


def readonly(a: object, shape: tuple[int, ...] | None = None) -> NDArray[np.float64]:
    """A read-only float64 copy of ``a`` (optionally reshaped)."""
    arr = np.array(a, dtype=np.float64)
    if shape is not None:
        arr = arr.reshape(shape)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, slots=True)
class JointLimits:
    """Limits of one joint [rad | m, rad/s | m/s, rad/s² | m/s², rad/s³ | m/s³, N·m | N].

    Unbounded quantities are ``±inf`` (a continuous joint has ``lower=-inf, upper=inf``).
    """

    lower: float = -np.inf
    upper: float = np.inf
    effort: float = np.inf
    velocity: float = np.inf
    acceleration: float = np.inf
    jerk: float = np.inf


@dataclass(frozen=True, slots=True)
class Mimic:
    """``q_this = multiplier * q[joint] + offset``."""

    joint: str
    multiplier: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True, slots=True)
class SafetyController:
    """URDF ``<safety_controller>``: soft limits and the gains that enforce them."""

    k_velocity: float
    k_position: float = 0.0
    soft_lower_limit: float = 0.0
    soft_upper_limit: float = 0.0


@dataclass(frozen=True, slots=True)
class Dynamics:
    """URDF ``<dynamics>``: damping [N·s/m | N·m·s/rad] and friction [N | N·m]."""

    damping: float = 0.0
    friction: float = 0.0


@dataclass(frozen=True, slots=True)
class Calibration:
    """URDF ``<calibration>``: reference positions of the rising / falling edges, or None."""

    rising: float | None = None
    falling: float | None = None


@dataclass(frozen=True, slots=True)
class Joint:
    """One joint: the pose of its frame in the parent link, and its motion.

    Attributes:
        name: Joint name.
        type: One of ``revolute, continuous, prismatic, fixed, floating, planar``.
        parent: Parent link name.
        child: Child link name.
        origin: ``T_parent_joint``, shape (4, 4), read-only.
        axis: Unit axis in the joint frame, shape (3,), read-only (planar: the plane normal).
        limits: Limits, or ``None`` where the file gave none.
        mimic: Mimic coupling, or ``None``.
        dynamics: ``<dynamics>`` or ``None``.
        calibration: ``<calibration>`` or ``None``.
        safety: ``<safety_controller>`` or ``None``.
        line: Source line in the URDF, when parsed from one.
    """

    name: str
    type: str
    parent: str
    child: str
    origin: NDArray[np.float64] = field(default_factory=lambda: _EYE4)
    axis: NDArray[np.float64] = field(default_factory=lambda: _X)
    limits: JointLimits | None = None
    mimic: Mimic | None = None
    dynamics: Dynamics | None = None
    calibration: Calibration | None = None
    safety: SafetyController | None = None
    line: int | None = None

    @property
    def movable(self) -> bool:
        """True for every type but ``fixed``."""
        return self.type != "fixed"


@dataclass(frozen=True, slots=True)
class Box:
    """Box geometry; ``size`` (x, y, z) [m]."""

    size: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class Cylinder:
    """Cylinder along z, centred on its origin [m]."""

    radius: float
    length: float


@dataclass(frozen=True, slots=True)
class Capsule:
    """URDF 1.1 capsule: a cylinder with hemispherical caps, along z [m]."""

    radius: float
    length: float


@dataclass(frozen=True, slots=True)
class Sphere:
    """Sphere centred on its origin [m]."""

    radius: float


@dataclass(frozen=True, slots=True)
class Mesh:
    """Mesh by URI (as written in the file) with a per-axis scale."""

    filename: str
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)


Geometry = Box | Cylinder | Capsule | Sphere | Mesh


@dataclass(frozen=True, slots=True)
class Material:
    """A material: RGBA colour in [0, 1] and/or a texture file name."""

    name: str | None = None
    color: tuple[float, float, float, float] | None = None
    texture: str | None = None


@dataclass(frozen=True, slots=True)
class Visual:
    """One ``<visual>`` of a link."""

    geometry: Geometry
    origin: NDArray[np.float64] = field(default_factory=lambda: _EYE4)
    material: Material | None = None
    name: str | None = None


@dataclass(frozen=True, slots=True)
class Collision:
    """One ``<collision>`` of a link."""

    geometry: Geometry
    origin: NDArray[np.float64] = field(default_factory=lambda: _EYE4)
    name: str | None = None


@dataclass(frozen=True, slots=True)
class Inertial:
    """Mass [kg], centre-of-mass frame and inertia about it [kg·m²], shape (3, 3)."""

    mass: float
    origin: NDArray[np.float64] = field(default_factory=lambda: _EYE4)
    inertia: NDArray[np.float64] = field(default_factory=lambda: readonly(np.zeros((3, 3))))


@dataclass(frozen=True, slots=True)
class Link:
    """One link with its inertial, visual and collision elements."""

    name: str
    inertial: Inertial | None = None
    visuals: tuple[Visual, ...] = ()
    collisions: tuple[Collision, ...] = ()
    line: int | None = None


@dataclass(frozen=True, slots=True)
class Description:
    """A whole robot description, as a URDF file holds it.

    Attributes:
        name: Robot name.
        links: Links, in file order.
        joints: Joints, in file order.
        materials: Robot-level materials.
        transmissions: ``<transmission>`` elements, typed (old and ros_control formats).
        extras: Any other top-level elements (``<gazebo>`` with its own ``<sensor>`` blocks,
            unknown tags, and sensors / transmissions / model states that could not be
            read) as raw XML strings.
        version: URDF version string (``"1.0"``, ``"1.1"``, ``"1.2"``).
        source: The file it came from, or ``None``.
        sensors: Top-level ``<sensor>`` elements, typed.
        model_states: ``<model_state>`` elements, typed (also named configurations).
        warnings: The defects the parser let through (see ``URDFWarning``); not compared.
        package_roots: The folders ``package://`` URIs were resolved in when it was read
            (its meshes are found there later); not compared.
    """

    name: str
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]
    materials: tuple[Material, ...] = ()
    transmissions: tuple[Transmission, ...] = ()
    extras: tuple[str, ...] = ()
    version: str = "1.0"
    source: str | None = None
    sensors: tuple[Sensor, ...] = ()
    model_states: tuple[ModelState, ...] = ()
    warnings: tuple[URDFWarning, ...] = field(default=(), compare=False)
    package_roots: tuple[str, ...] = field(default=(), compare=False)
