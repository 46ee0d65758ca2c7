"""The reachability map: per voxel, the fraction of the orientation set that IK reaches.

It holds one bit per (voxel, orientation), so a pose is looked up by its voxel and its
nearest orientation of the set, and a voxel's score is the fraction of its bits set.
Saved as a compressed ``.npz`` of plain arrays (read back without pickle).
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import InputError
from armature.reach._errors import MapFileError
from armature.reach._grid import Grid

__all__ = ["BasePlacement", "MapSlice", "ReachabilityMap"]

FORMAT = "armature.reachability/1"
# the metadata a map file carries as 0-d arrays, with their kinds
_META = {"robot": str, "robot_hash": str, "solver": str, "version": str, "tol_pos": float,
         "tol_rot": float, "seed": int, "max_restarts": int, "max_iter": int,
         "planar": bool}  # fmt: skip


def _pyplot() -> Any:
    try:
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise InputError("plot", "matplotlib is not installed: pip install 'armature[plot]'"
                         ) from exc  # fmt: skip
    return plt


@dataclass(frozen=True, slots=True)
class MapSlice:
    """One plane of a map's scores.

    Attributes:
        values: Scores, shape (n_a, n_b) for the two free axes a, b (e.g. x, y for a z slice).
        axes: Names of the free axes, e.g. ("x", "y").
        fixed: (name, value [m]) of the fixed axis: the centre of the sliced voxel layer.
        lo: Centres [m] of the first voxel along a and b, shape (2,).
        voxel: Voxel edge [m].
    """

    values: NDArray[np.float64]
    axes: tuple[str, str]
    fixed: tuple[str, float]
    lo: NDArray[np.float64]
    voxel: float

    def plot(self, ax: Any = None, path: str | Path | None = None, *, title: str | None = None,
             cmap: str = "viridis") -> Any:  # fmt: skip
        """Draw the slice as an image with a colour bar, axes in metres (matplotlib).

        Args:
            ax: Axes to draw into; a new figure when None.
            path: Image file to save (``.png``, ``.svg``), or None.
            title: Title; default names the slice.
            cmap: A matplotlib colour map name.

        Returns:
            The matplotlib Axes.

        Raises:
            InputError: matplotlib is missing.
        """
        plt = _pyplot()
        if ax is None:
            _, ax = plt.subplots(figsize=(6, 5))
        h = self.voxel / 2
        n_a, n_b = self.values.shape
        ext = (self.lo[0] - h, self.lo[0] + (n_a - 1) * self.voxel + h,
               self.lo[1] - h, self.lo[1] + (n_b - 1) * self.voxel + h)  # fmt: skip
        im = ax.imshow(self.values.T, origin="lower", extent=ext, vmin=0.0, vmax=1.0,
                       cmap=cmap, interpolation="nearest")  # fmt: skip
        ax.figure.colorbar(im, ax=ax, label="fraction of orientations reached")
        ax.set_xlabel(f"{self.axes[0]} [m]")
        ax.set_ylabel(f"{self.axes[1]} [m]")
        ax.set_aspect("equal")
        name, value = self.fixed
        ax.set_title(title if title is not None else f"reachability, {name} = {value:.3f} m")
        if path is not None:
            ax.figure.savefig(path, dpi=120, bbox_inches="tight")
        return ax


@dataclass(frozen=True, slots=True)
class BasePlacement:
    """Candidate base positions, best first.

    Attributes:
        positions: Base positions [m] in the frame of the task poses, shape (n, 3).
        scores: The rank score of each: min (or mean) over the task poses of their voxel's
            score, shape (n,).
        reachable: Whether every task pose's bit (its voxel, its nearest orientation of the
            set) is set, shape (n,).
        verified: With ``verify=True``: whether real IK (checked by FK) reaches every task
            pose from there, shape (n,); else None.
    """

    positions: NDArray[np.float64]
    scores: NDArray[np.float64]
    reachable: NDArray[np.bool_]
    verified: NDArray[np.bool_] | None


@dataclass(frozen=True, slots=True)
class ReachabilityMap:
    """A reachability map of one robot (see :func:`armature.reachability`).

    Attributes:
        grid: The voxel grid (``origin``, ``voxel``, ``shape``).
        orientations: The orientation set, shape (K, 3, 3), read-only.
        bits: Reached bits per voxel, packed along the orientations (``np.packbits``),
            shape (n_voxels, ceil(K / 8)), flat C-order voxels, read-only.
        meta: Robot name and kinematics hash, solver, tolerances, seed, version.
    """

    grid: Grid
    orientations: NDArray[np.float64]
    bits: NDArray[np.uint8]
    meta: dict[str, Any] = field(default_factory=dict)

    # ------------------------------------------------------------------ arrays
    @property
    def origin(self) -> NDArray[np.float64]:
        """Centre of voxel (0, 0, 0) [m], shape (3,)."""
        return self.grid.origin

    @property
    def voxel(self) -> float:
        """Voxel edge [m]."""
        return self.grid.voxel

    @property
    def shape(self) -> tuple[int, int, int]:
        """(nx, ny, nz)."""
        return self.grid.shape

    @property
    def n_orientations(self) -> int:
        """K, the size of the orientation set."""
        return int(self.orientations.shape[0])

    def reached(self) -> NDArray[np.bool_]:
        """The unpacked bits, shape (nx, ny, nz, K)."""
        K = self.n_orientations
        return np.unpackbits(self.bits, axis=1, count=K).astype(bool).reshape(*self.shape, K)

    @property
    def counts(self) -> NDArray[np.int32]:
        """Orientations reached per voxel, shape (nx, ny, nz)."""
        return self.reached().sum(axis=-1, dtype=np.int32)

    @property
    def scores(self) -> NDArray[np.float64]:
        """Fraction of the orientation set reached per voxel, 0..1, shape (nx, ny, nz)."""
        return self.counts / float(self.n_orientations)

    def centres(self) -> NDArray[np.float64]:
        """Every voxel centre [m], shape (nx, ny, nz, 3)."""
        return self.grid.centres().reshape(*self.shape, 3)

    # ------------------------------------------------------------------ queries
    def _index(self, xyz: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        """Flat voxel index of each point (nearest centre) and whether it is on the grid."""
        ijk = np.rint((xyz - self.grid.origin) / self.grid.voxel).astype(np.int64)
        n = np.array(self.shape)
        inside = np.asarray(((ijk >= 0) & (ijk < n)).all(axis=-1))
        ijk = np.where(inside[..., None], ijk, 0)
        return np.ravel_multi_index(tuple(np.moveaxis(ijk, -1, 0)), self.shape), inside

    def score(self, xyz: ArrayLike) -> NDArray[np.float64] | float:
        """The score of the voxel holding each point; 0 off the grid.

        Args:
            xyz: Points [m] in the robot's base frame, shape (3,) or (N, 3).

        Returns:
            A float for (3,), shape (N,) for (N, 3).

        Raises:
            InputError: A bad shape or non-finite points.
        """
        p = np.asarray(xyz, dtype=np.float64)
        if p.shape[-1:] != (3,) or p.ndim > 2 or not np.isfinite(p).all():
            raise InputError("xyz", f"expected finite points, shape (3,) or (N, 3), got {p.shape}")
        flat, inside = self._index(p)
        s = np.where(inside, self.scores.reshape(-1)[flat], 0.0)
        return float(s) if p.ndim == 1 else s

    def pose_reached(self, T: ArrayLike) -> NDArray[np.bool_] | bool:
        """Whether the map reached each pose's voxel at the set's nearest orientation.

        Args:
            T: Poses in the robot's base frame, shape (4, 4) or (N, 4, 4).

        Returns:
            A bool for (4, 4), shape (N,) for (N, 4, 4); False off the grid.

        Raises:
            InputError: A bad shape.
        """
        Ts = np.asarray(T, dtype=np.float64)
        one = Ts.ndim == 2
        Ts = Ts.reshape(-1, 4, 4) if Ts.shape[-2:] == (4, 4) and Ts.ndim <= 3 else None  # type: ignore[assignment]
        if Ts is None or not np.isfinite(Ts).all():
            raise InputError("T", "expected finite poses, shape (4, 4) or (N, 4, 4)")
        flat, inside = self._index(Ts[:, :3, 3])
        k = self._nearest(Ts[:, :3, :3])
        bit = (self.bits[flat, k >> 3] >> (7 - (k & 7))) & 1
        got = inside & (bit == 1)
        return bool(got[0]) if one else got

    def _nearest(self, R: NDArray[np.float64]) -> NDArray[np.int64]:
        """Index of the set's orientation nearest each rotation (largest trace of Rkᵀ R)."""
        return np.argmax(np.einsum("kij,nij->nk", self.orientations, R), axis=1)

    def dexterous(self) -> NDArray[np.float64]:
        """Centres [m] of the dexterous cells (every orientation of the set reached), (M, 3)."""
        return self.centres()[self.counts == self.n_orientations]

    def reachable(self) -> NDArray[np.float64]:
        """Centres [m] of the cells reached in at least one orientation, shape (M, 3)."""
        return self.centres()[self.counts > 0]

    def slice(self, x: float | None = None, y: float | None = None,
              z: float | None = None) -> MapSlice:  # fmt: skip
        """The voxel layer nearest one coordinate: give exactly one of x, y, z [m].

        Raises:
            InputError: Not exactly one coordinate, or one outside the grid.
        """
        given = [(a, v) for a, v in (("x", x), ("y", y), ("z", z)) if v is not None]
        if len(given) != 1:
            raise InputError("slice", "give exactly one of x=, y=, z=")
        name, value = given[0]
        ax = "xyz".index(name)
        i = int(np.rint((value - self.grid.origin[ax]) / self.grid.voxel))
        n = self.shape[ax]
        if not 0 <= i < n:
            lo = self.grid.origin[ax]
            hi = lo + (n - 1) * self.grid.voxel
            raise InputError(name, f"{value} m is off the grid: the voxel centres along {name} "
                                   f"span [{lo:.4g}, {hi:.4g}] m")  # fmt: skip
        vals = np.take(self.scores, i, axis=ax)
        free = tuple(a for a in "xyz" if a != name)
        lo2 = np.delete(self.grid.origin, ax)
        centre = float(self.grid.origin[ax] + i * self.grid.voxel)
        return MapSlice(vals, (free[0], free[1]), (name, centre), lo2, self.grid.voxel)

    def plot3d(self, ax: Any = None, path: str | Path | None = None, *,
               min_score: float = 1e-12, cmap: str = "viridis") -> Any:  # fmt: skip
        """Scatter the voxels with a score of at least ``min_score``, coloured by score.

        Args:
            ax: A 3D Axes to draw into; a new figure when None.
            path: Image file to save, or None.
            min_score: Voxels below this score are not drawn (default: unreached ones).
            cmap: A matplotlib colour map name.

        Returns:
            The matplotlib Axes.

        Raises:
            InputError: matplotlib is missing.
        """
        plt = _pyplot()
        if ax is None:
            fig = plt.figure(figsize=(7, 6))
            ax = fig.add_subplot(projection="3d")
            ax.set_box_aspect(None, zoom=0.85)  # room for the z label
        s = self.scores
        keep = s >= min_score
        p = self.centres()[keep]
        sc = ax.scatter(p[:, 0], p[:, 1], p[:, 2], c=s[keep], cmap=cmap, vmin=0.0, vmax=1.0,
                        s=6, depthshade=False)  # fmt: skip
        ax.figure.colorbar(sc, ax=ax, shrink=0.7, label="fraction of orientations reached")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        ax.set_title(f"reachability of {self.meta.get('robot', 'the robot')}")
        if path is not None:
            ax.figure.savefig(path, dpi=120, bbox_inches="tight")
        return ax

    def best_base_positions(  # noqa: PLR0913
        self,
        task_poses: ArrayLike,
        candidates: ArrayLike | None = None,
        top: int = 10,
        *,
        rank: str = "min",
        verify: bool = False,
        robot: Any = None,
    ) -> BasePlacement:
        """Base positions (same base orientation) from which the task poses are reachable.

        A base at b sees the task pose T at ``T - b`` (a translation); each candidate is
        ranked first by whether every task pose's bit is set (:meth:`pose_reached`), then
        by the min (or mean) over the poses of their voxel's score.

        Args:
            task_poses: Task poses in the frame of the candidates, shape (M, 4, 4) or (4, 4).
            candidates: Base positions [m], shape (P, 3); default a grid in the plane z = 0
                with the map's voxel step, wide enough for the map to cover every pose.
            top: How many to return.
            rank: ``"min"`` or ``"mean"`` of the task poses' scores.
            verify: Check the returned candidates by real IK (needs ``robot``): each pose
                solved and its FK within the map's tolerances.
            robot: The robot the map was made of (for ``verify``).

        Raises:
            InputError: Bad shapes, an unknown rank, ``verify`` without ``robot``, a robot
                whose kinematics differ from the map's.
        """
        Ts = np.asarray(task_poses, dtype=np.float64).reshape(-1, 4, 4)
        if not np.isfinite(Ts).all():
            raise InputError("task_poses", "non-finite entries")
        if rank not in ("min", "mean"):
            raise InputError("rank", f"must be 'min' or 'mean', not {rank!r}")
        if verify and robot is None:
            raise InputError("robot", "verify=True needs the robot the map was made of")
        p = Ts[:, :3, 3]
        if candidates is None:
            v = self.grid.voxel
            box_lo = self.grid.origin
            box_hi = box_lo + (np.array(self.shape) - 1) * v
            lo = np.floor((p.max(axis=0) - box_hi) / v) * v
            hi = np.ceil((p.min(axis=0) - box_lo) / v) * v
            xs = np.arange(lo[0], hi[0] + v / 2, v)
            ys = np.arange(lo[1], hi[1] + v / 2, v)
            gx, gy = np.meshgrid(xs, ys, indexing="ij")
            B = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=-1)
        else:
            B = np.asarray(candidates, dtype=np.float64)
            if B.ndim != 2 or B.shape[1] != 3 or not np.isfinite(B).all():
                raise InputError("candidates", f"expected finite (P, 3) positions, got {B.shape}")
        P, M = B.shape[0], Ts.shape[0]
        rel = p[None, :, :] - B[:, None, :]  # (P, M, 3): the task points seen from each base
        flat, inside = self._index(rel.reshape(-1, 3))
        s = np.where(inside, self.scores.reshape(-1)[flat], 0.0).reshape(P, M)
        k = np.tile(self._nearest(Ts[:, :3, :3]), P)
        bit = ((self.bits[flat, k >> 3] >> (7 - (k & 7))) & 1).reshape(P, M)
        ok = (inside.reshape(P, M) & (bit == 1)).all(axis=1)
        agg = s.min(axis=1) if rank == "min" else s.mean(axis=1)
        order = np.lexsort((-agg, ~ok))[: max(int(top), 0)]
        verified = None
        if verify:
            verified = np.array([self._verify(robot, Ts, B[i]) for i in order], dtype=bool)
        return BasePlacement(B[order], agg[order], ok[order], verified)

    def _verify(self, robot: Any, Ts: NDArray[np.float64], b: NDArray[np.float64]) -> bool:
        from armature.reach._chunks import pose_errors

        if kinematics_hash(robot) != self.meta.get("robot_hash"):
            raise InputError("robot", f"{robot.name}: not the kinematics this map was made of")
        T_rel = Ts.copy()
        T_rel[:, :3, 3] -= b
        kw: dict[str, Any] = {"tol_pos": self.meta["tol_pos"], "tol_rot": self.meta["tol_rot"],
                              "solver": self.meta["solver"]}  # fmt: skip
        r = robot.ik(T_rel, **kw)
        Q = np.asarray(r.q)
        ep, er = pose_errors(robot, Q, T_rel)
        good = np.asarray(r.success) & (ep <= kw["tol_pos"]) & (er <= kw["tol_rot"])
        good &= np.asarray(robot.within_limits(Q))
        return bool(good.all())

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path) -> Path:
        """Write the map as a compressed ``.npz`` (plain arrays, no pickle).

        Holds the bits, counts, scores, grid, orientation set and the metadata (robot name
        and kinematics hash, solver, tolerances, seed, armature version).

        Returns:
            The path written.
        """
        out = Path(path)
        arrays: dict[str, NDArray[Any]] = {
            "format": np.array(FORMAT),
            "bits": self.bits,
            "counts": self.counts,
            "scores": self.scores,
            "origin": self.grid.origin,
            "voxel": np.array(self.grid.voxel),
            "shape": np.array(self.shape, dtype=np.int64),
            "orientations": self.orientations,
        }
        for k, kind in _META.items():
            arrays[k] = np.array(kind(self.meta[k]))
        with open(out, "wb") as f:
            np.savez_compressed(f, **arrays)  # type: ignore[arg-type]
        return out

    @classmethod
    def load(cls, path: str | Path) -> ReachabilityMap:
        """Read a map written by :meth:`save`, checking every field.

        Raises:
            MapFileError: A missing, corrupt or foreign file (the message names it).
        """
        p = Path(path)
        try:
            with np.load(p, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        except FileNotFoundError:
            raise MapFileError(str(p), "no such file") from None
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise MapFileError(str(p), f"not a reachability map file ({exc})") from None
        return _from_arrays(str(p), data)


def _from_arrays(name: str, d: dict[str, NDArray[Any]]) -> ReachabilityMap:
    """A map from a file's arrays, every field checked (MapFileError names the file)."""
    need = ("format", "bits", "counts", "origin", "voxel", "shape", "orientations", *_META)
    missing = [k for k in need if k not in d]
    if missing:
        raise MapFileError(name, f"not a reachability map file (missing {', '.join(missing)})")
    if str(d["format"]) != FORMAT:
        raise MapFileError(name, f"format {str(d['format'])!r}, expected {FORMAT!r}")
    try:
        shape = tuple(int(n) for n in d["shape"])
        origin = np.asarray(d["origin"], dtype=np.float64)
        voxel = float(d["voxel"])
        R = np.asarray(d["orientations"], dtype=np.float64)
        bits = np.asarray(d["bits"])
        meta = {k: kind(d[k].item()) for k, kind in _META.items()}
    except (TypeError, ValueError) as exc:
        raise MapFileError(name, f"a field has the wrong type ({exc})") from None
    K = R.shape[0] if R.ndim == 3 else -1
    if (len(shape) != 3 or min(shape) < 1 or origin.shape != (3,) or not voxel > 0
            or R.shape != (K, 3, 3) or K < 1 or bits.dtype != np.uint8
            or bits.shape != (int(np.prod(shape)), -(-K // 8))):  # fmt: skip
        raise MapFileError(name, "inconsistent shapes of the grid, orientations and bits")
    for a in (origin, R, bits):
        a.setflags(write=False)
    m = ReachabilityMap(Grid(origin, voxel, shape), R, bits, meta)  # type: ignore[arg-type]
    if not np.array_equal(m.counts, d["counts"]):
        raise MapFileError(name, "the counts do not match the bits (a damaged file)")
    return m


def kinematics_hash(robot: Any) -> str:
    """A hash [hex] of what fixes the robot's FK and IK: its chain, base, tool and limits.

    The chain is read through the public view ``robot.segments`` (base link to tip).
    """
    import hashlib

    h = hashlib.sha256()
    segs = robot.segments
    for s in robot.chain_segments:
        seg = segs[s]
        h.update(seg.T_fixed.tobytes())
        h.update(seg.axis.tobytes())
        h.update(np.array([seg.code, seg.q_index, seg.multiplier, seg.offset]).tobytes())
    for a in (robot.base, robot.tool, robot.lower, robot.upper):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()
