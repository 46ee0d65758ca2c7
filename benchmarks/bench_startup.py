"""Start-up benchmark: what a new user waits for before armature's first answer.

Every measurement is a fresh Python process (``sys.executable``, so run this file with the
interpreter whose armature you want to measure), started from a small wrapper process
that reports the wall time from outside and the peak resident set size of the largest
process of the measurement (``RUSAGE_CHILDREN``: the controller's loop process included
when it is the largest, never summed).

* **import** — ``import armature`` (it compiles nothing, so the user's own numba cache
  serves): the time inside the process (``perf_counter`` around the import) and the
  process's whole wall time.
* **cold first use** — numba's cache pointed at a new empty folder (``NUMBA_CACHE_DIR``),
  so every kernel the run needs is compiled, as on a fresh install:

  - ``armature demo`` (``python -m armature``, the console script's entry point), writing
    its plot as the README's command does (into a temporary file),
  - FK + Jacobian + IK + a jerk-limited trajectory (plan and 1 kHz sampling) on one
    robot, each phase timed inside the process.

* **cached first use** — the same two runs again on the folder the cold run filled: what
  every later start costs.
* **issue 19's first calls**, each a fresh process on its own empty cache: the first FK +
  Jacobian of a URDF robot (``panda_urdf``), the first closed-form IK of a 6R (``puma560``,
  its FK not counted), the first numeric IK of a 7R (``panda``), and ``armature warmup``
  (what compiling ahead costs), each against its target;
* **a first collision session** on the Panda URDF (its meshes and SRDF, a table and a
  ball): the first ``in_collision(q)``, batch ``in_collision(Q)``, ``distance(q)`` and
  ``plan_path``, cold and cached, beside Pinocchio + coal's first ``computeCollisions``
  of the same robot in a fresh process; and, where installed (the
  ``bench`` extra), the peers' first call of the same kind in a fresh process: Pinocchio's
  FK + Jacobian of the Panda URDF, EAIK's closed-form IK of the PUMA 560 URDF, TRAC-IK's
  numeric IK of the Panda URDF (import, model from the URDF, the call: no JIT to wait for).

Besides the wall time the wrapper reports the CPU time of the run: user + system of every
process of it (the wrapper is a child subreaper on Linux, so the controller's forkserver
and loop and a background compile helper that outlives its parent are reaped, and counted,
by it; the wall time is still the command's own). On a loaded shared machine the wall time
scales with the load, the CPU time much less.

The children run with ``PYTHONDONTWRITEBYTECODE`` unset, whatever this process has: a
user's install has its bytecode cached (``.pyc``), and a sandbox that sets the variable
would otherwise make every run compile the bytecode of ~130 modules again (0.4 s).

Each repeat runs every measurement once, in turn, so load on a shared machine hits them
alike; the report gives min, median and max over the repeats (``--repeat``, default 3).

    python benchmarks/bench_startup.py                    # full run, about 10 minutes
    python benchmarks/bench_startup.py --quick   # import + one cold FK/Jacobian, ~60 s
    python benchmarks/bench_startup.py --out benchmarks/results/startup.md
    python benchmarks/bench_startup.py --only "(6R)" --only demo --repeat 2   # some rows
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _env import environment, markdown_env  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results" / "startup.md"

# Runs the command in argv[1:] and prints {"wall_s", "peak_rss_mib", "rc"} as JSON on its
# last line; the child's own output goes to the wrapper's stdout before it.
_WRAPPER = """
import ctypes, json, os, resource, subprocess, sys, time
try:  # PR_SET_CHILD_SUBREAPER: orphaned descendants are reaped here, their CPU counted
    ctypes.CDLL(None).prctl(36, 1, 0, 0, 0)
except (OSError, AttributeError):
    pass
t0 = time.perf_counter()
rc = subprocess.run(sys.argv[1:]).returncode
wall = time.perf_counter() - t0
while True:  # the forkserver, the loop, a compile helper that outlived the command
    try:
        os.wait()
    except ChildProcessError:
        break
ru = resource.getrusage(resource.RUSAGE_CHILDREN)
rss = ru.ru_maxrss / 1024.0
cpu = ru.ru_utime + ru.ru_stime
print(json.dumps({"wall_s": wall, "cpu_s": cpu, "peak_rss_mib": rss, "rc": rc}))
"""

_IMPORT = """
import json, time
t0 = time.perf_counter()
import armature
print(json.dumps({"import_s": time.perf_counter() - t0}))
"""

# one user's first session: each phase's first call (compile or cache load) timed alone
_FIRST_USE = """
import json, sys, time
phases = {}
t = time.perf_counter()
import numpy as np
import armature as am
phases["import"] = time.perf_counter() - t
t = time.perf_counter()
# its own phase: the trajectory kernels compile when their module is imported
from armature.trajectory import plan_joint
phases["import trajectory"] = time.perf_counter() - t
robot = am.models.get(sys.argv[1])
q = robot.random_q(seed=1)
t = time.perf_counter(); T = robot.fk(q); phases["fk"] = time.perf_counter() - t
t = time.perf_counter(); robot.jacobian(q); phases["jacobian"] = time.perf_counter() - t
t = time.perf_counter(); r = robot.ik(T); phases["ik"] = time.perf_counter() - t
if not r.success:
    raise SystemExit(f"ik failed on a reachable target: {r.reason}")
q1 = robot.random_q(seed=2)
t = time.perf_counter()
# explicit limits: the built-in DH models carry no velocity/acceleration limits
plan_joint(robot, q, q1, "jerk", v_max=1.0, a_max=2.0, j_max=20.0).at_rate(1000.0)
phases["jerk trajectory"] = time.perf_counter() - t
print(json.dumps(phases))
"""

_FK_ONLY = """
import json, sys, time
phases = {}
t = time.perf_counter()
import armature as am
phases["import"] = time.perf_counter() - t
robot = am.models.get(sys.argv[1])
q = robot.random_q(seed=1)
t = time.perf_counter(); robot.fk(q); phases["fk"] = time.perf_counter() - t
t = time.perf_counter(); robot.jacobian(q); phases["jacobian"] = time.perf_counter() - t
print(json.dumps(phases))
"""


# the first call of one kind on a fresh cache (issue 19's targets); argv: robot, what
_FIRST_CALL = """
import json, sys, time
import numpy as np
import armature as am
phases = {}
robot = am.models.get(sys.argv[1])
q = robot.random_q(seed=1)
t = time.perf_counter(); T = robot.fk(q); robot.jacobian(q)
phases["fk+jacobian"] = time.perf_counter() - t
if sys.argv[2] == "ik":
    t = time.perf_counter(); r = robot.ik(T, q0=np.clip(q + 0.1, robot.lower, robot.upper))
    phases[f"ik ({r.solver})"] = time.perf_counter() - t
    if not r.success:
        raise SystemExit(f"ik failed on a reachable target: {r.reason}")
print(json.dumps(phases))
"""

# a first collision session on the Panda URDF (its meshes and SRDF, a table and a ball):
# each call's first use timed alone; argv: the robots folder
_FIRST_COLLISION = """
import json, sys, time
from pathlib import Path
phases = {}
t = time.perf_counter()
import numpy as np
import armature as am
from armature.spatial import transl
phases["import"] = time.perf_counter() - t
root = Path(sys.argv[1])
srdf = root / "packages/example-robot-data/robots/panda_description/srdf/panda.srdf"
t = time.perf_counter()
robot = am.Robot.from_urdf(root / "franka_panda.urdf", package_roots=[root / "packages"],
                           srdf=srdf, tip="panda_hand")
scene = am.Scene(robot)
scene.add_box("table", (1.6, 1.6, 0.04), transl(0.0, 0.0, -0.021))
scene.add_sphere("ball", 0.08, transl(0.35, -0.4, 0.55))
scene.allow("panda_link0", "table")
phases["robot + scene"] = time.perf_counter() - t
qa = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
qb = np.array([1.2, 0.3, 0.0, -1.6, 0.0, 1.9, 0.785])
t = time.perf_counter(); scene.in_collision(qa); phases["in_collision(q)"] = time.perf_counter() - t
Q = np.random.default_rng(0).uniform(robot.lower, robot.upper, (64, robot.dof))
t = time.perf_counter(); scene.in_collision(Q); phases["in_collision(Q)"] = time.perf_counter() - t
t = time.perf_counter(); scene.distance(qa); phases["distance(q)"] = time.perf_counter() - t
t = time.perf_counter()
r = am.plan_path(scene, qa, qb, timeout=60.0, seed=0)
phases["plan_path"] = time.perf_counter() - t
if not r.success:
    raise SystemExit(f"no path between two free configurations: {r.reason}")
print(json.dumps(phases))
"""

# Pinocchio + coal's first collision check of the same robot in a fresh process (no JIT:
# import, models from the URDF, the SRDF's pairs, one computeCollisions); argv: the folder
_PEER_COAL = """
import json, sys, time
from pathlib import Path
phases = {}
t = time.perf_counter(); import numpy as np; import pinocchio as pin
phases["import"] = time.perf_counter() - t
root = Path(sys.argv[1])
urdf = str(root / "franka_panda.urdf")
srdf = root / "packages/example-robot-data/robots/panda_description/srdf/panda.srdf"
t = time.perf_counter()
model = pin.buildModelFromUrdf(urdf)
geom = pin.buildGeomFromUrdf(model, urdf, pin.GeometryType.COLLISION,
                             package_dirs=[str(root / "packages")])
geom.addAllCollisionPairs()
pin.removeCollisionPairs(model, geom, str(srdf))
data, gdata = model.createData(), pin.GeometryData(geom)
phases["models"] = time.perf_counter() - t
q = pin.neutral(model)
t = time.perf_counter(); pin.computeCollisions(model, data, geom, gdata, q, True)
phases["computeCollisions"] = time.perf_counter() - t
print(json.dumps(phases))
"""

# the peers' first call of the same kind, a fresh process each (no JIT: import, model,
# call); argv: the URDF, and for TRAC-IK its base and tip links
_PEER_PIN = """
import json, sys, time
phases = {}
t = time.perf_counter(); import numpy as np; import pinocchio as pin
phases["import"] = time.perf_counter() - t
t = time.perf_counter(); model = pin.buildModelFromUrdf(sys.argv[1]); data = model.createData()
phases["model"] = time.perf_counter() - t
q = pin.randomConfiguration(model)
t = time.perf_counter(); pin.forwardKinematics(model, data, q); data.oMi[model.njoints - 1]
pin.computeJointJacobian(model, data, q, model.njoints - 1)
phases["fk+jacobian"] = time.perf_counter() - t
print(json.dumps(phases))
"""

_PEER_EAIK = """
import json, sys, time
phases = {}
t = time.perf_counter(); import numpy as np; from eaik.IK_URDF import UrdfRobot
phases["import"] = time.perf_counter() - t
t = time.perf_counter(); bot = UrdfRobot(sys.argv[1]); phases["model"] = time.perf_counter() - t
T = bot.fwdKin(np.array([0.3, -0.4, 0.5, 0.2, 0.6, -0.1]))
t = time.perf_counter(); sol = bot.IK(T); phases["ik (all solutions)"] = time.perf_counter() - t
if sol.num_solutions() == 0:
    raise SystemExit("EAIK found no solution of a reachable target")
print(json.dumps(phases))
"""

_PEER_TRACIK = """
import json, sys, time
phases = {}
t = time.perf_counter(); import numpy as np; import pytracik
phases["import"] = time.perf_counter() - t
t = time.perf_counter()
text = open(sys.argv[1]).read()
solver = pytracik.TRAC_IK(sys.argv[2], sys.argv[3], text, 0.005, 1e-5, pytracik.SolveType.Speed)
import xml.etree.ElementTree as ET  # the binding reads no limits: the URDF's, as its user must
lim = [j.find("limit") for j in ET.fromstring(text).iter("joint") if j.get("type") == "revolute"]
pytracik.set_joint_limits(solver, [float(x.get("lower")) for x in lim],
                          [float(x.get("upper")) for x in lim])
phases["model"] = time.perf_counter() - t
# a reachable target inside the Panda's limits, solved from the middle of its ranges
T = pytracik.fk(solver, np.array([0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.5]))
q0 = np.array([0.0, 0.0, 0.0, -1.57, 0.0, 1.87, 0.0])
R = T[:3, :3]
k = int(np.argmax([R[0, 0], R[1, 1], R[2, 2], R.trace()]))  # Shepperd: the largest first
if k == 3:
    w = np.sqrt(1 + R.trace()) / 2
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (4 * w)
else:
    i, j, m = k, (k + 1) % 3, (k + 2) % 3
    v = np.zeros(3)
    v[i] = np.sqrt(1 + R[i, i] - R[j, j] - R[m, m]) / 2
    v[j], v[m] = (R[j, i] + R[i, j]) / (4 * v[i]), (R[m, i] + R[i, m]) / (4 * v[i])
    w = (R[m, j] - R[j, m]) / (4 * v[i])
t = time.perf_counter()
sol = pytracik.ik(solver, q0, T[0, 3], T[1, 3], T[2, 3], v[0], v[1], v[2], w)
phases["ik (numeric)"] = time.perf_counter() - t
if sol[0] < 0 or not np.allclose(pytracik.fk(solver, np.asarray(sol[1:])), T, atol=1e-4):
    raise SystemExit("TRAC-IK found no solution of a reachable target")
print(json.dumps(phases))
"""

# issue 19's targets [s, wall, on an idle 2-core machine]
TARGETS = {
    "demo cold": 20.0,
    "demo cached": 1.5,
    "fk urdf": 5.0,
    "ik 6R": 15.0,
    "ik 7R": 15.0,
}


def measure(cmd: list[str], cache_dir: str | None, timeout: float) -> dict:
    """Run ``cmd`` under the wrapper; its wall time, peak RSS and the last JSON it printed.

    A command that exits non-zero is a measurement too (a first use that fails is what a
    user meets): its exit code and last line of output go into ``error``.

    Raises:
        RuntimeError: The wrapper itself failed.
    """
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # a user's install has its .pyc files
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    p = subprocess.run(
        [sys.executable, "-c", _WRAPPER, *cmd],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
    if p.returncode != 0 or not lines:
        raise RuntimeError(f"{cmd}: wrapper failed: {p.stderr[-800:]}")
    out = json.loads(lines[-1])
    if out["rc"] != 0:
        tail = [ln for ln in (p.stderr + p.stdout).splitlines() if "error" in ln.lower()]
        last = re.sub(r" \(/[^)]*\)", "", (tail or ["?"])[-1].strip())  # no machine paths
        out["error"] = f"exit {out['rc']}: {last[:160]}"
        return out
    if len(lines) > 1:
        out["inner"] = json.loads(lines[-2])
    return out


def _wait_for_helpers(limit: float = 300.0) -> None:
    """Wait until no background compile helper (``armature.ik._warmup``) of an earlier run
    is left: it would load the machine under the next measurement."""
    t_end = time.perf_counter() + limit
    while time.perf_counter() < t_end:
        busy = False
        for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
            try:
                if b"armature.ik._warmup" in cmdline.read_bytes():
                    busy = True
                    break
            except OSError:
                continue
        if not busy:
            return
        time.sleep(0.5)


def _settle(below: float = 1.0, limit: float = 240.0) -> float:
    """Wait until the 1-minute load is below ``below`` (at most ``limit`` s); returns it.

    A cold run's compile helpers start only on a free core (``_sig._busy``: 1-minute load
    under ``cpu_count - 0.5``), so a cold run started on the load of the run before it
    (a cold collision session keeps both cores busy) would measure the machine without
    them, as no new user's idle machine is.
    """
    t_end = time.perf_counter() + limit
    while time.perf_counter() < t_end and os.getloadavg()[0] >= below:
        time.sleep(2.0)
    return os.getloadavg()[0]


def _has(script: str) -> bool:
    """Whether the peer a script imports is installed (the ``bench`` extra)."""
    module = "pinocchio" if "pinocchio" in script else "eaik" if "eaik" in script else "pytracik"
    import importlib.util

    return importlib.util.find_spec(module) is not None


def _stats(xs: list[float]) -> str:
    return f"{min(xs):.2f} | {statistics.median(xs):.2f} | {max(xs):.2f}"


def _target(name: str) -> str:
    """Issue 19's wall-time target of a measurement (its phase, for the first calls)."""
    if name.startswith("peer:") or "collision" in name:
        return "-"  # peers are there to compare with; issue 19 set no collision target
    key = (
        "demo cold" if "demo" in name and "cold" in name
        else "demo cached" if "demo" in name and "cached" in name
        else "fk urdf" if "URDF" in name
        else "ik 6R" if "(6R)" in name
        else "ik 7R" if "(7R)" in name
        else None
    )  # fmt: skip
    if key is None:
        return "-"
    return f"≤ {TARGETS[key]:g}" + ("" if key.startswith("demo") else " (its phase)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="import + one cold FK/Jacobian")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--robot", default="puma560", help="built-in model for the first-use run")
    ap.add_argument("--out", type=Path, default=None, help=f"markdown output (e.g. {RESULTS})")
    ap.add_argument(
        "--only",
        action="append",
        default=[],
        metavar="TEXT",
        help="run only the rows whose name contains TEXT (repeatable; a cached row"
        " keeps the cold row before it, which fills its cache)",
    )
    args = ap.parse_args(argv)
    started = time.perf_counter()
    env0 = environment()
    py = sys.executable
    script = _FK_ONLY if args.quick else _FIRST_USE
    what = "FK + Jacobian" if args.quick else "FK + Jacobian + IK + jerk trajectory"
    plans: list[tuple[str, list[str], str]] = [
        ("import armature (warm cache)", [py, "-c", _IMPORT], "warm"),
        (f"{what}, {args.robot}: cold (empty numba cache)", [py, "-c", script, args.robot], "cold"),
    ]
    if not args.quick:
        plans.append((f"{what}, {args.robot}: cached", [py, "-c", script, args.robot], "cached"))
        png = Path(tempfile.gettempdir()) / f"armature-bench-demo-{os.getpid()}.png"
        demo = [py, "-m", "armature", "demo", "--plot", str(png)]
        first = [py, "-c", _FIRST_CALL]
        plans += [
            ("`armature demo` (its plot written): cold (empty numba cache)", demo, "cold"),
            ("`armature demo` (its plot written): cached", demo, "cached"),
            ("first FK + Jacobian, panda_urdf (URDF): cold", [*first, "panda_urdf", "fk"], "cold"),
            ("first closed-form IK, puma560 (6R): cold", [*first, "puma560", "ik"], "cold"),
            ("first numeric IK, panda (7R): cold", [*first, "panda", "ik"], "cold"),
            ("`armature warmup puma560`: cold", [py, "-m", "armature", "warmup"], "cold"),
        ]
        robots = Path(__file__).resolve().parents[1] / "tests" / "robots"
        collide = [py, "-c", _FIRST_COLLISION, str(robots)]
        plans += [
            ("first collision session, Panda URDF meshes: cold", collide, "cold"),
            ("first collision session, Panda URDF meshes: cached", collide, "cached"),
        ]
        panda, puma = str(robots / "franka_panda.urdf"), str(robots / "puma560.urdf")
        peers = [  # kind "warm": no numba cache of theirs to empty
            ("peer: Pinocchio first FK + Jacobian, Panda URDF", [py, "-c", _PEER_PIN, panda]),
            ("peer: EAIK first closed-form IK, PUMA 560 URDF (6R)", [py, "-c", _PEER_EAIK, puma]),
            ("peer: TRAC-IK first numeric IK, Panda URDF (7R)",
             [py, "-c", _PEER_TRACIK, panda, "panda_link0", "panda_link8"]),
        ]  # fmt: skip
        peers.append(("peer: Pinocchio + coal first collision check, Panda URDF meshes",
                      [py, "-c", _PEER_COAL, str(robots)]))  # fmt: skip
        plans += [(name, cmd, "warm") for name, cmd in peers if _has(cmd[2])]
    if args.only:
        keep = [i for i, (name, _, _) in enumerate(plans) if any(t in name for t in args.only)]
        # a cached row measures the cache its cold row filled: keep that row too
        for i in list(keep):
            if plans[i][2] == "cached" and i > 0 and plans[i - 1][2] == "cold":
                keep.append(i - 1)
        plans = [plans[i] for i in sorted(set(keep))]
    repeat = 1 if args.quick else args.repeat
    results: dict[str, list[dict]] = {name: [] for name, _, _ in plans}
    with tempfile.TemporaryDirectory(
        prefix="armature-bench-cache-", ignore_cleanup_errors=True
    ) as root:
        for rep in range(repeat):
            cold_dir = None
            for name, cmd, kind in plans:
                if kind == "cold":
                    cold_dir = tempfile.mkdtemp(dir=root)
                # import compiles nothing: it runs on the user's own cache
                d = None if kind == "warm" else cold_dir
                _wait_for_helpers()
                load0 = _settle() if kind == "cold" else os.getloadavg()[0]
                results[name].append(measure(cmd, d, 900))
                last = results[name][-1]
                last["load0"] = load0
                print(f"  [{rep + 1}/{repeat}] {name}: {last['wall_s']:.2f} s,"
                      f" {last['peak_rss_mib']:.0f} MiB {last.get('error', '')}",
                      file=sys.stderr)  # fmt: skip
            # a report after every repeat: a long run cut short still leaves one
            text = report(args, plans, results, rep + 1, env0, started)
            if args.out:
                args.out.parent.mkdir(parents=True, exist_ok=True)
                args.out.write_text(text, encoding="utf-8")
        # a compile helper a short run left behind still writes into its cache folder
        _wait_for_helpers()
    print(text)
    return 0


def report(args, plans, results, repeat, env0, started) -> str:  # type: ignore[no-untyped-def]
    """The markdown report of the repeats done so far."""
    lines = [
        "# Start-up benchmark: import and first use from an empty numba cache",
        "",
        f"Generated by `benchmarks/bench_startup.py{' --quick' if args.quick else ''}` on"
        f" {datetime.now(UTC):%Y-%m-%d %H:%M} UTC in {time.perf_counter() - started:.0f} s;"
        f" {repeat} repeat(s), the measurements interleaved within each.",
        "",
        "Each row is a fresh process. *cold*: `NUMBA_CACHE_DIR` is a new empty folder, so"
        " every kernel the run calls is compiled (a fresh install); *cached*: the same run on"
        " the folder the cold run just filled. Wall time is measured outside the process;"
        " peak RSS is that of the largest process of the run. The shared 2-core machine is"
        " loaded by other work: compile times scale with that load. CPU: user + system"
        " time of every process of the run (the controller's forkserver and loop and"
        " compile helpers included). The children run with `PYTHONDONTWRITEBYTECODE`"
        " unset (a user's install has its `.pyc` files).",
        f"- Load average (1/5/15 min) at the start: {env0['load average (1/5/15 min)']}.",
        "- 1-minute load at each cold run's start (each waits, at most 240 s, for it to fall"
        " below 1.0: the compile helpers start only on a free core): "
        + "; ".join(
            f"{name.split(':')[0]} "
            + ", ".join(f"{r['load0']:.2f}" for r in results[name] if "load0" in r)
            for name, _, kind in plans
            if kind == "cold" and results[name]
        )
        + ".",
        "",
        "| measurement | wall s min | median | max | CPU s median (all processes) |"
        " target s (wall) | peak RSS MiB (max) |",
        "|---|--:|--:|--:|--:|--:|--:|",
    ]
    for name, _, _ in plans:
        rs = results[name]
        failed = [r for r in rs if "error" in r]
        errors = "; ".join(sorted({r["error"] for r in failed}))
        note = f" **failed {len(failed)}/{len(rs)}:** {errors}" if failed else ""
        cpu = statistics.median(r.get("cpu_s", float("nan")) for r in rs)
        lines.append(f"| {name}{note} | {_stats([r['wall_s'] for r in rs])} | {cpu:.1f} |"
                     f" {_target(name)} | {max(r['peak_rss_mib'] for r in rs):.0f} |")  # fmt: skip
    lines += ["", "Phases inside the process (first call of each, s; min / median / max):", ""]
    lines += ["| measurement | phase | min | median | max |", "|---|---|--:|--:|--:|"]
    for name, _, _ in plans:
        inner = [r["inner"] for r in results[name] if "inner" in r]
        if not inner:
            continue
        for phase in inner[0]:
            lines.append(f"| {name} | {phase} | {_stats([d[phase] for d in inner])} |")
    lines += ["", "## Environment", "", markdown_env(environment())]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
