"""Batch scaling: what a batch of N costs against N single calls, and whether it uses the cores.

For armature's public batch calls — ``robot.fk(Q)``, ``robot.jacobian(Q)`` (UR5 URDF), and
``ik(robot, Ts)`` closed form (PUMA 560) and numeric (UR5 URDF) — and every N, it measures

* the batch's wall time per item (one call on the (N, ...) array),
* the same items as single calls (a bare loop of ``robot.fk(q)`` over pre-built rows),
* *batch / singles*: the batch's time over the N single calls' time (target ≤ 2 for
  every N ≥ 1, < 1 where batching pays),
* *cores*: process CPU time / wall time during the batch (≈ 1: one thread; ≈ 2: both
  cores of this machine), and *threads*: how many threads of the process did real work
  during the batch (from ``/proc/self/task``, which load on the machine does not bias).

Each repeat times the batch and the single calls back to back for every N (interleaved);
the table gives min over the repeats for the ratios, the median and the run-to-run range.
JIT warm-up is excluded.

A second table puts the batch FK and Jacobian of 10,000 UR5 poses under load: as the machine
is found, then with one more core kept busy by a burner process. It times the public call
(which picks one thread or numba's pool per call, measuring both:
``armature.kinematics._fk.BatchDispatch``) against the one-thread kernel and the pool
kernel called directly; the public call must never be much slower than one thread.

    python benchmarks/bench_batch.py                 # full, a few minutes
    python benchmarks/bench_batch.py --quick         # smoke test, < 60 s
    python benchmarks/bench_batch.py --out benchmarks/results/batch.md
    python benchmarks/bench_batch.py --load-only     # only the table under load
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import armature as am
from armature.ik import ik

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _env import environment, markdown_env  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results" / "batch.md"
ROBOTS_DIR = Path(__file__).resolve().parents[1] / "tests" / "robots"


@dataclass
class Point:
    """One (call, N): the batch and its single-call twin."""

    call: str
    n: int
    batch: Callable[[], object]
    singles: Callable[[], object]
    number: int = 1
    t_batch: list[float] = field(default_factory=list)  # s per item
    t_single: list[float] = field(default_factory=list)  # s per item
    cores: list[float] = field(default_factory=list)
    work: dict[int, float] = field(default_factory=dict)  # CPU ticks per thread, all repeats


def _points(sizes_fk: list[int], sizes_ik: list[int], sizes_num: list[int]) -> list[Point]:
    ur5 = am.Robot.from_urdf(ROBOTS_DIR / "ur5.urdf", tip="tool0")
    puma = am.models.get("puma560")
    pts: list[Point] = []
    for n in sizes_fk:
        Q = ur5.random_q(n, seed=1)
        rows = list(Q)
        fk, jac = ur5.fk, ur5.jacobian
        pts.append(Point("robot.fk(Q), UR5", n, lambda Q=Q, fk=fk: fk(Q),
                         lambda rows=rows, fk=fk: [fk(q) for q in rows]))  # fmt: skip
        pts.append(Point("robot.jacobian(Q), UR5", n, lambda Q=Q, jac=jac: jac(Q),
                         lambda rows=rows, jac=jac: [jac(q) for q in rows]))  # fmt: skip
    for n in sizes_ik:
        Ts = puma.fk(puma.random_q(n, seed=2))
        Tl = list(Ts)
        pik = puma.ik
        pts.append(Point("ik(robot, Ts) closed form, PUMA 560", n, lambda Ts=Ts: ik(puma, Ts),
                         lambda Tl=Tl, pik=pik: [pik(T) for T in Tl]))  # fmt: skip
    for n in sizes_num:
        Ts = ur5.fk(ur5.random_q(n, seed=3))
        Tl = list(Ts)
        pts.append(Point("ik(robot, Ts, solver='numeric'), UR5", n,
                         lambda Ts=Ts: ik(ur5, Ts, solver="numeric"),
                         lambda Tl=Tl: [ik(ur5, T, solver="numeric") for T in Tl]))  # fmt: skip
    return pts


def _thread_cpu() -> dict[int, float]:
    """CPU time [ticks] of each thread of this process (Linux /proc; {} elsewhere)."""
    out: dict[int, float] = {}
    try:
        for tid in os.listdir("/proc/self/task"):
            with open(f"/proc/self/task/{tid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            out[int(tid)] = float(fields[11]) + float(fields[12])  # utime + stime
    except OSError:
        return {}
    return out


def _add_work(acc: dict[int, float], before: dict[int, float], after: dict[int, float]) -> None:
    """Add each thread's CPU ticks between ``before`` and ``after`` into ``acc``."""
    for t, v in after.items():
        acc[t] = acc.get(t, 0.0) + v - before.get(t, 0.0)


def _threads_busy(work: dict[int, float]) -> int:
    """Threads that did at least a fifth of the busiest thread's work (summed over repeats).

    The counters tick at 100 Hz: a thread needs 2 ticks to count, so a few ticks of
    bookkeeping in numba's pool do not pass for work; 0: too little work to tell.
    """
    top = max(work.values(), default=0.0)
    return sum(w >= max(0.2 * top, 2.0) for w in work.values())


def _calibrate(p: Point, budget: float) -> None:
    p.batch()  # warm-up: JIT and caches
    p.singles()
    t0 = time.perf_counter()
    p.batch()
    dt = time.perf_counter() - t0
    p.number = max(1, int(budget / max(dt, 1e-7)))


def run(points: list[Point], repeats: int, budget: float) -> None:
    for p in points:
        _calibrate(p, budget)
    for rep in range(repeats):
        for p in points:
            th0 = _thread_cpu()
            c0, t0 = time.process_time(), time.perf_counter()
            for _ in range(p.number):
                p.batch()
            wall = time.perf_counter() - t0
            p.cores.append((time.process_time() - c0) / wall)
            _add_work(p.work, th0, _thread_cpu())
            p.t_batch.append(wall / p.number / p.n)
            t0 = time.perf_counter()
            for _ in range(p.number):
                p.singles()
            p.t_single.append((time.perf_counter() - t0) / p.number / p.n)
        print(f"  repeat {rep + 1}/{repeats} done", file=sys.stderr)


def _us(x: float) -> str:
    x *= 1e6
    return f"{x:,.0f}" if x >= 100 else f"{x:.1f}" if x >= 10 else f"{x:.2f}"


def _layer() -> str:
    import numba

    try:
        return str(numba.threading_layer())
    except ValueError:  # no parallel region ran
        return "none started"


def _burn() -> None:  # pragma: no cover - runs in the burner process
    """Keep one core busy (pinned to the last CPU this process may use) until killed."""
    try:
        os.sched_setaffinity(0, {max(os.sched_getaffinity(0))})
    except (AttributeError, OSError):
        pass
    x = 0
    while True:
        x += 1


def _loadavg() -> str:
    try:
        with open("/proc/loadavg") as f:
            return " ".join(f.read().split()[:3])
    except OSError:
        return "n/a"


class _Forced:
    """A stand-in for a BatchDispatch that always takes one path (the baselines)."""

    pooled = False

    def __init__(self, use_pool: bool) -> None:
        self.use_pool = use_pool

    def run(self, serial, pool, model, Q, *outs) -> None:  # noqa: ANN001
        (pool if self.use_pool else serial)(model, Q, *outs)


def load_rows(repeats: int, n: int = 10_000, rounds: int = 3) -> list[str]:
    """Rows of the table under load: the public call against one thread and the pool.

    Each path is timed in blocks of its own calls (the baselines are the public call with
    the dispatch forced), one thread first and the pool last, then a pause: a pool's
    threads spin a while after a parallel region and would slow whatever runs next.
    """
    from armature.kinematics import _fk, _jacobian

    ur5 = am.Robot.from_urdf(ROBOTS_DIR / "ur5.urdf", tip="tool0")
    Q = ur5.random_q(n, seed=1)
    calls = {"fk": (ur5.fk, _fk, "_FK_BATCH"), "jacobian": (ur5.jacobian, _jacobian, "_JAC_BATCH")}
    rows = []
    for condition in ("as found", "one more core busy"):
        burner = None
        if condition != "as found":
            burner = multiprocessing.get_context("spawn").Process(target=_burn, daemon=True)
            burner.start()
            time.sleep(1.0)  # let it take its core
        try:
            load = _loadavg()
            for name, (f, module, attr) in calls.items():
                auto = getattr(module, attr)
                times: dict[str, list[float]] = {"one": [], "public": [], "pool": []}
                pooled = 0
                for _ in range(rounds):
                    for key in times:
                        disp = auto if key == "public" else _Forced(key == "pool")
                        setattr(module, attr, disp)
                        try:
                            f(Q)  # warm
                            for _ in range(repeats):
                                t0 = time.perf_counter()
                                f(Q)
                                times[key].append(time.perf_counter() - t0)
                                pooled += key == "public" and auto.pooled
                        finally:
                            setattr(module, attr, auto)
                        time.sleep(0.3)
                med = {k: statistics.median(v) for k, v in times.items()}
                mean = {k: statistics.fmean(v) for k, v in times.items()}
                rows.append(
                    f"| robot.{name}(Q), UR5 | {n:,} | {condition} (load {load}) |"
                    f" {med['public'] * 1e3:.2f} / {mean['public'] * 1e3:.2f} |"
                    f" {med['one'] * 1e3:.2f} / {mean['one'] * 1e3:.2f} |"
                    f" {med['pool'] * 1e3:.2f} / {mean['pool'] * 1e3:.2f} |"
                    f" {mean['public'] / mean['one']:.2f} |"
                    f" {pooled}/{rounds * repeats} |"
                )
        finally:
            if burner is not None:
                burner.kill()
                burner.join()
    return rows


def load_table(rows: list[str], repeats: int) -> list[str]:
    return [
        "## Under load: one thread or the pool",
        "",
        f"10,000 poses; 3 rounds of {repeats} calls per path, each path in blocks of its own;"
        " ms per call, median / mean (the mean carries the public call's occasional probe of"
        " the pool). *one thread* and *pool*: the public call with its choice forced."
        " *public / one thread*: means. *pool used*: public calls whose rest ran on the pool"
        " (probes included). A burner process pinned to one CPU makes the busy core.",
        "",
        "| call | N | machine | public ms | one thread ms | pool ms | public / one thread |"
        " pool used |",
        "|---|--:|---|--:|--:|--:|--:|--:|",
        *rows,
    ]


def report(points: list[Point], args, elapsed: float, load: list[str]) -> str:
    import numba

    lines = [
        "# Batch scaling: a batch of N against N single calls",
        "",
        f"Generated by `benchmarks/bench_batch.py{' --quick' if args.quick else ''}` on"
        f" {datetime.now(UTC):%Y-%m-%d %H:%M} UTC in {elapsed:.0f} s; {args.repeat} repeats,"
        f" batch and single calls interleaved; numba threads: {numba.get_num_threads()},"
        f" threading layer: {_layer()}.",
        "",
        "- µs per item; min and median over the repeats, *range* = max / min of the batch"
        " times. *batch / singles* = batch min / single-call min (≤ 2 is the target for every"
        " N; < 1: the batch is cheaper). *cores* = CPU time / wall time during the batch"
        " (median): ≈ 1 one thread, ≈ 2 both cores — on a loaded machine it stays below"
        " that; *threads*: threads of the process that did at least a fifth of the busiest"
        " one's CPU time (and 2 clock ticks) during the batch calls of all repeats; from"
        " /proc, so load does not bias it; 0: too little work to tell; a pool thread that spins"
        " after an earlier parallel region counts too, as it holds a core).",
        "",
        "| call | N | batch min µs | batch median µs | range | single min µs |"
        " batch / singles | cores | threads |",
        "|---|--:|--:|--:|--:|--:|--:|--:|--:|",
    ]
    for p in points:
        lo, s_lo = min(p.t_batch), min(p.t_single)
        lines.append(
            f"| {p.call} | {p.n:,} | {_us(lo)} | {_us(statistics.median(p.t_batch))} |"
            f" {max(p.t_batch) / lo:.2f} | {_us(s_lo)} | {lo / s_lo:.2f} |"
            f" {statistics.median(p.cores):.2f} | {_threads_busy(p.work)} |"
        )
    lines += ["", *load_table(load, args.load_repeat)]
    lines += ["", "## Environment", "", markdown_env(environment())]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer sizes and repeats (< 60 s)")
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--out", type=Path, default=None, help=f"markdown output (e.g. {RESULTS})")
    ap.add_argument("--load-only", action="store_true", help="only the table under load")
    ap.add_argument("--load-repeat", type=int, default=300, help="calls per cell under load")
    args = ap.parse_args(argv)
    if args.load_only:
        text = "\n".join(load_table(load_rows(args.load_repeat), args.load_repeat))
        text += "\n\n## Environment\n\n" + markdown_env(environment()) + "\n"
        if args.out:
            args.out.write_text(text, encoding="utf-8")
        print(text)
        return 0
    if args.quick:
        args.repeat = 3
        sizes = ([1, 100, 10_000], [1, 100, 1000], [1, 10])
        budget = 0.01
    else:
        sizes = ([1, 10, 100, 1000, 10_000, 100_000], [1, 10, 100, 1000, 10_000], [1, 10, 100])
        budget = 0.01
    started = time.perf_counter()
    pts = _points(*sizes)
    run(pts, args.repeat, budget)
    load = load_rows(args.load_repeat // (5 if args.quick else 1))
    text = report(pts, args, time.perf_counter() - started, load)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
