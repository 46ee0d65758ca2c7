"""Timed joint samples: what the viewer plays, from a plan, a controller log or a file.

The file format is the one ``armature plan --json`` and ``Trajectory.to_json`` write::

    {"joint_names": [...], "t": [t0, t1, ...], "positions": [[q...], [q...], ...], ...}

``t`` in seconds (non-decreasing), ``positions`` one row of dof joint values [rad | m] per
time; other keys (``velocities``, ``profile`` ...) are ignored.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import InputError

__all__ = ["Samples", "read_trajectory_json", "samples_of"]

# a planned trajectory is sampled this finely for playback [Hz]
_PLAY_HZ = 100.0


@dataclass(frozen=True, slots=True)
class Samples:
    """Joint positions over time.

    Attributes:
        t: Times [s], shape (N,), non-decreasing, N >= 1.
        q: Joint positions [rad | m], shape (N, dof).
        joint_names: Names of the dof joints, or ``None`` when unknown (a controller log).
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    joint_names: tuple[str, ...] | None = None

    @property
    def duration(self) -> float:
        """Time from the first sample to the last [s]."""
        return float(self.t[-1] - self.t[0])

    def at(self, time: float) -> NDArray[np.float64]:
        """Joint positions at ``time`` [s] from the first sample (linear between samples).

        Returns:
            Shape (dof,); the end samples outside the time range.
        """
        t = self.t[0] + time
        k = int(np.searchsorted(self.t, t, side="right"))
        if k <= 0:
            return self.q[0].copy()
        if k >= self.t.size:
            return self.q[-1].copy()
        t0, t1 = self.t[k - 1], self.t[k]
        s = 0.0 if t1 <= t0 else (t - t0) / (t1 - t0)
        return (1.0 - s) * self.q[k - 1] + s * self.q[k]

    def position(self, t: ArrayLike) -> NDArray[np.float64]:
        """Joint positions at times t [s] from the first sample, shape ``shape(t) + (dof,)``.

        Linear between samples, held at the ends (the face ``Trajectory.position`` has, so
        the static exports take samples where they take a trajectory).
        """
        ts = self.t[0] + np.asarray(t, dtype=np.float64)
        cols = [np.interp(ts, self.t, self.q[:, i]) for i in range(self.q.shape[1])]
        return np.stack(cols, axis=-1)


def _checked(t: Any, q: Any, names: tuple[str, ...] | None, where: str) -> Samples:
    try:
        ta = np.asarray(t, dtype=np.float64)
        qa = np.asarray(q, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(where, f"times and positions must be numbers: {exc}") from None
    if ta.ndim != 1 or ta.size == 0:
        raise InputError(where, f"times must be a non-empty list, got shape {ta.shape}")
    if qa.ndim != 2 or qa.shape[0] != ta.size:
        raise InputError(where, f"positions must be {ta.size} rows of joint values, got shape"
                                f" {qa.shape}")  # fmt: skip
    if not (np.all(np.isfinite(ta)) and np.all(np.isfinite(qa))):
        raise InputError(where, "times and positions must be finite")
    if np.any(np.diff(ta) < 0):
        k = int(np.argmax(np.diff(ta) < 0))
        raise InputError(where, f"times must not decrease (sample {k + 1}: {ta[k + 1]} <"
                                f" {ta[k]})")  # fmt: skip
    if names is not None and len(names) != qa.shape[1]:
        raise InputError(where, f"{len(names)} joint names but {qa.shape[1]} values per row")
    for a in (ta, qa):
        a.setflags(write=False)
    return Samples(ta, qa, names)


def samples_of(motion: Any) -> Samples:
    """The samples of a Trajectory, a controller Log or Samples.

    A trajectory is sampled at 100 Hz (ending at its duration); a log plays its measured
    joint positions (``q_measured``).

    Raises:
        InputError: ``motion`` is none of the three, or its arrays are malformed.
    """
    from armature.control import Log
    from armature.trajectory import Trajectory

    if isinstance(motion, Samples):
        return motion
    if isinstance(motion, Trajectory):
        t = motion.times(_PLAY_HZ)
        return _checked(t, motion.position(t), tuple(motion.joint_names), "traj")
    if isinstance(motion, Log):
        return _checked(motion.t, motion.q_measured, None, "traj")
    raise InputError(
        "traj", f"expected an am.Trajectory, a controller Log or Samples, got"
                f" {type(motion).__name__}",
    )  # fmt: skip


def read_trajectory_json(path: str | Path) -> Samples:
    """Read a trajectory JSON file (the format of ``armature plan --json``).

    Args:
        path: The file.

    Returns:
        Its samples, with the file's joint names.

    Raises:
        InputError: The file is not valid JSON or lacks ``t`` / ``positions`` (the
            message names the file).
        OSError: The file cannot be read.
    """
    p = Path(path)
    where = str(p)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise InputError(where, f"not JSON: {exc.msg} at line {exc.lineno}") from None
    if not isinstance(data, dict) or "t" not in data or "positions" not in data:
        raise InputError(where, "expected an object with 't' and 'positions' (armature plan"
                                " --json writes one)")  # fmt: skip
    names = data.get("joint_names")
    if names is not None and not (
        isinstance(names, list) and all(isinstance(n, str) for n in names)
    ):
        raise InputError(where, "'joint_names' must be a list of strings")
    return _checked(data["t"], data["positions"], None if names is None else tuple(names), where)
