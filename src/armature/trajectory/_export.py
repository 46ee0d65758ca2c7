"""Export: plain dicts, JSON, CSV, and the shape of ROS ``trajectory_msgs/JointTrajectory``."""

from __future__ import annotations

import csv
import io
import json
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from armature.trajectory._trajectory import Trajectory

__all__ = ["to_csv", "to_dict", "to_joint_trajectory_msg", "to_json"]


def to_dict(traj: Trajectory, hz: float = 100.0) -> dict[str, Any]:
    """Samples at a fixed rate as plain Python lists.

    Args:
        traj: The trajectory.
        hz: Sample rate [Hz].

    Returns:
        ``{"joint_names", "profile", "duration", "rate_hz", "t", "positions",
        "velocities", "accelerations"}``; the arrays are lists of shape (N,) or (N, dof).

    Raises:
        InputError: ``hz`` is not positive.
    """
    t, q, qd, qdd = traj.at_rate(hz)
    return {
        "joint_names": list(traj.joint_names),
        "profile": traj.profile,
        "duration": traj.duration,
        "rate_hz": float(hz),
        "t": t.tolist(),
        "positions": q.tolist(),
        "velocities": qd.tolist(),
        "accelerations": qdd.tolist(),
    }


def to_json(traj: Trajectory, path: str | None = None, *, hz: float = 100.0) -> str:
    """JSON text of :func:`to_dict` (full float precision), written to ``path`` if given."""
    text = json.dumps(to_dict(traj, hz))
    if path is not None:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
    return text


def to_csv(traj: Trajectory, path: str | None = None, *, hz: float = 100.0) -> str:
    """CSV text with a header ``t, q_<joint>..., qd_<joint>..., qdd_<joint>...``.

    Args:
        traj: The trajectory.
        path: File to write, or ``None``.
        hz: Sample rate [Hz].

    Returns:
        The CSV text (floats in ``repr`` precision).
    """
    t, q, qd, qdd = traj.at_rate(hz)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    n = traj.joint_names
    w.writerow(["t", *(f"q_{j}" for j in n), *(f"qd_{j}" for j in n), *(f"qdd_{j}" for j in n)])
    data = np.column_stack([t, q, qd, qdd])
    for row in data:
        w.writerow([repr(float(x)) for x in row])
    text = buf.getvalue()
    if path is not None:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
    return text


def to_joint_trajectory_msg(
    traj: Trajectory, hz: float = 100.0, *, include_mimic: bool = False
) -> dict[str, Any]:
    """A dict with the fields of ROS ``trajectory_msgs/JointTrajectory``.

    ``{"header": {"frame_id": ""}, "joint_names": [...], "points": [{"positions",
    "velocities", "accelerations", "effort": [], "time_from_start": {"sec", "nanosec"}},
    ...]}``; ``time_from_start`` is split into whole seconds and nanoseconds (ROS 2
    ``builtin_interfaces/Duration``).

    Args:
        traj: The trajectory.
        hz: Sample rate [Hz].
        include_mimic: Append the mimic joints (most controllers expect only active ones).
    """
    t, q, qd, qdd = traj.at_rate(hz)
    names = list(traj.joint_names)
    if include_mimic and traj.mimic:
        src = np.array([m[1] for m in traj.mimic])
        mul = np.array([m[2] for m in traj.mimic])
        off = np.array([m[3] for m in traj.mimic])
        q = np.column_stack([q, q[:, src] * mul + off])
        qd = np.column_stack([qd, qd[:, src] * mul])
        qdd = np.column_stack([qdd, qdd[:, src] * mul])
        names += [m[0] for m in traj.mimic]
    ns = np.round(t * 1e9).astype(np.int64)
    points = [
        {
            "positions": q[k].tolist(),
            "velocities": qd[k].tolist(),
            "accelerations": qdd[k].tolist(),
            "effort": [],
            "time_from_start": {
                "sec": int(ns[k] // 1_000_000_000),
                "nanosec": int(ns[k] % 1_000_000_000),
            },
        }  # fmt: skip
        for k in range(t.size)
    ]
    return {"header": {"frame_id": ""}, "joint_names": names, "points": points}
