"""Collision-free motion: ``plan_path`` (RRT-Connect + shortcutting) and ``plan_motion``."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import CollisionError, InputError
from armature.collision._advance import no_terms, terms
from armature.collision._result import PathResult
from armature.collision._scene import Scene, _continuous, _locked, _margin, _resolution

if TYPE_CHECKING:
    from armature.trajectory import Trajectory

__all__ = ["plan_motion", "plan_path"]

_CHUNK = 256  # RRT iterations between looks at the clock, at most
_SLICE = 0.005  # [s] about this long between looks at the clock
_CONNECT = 2000  # configurations one connect step may check (bounds an iteration's cost)
_UNLIMITED = 2**62
_GREEDY_FLOOR = 64  # checks the straight line may always spend
# [m] clearance plan_motion keeps at the path's checked samples beyond the caller's margin,
# so that the timed motion, sampled anywhere between them, keeps the margin
SLACK = 0.005
_CAP = 20000  # nodes per tree
# shortcut attempts per kernel call: the checks' budget (_cap) holds a call to the deadline,
# and each call costs ~10 us of dispatch and clock (16 a call: 10 calls a plan)
_ATTEMPTS = 64
# set by the compile helper (_warmup.ahead): it compiles the planner's kernels last first,
# so that the user's process, arriving at its first plan while the helper compiles the
# edge checks (advancement: most of the compile), takes the tree search's kernel itself
# (each kernel's lock lets one process compile it and the other load it)
HELPER_ORDER = False


def _kernels() -> Any:
    from armature.collision._kernels import _plan

    return _plan


def _checks() -> Any:
    from armature.collision._kernels import _scene

    return _scene


def _bounds(
    scene: Scene, q0: NDArray[np.float64], bounds: Any
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    robot = scene.robot
    lo, hi = robot.lower, robot.upper
    if bounds is not None:
        try:
            blo, bhi = (np.broadcast_to(np.asarray(b, dtype=np.float64), (robot.dof,))
                        for b in bounds)  # fmt: skip
        except (TypeError, ValueError):
            raise InputError("bounds", f"expected (lower, upper), each ({robot.dof},)") from None
        # one comparison: a NaN fails it too
        if not bool((blo <= bhi).all()):
            raise InputError("bounds", "expected lower <= upper, no NaN")
        lo, hi = np.maximum(lo, blo), np.minimum(hi, bhi)
    # an unbounded (continuous) joint: one turn either side of the start
    if not bool(np.isfinite(hi - lo).all()):
        lo = np.where(np.isfinite(lo), lo, q0 - np.pi)
        hi = np.where(np.isfinite(hi), hi, q0 + np.pi)
    return np.ascontiguousarray(lo), np.ascontiguousarray(hi)


def _compile(K: Any, S: Any, q: NDArray[np.float64], margin: float, counter: NDArray[np.int64],
             grow: tuple[Any, ...], edge: tuple[Any, ...]) -> None:  # fmt: skip
    # the planner's kernels compile (or load) before the clock starts: a first plan must not
    # spend its budget in the compiler. No iterations, an edge of no length (grow, edge:
    # their arguments), and q's check; the counter is reset after. Once done, skipped: each
    # empty call still costs its dispatch and a query
    from armature.collision import _compile as compile_

    kernels = (K.rrt_connect, K.drive, _checks().check_batch)
    if all(id(k) in compile_._DONE for k in kernels):
        return
    calls = [
        (K.rrt_connect, grow),
        (K.drive, edge),
        (kernels[2], (S, np.ascontiguousarray(q[None]), margin, np.empty(1, np.int64))),
    ]
    for kernel, args in reversed(calls) if HELPER_ORDER else calls:
        compile_.first_call(kernel, *args)
    counter[0] = 0


@_locked
def plan_path(
    scene: Scene,
    q_start: ArrayLike,
    q_goal: ArrayLike,
    *,
    timeout: float = 1.0,
    seed: int | None = 0,
    resolution: float = 0.01,
    margin: float = 0.0,
    step: float | None = None,
    shortcut: int = 200,
    bounds: tuple[ArrayLike, ArrayLike] | None = None,
    continuous: bool = True,
) -> PathResult:
    """A collision-free joint path from ``q_start`` to ``q_goal`` (RRT-Connect).

    Thread-safe per scene: plans and queries of one scene run one at a time.

    The straight line is tried first; else two trees grow from the ends until they meet
    (within the joint limits), and the path is shortcut. The trees grow lazily: their
    edges are only sampled every 32 ``resolution`` steps, and the path they make is then
    certified, each waypoint joined to the farthest it reaches (a blocked edge is dropped
    with its subtree and the search goes on): every edge of the path returned is checked
    as follows. Edges are certified free for every point of them, not only at samples
    (conservative advancement: a distance query bounds how far the links can move before
    they could touch, and the check jumps that far), with the scene's own geometry
    (non-convex meshes by their triangles, or as hulls for ``Scene(meshes="hull")``), or
    checked at joint steps of at most ``resolution`` (see ``continuous``). The answer is a
    :class:`PathResult` whether or not a path was found, as IK answers.

    Args:
        scene: The scene.
        q_start: (dof,) start configuration, within the limits.
        q_goal: (dof,) goal configuration, within the limits.
        timeout: [s] wall-clock budget of the search, shortcutting included (the checks
            of both ends, the kernels' compile and, on a scene's first plan, a rate probe
            come before it). The kernels are given a budget of checks from the rate
            measured so far (this plan's, else the scene's last plan's); a plan may end
            past the timeout by about what its dearest checks cost (milliseconds each near
            the UR5's non-convex meshes). An iteration the budget cuts short is undone, so
            the budget never changes what a plan that finishes in time finds.
        seed: Random seed (``None``: a fresh one); the same seed gives the same path.
        resolution: Largest joint step [rad | m] between checked configurations (with
            ``continuous``, the step below which a mesh's triangles are worth computing).
        margin: Clearance [m] every configuration keeps from contact.
        step: RRT extension length (Euclidean in joint space); default 0.2 of the
            limits' diagonal, as OMPL's ``range``.
        shortcut: Shortcutting attempts.
        bounds: ``(lower, upper)`` (dof,) to plan within, inside the joint limits (a UR
            arm's ±2π joints are a large space to search; ±π is MoveIt's usual choice).
        continuous: Certify edges by conservative advancement (to within 1 µm of
            ``margin``, see ``docs/collision.md``; the default), or sample them at
            ``resolution`` (False). Certified is measured the faster everywhere, the UR5's
            exact meshes included since their distances go by the trees
            (``benchmarks/results/planning.md``).

    Returns:
        The :class:`PathResult`: ``q`` (M, dof), first ``q_start``, last ``q_goal``.

    Raises:
        InputError: A configuration has the wrong shape, is not finite, or leaves the
            joint limits; a non-positive timeout, resolution or step.
    """
    t_call = time.perf_counter()
    robot = scene.robot
    qs = _in_limits(scene, q_start, "q_start")
    qg = _in_limits(scene, q_goal, "q_goal")
    resolution = _resolution(resolution)
    margin = _margin(margin)
    continuous = _continuous(continuous)
    if not (float(timeout) > 0):
        raise InputError("timeout", f"expected a positive time [s], got {timeout!r}")
    K = _kernels()
    P = scene._packed()
    S = P.kernel_args()
    B = P.block_args()
    C = terms(P, robot) if continuous else no_terms(robot.dof)
    hit = np.empty(3, dtype=np.int64)
    # configurations checked, and the budget of them (set from the time left, see _cap)
    counter = np.array([0, _UNLIMITED], dtype=np.int64)
    lo, hi = _bounds(scene, qs, bounds)
    # the kernels write each node's row, parent and flags as they add it: only the roots
    # are set here (a filled 20000-node tree would cost more than an easy plan)
    tree = np.empty((2, _CAP, robot.dof))
    parent = np.empty((2, _CAP), dtype=np.int64)
    flags = np.empty((2, _CAP), dtype=np.int8)
    tree[0, 0], tree[1, 0] = qs, qg
    parent[:, 0] = -1
    flags[:, 0] = 0
    count = np.ones(2, dtype=np.int64)
    state = np.zeros(5, dtype=np.int64)
    # the blocked samples found so far (a ring): certify's and the shortcuts' sampled checks
    # look there first; nb: how many, then the certified edges' tally (see _certified)
    memo = np.empty((K.MEMO, robot.dof))
    nb = np.zeros(3, dtype=np.int64)
    empty = np.zeros((0, robot.dof))
    q_tmp = np.empty(robot.dof)
    rng = np.ones(1, dtype=np.uint64)  # the generator's whole state, seeded below
    misses = np.zeros(3, np.int64)

    def drive_args(op: int, iterations: int = 0, n: int = 0, path: NDArray[np.float64] = empty,
                   qb: NDArray[np.float64] = qg) -> tuple[Any, ...]:  # fmt: skip
        # drive's arguments (the edge checks' compiled entry, see _plan.drive) for
        # operation op; its edge is q_start -> qb
        return (op, S, B, C, margin, resolution, iterations, rng, tree, parent, flags, count,
                state, counter, path, n, misses, memo, nb, qs, qb, hit, q_tmp)  # fmt: skip

    def run(op: int, iterations: int = 0, n: int = 0, path: NDArray[np.float64] = empty) -> int:
        return int(K.drive(*drive_args(op, iterations, n, path)))

    t_compile = time.perf_counter()
    _compile(K, S, qs, margin, counter,
             (S, B, lo, hi, 1.0, margin, resolution, 0, rng, tree, parent, flags, count, state,
              counter, 1),
             drive_args(K.EDGE, qb=qs))  # fmt: skip
    # the result's time is the whole call's but the kernels' compile (or load: once a
    # process); the ends' checks and the rate probe are set-up, like the compile: on a
    # loaded machine or a process whose first checks load their kernels they can take
    # seconds, which the search's budget must not lose (the budget's rate comes from the
    # probe, or from the last plan of this pack)
    t_setup = time.perf_counter()
    t_call += t_setup - t_compile
    status = np.empty(2, dtype=np.int64)
    _checks().check_batch(S, np.vstack([qs, qg]), margin, status)
    for q, what, st in ((qs, "start", status[0]), (qg, "goal", status[1])):
        if st != _checks().FREE:
            near = scene.contacts(q, margin)
            pair = f"{near[0].a} - {near[0].b}" if near else "a non-convex mesh's hull"
            return PathResult(False, empty, f"{what} in collision: {pair}",
                              time.perf_counter() - t_call)  # fmt: skip
    rate0 = P.plan_rate or _check_rate(scene, lo, hi)
    t0 = time.perf_counter()
    _cap(counter, t0, timeout, rate0, floor=_GREEDY_FLOOR)
    if run(K.EDGE):
        path = np.vstack([qs, qg])
        return _done(path, 0, counter, t0, t_call, P)
    if step is None:
        step = 0.2 * float(np.linalg.norm(hi - lo))
    if not (float(step) > 0) or not np.isfinite(step):
        raise InputError("step", f"expected a positive length, got {step!r}")
    # the generator's whole state (xorshift64*, never 0): the kernels undo an iteration
    # the budget cut short, so the same seed gives the same path
    words = np.random.SeedSequence(seed).generate_state(2, dtype=np.uint64)
    rng[0] = np.uint64(int(words[0]) | 1)
    found = False
    chunk = 8
    path = empty
    n = 0
    while time.perf_counter() - t0 < timeout:
        t_chunk = time.perf_counter()
        _cap(counter, t0, timeout, rate0)
        code = K.rrt_connect(S, B, lo, hi, float(step), margin, resolution, chunk, rng, tree,
                             parent, flags, count, state, counter, _CONNECT)  # fmt: skip
        if code == 1:
            # the trees met: certify their path (lazy), or drop its blocked edge and go on
            if len(path) < count.sum() + int(shortcut) + 2:
                path = np.zeros((2 * int(count.sum()) + int(shortcut) + 2, robot.dof))
            while True:
                n = run(K.CERTIFY, path=path)
                if n >= 0 or time.perf_counter() - t0 >= timeout:
                    break
                _cap(counter, t0, timeout, rate0)
            found = n > 0
        if found or count.max() >= _CAP:
            break
        # chunks of about _SLICE seconds: the clock is watched often enough, cheaply
        dt = max(time.perf_counter() - t_chunk, 1e-6)
        chunk = int(min(max(chunk * _SLICE / dt, 1), 4 * chunk, _CHUNK))
    iterations = int(state[1])
    if not found:
        reason = "timeout" if count.max() < _CAP else "iterations"
        _measured(P, counter, t0)
        return PathResult(False, empty, reason, time.perf_counter() - t_call, iterations,
                          int(counter[0]))  # fmt: skip
    # shortcutting within what is left of the budget, in chunks (certify has made the
    # greedy pass: each waypoint joined to the farthest it reaches). Each shortcut's edge
    # is certified as it is made: accepting shortcuts on their coarse samples and
    # certifying only the final path's edges (a blocked one undone) was measured slower
    # on the Panda tabletop problems, A/B in one process: median 8.2 -> 8.7 ms, 2x the
    # checks (the coarse samples pass most shortcuts that graze an obstacle: 340 of 473
    # final certifications found a blocked edge); sampled every 8 or 4 steps instead,
    # the same paths at 9.1 and 9.8 ms
    left = int(shortcut)
    rng[0] = np.uint64(int(words[1]) | 1)
    while left > 0 and time.perf_counter() - t0 < timeout:
        take = min(left, _ATTEMPTS)
        _cap(counter, t0, timeout, rate0)
        n0, m0 = n, int(misses[0])
        n = run(K.SHORTCUT, take, n, path)
        # attempts made: those that changed the path or missed (an undone one is redone)
        left -= (n != n0) + max(int(misses[0]) - m0, 0) if misses[1] else take
        if misses[0] >= K._PATIENCE:
            break
    counter[1] = _UNLIMITED
    return _done(np.ascontiguousarray(path[:n]), iterations, counter, t0, t_call, P)


def _cap(
    counter: NDArray[np.int64], t0: float, timeout: float, rate0: float, floor: int = 16
) -> None:
    """Budget the checks of the next kernel call by the time left and the rate so far.

    The budget binds only near the deadline (given a fair rate), so it does not change
    what a plan that finishes in time finds: the same seed still gives the same path.
    """
    elapsed = time.perf_counter() - t0
    done = int(counter[0])
    rate = done / elapsed if done >= 32 and elapsed > 0.0 else rate0  # checks per second
    counter[1] = done + max(int(rate * max(timeout - elapsed, 0.0)), floor)


def _check_rate(scene: Scene, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> float:
    """Checks per second of this scene, from 8 configurations spread over the bounds."""
    u = (np.arange(8)[:, None] * np.array([0.618034, 0.414214, 0.732051, 0.236068, 0.645751,
                                           0.162278, 0.872983])[None, : len(lo)] % 1.0
         if len(lo) <= 7 else np.linspace(0, 1, 8)[:, None] * np.ones(len(lo)))  # fmt: skip
    Q = np.ascontiguousarray(lo + u * (hi - lo))
    status = np.empty(len(Q), dtype=np.int64)
    t = time.perf_counter()
    _checks().check_batch(scene._packed().kernel_args(), Q, 0.0, status)
    # configurations near obstacles, which a planner checks most, cost more than these:
    # a quarter of the rate, until the plan's own checks measure it
    return 0.25 * len(Q) / max(time.perf_counter() - t, 1e-6)


def _measured(P: Any, counter: NDArray[np.int64], t0: float) -> None:
    # the checks' rate this plan measured, for the next plan's budget (see _cap): only
    # from enough checks to be a rate, and never more than a tenth off the last (a plan of
    # dear near-contact checks must not make a later plan's budget too tight, nor one of
    # cheap open ones too loose)
    done = int(counter[0])
    elapsed = time.perf_counter() - t0
    if done >= 64 and elapsed > 0.0:
        rate = done / elapsed
        P.plan_rate = rate if P.plan_rate <= 0.0 else min(max(rate, 0.9 * P.plan_rate),
                                                          1.1 * P.plan_rate)  # fmt: skip


def _done(path: NDArray[np.float64], iterations: int, counter: NDArray[np.int64], t0: float,
          t_call: float, P: Any) -> PathResult:  # fmt: skip
    _measured(P, counter, t0)
    d = path[1:] - path[:-1]
    length = float(np.sqrt((d * d).sum(axis=1)).sum())
    return PathResult(True, path, "", time.perf_counter() - t_call, iterations,
                      int(counter[0]), length)  # fmt: skip


def _in_limits(scene: Scene, q: ArrayLike, argument: str) -> NDArray[np.float64]:
    # writable: numba types a read-only array apart, and would compile the planner again
    robot = scene.robot
    try:
        arr = np.array(q, dtype=np.float64)
    except (TypeError, ValueError):
        arr = None
    # one comparison decides the usual call (a NaN fails it); else the checks that say why
    if (
        arr is not None
        and arr.shape == (robot.dof,)
        and bool(((arr >= robot.lower) & (arr <= robot.upper)).all())
    ):
        return arr
    arr = np.require(scene._q(q, argument), np.float64, ("C", "W"))
    if arr.ndim != 1:
        raise InputError(argument, f"expected one configuration of shape ({scene.robot.dof},)")
    bad = np.flatnonzero((arr < robot.lower) | (arr > robot.upper))
    if len(bad):
        j = int(bad[0])
        raise InputError(argument, f"joint {robot.joint_names[j]!r} = {arr[j]:.6g} is outside "
                         f"[{robot.lower[j]:.6g}, {robot.upper[j]:.6g}]")  # fmt: skip
    return arr


def plan_motion(
    scene: Scene,
    q_start: ArrayLike,
    q_goal: ArrayLike,
    *,
    profile: str = "jerk",
    timeout: float = 1.0,
    seed: int | None = 0,
    resolution: float = 0.01,
    margin: float = 0.0,
    speed_scale: float = 1.0,
    v_max: ArrayLike | None = None,
    a_max: ArrayLike | None = None,
    j_max: ArrayLike | None = None,
) -> Trajectory:
    """A collision-free, time-parameterised motion: planned, shortcut, timed, re-checked.

    The path keeps ``margin`` + :data:`SLACK` (5 mm) from contact at its checked samples,
    so that the timed motion keeps ``margin`` between them (it is planned again with more
    if a timed sample comes nearer). Each path segment is timed from rest to rest with
    ``plan_joint(profile=...)`` within
    the robot's limits; the *timed* trajectory is then sampled at joint steps of at most
    ``resolution`` and checked again. A segment whose timed motion leaves its checked
    straight line and touches (a jerk-limited profile whose joints do not keep one phase)
    is re-timed as a quintic, which stays exactly on the line.

    Args:
        scene: The scene.
        q_start: (dof,) start configuration, within the limits.
        q_goal: (dof,) goal configuration, within the limits.
        timeout: [s] planning budget (as :func:`plan_path`).
        seed: Random seed (as :func:`plan_path`).
        resolution: Largest joint step between checked configurations, for the path and
            for the timed trajectory.
        margin: Clearance [m] kept from contact.
        profile: A :func:`~armature.plan_joint` profile (``"jerk"``, ``"quintic"``, ...).
        speed_scale: Scales the velocity limits (accelerations by its square).
        v_max: Velocity limits [/s] (scalar or (dof,)) over the robot's, as ``plan_joint``
            takes them (e.g. a controller arm's limits, for a model without them).
        a_max: Acceleration limits [/s²], likewise.
        j_max: Jerk limits [/s³], likewise.

    Returns:
        The trajectory from ``q_start`` to ``q_goal``.

    Raises:
        CollisionError: No path was found in time (the reason says why); for a start or goal
            in collision it names the pair.
        InputError: As :func:`plan_path`.
    """
    from armature.trajectory import concatenate, plan_joint

    robot = scene.robot
    kw: dict[str, Any] = {"speed_scale": speed_scale} if speed_scale != 1.0 else {}
    for name, lim in (("v_max", v_max), ("a_max", a_max), ("j_max", j_max)):
        if lim is not None:
            kw[name] = lim
    t0 = time.perf_counter()
    slack = SLACK
    for _ in range(3):
        budget = max(timeout - (time.perf_counter() - t0), 1e-3)
        res = plan_path(scene, q_start, q_goal, timeout=budget, seed=seed,
                        resolution=resolution, margin=margin + slack)  # fmt: skip
        if not res.success and slack > 0 and "collision" in res.reason:
            # the start or goal is within the slack, not in contact: plan without it
            slack = 0.0
            continue
        if not res.success:
            a, b = _pair_of(res.reason)
            raise CollisionError(f"no collision-free path ({res.reason})", a=a, b=b)
        parts = []
        for k in range(len(res.q) - 1):
            seg = plan_joint(robot, res.q[k], res.q[k + 1], profile=profile, **kw)
            if profile != "quintic" and _timed_hit(scene, seg, resolution, margin):
                seg = plan_joint(robot, res.q[k], res.q[k + 1], profile="quintic", **kw)
            parts.append(seg)
        traj = parts[0] if len(parts) == 1 else concatenate(parts)
        if not _timed_hit(scene, traj, resolution, margin):
            return traj
        # a sample of the timed motion fell between the path's checked samples, nearer
        # than they were: keep more clearance at the samples and plan again
        slack = 2 * slack if slack > 0 else SLACK
    hit = scene.check_path(traj.sample(np.linspace(0, traj.duration, 512))[0], resolution,
                           margin)  # fmt: skip
    raise CollisionError(
        "the timed trajectory touches",
        a=hit.a if hit else "",
        b=hit.b if hit else "",
        fraction=hit.fraction if hit else None,
    )


def _timed_hit(scene: Scene, traj: Any, resolution: float, margin: float) -> bool:
    # samples at joint steps <= resolution: from a coarse sampling's largest step
    t = np.linspace(0.0, traj.duration, 64)
    q, _, _ = traj.sample(t)
    worst = float(np.abs(np.diff(q, axis=0)).max()) if len(q) > 1 else 0.0
    n = max(64, int(np.ceil(64 * worst / resolution)) + 1)
    t = np.linspace(0.0, traj.duration, n)
    q, _, _ = traj.sample(t)
    return bool(np.any(scene.in_collision(q, margin)))


def _pair_of(reason: str) -> tuple[str, str]:
    _, _, pair = reason.partition(": ")
    a, _, b = pair.partition(" - ")
    return a, b
