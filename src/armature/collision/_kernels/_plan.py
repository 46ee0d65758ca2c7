"""RRT-Connect over joint space on the compiled scene checks, and path shortcutting.

The planner's trees live in caller-allocated arrays, so a plan runs in chunks of
iterations between which the caller watches its clock (numba has no cheap clock), and a
chunk resumes exactly where the last stopped. A configuration is valid when the scene
check says ``FREE`` (non-convex meshes decided by their triangles). An edge is certified
free by conservative advancement (:mod:`._advance`: every point of it, not only samples,
in a few distance queries where it runs clear of obstacles) given the pairs' rates ``C``;
with ``C`` empty (some rate unbounded) it is checked at joint steps of at most
``resolution``, in bisection order, so a blocked edge is usually found in a few checks.

Sampled checks (an edge's, and before its advancement its coarse ones) go to the block
check of ``_block`` after their first sample, ``LANES`` configurations at once, as VAMP
checks a motion's samples in SIMD lanes: the same answers, at a quarter of the cost of a
configuration on the Panda. Measured on the tabletop problems (the same paths): the
sampled plans 2-4x faster, the Panda's certified ones 1.2-1.6x in paired runs
(``benchmarks/results/planning.md``).

A certified edge's clear stretches are certified by block checks, each pair's margin
lifted by the most it moves over half the interval around each checked configuration,
and only the rest by advancement (:func:`_certified`: the Panda's plans 9-19% faster
with one lift for all pairs, 13% more with each pair's own; the same paths).

The trees grow lazily: a new edge is only sampled every ``_GROW`` resolution steps, and
when the trees meet :func:`certify` checks the path they make (greedily shortened, so most
tree edges are never certified), dropping a blocked edge's subtree.
"""

import math
from typing import Any

import numpy as np
from numba import njit

from armature.collision._advance import no_terms
from armature.collision._kernels._advance import (
    FREE_EDGE,
    PAUSED,
    STEP_TOL,
    advance_until_clear,
    static_rate,
)
from armature.collision._kernels._block import (
    LANES,
    _exact_pairs,
    _load_rows,
    _spheres_phase,
    _work,
)
from armature.collision._kernels._mesh import mesh_work
from armature.collision._kernels._scene import _LATER, FREE, HIT, _triangle_stage, check, pose_robot

__all__ = [
    "CERTIFY",
    "EDGE",
    "MEMO",
    "SHORTCUT",
    "certify",
    "drive",
    "edge_free",
    "lanes",
    "rrt_connect",
    "sampled_free",
    "valid",
]

_OPTS = {"cache": True, "boundscheck": False, "error_model": "numpy"}
_INLINE = {"inline": "always", "boundscheck": False, "error_model": "numpy"}

# shortcut attempts in a row that find nothing before shortcutting stops (measured, A/B in
# one process, the tabletop problems, certified: 40 against 60 the Panda's plans 6% faster
# at the median, the UR5's 8% (its hulls' 11%), the median path 0.3% longer (UR5 1.3%, its
# hulls 0.8%); 30 cost 5-7% of path length, 50 gained nothing)
_PATIENCE = 40
# sampled steps between the checks before an edge's advancement (measured on the tabletop
# problems with separating-plane advancement: 32 took 11% fewer checks than 16, 3-5% less
# time on the Panda and the UR5 hull; 64 faster on the UR5, slower on the Panda. With the
# block checks 17% cheaper and the lifted ones per pair, A/B in one process, the same
# paths: 24 the Panda's plans 8% faster than 32 in two runs, the UR5 hulls' the same)
_COARSE = 24
# sampled steps between the checks of a tree's new edge (lazy; measured on the Panda
# tabletop problems: 14% fewer checks than 16, the same paths, 64 more)
_GROW = 32
# the share of the path's length a shortcut must save to be checked: _GAIN0 at first,
# shrinking by _DECAY an attempt down to _GAIN (measured on the Panda tabletop problems:
# as short paths as a fixed 2% and a greedy pass after it, at 20% fewer checks)
_GAIN0 = 0.2
_DECAY = 0.93
_GAIN = 0.01
_TRY = 200  # queries a shortcut's certified edge may take (the rare grazing one takes 1000s)
# blocked samples a plan remembers to order its sampled checks (measured on the Panda
# tabletop problems: the shortcuts' sampled checks 26% fewer with 16, 27% with 64)
MEMO = 16
# samples an edge's sampled check takes one at a time before its blocks of LANES: a blocked
# edge is most often found at its first sample, where a block's other lanes are waste
# (measured, A/B in one process, the tabletop problems: 0, 1, 2 the same on the Panda and
# the UR5's meshes, 1 fastest on the UR5's hulls: 4.75 against 5.01 and 4.97 ms)
_HEAD = 1
# [m] the most a certified edge's block checks lift the margin (see _certified; measured,
# A/B in one process, the Panda tabletop problems, the same paths: 0.01 m 7% faster than
# advancement alone, 0.02-0.04 m 19%, 0.07 m 10%, 0.12 m none; with the trees' path edges
# certified by them too: 0.025 m against 0.04 the Panda's plans 10% faster at the median
# (0.03 m 7-8%, 0.05 m 1% slower), the UR5 hulls' 4%, its exact meshes' 3%)
_LIFT = 0.025
_MAX_LIFTED = 4096  # intervals an edge's lifted checks take at most (else advancement alone)
_LIFT_TRIES = 2  # edges handed to advancement beyond twice those blocks certified: stop

TRAPPED = 0
ADVANCED = 1
REACHED = 2

# node flags: its edge to its parent certified; dropped (that edge, or one above, blocked)
CERTIFIED = 1
DROPPED = 2


@njit(**_OPTS)
def valid(S, q, margin, hit):
    """True when configuration q is free of contact within ``margin`` [m]."""
    pose_robot(S, q)
    return check(S, margin, hit) == FREE


@njit(**_OPTS)
def lanes(S, B):
    """The work arrays of the planner's block checks (``B``: ``Pack.block_args()``).

    Made once per kernel call: the block's lanes (``_block._work``), GJK's, the deferred
    triangle rows' and the meshes' (:func:`_any_blocked`), and the pairs' margins
    (``mg`` (P,) [m]: a block's, see :func:`_margins`).
    """
    return (_work(S, B), np.empty((12, 9)), np.empty(10), np.empty(6),
            np.empty((_LATER, 3), dtype=np.int64), mesh_work(),
            np.empty(max(S[19].shape[0], 1)))  # fmt: skip


@njit(**_INLINE)
def _margins(L, margin):
    # every pair's margin the same: L's mg for a plain block check
    mg = L[6]
    for p in range(mg.shape[0]):
        mg[p] = margin
    return mg


@njit(**_OPTS)
def _any_blocked(S, B, L, R, mg, hit):
    """The first row of R (m, dof), m <= ``LANES``, with a pair p within ``mg[p]``, or -1.

    ``mg`` (P,) [m]: each checked pair's margin (all the same from :func:`_margins`; each
    pair's own lifted one from :func:`_certified`). One block check (``_block``: the rows
    posed and culled together in SIMD lanes, the pairs the spheres leave open decided
    exactly): the answers of ``valid`` row by row, at a quarter of its cost a row on the
    Panda (measured: 1.3 against 4.9 µs on the tabletop problems' straight lines). ``L``:
    :func:`lanes`.
    """
    work, W, lam, wit, later, mw = L[:6]
    px_at = work[16]
    for s in range(px_at.shape[0]):
        for k in range(LANES):
            px_at[s, k] = -1  # the proxies posed for the last block are stale
    # np.int64: a literal 0 would compile another _spheres_phase than the batch check's
    _spheres_phase(S, B, R, np.int64(0), mg, work)
    lane_hit = work[10]
    n_open = work[11]
    rows = work[12]
    for k in range(R.shape[0]):
        if lane_hit[k]:
            return k
        if n_open[k] == 0:
            continue
        _load_rows(S, work, k)
        got = _exact_pairs(S, mg, rows[k], n_open[k], hit, W, lam, wit, later)
        if got > later.shape[0]:
            return k
        if got != 0:
            # the triangles (or, with more rows deferred than ``later`` holds, the single
            # check) at the pairs' largest margin: the same answer where the margins are
            # the same, else a contact at most where a pair's own margin has none (only
            # the lifted checks differ, and a contact there hands the edge to advancement)
            top = mg[0]
            for p in range(mg.shape[0]):
                top = max(top, mg[p])
            if got < 0:
                pose_robot(S, R[k])
                if check(S, top, hit) != FREE:
                    return k
            elif _triangle_stage(S, top, hit, W, lam, wit, later, got, mw) == HIT:
                return k
    return -1


@njit(**_INLINE)
def _first(qa, qb, n, memo, nb):
    # the inner sample (1..n-1) nearest a remembered blocked configuration (each one's
    # projection on the edge), or 0 (none remembered)
    m = min(nb[0], memo.shape[0])
    dd = 0.0
    for j in range(qa.shape[0]):
        e = qb[j] - qa[j]
        dd += e * e
    if m == 0 or n < 2 or dd <= 0.0:
        return 0
    best = np.inf
    first = 0
    for r in range(m):
        t = 0.0
        for j in range(qa.shape[0]):
            t += (memo[r, j] - qa[j]) * (qb[j] - qa[j])
        k = int(math.floor(t / dd * n + 0.5))
        k = min(max(k, 1), n - 1)
        s = k / n
        d2 = 0.0
        for j in range(qa.shape[0]):
            e = qa[j] + s * (qb[j] - qa[j]) - memo[r, j]
            d2 += e * e
        if d2 < best:
            best = d2
            first = k
    return first


@njit(**_INLINE)
def _order(n, first, end, ks):
    # the samples' order into ks, returns how many: the end (k = n) when asked, the one
    # nearest memory (first > 0), then the inner points 1..n-1 in bisection order (odd
    # multiples of each halving step)
    m = 0
    if end:
        ks[m] = n
        m += 1
    if first > 0:
        ks[m] = first
        m += 1
    step = 1
    while step < n:
        step *= 2
    while step > 1:
        half = step // 2
        k = half
        while k < n:
            if k % step != 0 and k != first:
                ks[m] = k
                m += 1
            k += half
        step = half
    return m


@njit(**_OPTS)
def _sampled(S, B, L, qa, qb, margin, resolution, hit, q, counter, memo, nb, end):
    """:func:`sampled_free`, first at the sample nearest a blocked configuration of ``memo``.

    ``memo`` (M, dof) remembers the last blocked samples found (``nb[0]`` counts them,
    a ring of M; M = 0: none). A path's shortcuts and greedy joins graze the obstacles that
    blocked the ones before: checked there first, a blocked edge is found in fewer checks
    (measured on the Panda tabletop problems: 26% fewer checks in shortcutting). The order
    changes the cost only, never the answer: every inner sample is checked once. With
    ``end``, qb is checked too, first. The samples go ``LANES`` at a time to a block check
    (:func:`_any_blocked`); the first blocked one in this order (``q`` holds it) is the one
    remembered, as checked one by one. ``counter[0]`` counts the samples checked, a
    block's all at once: past ``counter[1]`` the edge counts as blocked, unfinished.
    """
    dof = qa.shape[0]
    span = 0.0
    for j in range(dof):
        span = max(span, abs(qb[j] - qa[j]))
    n = int(math.ceil(span / resolution))
    ks = np.empty(max(n, 1) + 1, dtype=np.int64)
    m = _order(n, _first(qa, qb, n, memo, nb), end, ks)
    mg = _margins(L, margin)
    i0 = 0
    while i0 < m:
        rows = min(LANES if i0 >= _HEAD else _HEAD - i0, m - i0)
        counter[0] += rows
        if counter[0] > counter[1]:
            return False
        R = np.empty((rows, dof))
        for r in range(rows):
            s = ks[i0 + r] / n if n > 0 else 1.0
            for j in range(dof):
                R[r, j] = qa[j] + s * (qb[j] - qa[j])
        r = _any_blocked(S, B, L, R, mg, hit)
        if r >= 0:
            for j in range(dof):
                q[j] = R[r, j]
            if memo.shape[0] > 0:
                memo[nb[0] % memo.shape[0]] = R[r]
                nb[0] += 1
            return False
        i0 += rows
    return True


@njit(**_INLINE)
def _edge_free(S, B, L, C, qa, qb, margin, resolution, hit, q, counter, memo, nb):
    # edge_free, its samples first where memo's blocked configurations are (see _sampled)
    if C[3].shape[0] == 0:
        return _sampled(S, B, L, qa, qb, margin, resolution, hit, q, counter, memo, nb,
                        np.bool_(False))  # fmt: skip
    # certified: a few sampled checks first (an edge into an obstacle is usually found
    # by them, where advancement would creep up to the contact), then advancement
    if not _sampled(S, B, L, qa, qb, margin, resolution * _COARSE, hit, q, counter, memo, nb,
                    np.bool_(False)):  # fmt: skip
        return False
    return _certified(S, B, L, C, qa, qb, margin, resolution, hit, q, counter, nb)


@njit(**_OPTS)
def _certified(S, B, L, C, qa, qb, margin, resolution, hit, q, counter, nb):
    """Whether every point of qa -> qb keeps ``margin``: lifted block checks and advancement.

    No point of checked pair p moves faster than ``rate_p`` [m per unit s] relative to
    the other object (its :func:`._advance.static_rate` over the edge), so a configuration
    where each pair p is more than ``margin + rate_p h / 2`` apart keeps ``margin`` over
    the interval of length ``h`` around it. The edge is cut into ``n`` such intervals,
    ``n`` the fewest that lift no pair's margin by more than ``_LIFT``, and their centres
    go ``LANES`` at a time to the block check, each pair at its own lifted margin (a self
    pair that few joints move is lifted little: one lift for all, the largest, cost the
    Panda's plans 13% and the UR5 hulls' 8%, A/B in one process, the same paths): a clear
    stretch is certified at a block's cost (in open space a block covers about what three
    advancement queries do). From the first interval a block does not clear, advancement
    takes the edge until it runs in the clear past that interval
    (:func:`._advance.advance_until_clear`), and the blocks take the rest again, its
    intervals cut anew (advancement's queries in the clear cost about 17 lanes each, and
    stepped the longest they ask in 55% of them on the Panda's plans).

    ``nb[1]``, ``nb[2]`` (where ``nb`` has 3 entries) count the plan's edges certified by
    blocks alone and those handed to advancement: a plan whose lifted checks keep failing
    stops trying them; ``nb[3]`` (where it has 4) counts advancement's hand-backs. The
    counter counts each block's lanes. Not inlined, and one advancement call site: the
    edge check is inlined at six call sites (an empty cache, one process: ``drive``
    compiled in 14.8 s before this, 32.1 s with it inlined, 21.5-24.9 s as it is).
    """
    dof = qa.shape[0]
    mg = L[6]
    tally = nb.shape[0] >= 3
    qs = np.empty(dof)
    s0 = 0.0  # the edge up to s0 is certified
    first_round = True
    while True:
        for j in range(dof):
            qs[j] = qa[j] + s0 * (qb[j] - qa[j])
        rate = 0.0
        for p in range(C[3].shape[0]):
            mg[p] = static_rate(C, p, qs, qb)  # over what is left of the edge
            rate = max(rate, mg[p])
        n = int(math.ceil(rate / (2.0 * _LIFT))) if rate > 0.0 else 0
        if first_round:
            blocks = 2 <= n <= _MAX_LIFTED and not (tally and nb[2] > 2 * nb[1] + _LIFT_TRIES)
        else:
            n = max(n, 1)  # what advancement left is in the clear: a block may hold it
            blocks = n <= _MAX_LIFTED
        sf = s0  # advancement's start
        after = -1.0  # advancement goes to the end
        if blocks:
            h = 1.0 / n
            for p in range(C[3].shape[0]):
                mg[p] = margin + 0.5 * mg[p] * h + STEP_TOL  # pair p's lifted margin
            u0 = 1.0  # in qs -> qb's own s
            k0 = 0
            while k0 < n:
                m = min(LANES, n - k0)
                counter[0] += m
                if counter[0] > counter[1]:
                    return False
                R = np.empty((m, dof))
                for r in range(m):
                    u = (k0 + r + 0.5) * h
                    for j in range(dof):
                        R[r, j] = qs[j] + u * (qb[j] - qs[j])
                first = _any_blocked(S, B, L, R, mg, hit)
                if first >= 0:
                    u0 = (k0 + first) * h
                    break
                k0 += m
            if tally and first_round:
                nb[1 if u0 >= 1.0 else 2] += 1
            if u0 >= 1.0:
                return True
            sf = s0 + u0 * (1.0 - s0)
            after = h * (1.0 - s0) / (1.0 - sf)  # the failed interval's end, in sf -> qb's s
        first_round = False
        # one advancement call site (each inlined copy of it costs the first compile)
        for j in range(dof):
            qs[j] = qa[j] + sf * (qb[j] - qa[j])
        r = advance_until_clear(S, C, qs, qb, margin, resolution, hit, q, counter, after)
        if r == FREE_EDGE:
            return True
        if r > PAUSED:
            return False  # a contact (q holds it), or the budget out
        if nb.shape[0] >= 4:
            nb[3] += 1
        s0 = sf + (PAUSED - r) * (1.0 - sf)


@njit(**_OPTS)
def _nearest(nodes, flags, n, q):
    best = np.inf
    bi = 0
    for i in range(n):
        if flags[i] & DROPPED:
            continue
        d = 0.0
        for j in range(q.shape[0]):
            e = nodes[i, j] - q[j]
            d += e * e
        if d < best:
            best = d
            bi = i
    return bi


@njit(**_INLINE)
def _extend(S, B, L, tree, parent, flags, count, t, target, rng_step, margin, resolution, hit,
            q_new, q_tmp, counter, memo, nb):  # fmt: skip
    # one step of tree t toward target: TRAPPED, ADVANCED or REACHED (q_new is added). Its
    # edge is sampled coarsely (lazy: only the edges of a path the trees make are certified,
    # by :func:`certify`); memo, nb: an empty memory (the trees' samples are not remembered)
    n = count[t]
    if n >= tree.shape[1]:
        return TRAPPED
    i = _nearest(tree[t], flags[t], n, target)
    near = tree[t, i]
    d = 0.0
    for j in range(target.shape[0]):
        e = target[j] - near[j]
        d += e * e
    d = math.sqrt(d)
    reached = d <= rng_step
    s = 1.0 if reached else rng_step / d
    for j in range(target.shape[0]):
        q_new[j] = near[j] + s * (target[j] - near[j])
    # the new node first (alone, see _HEAD), then its edge's samples in a block check
    # (np.bool_: a constant True or False would be typed as a literal, and compile
    # _sampled once per value; bool() of a constant, which ruff rewrites to the constant)
    if not _sampled(S, B, L, near, q_new, margin, resolution * _GROW, hit, q_tmp, counter,
                    memo, nb, np.bool_(True)):  # fmt: skip
        return TRAPPED
    for j in range(target.shape[0]):
        tree[t, n, j] = q_new[j]
    parent[t, n] = i
    flags[t, n] = 0
    count[t] = n + 1
    return REACHED if reached else ADVANCED


@njit(**_INLINE)
def _uniform(rng):
    # xorshift64*: a generator whose whole state is rng[0], so an iteration can be undone
    x = rng[0]
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    rng[0] = x
    return float((x * np.uint64(2685821657736338717)) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(**_INLINE)
def _grow(S, B, L, lo, hi, rng_step, margin, resolution, iterations, rng, tree, parent, flags,
          count, state, counter, max_checks):  # fmt: skip
    """Run up to ``iterations`` RRT-Connect iterations.

    Returns 1 when the trees have met, 0 when the iterations ran out, 2 when the caller's
    budget of checks (``counter[1]``) ran out mid-iteration: that iteration is undone (its
    nodes dropped, the generator rewound), so a later call redoes it exactly and the same
    seed gives the same trees however the budget cut the calls.

    ``tree`` (2, cap, dof) holds the start tree (0, root = start) and the goal tree (1);
    ``parent`` (2, cap), ``flags`` (2, cap) int8 (``CERTIFIED``, ``DROPPED``), ``count``
    (2,). ``state`` (5,) int carries, between calls, which tree grows next, the iterations
    run, and once met the two node indices that join. Samples are uniform in ``[lo, hi]``
    from the generator ``rng`` (1,) uint64. A connect stops after ``max_checks``
    configurations checked (keeping the nodes it added).

    Lazy: new nodes are checked, their edges only sampled every ``_GROW`` resolution
    steps; the path the trees make is then :func:`certify`'d (most tree edges never lie
    on it, and edges sampled that finely are nearly always free).
    """
    dof = lo.shape[0]
    q_rand = np.empty(dof)
    q_new = np.empty(dof)
    q_tmp = np.empty(dof)
    target = np.empty(dof)
    hit = np.empty(3, dtype=np.int64)
    memo = np.empty((0, dof))
    nb = np.zeros(1, dtype=np.int64)
    for _ in range(iterations):
        saved = (count[0], count[1], rng[0])
        a = state[0]
        b = 1 - a
        for j in range(dof):
            q_rand[j] = lo[j] + _uniform(rng) * (hi[j] - lo[j])
        r = _extend(S, B, L, tree, parent, flags, count, a, q_rand, rng_step, margin,
                    resolution, hit, q_new, q_tmp, counter, memo, nb)  # fmt: skip
        if r != TRAPPED and counter[0] <= counter[1]:
            # connect: grow the other tree toward the new node until it arrives or is stuck
            budget = counter[0] + max_checks
            for j in range(dof):
                target[j] = q_new[j]
            while True:
                r = _extend(S, B, L, tree, parent, flags, count, b, target, rng_step, margin,
                            resolution, hit, q_new, q_tmp, counter, memo, nb)  # fmt: skip
                if r != ADVANCED or counter[0] >= budget or counter[0] > counter[1]:
                    break
        if counter[0] > counter[1]:
            # the budget ran out inside this iteration: undo it
            count[0] = saved[0]
            count[1] = saved[1]
            rng[0] = saved[2]
            return 2
        state[1] += 1
        if r == REACHED:
            # the join: the last node of a, and the node of b that reached it
            state[2 + a] = count[a] - 1
            state[2 + b] = count[b] - 1
            state[4] = 1
            state[0] = b  # should certify drop an edge, the search goes on from here
            return 1
        state[0] = b
    return 0


@njit(**_OPTS)
def _drop(parent, flags, count, t, c):
    # node c of tree t and its subtree leave the tree (parents come before their children)
    flags[t, c] |= DROPPED
    for i in range(c + 1, count[t]):
        if flags[t, parent[t, i]] & DROPPED:
            flags[t, i] |= DROPPED


@njit(**_INLINE)
def _certify(S, B, L, C, tree, parent, flags, count, state, path, margin, resolution, counter,
             memo, nb):  # fmt: skip
    """The path the trees made (``state``'s join), certified and greedily shortened.

    Joins each kept waypoint to the farthest one it reaches by an edge :func:`edge_free`
    finds free, so only the edges of the path returned are certified. Returns its length
    ``n`` (``path[:n]``, from the start root to the goal root), or 0 when an edge of the
    trees is blocked (it and its subtree are dropped: the search goes on without them), or
    -1 when the caller's budget ran out (the edges certified so far are kept, flagged, so
    a later call redoes only the rest and finds the same). ``path`` needs room for the
    join's nodes. ``memo`` (MEMO, dof), ``nb`` (1,) or (3,): the blocked samples found so
    far, kept between calls, which order the sampled checks (:func:`_sampled`; the answers
    are the same in any order), and the certified edges' tally (:func:`_certified`).
    """
    dof = tree.shape[2]
    a = state[2]
    b = state[3]
    n0 = 0
    i = a
    while i >= 0:
        n0 += 1
        i = parent[0, i]
    n1 = 0
    i = b
    while i >= 0:
        n1 += 1
        i = parent[1, i]
    n = n0 + n1 - 1  # both trees hold the meeting configuration
    raw = np.empty((n, dof))
    # the tree and node of each edge's child: the edge (e, e + 1) is that node's to its parent
    ct = np.empty(n, dtype=np.int64)
    cn = np.empty(n, dtype=np.int64)
    i = a
    k = n0 - 1
    while i >= 0:
        raw[k] = tree[0, i]
        if k >= 1:
            ct[k - 1] = 0
            cn[k - 1] = i
        i = parent[0, i]
        k -= 1
    i = b
    k = n0 - 1
    while parent[1, i] >= 0:
        ct[k] = 1
        cn[k] = i
        i = parent[1, i]
        k += 1
        raw[k] = tree[1, i]
    hit = np.empty(3, dtype=np.int64)
    q_tmp = np.empty(dof)
    out = 0
    i = 0
    while i < n - 1:
        k = n - 1
        while k > i + 1:
            if _edge_free(S, B, L, C, raw[i], raw[k], margin, resolution, hit, q_tmp, counter,
                          memo, nb):  # fmt: skip
                break
            if counter[0] > counter[1]:
                return -1
            k -= 1
        if k == i + 1:
            t = ct[i]
            c = cn[i]
            if not flags[t, c] & CERTIFIED:
                # a tree edge, sampled as it grew (nearly always free): certified without
                # the coarse samples first (lifted blocks, then advancement; advancement
                # alone was 4% slower on the Panda's plans on average, A/B in one process,
                # the same paths, the UR5's the same)
                if C[3].shape[0] > 0:
                    free = _certified(S, B, L, C, raw[i], raw[k], margin, resolution, hit,
                                      q_tmp, counter, nb)  # fmt: skip
                else:
                    free = _edge_free(S, B, L, C, raw[i], raw[k], margin, resolution, hit,
                                      q_tmp, counter, memo, nb)  # fmt: skip
                if not free:
                    if counter[0] > counter[1]:
                        return -1
                    _drop(parent, flags, count, t, c)
                    return 0
                flags[t, c] |= CERTIFIED
        path[out] = raw[i]
        out += 1
        i = k
    path[out] = raw[n - 1]
    return out + 1


@njit(**_OPTS)
def _point_at(path, n, cum, t, out):
    # the point at arc length t along path[:n] into out; returns its segment
    i = 0
    while i < n - 2 and cum[i + 1] < t:
        i += 1
    seg = cum[i + 1] - cum[i]
    s = (t - cum[i]) / seg if seg > 0.0 else 0.0
    for j in range(path.shape[1]):
        out[j] = path[i, j] + s * (path[i + 1, j] - path[i, j])
    return i


@njit(**_INLINE)
def _shortcut(S, B, L, C, path, n, attempts, rng, margin, resolution, counter, misses, memo, nb):
    """Shortcut path[:n] (n, dof) in place; returns the new length n.

    Each attempt picks two points anywhere along the path (uniform in arc length, so a
    corner can be cut, not only waypoints dropped) and, when the straight edge between
    them is free, replaces what lies between. An attempt is checked only when it would
    save a share of the path's length (known before any check) of at least
    ``max(_GAIN, _GAIN0 * _DECAY ** a)`` at the a-th attempt: the large cuts are found
    first, and each edge certified buys more length. A certified edge that takes more
    than ``_TRY`` queries (one grazing an obstacle) is given up as a miss. ``misses[0]``
    counts the attempts in a row that found nothing, ``misses[2]`` the attempts made
    (both carried between calls, so shortcutting can run in chunks).
    ``path`` needs ``n + attempts`` rows of room; its edges must be free by the same edge
    check (with ``C``, certified: the pieces of them a shortcut keeps are not checked
    again). Points are drawn from ``rng`` (1,) uint64. When the caller's budget of checks
    (``counter[1]``) runs out, the attempt in progress is undone and ``misses[1]`` set (a
    later call redoes it). ``memo``, ``nb`` as :func:`certify`.
    """
    misses[1] = 0
    dof = path.shape[1]
    q_tmp = np.empty(dof)
    p1 = np.empty(dof)
    p2 = np.empty(dof)
    cum = np.empty(path.shape[0])
    hit = np.empty(3, dtype=np.int64)
    sampled = C[3].shape[0] == 0
    for _ in range(attempts):
        if n < 3 or n + 1 > path.shape[0] or misses[0] >= _PATIENCE:
            break
        saved = rng[0]
        misses[0] += 1
        misses[2] += 1
        cum[0] = 0.0
        for i in range(n - 1):
            d = 0.0
            for j in range(dof):
                e = path[i + 1, j] - path[i, j]
                d += e * e
            cum[i + 1] = cum[i] + math.sqrt(d)
        total = cum[n - 1]
        if total <= 0.0:
            break
        t1 = _uniform(rng) * total
        t2 = _uniform(rng) * total
        if t1 > t2:
            t1, t2 = t2, t1
        i = _point_at(path, n, cum, t1, p1)
        k = _point_at(path, n, cum, t2, p2)
        if k <= i:
            continue
        # what the shortcut would save (the arc between the points minus the chord), known
        # before any check: one that would save too little is not worth its edge's checks
        chord = 0.0
        for j in range(dof):
            e = p2[j] - p1[j]
            chord += e * e
        gain = max(_GAIN, _GAIN0 * _DECAY ** (misses[2] - 1))
        if (t2 - t1) - math.sqrt(chord) < gain * total:
            continue
        budget = counter[1]
        if not sampled and counter[0] + _TRY < budget:
            counter[1] = counter[0] + _TRY
        free = _edge_free(S, B, L, C, p1, p2, margin, resolution, hit, q_tmp, counter, memo, nb)
        counter[1] = budget
        if not free:
            if counter[0] > counter[1]:
                rng[0] = saved
                misses[0] -= 1
                misses[2] -= 1
                misses[1] = 1
                return n
            continue
        # the new waypoints and the pieces of the old edges they cut are checked too, at
        # the sampling a later check of this path uses (the old edges were sampled
        # elsewhere); certified, the old edges were free at every point (advancement
        # certified them with their ends), so their pieces are: only sampled paths check
        # them again
        if sampled:
            counter[0] += 2
            if not (valid(S, p1, margin, hit) and valid(S, p2, margin, hit)):
                continue
        if sampled and not (
            _edge_free(S, B, L, C, path[i], p1, margin, resolution, hit, q_tmp, counter, memo, nb)
            and _edge_free(
                S, B, L, C, p2, path[k + 1], margin, resolution, hit, q_tmp, counter, memo, nb
            )
        ):
            if counter[0] > counter[1]:
                rng[0] = saved
                misses[0] -= 1
                misses[2] -= 1
                misses[1] = 1
                return n
            continue
        # path[:i+1], p1, p2, path[k+1:n]
        new_n = n - (k - i) + 2
        shift = (i + 3) - (k + 1)
        if shift > 0:
            for m in range(n - 1, k, -1):
                path[m + shift] = path[m]
        elif shift < 0:
            for m in range(k + 1, n):
                path[m + shift] = path[m]
        path[i + 1] = p1
        path[i + 2] = p2
        n = new_n
        misses[0] = 0
    return n


# drive's operations
CERTIFY = 1
SHORTCUT = 2
EDGE = 3


@njit(**_OPTS)
def rrt_connect(S, B, lo, hi, rng_step, margin, resolution, iterations, rng, tree, parent,
                flags, count, state, counter, max_checks):  # fmt: skip
    """:func:`_grow`: 1 when the trees have met, 0 when the iterations ran out, 2 budget out.

    The tree search's compiled entry; :func:`drive` is the edge checks' (two entries, so
    that a first plan's two processes compile them side by side: see ``drive``).
    """
    return _grow(S, B, lanes(S, B), lo, hi, rng_step, margin, resolution, iterations, rng,
                 tree, parent, flags, count, state, counter, max_checks)  # fmt: skip


@njit(**_OPTS)
def drive(op, S, B, C, margin, resolution, iterations, rng, tree, parent, flags, count, state,
          counter, path, n, misses, memo, nb, qa, qb, hit, q):  # fmt: skip
    """The edge checks' compiled entry: ``op`` is ``CERTIFY``, ``SHORTCUT`` or ``EDGE``.

    ``CERTIFY``: :func:`_certify` (the trees' path, certified); ``SHORTCUT``:
    :func:`_shortcut` (``iterations`` attempts on ``path[:n]``); ``EDGE``: 1 when qa -> qb
    is free, else 0 (:func:`edge_free`). Each takes the arguments its function names and
    ignores the others. One entry for the three, not three: numba links a kernel's callees
    into it and generates their machine code again for each kernel called from Python, so
    each of three entries generated the edge checks (the block check, advancement) anew.
    The tree search is its own entry (:func:`rrt_connect`): on a cold cache the compile
    helper compiles this one while the user's process compiles that one (measured on an
    empty cache, one process, the Panda's scene: the planner's compile 49.5 s as four
    entries, 43.8 s as one; as two, see ``benchmarks/results/startup_collision.md``).
    """
    L = lanes(S, B)
    if op == CERTIFY:
        return _certify(S, B, L, C, tree, parent, flags, count, state, path, margin, resolution,
                        counter, memo, nb)  # fmt: skip
    if op == SHORTCUT:
        return _shortcut(S, B, L, C, path, n, iterations, rng, margin, resolution, counter,
                         misses, memo, nb)  # fmt: skip
    free = _edge_free(S, B, L, C, qa, qb, margin, resolution, hit, q, counter, memo, nb)
    return 1 if free else 0


def _spare(dof: int, **given: Any) -> dict[str, Any]:
    # drive's arguments after B, in its order: those an operation ignores typed as the
    # planner passes them (other types would compile drive again), those it reads given
    args = {
        "C": no_terms(dof), "margin": 0.0, "resolution": 1.0, "iterations": 0,
        "rng": np.ones(1, np.uint64),
        "tree": np.zeros((2, 1, dof)), "parent": np.zeros((2, 1), np.int64),
        "flags": np.zeros((2, 1), np.int8), "count": np.ones(2, np.int64),
        "state": np.zeros(5, np.int64), "counter": np.array([0, 2**62], dtype=np.int64),
        "path": np.zeros((0, dof)), "n": 0, "misses": np.zeros(3, np.int64),
        "memo": np.empty((0, dof)), "nb": np.zeros(1, np.int64), "qa": np.zeros(dof),
        "qb": np.zeros(dof), "hit": np.empty(3, np.int64), "q": np.empty(dof),
    }  # fmt: skip
    unknown = set(given) - set(args)
    if unknown:
        raise TypeError(f"drive takes no {sorted(unknown)}")
    args.update(given)
    return args


def _call(op: int, S: Any, B: Any, dof: int, **given: Any) -> int:
    a = _spare(dof, **given)
    return int(drive(op, S, B, *a.values()))


def certify(S, B, C, tree, parent, flags, count, state, path, margin, resolution, counter, memo,
            nb):  # fmt: skip
    """:func:`_certify` through :func:`drive`: the certified path's length, 0 or -1."""
    return _call(CERTIFY, S, B, tree.shape[2], C=C, tree=tree, parent=parent, flags=flags,
                 count=count, state=state, path=path, margin=float(margin),
                 resolution=float(resolution), counter=counter, memo=memo, nb=nb)  # fmt: skip


def edge_free(S, B, C, qa, qb, margin, resolution, hit, q, counter):
    """Whether the straight joint-space edge qa -> qb is free.

    With the pairs' rate terms ``C`` (see :mod:`._advance`), certified for every point of it, its
    ends included, by conservative advancement. With ``C`` empty, checked at ``n = ceil(max
    |qb - qa| / resolution)`` steps (ends excluded), in bisection order (the middle first).
    ``counter[0]`` counts the configurations checked (distance queries); once it reaches
    ``counter[1]`` (the caller's budget) the edge counts as blocked, unfinished.
    """
    return bool(_call(EDGE, S, B, qa.shape[0], C=C, qa=qa, qb=qb, margin=float(margin),
                      resolution=float(resolution), hit=hit, q=q, counter=counter))  # fmt: skip


def sampled_free(S, B, qa, qb, margin, resolution, hit, q, counter):
    """Whether qa -> qb is free at ``n = ceil(max |qb - qa| / resolution)`` steps, ends excluded.

    In bisection order (the middle first), ``LANES`` samples a block check after the first,
    so a blocked edge is usually found in the first few checks. ``counter`` as
    :func:`edge_free`.
    """
    return edge_free(S, B, no_terms(qa.shape[0]), qa, qb, margin, resolution, hit, q, counter)
