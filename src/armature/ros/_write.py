"""``Trajectory.to_rosbag``: a planned trajectory as a bag that Foxglove and rviz play."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from armature._errors import InputError
from armature.ros._messages import ArmFrames, Msgs, matrix_to_quat, stamp_ns

if TYPE_CHECKING:
    from armature.model import Robot
    from armature.trajectory import Trajectory

__all__ = ["write_trajectory"]


def write_trajectory(
    traj: Trajectory,
    path: str | os.PathLike[str],
    robot: Robot,
    *,
    topic: str | None = None,
    hz: float = 100.0,
) -> Path:
    """Write ``traj`` as a rosbag2 folder (MCAP) and return its path.

    The bag holds the trajectory on ``topic`` (``trajectory_msgs/msg/JointTrajectory``,
    sampled at ``hz``, at time 0; default ``/<robot>/planned_trajectory``) and, so that a
    player shows the robot moving along it, ``/<robot>/robot_description`` (latched),
    ``/tf_static``, and at ``hz`` ``/<robot>/joint_states`` and ``/tf`` of the samples.

    Raises:
        InputError: The trajectory's joints are not the robot's, or ``hz`` not positive.
        BagError: The folder exists already or cannot be written.
    """
    from armature.ros._bag import BagWriter

    if tuple(traj.joint_names) != tuple(robot.joint_names):
        raise InputError(
            "robot",
            f"the trajectory's joints {list(traj.joint_names)} are not {robot.name!r}'s "
            f"{list(robot.joint_names)}",
        )
    if not (isinstance(hz, int | float) and np.isfinite(hz) and hz > 0):
        raise InputError("hz", f"must be a positive rate [Hz], not {hz!r}")
    name = robot.name
    topic = f"/{name}/planned_trajectory" if topic is None else topic
    if not isinstance(topic, str) or not topic.startswith("/"):
        raise InputError("topic", f"must be an absolute topic name ('/...'), not {topic!r}")
    t, q, qd, qdd = traj.at_rate(hz)
    m = Msgs()
    frames = ArmFrames(robot, name, np.eye(4), np.eye(4))
    bag = BagWriter(path)
    try:
        names = list(robot.joint_names)
        bag.write(
            f"/{name}/robot_description",
            "std_msgs/msg/String",
            0,
            m.string(frames.urdf),
            latched=True,
        )
        static = [m.transform(0, p, c, T, matrix_to_quat(T[:3, :3])) for p, c, T in frames.static]
        bag.write("/tf_static", "tf2_msgs/msg/TFMessage", 0, m.tf(static), latched=True)
        bag.write(
            topic, "trajectory_msgs/msg/JointTrajectory", 0, m.trajectory(0, names, t, q, qd, qdd)
        )
        moving = frames.moving_transforms(q)
        quats = [matrix_to_quat(Ts[:, :3, :3]) for _, _, Ts in moving]
        for k in range(t.size):
            ns = stamp_ns(t[k])
            bag.write(
                f"/{name}/joint_states",
                "sensor_msgs/msg/JointState",
                ns,
                m.joint_state(ns, names, q[k], qd[k]),
            )
            items = [
                m.transform(ns, p, c, Ts[k], quats[i][k]) for i, (p, c, Ts) in enumerate(moving)
            ]
            bag.write("/tf", "tf2_msgs/msg/TFMessage", ns, m.tf(items))
    finally:
        bag.close()
    return Path(path)
