"""Where the chunks are solved: in this process, or mapped over a Dask cluster.

``client`` chooses: ``"local-process"`` solves the chunks here, one after another, each
with numba's threads (no Dask needed); ``None`` starts a ``LocalCluster`` (one process per
core, one thread each) for the call and closes it after, or solves here when the ``dask``
extra is not installed; a ``distributed.Client`` or a scheduler address
(``"tcp://host:8786"``) uses that cluster. Results come back to this process and are handed
to ``on_done`` as they finish (it writes them to disk), so a worker that dies loses no
finished chunk: Dask reschedules its unfinished tasks elsewhere.
"""

from __future__ import annotations

import importlib
import logging
import os
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armature.model._robot import Robot
from armature.reach._chunks import RunSpec, solve_chunk
from armature.reach._errors import ClusterError

__all__ = ["LOCAL", "run_chunks", "warm"]

LOCAL = "local-process"
_EXTRA = "the dask extra is not installed: pip install 'armature[dask]'"
OnDone = Callable[[int, NDArray[np.uint8]], None]


def warm(robot: Robot, spec: RunSpec) -> None:
    """Compile every kernel a chunk calls in this process (or load it from the disk cache).

    Worker processes then load the cached machine code instead of each compiling it. A
    batch of 16 targets takes the parallel batch kernels (single calls stop at 8), both
    the spec's solver and the numeric one (the closed form's fallback).
    """
    from armature.reach._chunks import targets

    Ts = targets(spec, 0)
    Ts = np.concatenate([Ts] * (-(-16 // Ts.shape[0])))[:16]
    robot.ik(Ts, solver="numeric", max_restarts=0, max_iter=2)
    if spec.solver != "numeric":
        robot.ik(Ts, solver=spec.solver, tol_pos=spec.tol_pos, tol_rot=spec.tol_rot)
    robot.fk(np.zeros((16, robot.dof)))


def _worker_solve(chunk: int, robot: Robot, spec: RunSpec) -> NDArray[np.uint8]:
    """A Dask task: one chunk, with one numba thread (a worker per core: no oversubscription)."""
    # looked up by name: a module whose text imports the JIT counts as a kernel source for
    # armature._jit_cache, and an edit of one would drop everybody's compiled kernels
    importlib.import_module("numba").set_num_threads(1)
    return solve_chunk(robot, spec, chunk)


def run_chunks(  # noqa: PLR0913
    robot: Robot,
    spec: RunSpec,
    todo: Sequence[int],
    client: Any,
    on_done: OnDone,
    *,
    timeout: float,
    n_workers: int | None,
) -> str:
    """Solve the chunks ``todo`` and hand each result to ``on_done(chunk, bits)``.

    Args:
        robot: The robot.
        spec: The run.
        todo: Chunk indices to solve.
        client: ``"local-process"``, None, a ``distributed.Client`` or a scheduler address.
        on_done: Called in this process for each finished chunk, in completion order; an
            exception from it stops the run (tasks not finished are cancelled).
        timeout: Seconds to wait for a scheduler address to answer.
        n_workers: Workers of the LocalCluster that ``client=None`` starts (default: cores).

    Returns:
        Where the chunks ran, in words (``"this process"``, ``"LocalCluster of 2 workers"``,
        the scheduler address).

    Raises:
        ClusterError: A scheduler that does not answer within ``timeout``; a Client or an
            address without the dask extra installed.
    """
    if isinstance(client, str) and client == LOCAL:
        _local(robot, spec, todo, on_done)
        return "this process"
    try:
        import distributed
    except ImportError:
        if client is None:  # the default works without the extra: solve here
            _local(robot, spec, todo, on_done)
            return "this process"
        raise ClusterError(client if isinstance(client, str) else None, _EXTRA) from None
    if not todo:
        return "nothing to do"
    if client is None:
        n = n_workers or os.cpu_count() or 1
        with distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                      dashboard_address=":0",
                                      silence_logs=logging.ERROR) as cluster:  # fmt: skip
            with distributed.Client(cluster) as c:
                _dask(c, robot, spec, todo, on_done)
        return f"LocalCluster of {n} workers"
    if isinstance(client, str):
        try:
            c = distributed.Client(client, timeout=timeout)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ClusterError(client, f"did not answer within {timeout:g} s ({exc})") from None
        with c:
            _dask(c, robot, spec, todo, on_done)
        return client
    if not isinstance(client, distributed.Client):
        raise ClusterError(None, f"client must be None, {LOCAL!r}, a distributed.Client or "
                                 f"a scheduler address, not {type(client).__name__}")  # fmt: skip
    _dask(client, robot, spec, todo, on_done)
    return str(client.scheduler.address)


def _local(robot: Robot, spec: RunSpec, todo: Sequence[int], on_done: OnDone) -> None:
    for c in todo:
        on_done(c, solve_chunk(robot, spec, c))


def _dask(client: Any, robot: Robot, spec: RunSpec, todo: Sequence[int], on_done: OnDone) -> None:
    import distributed

    # the robot and the spec go to every worker once; tasks carry only their chunk index
    r_f = client.scatter(robot, broadcast=True, hash=False)
    s_f = client.scatter(spec, broadcast=True, hash=False)
    futures = client.map(_worker_solve, list(todo), robot=r_f, spec=s_f, pure=False)
    chunk_of = {f.key: c for f, c in zip(futures, todo, strict=True)}
    try:
        # finished futures in batches, each fetched by one gather from this thread (an error
        # there is raised here, not lost in the client's event loop)
        for batch in distributed.as_completed(futures).batches():
            for fut, bits in zip(batch, client.gather(batch), strict=True):
                on_done(chunk_of[fut.key], bits)
                fut.release()
    finally:
        client.cancel(futures)
        client.cancel([r_f, s_f])
