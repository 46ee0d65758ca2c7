"""IK benchmark: armature beside EAIK, ik-geo, the Robotics Toolbox, Pinocchio and ikpy.

Like with like:

* **Same targets for every solver of a robot**: FK (armature's) of random q inside the
  limits, built once, before any timing, in each library's own input layout (4x4 arrays,
  ``SE3`` objects, nested lists).
* **Bare calls**: each solver is timed as a list comprehension of its own fastest
  documented call over the pre-built targets (``[bot.calculate_IK(T) for T in Ts]``), or
  as one call of its batch API; nothing is subtracted and no harness code runs inside the
  timing. Converting the answers (ik-geo's and EAIK's joint angles to armature's order)
  and verifying them come after.
* **One success rule**: a returned q counts when, after moving each revolute joint by a
  multiple of 2π into its limits where one fits, it lies inside the joint limits and
  armature's FK of it is within 1e-6 m and 1e-6 rad of the target. All-solution solvers:
  the target counts when at least one returned solution passes; the table also gives the
  mean number of distinct passing solutions per target.
* **Groups**: all-solution calls are compared with all-solution calls (armature
  ``ik_all(..., equivalents=False)``, EAIK, ik-geo), one-solution calls with one-solution
  calls (``robot.ik``, RTB ``ikine_a``; the numeric solvers). Each group's ratio is
  *solver / armature's first row of the group* (> 1: armature is faster).

Timing: every repeat times each solver of a group once, their order rotated from one
repeat to the next, so load on a shared machine hits them alike; the table gives min and
median per-target time over the repeats and the run-to-run range (max / min). JIT
warm-up is excluded (every solver runs once first).

    python benchmarks/bench_ik.py                       # full run, a few minutes
    python benchmarks/bench_ik.py --quick               # smoke test, < 60 s
    python benchmarks/bench_ik.py --out benchmarks/results/ik.md
    python benchmarks/bench_ik.py --closed-form-only    # the EAIK / ik-geo rows only
"""

from __future__ import annotations

import argparse
import contextlib
import io
import statistics
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

import armature as am
from armature.ik import ik, ik_all
from armature.ik._analysis import chain_geometry
from armature.kinematics import fk

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _env import environment, markdown_env  # noqa: E402
from bench_kinematics import ROBOTS_DIR, _rtb_urdf, _urdf_path  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results" / "ik.md"
PEERS = ("eaik", "ik-geo", "roboticstoolbox-python", "spatialmath-python", "pin", "ikpy")
TOL = 1e-6  # [m] and [rad]: the one success rule
TWO_PI = 2.0 * np.pi


# ---------------------------------------------------------------------- the one rule


def _rot_err(R1: np.ndarray, R2: np.ndarray) -> float:
    c = np.clip(0.5 * (np.trace(R1.T @ R2) - 1.0), -1.0, 1.0)
    return float(np.arccos(c))


def _into_limits(robot: am.Robot, q: np.ndarray) -> np.ndarray:
    """Each joint moved by a multiple of 2π into its limits where one fits (else kept)."""
    q = np.array(q, dtype=float)
    lo, hi = robot.lower, robot.upper
    bounded = np.isfinite(lo) & np.isfinite(hi)
    k = np.ceil((np.where(bounded, lo, q) - q) / TWO_PI)  # smallest shift reaching the lower
    shifted = q + k * TWO_PI
    fits = bounded & (shifted <= hi)
    q[fits] = shifted[fits]
    return q


def valid(robot: am.Robot, q, T: np.ndarray) -> bool:
    """In limits (after the 2π move) and FK-verified to TOL by armature's FK."""
    q = np.asarray(q, dtype=float).ravel()
    if q.shape != (robot.dof,) or not np.isfinite(q).all():
        return False
    q = _into_limits(robot, q)
    if not ((q >= robot.lower) & (q <= robot.upper)).all():
        return False
    E = fk(robot, q)
    return bool(
        np.linalg.norm(E[:3, 3] - T[:3, 3]) <= TOL and _rot_err(E[:3, :3], T[:3, :3]) <= TOL
    )


def _distinct(robot: am.Robot, qs: list[np.ndarray]) -> int:
    keep: list[np.ndarray] = []
    for q in qs:
        q = _into_limits(robot, q)
        if all(np.abs(q - k).max() > 1e-6 for k in keep):
            keep.append(q)
    return len(keep)


# ---------------------------------------------------------------------- timing


@dataclass
class Solver:
    """One solver on one robot's targets.

    A loop solver's ``run(chunk)`` is the bare list comprehension of its call over a chunk of
    its pre-built per-target ``inputs``; a batch solver (``inputs`` None) has one ``run(None)``
    over every target.
    """

    group: str  # "all solutions" | "one solution" | "numeric"
    name: str
    run: Callable[[list | None], object]
    answers: Callable[[object], list[list[np.ndarray]]]  # per target: candidate q's
    n: int  # targets
    inputs: list | None = None
    chunks: list = field(default_factory=list)
    times: list[list[float]] = field(default_factory=list)  # [chunk][repeat] seconds
    success: float = float("nan")
    n_valid: float = float("nan")

    def per_target_us(self) -> tuple[float, list[float]]:
        """(sum over chunks of each chunk's min, every repeat's total), µs per target."""
        best = sum(min(t) for t in self.times) / self.n * 1e6
        totals = [sum(t[r] for t in self.times) / self.n * 1e6 for r in range(len(self.times[0]))]
        return best, totals


@dataclass
class Case:
    robot_label: str
    robot: am.Robot
    Ts: np.ndarray
    solvers: list[Solver] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)


def _verify(case: Case, s: Solver, out: object) -> None:
    per = s.answers(out)
    ok, nv = [], []
    for cands, T in zip(per, case.Ts, strict=True):
        good = [q for q in cands if valid(case.robot, q, T)]
        ok.append(bool(good))
        nv.append(_distinct(case.robot, good))
    s.success, s.n_valid = float(np.mean(ok)), float(np.mean(nv))


def _run_all(s: Solver) -> object:
    if s.inputs is None:
        return s.run(None)
    return [y for c in s.chunks for y in s.run(c)]  # type: ignore[union-attr]


def time_cases(cases: list[Case], repeats: int, chunk: int) -> None:
    """Warm-up and verification, then ``repeats`` interleaved timings.

    Loop solvers are timed chunk by chunk (``chunk`` targets each) and a chunk's time is its
    min over the repeats: on a loaded machine a short slice is more often undisturbed.
    """
    for case in cases:
        for s in list(case.solvers):
            xs = s.inputs
            s.chunks = (
                [None] if xs is None else [xs[i : i + chunk] for i in range(0, len(xs), chunk)]
            )
            s.times = [[] for _ in s.chunks]
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    _verify(case, s, _run_all(s))  # warm-up (JIT, caches) and the answers
            except Exception as e:
                if s.name.startswith("armature"):
                    raise
                case.solvers.remove(s)
                case.skipped.append(f"{s.name}: {type(e).__name__}: {str(e)[:200]}")
    for rep in range(repeats):
        for case in cases:
            k = rep % len(case.solvers)
            order = case.solvers[k:] + case.solvers[:k]
            for j in range(max(len(s.chunks) for s in order)):
                for s in order:
                    if j >= len(s.chunks):
                        continue
                    c = s.chunks[j]
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        t0 = time.perf_counter()
                        s.run(c)
                        dt = time.perf_counter() - t0
                    s.times[j].append(dt)
        print(f"  repeat {rep + 1}/{repeats} done", file=sys.stderr)


def _try(case: Case, peer: str, make: Callable[[], list[Solver]]) -> None:
    try:
        case.solvers += make()
    except ImportError as e:
        case.skipped.append(f"{peer}: not installed ({e.name})")
    except Exception as e:  # noqa: BLE001 - a peer that cannot load the robot is reported
        case.skipped.append(f"{peer}: {type(e).__name__}: {str(e)[:200]}")


# ---------------------------------------------------------------------- closed form


def closed_form_case(name: str, n: int) -> Case:
    robot = am.models.get(name)
    Ts = fk(robot, robot.random_q(n, seed=1))
    Tl = [np.ascontiguousarray(T) for T in Ts]
    case = Case(name, robot, Ts)

    def run_all(Tc):
        return [ik_all(robot, T, equivalents=False) for T in Tc]

    def run_one(Tc):
        return [robot.ik(T) for T in Tc]

    def run_batch(_):
        return ik(robot, Ts)

    case.solvers += [
        Solver("all solutions", "armature ik_all(T, equivalents=False)", run_all,
               lambda out: [list(S.q) for S in out], n, Tl),
        Solver("one solution", "armature robot.ik(T) (nearest closed form)", run_one,
               lambda out: [[r.q] for r in out], n, Tl),
        Solver("one solution", f"armature ik(robot, Ts) batch of {n}, per target", run_batch,
               lambda out: [[q] for q in out.q], n),
    ]  # fmt: skip

    g = chain_geometry(robot)
    # the peers get armature's POE geometry: p_01 = P0, p_i,i+1 = P_i − P_i−1, p_6T = tip − P5
    Pv = np.vstack([g.P[0], np.diff(g.P, axis=0), g.M[:3, 3] - g.P[5]])

    def to_q(theta) -> np.ndarray:
        q = np.empty(robot.dof)
        q[g.qidx] = (np.asarray(theta, dtype=float) - g.off) / g.mult
        return q

    def make_eaik() -> list[Solver]:
        import eaik.pybindings.EAIK as EAIK

        bot = EAIK.Robot(g.H.T, Pv.T, g.M[:3, :3], [], True)
        calc, batched = bot.calculate_IK, bot.calculate_IK_batched

        def run(Tc):
            return [calc(T) for T in Tc]

        def answers(out):
            return [[to_q(q) for q in s.Q] for s in out]

        return [
            Solver("all solutions", "EAIK calculate_IK(T)", run, answers, n, Tl),
            *(Solver("all solutions", f"EAIK calculate_IK_batched(Ts, {k} thread(s)), per"
                     " target", lambda _, k=k: batched(Tl, k), answers, n) for k in (1, 2)),
        ]  # fmt: skip

    def make_ikgeo() -> list[Solver]:
        from ik_geo import Robot as IGRobot

        three = bool(np.allclose(np.cross(g.H[1], g.H[2]), 0) and
                     np.allclose(np.cross(g.H[2], g.H[3]), 0))  # fmt: skip
        make = IGRobot.three_parallel_two_intersecting if three else IGRobot.spherical_two_parallel
        P = Pv
        if not three:
            # ik-geo's spherical solvers want the wrist axes' points at their intersection
            # (p_45 = p_56 = 0): move joints 4 and 6's points along their axes to joint 5's
            wc = g.P[4]
            for i in (3, 5):
                d = wc - g.P[i]
                if np.linalg.norm(d - (d @ g.H[i]) * g.H[i]) > 1e-12:
                    raise RuntimeError(f"wrist axes do not meet (joint {i + 1})")
            P = np.vstack([g.P[0], np.diff(g.P[:3], axis=0), wc - g.P[2], np.zeros((2, 3)),
                           g.M[:3, 3] - wc])  # fmt: skip
        bot = make(g.H.tolist(), P.tolist())
        get = bot.get_ik
        # ik-geo solves for the last joint's frame: the tool rotation comes off; it reads
        # the nested rotation list column by column (its own layout, built here)
        R6T = g.M[:3, :3]
        args = [((T[:3, :3] @ R6T.T).T.tolist(), T[:3, 3].tolist()) for T in Tl]

        def run(chunk):
            return [get(R, p) for R, p in chunk]

        def answers(out):
            return [[to_q(s[0]) for s in sols] for sols in out]

        kind = "three_parallel_two_intersecting" if three else "spherical_two_parallel"
        return [Solver("all solutions", f"ik-geo {kind}.get_ik(R, p)", run, answers, n, args)]

    _try(case, "eaik", make_eaik)
    _try(case, "ik-geo", make_ikgeo)
    return case


def rtb_puma_case(n: int) -> Case:
    """One solution, configuration 'lun', on RTB's own DH PUMA and armature's same table."""
    Tz = np.eye(4)
    Tz[2, 3] = 26.45 * 0.0254  # RTB's d1 (floor to shoulder) as armature's base shift
    robot = am.models.puma560("corke").with_base(Tz)
    Ts = fk(robot, robot.random_q(n, seed=5))
    Tl = [np.ascontiguousarray(T) for T in Ts]
    case = Case('puma560("corke") = RTB DH.Puma560', robot, Ts)

    def run_nearest(Tc):
        return [robot.ik(T) for T in Tc]

    def run_lun(Tc):
        return [robot.ik(T, config="lun") for T in Tc]

    case.solvers += [
        Solver("one solution", "armature robot.ik(T) (nearest)", run_nearest,
               lambda out: [[r.q] for r in out], n, Tl),
        Solver("one solution", 'armature robot.ik(T, config="lun")', run_lun,
               lambda out: [[r.q] for r in out], n, Tl),
    ]  # fmt: skip

    def make_rtb() -> list[Solver]:
        import roboticstoolbox as rtb
        from spatialmath import SE3

        p = rtb.models.DH.Puma560()
        d = max(np.abs(p.fkine(q).A - robot.fk(q)).max() for q in robot.random_q(20, seed=9))
        if d > 1e-9:
            raise RuntimeError(f"RTB's PUMA differs from armature's by {d:.1e}")
        Ss = [SE3(T, check=False) for T in Tl]
        solve = p.ikine_a

        def run(chunk):
            return [solve(S, "lun") for S in chunk]

        return [Solver("one solution", 'RTB DH.Puma560.ikine_a(SE3, "lun")', run,
                       lambda out: [[np.asarray(s.q)] if s.success else [] for s in out],
                       n, Ss)]  # fmt: skip

    _try(case, "roboticstoolbox", make_rtb)
    return case


# ---------------------------------------------------------------------- numeric

NUMERIC = (
    ("Panda", "franka_panda.urdf", "panda_link8"),
    ("UR5", "ur5.urdf", "tool0"),
    ("iiwa 14", "kuka_lbr_iiwa_14_r820.urdf", "tool0"),
)


def numeric_case(label: str, fname: str, tip: str, n: int) -> Case:
    path = ROBOTS_DIR / fname
    robot = am.Robot.from_urdf(path, tip=tip)
    Ts = fk(robot, robot.random_q(n, seed=2))
    Tl = [np.ascontiguousarray(T) for T in Ts]
    case = Case(f"{label} (URDF, numeric)", robot, Ts)

    def run_single(Tc):
        return [ik(robot, T, solver="numeric") for T in Tc]

    def run_batch(_):
        return ik(robot, Ts, solver="numeric")

    case.solvers += [
        Solver("numeric", "armature ik(T, solver='numeric') (LM, limits, restarts)",
               run_single, lambda out: [[r.q] for r in out], n, Tl),
        Solver("numeric", f"armature ik(Ts, solver='numeric') batch of {n}, per target",
               run_batch, lambda out: [[q] for q in out.q], n),
    ]  # fmt: skip

    def make_rtb() -> list[Solver]:
        R = _rtb_urdf(path)
        ets = R.ets(end=tip)
        if ets.n != robot.dof:
            raise RuntimeError(f"ETS to {tip} has {ets.n} joints, armature {robot.dof}")
        d = max(np.abs(ets.eval(q) - robot.fk(q)).max() for q in robot.random_q(20, seed=9))
        if d > 1e-9:
            raise RuntimeError(f"RTB's ETS differs from armature's FK by {d:.1e}")
        solve = ets.ik_LM

        # its stopping rule is E = ½|e|² < tol: 1e-13 gives |e| < 4.5e-7, inside TOL
        def run(Tc):
            return [solve(T, tol=1e-13, joint_limits=True) for T in Tc]

        return [Solver("numeric", "RTB ets.ik_LM(T, tol=1e-13, joint_limits=True) (C++)", run,
                       lambda out: [[np.asarray(s.q)] if s.success else [] for s in out],
                       n, Tl)]  # fmt: skip

    def make_pin() -> list[Solver]:
        import pinocchio as pin

        full = pin.buildModelFromUrdf(str(path))
        keep = set(robot.joint_names)
        lock = [i for i in range(1, full.njoints) if full.names[i] not in keep]
        model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
        if [model.names[i] for i in range(1, model.njoints)] != list(robot.joint_names):
            raise RuntimeError("joint layout differs")
        data = model.createData()
        fid = model.getFrameId(tip)
        targets = [pin.SE3(T[:3, :3].copy(), T[:3, 3].copy()) for T in Tl]
        q_start = pin.neutral(model)
        eye6 = np.eye(6)

        def solve(target):  # the CLIK loop of Pinocchio's documentation (it has no IK call)
            q = q_start
            for _ in range(1000):
                pin.forwardKinematics(model, data, q)
                pin.updateFramePlacement(model, data, fid)
                iMd = data.oMf[fid].actInv(target)
                err = pin.log(iMd).vector
                if np.linalg.norm(err) < 1e-7:
                    break
                J = pin.computeFrameJacobian(model, data, q, fid)
                J = -pin.Jlog6(iMd.inverse()) @ J
                v = -J.T @ np.linalg.solve(J @ J.T + 1e-12 * eye6, err)
                q = pin.integrate(model, q, v * 0.1)
            return q

        def run(chunk):
            return [solve(t) for t in chunk]

        return [Solver("numeric", "Pinocchio CLIK loop of its docs (Python, no limits)", run,
                       lambda out: [[q] for q in out], n, targets)]  # fmt: skip

    def make_ikpy() -> list[Solver]:
        import logging

        import ikpy.chain

        base, chain_joints = _urdf_path(path, tip)
        elements = [base]
        for jname, _typ, child in chain_joints:
            elements += [jname, child]
        logging.getLogger("ikpy").setLevel(logging.ERROR)
        with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()):
            warnings.simplefilter("ignore")
            c = ikpy.chain.Chain.from_urdf_file(str(path), base_elements=elements)
            links = c.links[: 1 + len(chain_joints)]
            mask = [lk.joint_type != "fixed" for lk in links]
            mask[0] = False
            chain = ikpy.chain.Chain(links, active_links_mask=mask)
        pos = {lk.name: i for i, lk in enumerate(links)}
        idx = np.array([pos[j] for j in robot.joint_names])
        solve = chain.inverse_kinematics_frame

        def run(Tc):
            return [solve(T, orientation_mode="all") for T in Tc]

        return [Solver("numeric", "ikpy inverse_kinematics_frame(T, orientation_mode='all')",
                       run, lambda out: [[np.asarray(f)[idx]] for f in out], n, Tl)]  # fmt: skip

    _try(case, "roboticstoolbox", make_rtb)
    _try(case, "pinocchio", make_pin)
    _try(case, "ikpy", make_ikpy)
    return case


# ---------------------------------------------------------------------- report


def _f(x: float) -> str:
    return f"{x:,.0f}" if x >= 100 else f"{x:.2f}" if x < 10 else f"{x:.1f}"


def report(cases: list[Case], args, repeats: int, elapsed: float) -> str:
    lines = [
        "# IK benchmark: armature beside EAIK, ik-geo, the Robotics Toolbox, Pinocchio, ikpy",
        "",
        f"Generated by `benchmarks/bench_ik.py{' --quick' if args.quick else ''}` on"
        f" {datetime.now(UTC):%Y-%m-%d %H:%M} UTC in {elapsed:.0f} s; {repeats} repeats"
        " interleaved (order rotated per repeat).",
        "",
        f"- Closed form: {args.n} targets per robot; numeric: {args.n_numeric} targets per"
        " robot, the same for every solver of that robot. Loop solvers are timed in chunks"
        f" of {args.chunk} targets, interleaved chunk by chunk across the solvers: *min µs* ="
        " the sum over chunks of each chunk's min over the repeats / the target count (the"
        " least disturbed estimate on a loaded machine); *median µs* = the median over the"
        " repeats of a whole repeat's time per target; *range* = max / min of those repeat"
        " times. Batch rows are one call over all targets.",
        "- Success: at least one returned q inside the joint limits (after a 2π move where"
        f" one fits) with armature's FK within {TOL:g} m and {TOL:g} rad of the target; *sols*:"
        " distinct passing solutions per target (mean). Verification is outside the timing.",
        "- Ratio: min / the min of armature's first row of the same group on the same robot"
        " (> 1: armature is faster, < 1: **the peer is faster**). armature's `ik_all` and"
        " `robot.ik` times include its limit checks and FK verification; the peers' do not.",
        "",
        "| robot | group | solver | success | sols | min µs | median µs | range | ratio |",
        "|---|---|---|--:|--:|--:|--:|--:|--:|",
    ]
    notes: list[str] = []
    for case in cases:
        ref: dict[str, float] = {}
        for s in case.solvers:
            lo, totals = s.per_target_us()
            ref.setdefault(s.group, lo)
            ratio = lo / ref[s.group]
            lines.append(
                f"| {case.robot_label} | {s.group} | {s.name} | {100 * s.success:.1f}% |"
                f" {s.n_valid:.2f} | {_f(lo)} | {_f(statistics.median(totals))} |"
                f" {max(totals) / min(totals):.2f} | {ratio:.2f} |"
            )
        notes += [f"- {case.robot_label}: skipped {s}" for s in case.skipped]
    lines += ["", "## Notes", "", *(notes or ["- No peer was skipped."])]
    lines += [
        "- EAIK and ik-geo get armature's own POE geometry of each robot (axes, points, tool"
        " rotation), so they solve exactly armature's chain; their angles are mapped to"
        " armature's joints (offsets, signs) after the timing.",
        '- RTB `ikine_a` and armature\'s `config="lun"` pick the same single configuration;'
        " `robot.ik` without config picks the in-limits solution nearest q0.",
        "- The numeric rows start from each solver's own default (armature: q0 = zeros with"
        " random restarts; RTB: random start with restarts; Pinocchio: neutral; ikpy: zeros).",
        "",
        "## Environment",
        "",
        markdown_env(environment(PEERS)),
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="few targets and repeats (< 60 s)")
    ap.add_argument("--n", type=int, default=1000, help="closed-form targets per robot")
    ap.add_argument("--n-numeric", type=int, default=100, help="numeric targets per robot")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--chunk", type=int, default=50, help="targets per timed chunk")
    ap.add_argument("--out", type=Path, default=None, help=f"markdown output (e.g. {RESULTS})")
    ap.add_argument("--closed-form-only", action="store_true",
                    help="only the closed-form robots beside EAIK and ik-geo")  # fmt: skip
    args = ap.parse_args(argv)
    if args.quick:
        args.n, args.n_numeric, args.repeat, args.chunk = 100, 5, 3, 25
    started = time.perf_counter()
    cases = [closed_form_case(nm, args.n) for nm in ("puma560", "ur5", "ur5_urdf", "abb_irb2400")]
    if not args.closed_form_only:
        cases.append(rtb_puma_case(args.n if args.quick else min(args.n, 300)))
        cases += [numeric_case(*c, args.n_numeric) for c in NUMERIC]
    time_cases(cases, args.repeat, args.chunk)
    text = report(cases, args, args.repeat, time.perf_counter() - started)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
