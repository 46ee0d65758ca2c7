"""Trajectories: a jerk-limited joint motion through via points, and a straight Cartesian line."""

from __future__ import annotations

import numpy as np

import armature as am


def main() -> None:
    robot = am.models.panda()  # velocity, acceleration and jerk limits from Franka's data sheet
    q0 = robot.named_positions["ready"]
    q1 = q0 + np.array([0.5, 0.2, -0.3, 0.4, 0.2, -0.3, 0.5])
    q2 = q0 + np.array([-0.4, 0.3, 0.2, 0.3, -0.3, 0.2, -0.5])

    traj = am.plan_joint(robot, [q0, q1, q2], profile="jerk")
    t, Q, Qd, Qdd = traj.at_rate(1000)
    print(f"via-point motion: {traj.duration:.3f} s, {len(t)} samples at 1 kHz")
    print("peak |qd| / vmax:", np.round(np.abs(Qd).max(axis=0) / robot.velocity_limits, 3))
    print("peak |qdd| / amax:", np.round(np.abs(Qdd).max(axis=0) / robot.acceleration_limits, 3))

    # straight line of the tool, 20 cm along x, orientation held
    T0 = robot.fk(q0)
    T1 = T0.copy()
    T1[0, 3] += 0.2
    line = am.plan_cartesian(robot, T0, T1, q0, v_max=0.25, a_max=1.0)
    _, Ql, _, _ = line.at_rate(250)
    dev = np.abs(robot.fk(Ql)[:, 1:3, 3] - T0[1:3, 3]).max()
    print(f"Cartesian line: {line.duration:.3f} s, max deviation from the line {dev:.1e} m")

    msg = traj.to_joint_trajectory_msg()
    print("JointTrajectory:", len(msg["points"]), "points for", msg["joint_names"][:2], "...")
    traj.plot("trajectory.png")
    print("plot written to trajectory.png")


if __name__ == "__main__":
    main()
