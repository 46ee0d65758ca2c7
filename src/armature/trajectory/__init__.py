"""Trajectory planning: time scalings, via points, time-optimal paths, Cartesian motions.

Every planner returns a :class:`Trajectory` (piecewise polynomials in time, sampled
vectorised) that has been checked against the robot's position, velocity, acceleration and
(where given) jerk limits, its mimic joints' limits and its URDF soft limits::

    traj = plan_joint(robot, q_start, q_goal, profile="jerk")
    planner = JointPlanner(robot, "jerk")  # limits resolved once, then planner.plan(q0, q1)
    path = CartesianPath.line(T_start, T_goal)    # or .arc(...), .waypoints([...], blend=)
    traj = plan_cartesian_path(robot, path, q_start, limits=CartesianLimits(v_max=0.2))
    q, qd, qdd = traj.sample(t)            # t scalar or array
    t, q, qd, qdd = traj.at_rate(1000)      # 1 kHz control loop samples

Dependencies: ``ruckig`` (jerk-limited profiles, community edition, MIT) and ``scipy`` (the
path's cubic spline); TOPP-RA is armature's own compiled kernel (toppra's algorithm, tested
against toppra); ``matplotlib`` for plots (the ``plot`` extra).
"""

from __future__ import annotations

from armature.trajectory._cartesian import CartesianLimits, plan_cartesian_path
from armature.trajectory._cartesian_moves import plan_arc, plan_cartesian, plan_cartesian_waypoints
from armature.trajectory._cartesian_path import CartesianPath
from armature.trajectory._export import to_csv, to_dict, to_joint_trajectory_msg, to_json
from armature.trajectory._joint import PROFILES, plan_joint
from armature.trajectory._limits import check_trajectory, resolve_limits
from armature.trajectory._planner import JointPlanner
from armature.trajectory._plot import plot, plot_path_3d
from armature.trajectory._profiles import (
    cubic_coefficients,
    lspb_coefficients,
    min_time_cubic,
    min_time_jerk,
    min_time_quintic,
    min_time_trapezoid,
    quintic_coefficients,
)
from armature.trajectory._toppra import plan_path
from armature.trajectory._trajectory import Limits, Trajectory, concatenate

__all__ = [
    "PROFILES",
    "CartesianLimits",
    "CartesianPath",
    "JointPlanner",
    "Limits",
    "Trajectory",
    "check_trajectory",
    "concatenate",
    "cubic_coefficients",
    "lspb_coefficients",
    "min_time_cubic",
    "min_time_jerk",
    "min_time_quintic",
    "min_time_trapezoid",
    "plan_arc",
    "plan_cartesian",
    "plan_cartesian_path",
    "plan_cartesian_waypoints",
    "plan_joint",
    "plan_path",
    "plot",
    "plot_path_3d",
    "quintic_coefficients",
    "resolve_limits",
    "to_csv",
    "to_dict",
    "to_joint_trajectory_msg",
    "to_json",
]
