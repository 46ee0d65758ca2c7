"""``reachability()``: build a map, here or on a Dask cluster, resumable from a work folder."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import FrameError, InputError
from armature.model._robot import Robot
from armature.reach._chunks import RunSpec
from armature.reach._grid import (
    default_bounds,
    grid_from_bounds,
    planar_orientations,
    plane_of,
    reach_ball,
    so3_orientations,
)
from armature.reach._map import ReachabilityMap, kinematics_hash
from armature.reach._parts import Parts
from armature.reach._run import run_chunks, warm

__all__ = ["reachability"]

_SOLVERS = ("auto", "closed", "numeric")
# targets per chunk by default: seconds of numeric IK, milliseconds of closed form
_CHUNK_TARGETS = 4096


def reachability(  # noqa: PLR0913
    robot: Robot,
    voxel: float = 0.05,
    orientations: int | ArrayLike = 64,
    client: Any = None,
    *,
    bounds: ArrayLike | None = None,
    seed: int = 0,
    chunk_size: int | None = None,
    solver: str = "auto",
    tol_pos: float = 1e-4,
    tol_rot: float = 1e-3,
    max_restarts: int = 10,
    max_iter: int = 50,
    workdir: str | Path | None = None,
    progress: bool | None = None,
    callback: Callable[[int, int], None] | None = None,
    timeout: float = 10.0,
    n_workers: int | None = None,
) -> ReachabilityMap:
    """The reachability map of a robot: per voxel, the fraction of orientations IK reaches.

    Targets are every voxel centre of a grid over ``bounds`` combined with every rotation
    of one orientation set. Each target is solved by the batch IK (the closed form where
    the robot has one, else damped least squares with ``max_restarts`` restarts) and counts
    as reached when FK of the answer is within ``tol_pos`` / ``tol_rot`` of it and inside
    the joint limits. Targets farther than ``tol_pos`` outside a ball that provably holds
    every tool position (centred where the first joint acts, with the sum of the link
    offsets, prismatic travel and tool as its radius) are counted unreachable without IK.
    A planar arm (every tool pose in one plane z = const, turning about
    z) gets a flat grid in its plane and the planar angles ``2 pi k / K`` as its set.

    The targets are split into chunks of ``chunk_size`` voxels; the numeric restarts of a
    chunk are seeded by (seed, chunk index), so the map is the same for any number of
    workers and any order. With ``workdir``, each finished chunk is written there at once
    (atomically) under a hash of every parameter, the robot's kinematics and the armature
    version; a rerun with the same parameters skips the chunks already there.

    Args:
        robot: A serial robot (a tree needs a tip).
        voxel: Voxel edge [m].
        orientations: Size K of the quasi-uniform SO(3) set (super-Fibonacci spiral; planar
            angles for a planar arm), or the rotations themselves, shape (K, 3, 3).
        client: ``None`` (a ``LocalCluster`` of ``n_workers`` processes, one thread each,
            started and closed by the call; this process when the ``dask`` extra is
            missing), ``"local-process"`` (this process, no Dask), a
            ``distributed.Client`` or a scheduler address such as ``"tcp://host:8786"``.
        bounds: Box [[x0, y0, z0], [x1, y1, z1]] [m] of the voxel centres, in the robot's
            world frame; default a sampled FK cloud's box grown by 5 % and one voxel.
        seed: Seed of the numeric solver's restarts.
        chunk_size: Voxels per chunk; default about 4096 targets a chunk.
        solver: ``"auto"``, ``"closed"`` or ``"numeric"`` (as :func:`armature.ik.ik`).
        tol_pos: Position tolerance of a reached target [m].
        tol_rot: Rotation tolerance of a reached target [rad].
        max_restarts: Random restarts of the numeric solver per target.
        max_iter: Iterations per start of the numeric solver.
        workdir: Folder for the finished chunks (resume); None keeps them in memory.
        progress: A rich progress bar on stderr; default when stderr is a terminal.
        callback: Called as ``callback(done, total)`` (chunks) after each chunk this call
            solves; an exception from it stops the run (finished chunks stay in workdir).
        timeout: Seconds a scheduler address has to answer.
        n_workers: Workers of the default LocalCluster (default: the number of cores).

    Returns:
        The :class:`ReachabilityMap`.

    Raises:
        InputError: Bad voxel, orientations, bounds, solver, tolerances or chunk size.
        ClusterError: A scheduler address that does not answer within ``timeout``, or a
            Dask client without the ``dask`` extra installed.
    """
    from armature import __version__

    if not (isinstance(voxel, int | float) and np.isfinite(voxel) and voxel > 0):
        raise InputError("voxel", f"must be a positive length [m], not {voxel!r}")
    if solver not in _SOLVERS:
        raise InputError("solver", f"must be one of {', '.join(_SOLVERS)}, not {solver!r}")
    if not (tol_pos > 0 and tol_rot > 0):
        raise InputError("tol_pos, tol_rot", "tolerances must be positive")
    for name, v, least in (("max_restarts", max_restarts, 0), ("max_iter", max_iter, 1)):
        if not isinstance(v, int | np.integer) or v < least:
            raise InputError(name, f"must be an integer >= {least}, not {v!r}")
    if robot.tip_link is None:
        raise FrameError(
            "<no tip>", robot.leaves, argument="tip (this robot is a tree: name a link)"
        )
    plane = plane_of(robot)
    R = _orientation_set(orientations, plane)
    K = R.shape[0]
    box = default_bounds(robot, float(voxel), plane) if bounds is None else bounds
    grid = grid_from_bounds(box, float(voxel))
    if chunk_size is None:
        chunk_size = max(1, _CHUNK_TARGETS // K)
    elif not isinstance(chunk_size, int | np.integer) or chunk_size < 1:
        raise InputError("chunk_size", f"must be a positive integer, not {chunk_size!r}")
    spec = RunSpec(grid, R, int(chunk_size), solver, float(tol_pos), float(tol_rot), int(seed),
                   int(max_restarts), int(max_iter), reach_ball(robot))  # fmt: skip
    r_hash = kinematics_hash(robot)
    meta = {"robot": robot.name, "robot_hash": r_hash, "solver": solver, "version": __version__,
            "tol_pos": float(tol_pos), "tol_rot": float(tol_rot), "seed": int(seed),
            "max_restarts": int(max_restarts), "max_iter": int(max_iter),
            "planar": plane is not None}  # fmt: skip
    row = -(-K // 8)
    bits = np.zeros((grid.size, row), dtype=np.uint8)
    parts = None
    if workdir is not None:
        parts = Parts(workdir, spec.digest(r_hash, __version__), row,
                      {**meta, "voxel": grid.voxel, "shape": list(grid.shape)})  # fmt: skip
    todo = []
    for c in range(spec.n_chunks):
        a, b = spec.voxels(c)
        got = parts.load(c, b - a) if parts is not None else None
        if got is None:
            todo.append(c)
        else:
            bits[a:b] = got
    total = spec.n_chunks
    state = {"done": total - len(todo)}
    bar = _progress(progress, total, state["done"], f"{robot.name}: {grid.size * K:,} targets")

    def on_done(c: int, got: NDArray[np.uint8]) -> None:
        a, b = spec.voxels(c)
        bits[a:b] = got
        if parts is not None:
            parts.save(c, got)
        state["done"] += 1
        if bar is not None:
            bar[0].advance(bar[1])
        if callback is not None:
            callback(state["done"], total)

    if todo:
        warm(robot, spec)
    try:
        run_chunks(robot, spec, todo, client, on_done, timeout=timeout, n_workers=n_workers)
    finally:
        if bar is not None:
            bar[0].stop()
    bits.setflags(write=False)
    return ReachabilityMap(grid, R, bits, meta)


def _orientation_set(orientations: Any, plane: Any) -> NDArray[np.float64]:
    """The (K, 3, 3) rotations of ``orientations`` (a count or the rotations), read-only."""
    if isinstance(orientations, int | np.integer) and not isinstance(orientations, bool):
        n = int(orientations)
        if n < 1:
            raise InputError("orientations", f"need at least 1, got {n}")
        R = so3_orientations(n) if plane is None else planar_orientations(n, plane.R0)
    else:
        R = np.array(orientations, dtype=np.float64)
        if R.ndim != 3 or R.shape[1:] != (3, 3) or R.shape[0] < 1:
            raise InputError("orientations", f"expected a count or rotations of shape (K, 3, 3), "
                                             f"got shape {R.shape}")  # fmt: skip
        eye = np.einsum("kji,kjl->kil", R, R)
        bad = np.flatnonzero(~(np.abs(eye - np.eye(3)).max(axis=(1, 2)) < 1e-9)
                             | ~(np.linalg.det(R) > 0))  # fmt: skip
        if bad.size:
            raise InputError("orientations", f"entry {int(bad[0])} is not a rotation matrix")
    R.setflags(write=False)
    return R


def _progress(show: bool | None, total: int, done: int, what: str) -> Any:
    """A started rich progress bar and its task, or None."""
    if show is None:
        show = sys.stderr.isatty()
    if not show:
        return None
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    p = Progress("{task.description}", BarColumn(), MofNCompleteColumn(), "chunks",
                 TimeRemainingColumn(), console=Console(stderr=True))  # fmt: skip
    task = p.add_task(what, total=total, completed=done)
    p.start()
    return p, task
