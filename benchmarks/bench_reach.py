"""Reachability maps: IK queries per second, one process vs a LocalCluster, and scaling.

For a closed-form robot (UR5, DH) and the numeric Panda (DH, 7 joints), one map each, built
by :func:`armature.reachability` in these ways:

* *process, all threads*: ``client="local-process"``, numba's threads on every core;
* *process, 1 thread*: the same with ``numba.set_num_threads(1)`` — the per-core rate;
* *LocalCluster, n workers*: a ``distributed.LocalCluster`` of n processes, one thread each,
  started before the timing (its start-up is timed separately), for n = 1, 2.

Rates are targets (voxel x orientation IK queries, each checked by FK) per second of the
whole call: grid, chunks, solves, FK checks, results back, merge. Every target of the
default box counts, also those outside the robot's reach ball (unreachable by a bound,
not solved: the box's corners). Repeats are interleaved
(each repeat runs every way once); the table gives the best and the median. JIT warm-up is
excluded (a first map is built before the timing). The report ends with an estimate of the
cluster for a 2 cm, 256-orientation Panda map from the measured per-core rate.

    python benchmarks/bench_reach.py                 # a few minutes
    python benchmarks/bench_reach.py --quick         # smoke test
    python benchmarks/bench_reach.py --out benchmarks/results/reach.md
"""

from __future__ import annotations

import argparse
import logging
import statistics
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

import numba

import armature as am
from armature.reach._grid import default_bounds, grid_from_bounds

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _env import environment, markdown_env  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results" / "reach.md"


def _cases(quick: bool) -> list[tuple[str, am.Robot, dict]]:
    ur5 = {"voxel": 0.15 if quick else 0.08, "orientations": 16 if quick else 32}
    panda = {"voxel": 0.35 if quick else 0.2, "orientations": 8 if quick else 16}
    return [("UR5 (closed form)", am.models.ur5(), ur5),
            ("Panda (numeric, 10 restarts)", am.models.panda(), panda)]  # fmt: skip


def _time(robot: am.Robot, client: object, kw: dict) -> float:
    t = time.perf_counter()
    am.reachability(robot, client=client, **kw)
    return time.perf_counter() - t


def main(argv: list[str] | None = None) -> int:  # noqa: PLR0915
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    from distributed import Client, LocalCluster

    all_threads = numba.get_num_threads()
    rows = []
    per_core: dict[str, float] = {}
    starts = []
    for label, robot, kw in _cases(args.quick):
        common = {**kw, "progress": False}
        m = am.reachability(robot, client="local-process", **common)  # warm-up, and the size
        n_targets = m.grid.size * m.n_orientations
        ways: dict[str, list[float]] = {"process, all threads": [], "process, 1 thread": [],
                                        "LocalCluster, 1 worker": [],
                                        "LocalCluster, 2 workers": []}  # fmt: skip
        clusters = {}
        for n in (1, 2):
            t0 = time.perf_counter()
            lc = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                              dashboard_address=":0", silence_logs=logging.ERROR)  # fmt: skip
            c = Client(lc)
            starts.append(time.perf_counter() - t0)
            am.reachability(robot, client=c, **{**common, "voxel": 0.5})  # workers warm
            clusters[n] = (lc, c)
        try:
            for _ in range(args.repeats):
                numba.set_num_threads(all_threads)
                ways["process, all threads"].append(_time(robot, "local-process", common))
                numba.set_num_threads(1)
                ways["process, 1 thread"].append(_time(robot, "local-process", common))
                numba.set_num_threads(all_threads)
                for n, (_, c) in clusters.items():
                    key = f"LocalCluster, {n} worker" + ("s" if n > 1 else "")
                    ways[key].append(_time(robot, c, common))
        finally:
            for lc, c in clusters.values():
                c.close()
                lc.close()
        for way, ts in ways.items():
            best, med = min(ts), statistics.median(ts)
            rows.append((label, f"{m.shape[0]}x{m.shape[1]}x{m.shape[2]} x {m.n_orientations}",
                         n_targets, way, n_targets / best, n_targets / med, best))  # fmt: skip
        per_core[label] = n_targets / min(ways["process, 1 thread"])
        rows.append((label, "", n_targets, "reached (fraction of targets)",
                     float(m.scores.mean()), float("nan"), float("nan")))  # fmt: skip

    lines = [f"# Reachability maps: IK queries per second ({datetime.now(UTC):%Y-%m-%d %H:%M} UTC)",
             "", "Targets per second of the whole `am.reachability` call (grid, chunks, batch IK,"
             " FK check of every answer, merge; every target of the default box counts, also"
             " the corners outside the reach ball, which are not solved); best / median of "
             "the interleaved repeats. "
             "LocalCluster rows: the cluster started before the timing.", "",
             "| robot | grid x orientations | targets | way | targets/s (best) | targets/s "
             "(median) | s (best) |", "|---|---|---:|---|---:|---:|---:|"]  # fmt: skip
    for label, g, n, way, best, med, sec in rows:
        if way.startswith("reached"):
            lines.append(f"| {label} | {g} | {n:,} | {way} | {best:.3f} | | |")
        else:
            lines.append(f"| {label} | {g} | {n:,} | {way} | {best:,.0f} | {med:,.0f} | "
                         f"{sec:.2f} |")  # fmt: skip
    lines += ["", f"LocalCluster start-up (n = 1 and 2 workers, each a fresh process that "
                  f"imports armature and loads the kernels from numba's cache on its first "
                  f"task): {', '.join(f'{s:.1f} s' for s in starts)}."]  # fmt: skip
    # the estimate: a 2 cm, 256-orientation Panda map, from the per-core rate measured here
    panda = am.models.panda()
    box = default_bounds(panda, 0.02, None)
    g = grid_from_bounds(box, 0.02)
    n = g.size * 256
    rate = per_core["Panda (numeric, 10 restarts)"]
    lines += ["", "## Estimate: a 2 cm, 256-orientation Panda map", "",
              f"The default box of the Panda (its sampled FK cloud grown by 5 % and a voxel) "
              f"is {g.shape[0]} x {g.shape[1]} x {g.shape[2]} = {g.size:,} voxels at 2 cm; "
              f"x 256 orientations = {n:,} IK queries. At the per-core rate measured here "
              f"({rate:,.0f} targets/s, one process, one numba thread, same solver settings and "
              "a box of the same shape, so a similar share of unreachable targets, which cost "
              "the most: every restart runs to its iteration limit):", "",
              "| cores | wall time |", "|---:|---:|"]  # fmt: skip
    for cores in (1, 16, 64, 256, 1024):
        sec = n / (rate * cores)
        lines.append(f"| {cores} | {sec / 3600:,.1f} h |" if sec >= 3600
                     else f"| {cores} | {sec / 60:,.1f} min |")  # fmt: skip
    lines += ["", "Chunks are independent and only their results (ceil(K / 8) bytes a voxel) "
              "travel back, so the time scales with 1 / cores until the scheduler's task rate "
              "(thousands of tasks a second) matters: at 4096 targets a chunk (16 voxels x 256 "
              f"orientations) that is {n // 4096:,} tasks; use a larger `chunk_size` on "
              "a thousand cores.", "", "The estimate assumes that the 2 cm map has the same "
              "shares of pruned, unreachable and reachable targets as the map measured here "
              "(the same box, so about the same; the cost of a target depends mostly on which "
              "of the three it is).", "", "## Environment", "",
              markdown_env(environment(["dask", "distributed"]))]  # fmt: skip
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out is not None:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
