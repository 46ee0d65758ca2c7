"""Chunks of a map's targets and the solve of one chunk (what a worker runs).

A chunk is a run of consecutive voxels (flat C-order indices) times the whole orientation
set. Its result is one bit per (voxel, orientation): reached or not, by one rule: the IK
solution's own FK is within ``tol_pos`` and ``tol_rot`` of the target and inside the joint
limits. The numeric solver's restarts are seeded by (seed, chunk index), so a chunk's bits
are the same whichever worker solves it, in whatever order.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from armature.model._robot import Robot
from armature.reach._grid import Grid

__all__ = ["RunSpec", "chunk_seed", "pose_errors", "solve_chunk", "targets"]


@dataclass(frozen=True, slots=True)
class RunSpec:
    """Everything that fixes a map's bits, apart from the robot.

    Attributes:
        grid: The voxel grid.
        orientations: The orientation set, shape (K, 3, 3), read-only.
        chunk_size: Voxels per chunk.
        solver: ``"auto"``, ``"closed"`` or ``"numeric"`` (as :func:`armature.ik.ik`).
        tol_pos: Position tolerance of a success [m].
        tol_rot: Rotation tolerance of a success [rad].
        seed: Seed of the numeric restarts.
        max_restarts: Restarts of the numeric solver per target.
        max_iter: Iterations per start of the numeric solver.
        ball: (centre [m] (3,), radius [m]) holding every tool position of the robot (see
            :func:`armature.reach._grid.reach_ball`): targets outside it by more than
            ``tol_pos`` are unreachable and not solved; None solves every target.
    """

    grid: Grid
    orientations: NDArray[np.float64]
    chunk_size: int
    solver: str
    tol_pos: float
    tol_rot: float
    seed: int
    max_restarts: int
    max_iter: int
    ball: tuple[NDArray[np.float64], float] | None = None

    @property
    def n_chunks(self) -> int:
        """Number of chunks."""
        return -(-self.grid.size // self.chunk_size)

    def voxels(self, chunk: int) -> tuple[int, int]:
        """Flat voxel indices [start, stop) of a chunk."""
        start = chunk * self.chunk_size
        return start, min(start + self.chunk_size, self.grid.size)

    def digest(self, robot_hash: str, version: str) -> str:
        """A hash of the spec, the robot's kinematics and the armature version (hex)."""
        h = hashlib.sha256()
        g = self.grid
        h.update(repr((robot_hash, version, g.voxel, g.shape, self.chunk_size, self.solver,
                       self.tol_pos, self.tol_rot, self.seed, self.max_restarts,
                       self.max_iter)).encode())  # fmt: skip
        h.update(np.ascontiguousarray(g.origin).tobytes())
        h.update(np.ascontiguousarray(self.orientations).tobytes())
        if self.ball is not None:
            h.update(np.append(self.ball[0], self.ball[1]).tobytes())
        return h.hexdigest()


def chunk_seed(seed: int, chunk: int) -> int:
    """The numeric solver's seed for one chunk: from (seed, chunk index) only."""
    return int(np.random.SeedSequence([seed, chunk]).generate_state(1, np.uint32)[0])


def targets(spec: RunSpec, chunk: int) -> NDArray[np.float64]:
    """The target poses of a chunk, voxel-major, shape (n_voxels * K, 4, 4)."""
    start, stop = spec.voxels(chunk)
    p = spec.grid.centres(start, stop)
    K = spec.orientations.shape[0]
    Ts = np.zeros((p.shape[0], K, 4, 4))
    Ts[:, :, :3, :3] = spec.orientations
    Ts[:, :, :3, 3] = p[:, None, :]
    Ts[:, :, 3, 3] = 1.0
    return Ts.reshape(-1, 4, 4)


def pose_errors(
    robot: Robot, Q: NDArray[np.float64], Ts: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(position error [m], rotation angle [rad]) of FK(Q) against Ts, each shape (N,)."""
    Tq = robot.fk(Q)
    ep = np.linalg.norm(Tq[:, :3, 3] - Ts[:, :3, 3], axis=-1)
    tr = np.einsum("nij,nij->n", Tq[:, :3, :3], Ts[:, :3, :3])
    return ep, np.arccos(np.clip(0.5 * (tr - 1.0), -1.0, 1.0))


def solve_chunk(robot: Robot, spec: RunSpec, chunk: int) -> NDArray[np.uint8]:
    """The reached bits of one chunk, packed along the orientations: (n_voxels, ceil(K/8)).

    Targets outside the spec's reach ball are unreachable without IK. Every IK answer is
    checked by FK (the solver's own success flag is not trusted alone): a target is reached
    when the solver says so and FK of its q is within the tolerances and q within the
    joint limits.
    """
    Ts = targets(spec, chunk)
    K = spec.orientations.shape[0]
    ok = np.zeros(Ts.shape[0], dtype=bool)
    solve = np.ones(Ts.shape[0], dtype=bool)
    if spec.ball is not None:  # exact: no tool position lies outside the ball
        centre, radius = spec.ball
        d = np.linalg.norm(Ts[::K, :3, 3] - centre, axis=-1)
        solve = np.repeat(d <= radius + spec.tol_pos, K)
    if solve.any():
        Tin = Ts[solve]
        kw: dict[str, float | int | str] = {"solver": spec.solver, "tol_pos": spec.tol_pos,
                                            "tol_rot": spec.tol_rot}  # fmt: skip
        if spec.solver != "closed":
            kw.update(seed=chunk_seed(spec.seed, chunk), max_restarts=spec.max_restarts,
                      max_iter=spec.max_iter)  # fmt: skip
        res = robot.ik(Tin, **kw)
        Q = np.asarray(res.q)
        ep, er = pose_errors(robot, Q, Tin)
        good = np.asarray(res.success) & (ep <= spec.tol_pos) & (er <= spec.tol_rot)
        ok[solve] = good & np.asarray(robot.within_limits(Q))
    return np.packbits(ok.reshape(-1, K), axis=1)
