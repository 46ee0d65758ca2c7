"""Forward kinematics, Jacobians and manipulability: compiled kernels and their faces."""

from armature.kinematics._fk import as_q, fk, fk_all, fk_link
from armature.kinematics._jacobian import (
    condition_number,
    is_singular,
    jacobian,
    jacobian_and_pose,
    jacobian_tool,
    manipulability,
)

__all__ = [
    "as_q",
    "condition_number",
    "fk",
    "fk_all",
    "fk_link",
    "is_singular",
    "jacobian",
    "jacobian_and_pose",
    "jacobian_tool",
    "manipulability",
]
