"""The controlled stop in closed form: the brake's profile, and where it goes.

One joint's time-optimal stop from ``(p0, v0, a0)`` to ``v = a = 0`` under ``|a| ≤ A``,
``|j| ≤ J`` has at most three phases — jerk ``d·J`` until the acceleration reaches
``d·α``, constant ``d·α``, jerk ``−d·J`` back to zero — where ``d`` opposes the velocity
the joint would reach if its acceleration were only ramped to zero (:class:`Stop1D`).

An arm stops along its joint-space line when its velocity and acceleration are parallel
(a joint motion, or any state at constant direction): every joint follows the profile of
the joint that needs longest, scaled — the path is kept, the stop takes no longer than
the slowest joint's own. When that scaled profile would exceed another joint's limits, or
the state is not on a line, each joint stops on its own (shortest for each). Either way
the arm stops at its full limits (IEC 60204-1 category 1/2).

The brake (``_tracking.Brake``) samples this plan, and the safety gate (``_safety``) asks
the same plan where a stop from a candidate command would go: the two cannot disagree.
Its position extremes are at the ends of phases or where a velocity crosses zero, found
exactly in a few float operations. ``tests/control/test_stopping.py`` holds the profile to
Ruckig's velocity interface.
"""

from __future__ import annotations

import math

__all__ = ["Stop1D", "StopPlan", "plan_stop"]

_PAR = 1e-9  # relative tolerance of "velocity and acceleration are parallel"


class Stop1D:
    """One joint's time-optimal stop (see the module).

    Args:
        p0: Start position [rad | m].
        v0: Start velocity [rad/s | m/s].
        a0: Start acceleration [rad/s² | m/s²].
        A: Acceleration limit [rad/s² | m/s²] (positive, finite).
        J: Jerk limit [rad/s³ | m/s³] (positive, finite).

    Attributes:
        duration: Time to rest [s].
        lo, hi: Lowest and highest position passed [rad | m].
        v_peak: Largest speed reached [rad/s | m/s] (``|v0|`` or more, when ``a0`` first
            pushes the joint on).
        a_peak: Largest |acceleration| [rad/s² | m/s²].
        p_end: Position at rest [rad | m].
    """

    __slots__ = ("a_peak", "duration", "hi", "lo", "p_end", "phases", "v_peak")

    def __init__(self, p0: float, v0: float, a0: float, A: float, J: float) -> None:
        vr = v0 + a0 * abs(a0) / (2.0 * J)  # the velocity once a is ramped to 0
        if vr == 0.0:
            spec = [(a0, -math.copysign(J, a0) if a0 else 0.0, abs(a0) / J)]
        else:
            d = -1.0 if vr > 0.0 else 1.0
            w = -d * v0
            alpha = math.sqrt(max(J * w + 0.5 * a0 * a0, 0.0))
            t2 = 0.0
            if alpha > A:
                alpha = A
                t2 = max((w - (2.0 * A * A - a0 * a0) / (2.0 * J)) / A, 0.0)
            spec = [
                (a0, d * J, max((alpha - d * a0) / J, 0.0)),
                (d * alpha, 0.0, t2),
                (d * alpha, -d * J, alpha / J),
            ]
        lo = hi = p = p0
        v = v0
        vpk, apk = abs(v0), abs(a0)
        t0 = 0.0
        self.phases: list[tuple[float, float, float, float, float]] = []
        for a, j, T in spec:
            if T <= 0.0:
                continue
            self.phases.append((t0, p, v, a, j))
            for t in _roots(v, a, 0.5 * j, T):  # the joint turns back: a position extreme
                x = p + t * (v + t * (0.5 * a + t * j / 6.0))
                lo, hi = min(lo, x), max(hi, x)
            if j != 0.0 and (a > 0.0) != (a + j * T > 0.0):
                tv = -a / j  # the acceleration crosses zero: a speed peak
                vpk = max(vpk, abs(v + tv * (a + 0.5 * j * tv)))
            p += T * (v + T * (0.5 * a + T * j / 6.0))
            v += T * (a + 0.5 * j * T)
            apk = max(apk, abs(a + j * T))
            lo, hi = min(lo, p), max(hi, p)
            t0 += T
        self.duration = t0
        self.lo, self.hi, self.v_peak, self.a_peak, self.p_end = lo, hi, vpk, apk, p

    def at(self, t: float) -> tuple[float, float, float]:
        """Position, velocity and acceleration at time ``t`` [s] after the start."""
        if t >= self.duration:
            return self.p_end, 0.0, 0.0
        ph = self.phases[0]
        for x in self.phases:
            if x[0] > t:
                break
            ph = x
        t0, p, v, a, j = ph
        s = t - t0
        return (
            p + s * (v + s * (0.5 * a + s * j / 6.0)),
            v + s * (a + 0.5 * j * s),
            a + j * s,
        )


class StopPlan:
    """A whole arm's stop: on its joint-space line (``line``) or joint by joint.

    Attributes:
        line: True when every joint follows one scaled profile (the path is kept).
        duration: Time to rest [s].
        lo, hi: Per joint, the lowest and highest position passed [rad | m].
        v_peak: Per joint, the largest speed reached [rad/s | m/s].
    """

    __slots__ = ("_k", "_ratio", "_stops", "duration", "hi", "line", "lo", "q0", "v_peak")

    def __init__(
        self, q0: list[float], stops: list[Stop1D], k: int, ratio: list[float] | None
    ) -> None:
        self.q0 = q0
        self._stops = stops
        self._k = k
        self._ratio = ratio
        self.line = ratio is not None
        if ratio is None:
            self.duration = max((s.duration for s in stops), default=0.0)
            self.lo = [s.lo for s in stops]
            self.hi = [s.hi for s in stops]
            self.v_peak = [s.v_peak for s in stops]
        else:
            sk = stops[k]
            pk = q0[k]
            self.duration = sk.duration
            self.lo = [
                q + min(r * (sk.lo - pk), r * (sk.hi - pk)) for q, r in zip(q0, ratio, strict=True)
            ]
            self.hi = [
                q + max(r * (sk.lo - pk), r * (sk.hi - pk)) for q, r in zip(q0, ratio, strict=True)
            ]
            self.v_peak = [abs(r) * sk.v_peak for r in ratio]

    def at(self, t: float) -> tuple[list[float], list[float], list[float]]:
        """Positions, velocities and accelerations at ``t`` [s] after the start, per joint."""
        if self._ratio is None:
            q, qd, qdd = [], [], []
            for s in self._stops:
                p, v, a = s.at(t)
                q.append(p)
                qd.append(v)
                qdd.append(a)
            return q, qd, qdd
        sk = self._stops[self._k]
        p, v, a = sk.at(t)
        dp = p - self.q0[self._k]
        r = self._ratio
        if t >= self.duration:  # at rest: exactly zero, no rounding residue
            z = [0.0] * len(r)
            return [q + ri * dp for q, ri in zip(self.q0, r, strict=True)], z, list(z)
        return (
            [q + ri * dp for q, ri in zip(self.q0, r, strict=True)],
            [ri * v for ri in r],
            [ri * a for ri in r],
        )


def plan_stop(
    q: list[float],
    qd: list[float],
    qdd: list[float],
    V: list[float],
    A: list[float],
    J: list[float],
) -> StopPlan:
    """The stop from ``(q, qd, qdd)`` at the full limits ``V``, ``A``, ``J`` (per joint)."""
    n = len(q)
    stops = [Stop1D(q[i], qd[i], qdd[i], A[i], J[i]) for i in range(n)]
    k = max(range(n), key=lambda i: stops[i].duration) if n else 0
    ratio = _line_ratio(qd, qdd, k) if n else None
    if ratio is not None:
        sk = stops[k]
        for i in range(n):
            r = abs(ratio[i])
            if (
                r * sk.v_peak > V[i] * (1 + 1e-12)
                or r * sk.a_peak > A[i] * (1 + 1e-12)
                or r * J[k] > J[i] * (1 + 1e-12)
            ):
                ratio = None  # the scaled stop would exceed joint i: each joint on its own
                break
    return StopPlan(list(q), stops, k, ratio)


def _line_ratio(qd: list[float], qdd: list[float], k: int) -> list[float] | None:
    """Each joint's share of joint ``k``'s motion when ``qd`` and ``qdd`` lie on one line."""
    ref = qd if qd[k] != 0.0 else qdd
    if ref[k] == 0.0:
        return None
    r = [x / ref[k] for x in ref]
    for vec in (qd, qdd):
        scale = max(abs(x) for x in vec)
        for x, ri in zip(vec, r, strict=True):
            if abs(x - ri * vec[k]) > _PAR * scale:
                return None
    return r


def _roots(c0: float, c1: float, c2: float, T: float) -> list[float]:
    """Roots of ``c0 + c1·t + c2·t²`` strictly inside ``(0, T)``."""
    if c2 == 0.0:
        if c1 == 0.0:
            return []
        t = -c0 / c1
        return [t] if 0.0 < t < T else []
    disc = c1 * c1 - 4.0 * c2 * c0
    if disc < 0.0:
        return []
    s = math.sqrt(disc)
    q = -0.5 * (c1 + math.copysign(s, c1))  # the stable pair (no cancellation)
    out = []
    for t in (q / c2, c0 / q if q != 0.0 else math.inf):
        if 0.0 < t < T:
            out.append(t)
    return out
