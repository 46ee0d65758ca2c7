"""ROS 2 without ROS: runs and trajectories as ROS 2 bags (rosbag2 + MCAP), read back.

``Controller(..., record="run")`` (or ``armature run prog.py --record run``) records the
whole run as a bag that Foxglove, rviz and ``ros2 bag play`` play (topics in
:mod:`armature.ros._recorder`); :meth:`Trajectory.to_rosbag` writes a planned trajectory;
:func:`read_trajectory` and :func:`read_log` read them — and bags of other tools — back::

    with am.Controller(rate=500, clock="sim", record="run") as ctl:
        arm = ctl.attach(am.models.puma560(), name="puma")
        arm.movej(q); arm.wait()
    traj = am.ros.read_trajectory("run", "/puma/planned_trajectory", robot)
    log = am.ros.read_log("run", "puma")

Writing and reading use ``rosbags`` (pure Python, the ``ros`` extra); nothing here imports
it before it is used, so the control loop's process, which imports the recorder's tap,
does not load it.
"""

from __future__ import annotations

from armature._errors import BagError
from armature.ros._read import read_log, read_trajectory, topics
from armature.ros._write import write_trajectory

__all__ = ["BagError", "read_log", "read_trajectory", "topics", "write_trajectory"]
