"""The pre-check of a Cartesian segment: reachable all along, and slow enough for the joints.

The planned Cartesian profile is sampled at the control period and solved by IK along
the line as the cycle will (seeded with the previous sample, q̇ and q̈ from the Jacobian,
``_tracking.joint_rates``): a sample out of reach rejects the segment before any motion,
with the path fraction; joint speeds, accelerations or jerks above the limits scale the
Cartesian limits down (velocity by f, acceleration by f², jerk by f³: the same path,
slower) until they fit. Long segments are sampled at most ``_MAX_SAMPLES`` times (the
safety gate still checks every cycle). Under the real clock this runs off the cycle.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import ruckig
from numpy.typing import NDArray

from armature._errors import LimitError, UnreachableError
from armature.control._scalar import exp_pose
from armature.control._tracking import joint_rates
from armature.trajectory._ruckig_safe import calculate_safe

if TYPE_CHECKING:
    from armature.control._arm import Arm
    from armature.control._tracking import CartTracker

__all__ = ["fit_cartesian"]

FloatArray = NDArray[np.float64]
_FILL = 0.85  # the sampled peak, of the limit: the cycle's own samples differ slightly
_MAX_SAMPLES = 600  # analytic joint rates: a coarser grid still sees the peaks
_ROUNDS = 6


def fit_cartesian(
    arm: Arm, tr: CartTracker, q0: FloatArray, qd0: FloatArray, qdd0: FloatArray, name: str
) -> float:
    """The factor f in (0, 1] that makes the segment fit the joint limits.

    Raises:
        UnreachableError: A sample of the line is out of reach (``fraction`` along it).
        LimitError: No trajectory, or no factor fits within the rounds.
    """
    lim = arm.limits
    v, a, j = lim.velocity, lim.acceleration, lim.jerk
    inp = ruckig.InputParameter(6)
    for field in ("current_position", "current_velocity", "current_acceleration"):
        setattr(inp, field, getattr(tr.inp, field))
    inp.target_position = tr.inp.target_position
    inp.target_velocity = tr.inp.target_velocity
    inp.target_acceleration = tr.inp.target_acceleration
    inp.synchronization = ruckig.Synchronization.Phase
    base = (list(tr.inp.max_velocity), list(tr.inp.max_acceleration), list(tr.inp.max_jerk))
    f = 1.0
    for _ in range(_ROUNDS):
        inp.max_velocity = [x * f for x in base[0]]
        inp.max_acceleration = [x * f * f for x in base[1]]
        inp.max_jerk = [x * f**3 for x in base[2]]
        traj = ruckig.Trajectory(6)
        try:
            calculate_safe(ruckig.Ruckig(6), inp, traj, names=("x", "y", "z", "rx", "ry", "rz"))
        except LimitError as exc:
            raise LimitError(f"{arm.name}: no Cartesian trajectory to {name!r} ({exc})") from None
        T_end = float(traj.duration)
        if T_end <= 0:
            tr.fit_path = q0[None].copy()
            return f
        dt = arm.period
        n = max(1, math.ceil(T_end / dt - 1e-9))
        h = dt
        if n > _MAX_SAMPLES:
            n, h = _MAX_SAMPLES, T_end / _MAX_SAMPLES
        q, qdd = q0.copy(), qdd0.copy()
        rv = ra = rj = 0.0
        T = np.eye(4)
        samples = [q0.copy()]
        for k in range(1, n + 1):
            s = min(T_end, k * h)
            exp_pose(tr.R0_rows, traj.at_time(s)[0], T)  # the cycle's own target
            r = arm.robot.ik(T, q0=q)
            if not r.success:
                raise UnreachableError(
                    f"{arm.name}: the straight line to position {name!r} leaves the "
                    f"workspace ({r.reason})",
                    result=r,
                    fraction=s / T_end,
                )
            q1 = np.array(arm.unwrap(r.q.tolist(), q.tolist())) + tr.delta
            x, xd, xdd = traj.at_time(s)
            qd1, qdd1 = (np.array(u) for u in joint_rates(arm.robot, q1, tr.R0, x, xd, xdd))
            rv = max(rv, float(np.max(np.abs(qd1) / v)))
            ra = max(ra, float(np.max(np.abs(qdd1) / a)))
            rj = max(rj, float(np.max(np.abs(qdd1 - qdd) / h / j)))
            q, qdd = q1, qdd1
            samples.append(q1)
        worst = max(rv, math.sqrt(ra), math.cbrt(rj))
        if worst <= _FILL:
            tr.fit_path = np.array(samples)  # the joint path the collision pre-check checks
            return f
        f *= 0.95 * _FILL / worst
    raise LimitError(
        f"{arm.name}: the straight line to {name!r} needs joint rates beyond the limits even "
        f"at {f:.3g} of the Cartesian limits (a singularity on the way?); move in joint mode"
    )
