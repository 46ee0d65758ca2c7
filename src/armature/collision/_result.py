"""What collision queries answer: contacts, the first hit along a path, planned paths."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["Contact", "PathHit", "PathResult"]


@dataclass(frozen=True)
class Contact:
    """A pair in contact, or within a query's margin.

    Attributes:
        a, b: The two names (links, or a link and a scene object).
        distance: [m]; ``<= 0`` in contact.
        point_a, point_b: (3,) the closest points on a and b, world frame [m].
    """

    a: str
    b: str
    distance: float
    point_a: NDArray[np.float64]
    point_b: NDArray[np.float64]


@dataclass(frozen=True)
class PathHit:
    """The first colliding configuration along a joint path.

    Attributes:
        q: (dof,) the configuration.
        segment: Index of the path segment (waypoint ``segment`` to ``segment + 1``).
        fraction: How far along the whole path, in [0, 1] (by the largest joint travel).
        a, b: The pair in contact.
    """

    q: NDArray[np.float64]
    segment: int
    fraction: float
    a: str
    b: str


@dataclass(frozen=True)
class PathResult:
    """What :func:`armature.plan_path` found.

    Attributes:
        success: A collision-free path was found.
        q: (M, dof) waypoints, first ``q_start``, last ``q_goal``; (0, dof) on failure.
        reason: Why it failed (``""`` on success): ``"start in collision: a-b"``,
            ``"goal in collision: a-b"``, ``"timeout"``, ``"iterations"``.
        time: [s] the whole call's time: set-up, search and shortcutting (not the
            kernels' compile or load, once a process).
        iterations: Tree extensions tried.
        checks: Configurations checked.
    """

    success: bool
    q: NDArray[np.float64]
    reason: str = ""
    time: float = 0.0
    iterations: int = 0
    checks: int = 0
    length: float = field(default=0.0)

    def __bool__(self) -> bool:
        return self.success
