"""``armature reach``: a reachability map from the command line, here or on a Dask cluster."""

from __future__ import annotations

import argparse
import shutil
import time
from pathlib import Path

from armature.cli._common import add_robot_args, load_robot

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``reach`` command to an ``argparse`` sub-parser set.

    Args:
        subparsers: The object ``ArgumentParser.add_subparsers()`` returned.

    Returns:
        The new parser (its ``func`` default is :func:`run`).
    """
    p = subparsers.add_parser(
        "reach",
        help="compute a reachability map (all cores, or a Dask cluster)",
        description="Compute the reachability map of ROBOT: per voxel, the fraction of a set of"
        " tool orientations that IK reaches. Runs on a LocalCluster of all cores (the dask"
        " extra), in this process (--local), or on a Dask scheduler (--scheduler); resumes"
        " from OUT.parts/ after an interruption.",
    )
    add_robot_args(p)
    p.add_argument("--voxel", type=float, default=0.05, help="voxel edge [m] (default 0.05)")
    p.add_argument("--orientations", type=int, default=64,
                   help="orientations per voxel (default 64)")  # fmt: skip
    p.add_argument("--out", default=None, metavar="NPZ",
                   help="map file to write (default: <robot>_reach.npz)")  # fmt: skip
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", default=None, metavar="ADDR",
                       help="a Dask scheduler address, e.g. tcp://host:8786")  # fmt: skip
    where.add_argument("--local", action="store_true",
                       help="solve in this process (no Dask)")  # fmt: skip
    p.add_argument("--workers", type=int, default=None,
                   help="workers of the LocalCluster (default: the number of cores)")  # fmt: skip
    p.add_argument("--bounds", type=float, nargs=6, default=None,
                   metavar=("X0", "Y0", "Z0", "X1", "Y1", "Z1"),
                   help="box of the voxel centres [m] (default: the robot's reach)")  # fmt: skip
    p.add_argument("--solver", default="auto", choices=["auto", "closed", "numeric"])
    p.add_argument("--seed", type=int, default=0, help="seed of the numeric restarts")
    p.add_argument("--tol-pos", type=float, default=1e-4, help="position tolerance [m]")
    p.add_argument("--tol-rot", type=float, default=1e-3, help="rotation tolerance [rad]")
    p.add_argument("--max-restarts", type=int, default=10, help="numeric restarts per target")
    p.add_argument("--chunk-size", type=int, default=None, help="voxels per chunk")
    p.add_argument("--timeout", type=float, default=10.0,
                   help="seconds the scheduler has to answer (default 10)")  # fmt: skip
    p.add_argument("--keep-parts", action="store_true",
                   help="keep OUT.parts/ (finished chunks) after writing the map")  # fmt: skip
    p.add_argument("--plot", metavar="PNG", default=None, help="save a z slice of the map")
    p.add_argument("--plot-z", type=float, default=None,
                   help="height of that slice [m] (default: the middle layer)")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``armature reach``; armature errors print one line (exit status 2).

    Returns:
        0 when the map is written.
    """
    import armature as am

    robot = load_robot(args)
    out = Path(args.out) if args.out else Path(f"{robot.name}_reach.npz")
    parts = out.with_name(out.name + ".parts")
    client = args.scheduler if args.scheduler else ("local-process" if args.local else None)
    bounds = None if args.bounds is None else [args.bounds[:3], args.bounds[3:]]
    t0 = time.perf_counter()
    m = am.reachability(
        robot,
        voxel=args.voxel,
        orientations=args.orientations,
        client=client,
        bounds=bounds,
        seed=args.seed,
        chunk_size=args.chunk_size,
        solver=args.solver,
        tol_pos=args.tol_pos,
        tol_rot=args.tol_rot,
        max_restarts=args.max_restarts,
        workdir=parts,
        progress=False if args.no_progress else None,
        timeout=args.timeout,
        n_workers=args.workers,
    )
    dt = time.perf_counter() - t0
    m.save(out)
    if not args.keep_parts:
        shutil.rmtree(parts, ignore_errors=True)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        z = args.plot_z if args.plot_z is not None else float(
            m.origin[2] + (m.shape[2] // 2) * m.voxel)  # fmt: skip
        m.slice(z=z).plot(path=args.plot)
    n = m.counts
    print(f"{robot.name}: {m.shape[0]}x{m.shape[1]}x{m.shape[2]} voxels of {m.voxel:g} m x "
          f"{m.n_orientations} orientations, {int((n > 0).sum())} reachable, "
          f"{int((n == m.n_orientations).sum())} dexterous, {dt:.1f} s -> {out}")  # fmt: skip
    return 0
