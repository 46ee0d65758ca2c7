"""The README's table of ratios against the project's speed targets, from the reports.

Reads the markdown reports that the other scripts wrote (``ik.md``, ``kinematics.md``,
``trajectory.md``, ``batch.md``, ``startup.md``) in one or more result folders — one folder
per full run — and writes, per target, the measured ratio (armature / peer, or seconds)
of each run, their range, and whether the target is met; where a peer is faster it says so.

    python benchmarks/summary.py benchmarks/results [more result folders ...] \
        --out benchmarks/results/SUMMARY.md
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable
from pathlib import Path

Table = list[dict[str, str]]


def tables(path: Path) -> list[Table]:
    """Every markdown table of a file, as rows keyed by the header cells."""
    out: list[Table] = []
    head: list[str] | None = None
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith("|"):
            head = None
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if head is None:
            head = cells
            out.append([])
        elif set("".join(cells)) <= set("-: "):
            continue
        else:
            out[-1].append(dict(zip(head, cells, strict=False)))
    return out


def num(cell: str) -> float:
    """The first number of a cell ('1,234', '0.87 (1.05)', '1.2×') as a float."""
    m = re.search(r"-?[\d,]*\.?\d+(?:e[-+]?\d+)?", cell.replace(",", ""))
    if m is None:
        raise ValueError(f"no number in {cell!r}")
    return float(m.group(0))


def rows(folder: Path, name: str) -> Table:
    f = folder / name
    if not f.exists():
        return []
    return [r for t in tables(f) for r in t]


def pick(tab: Table, **match: str) -> dict[str, str] | None:
    for r in tab:
        if all(v in r.get(k, "") for k, v in match.items()):
            return r
    return None


# ---------------------------------------------------------------------- the targets
# each: (target text, bound, unit, fn(folder) -> list of (label, value))


def ik_all_vs(peer: str) -> Callable[[Path], list[tuple[str, float]]]:
    def f(folder: Path) -> list[tuple[str, float]]:
        t = rows(folder, "ik.md")
        out = []
        for robot in ("puma560", "ur5", "abb_irb2400"):
            mine = [r for r in t if r.get("robot") == robot]
            a = pick(mine, solver="armature ik_all")
            p = pick(mine, solver=peer)
            if a and p:
                out.append((robot, num(a["min µs"]) / num(p["min µs"])))
        return out

    return f


def fk_vs_pin_se3(folder: Path) -> list[tuple[str, float]]:
    t = rows(folder, "kinematics.md")
    out = []
    for robot in ("Panda", "UR5"):
        mine = [r for r in t if r.get("robot") == robot]
        a = pick(mine, library="armature")
        p = pick(mine, library="Pinocchio (SE3)")
        if a and p:
            out.append((robot, num(a["FK min µs"]) / num(p["FK min µs"])))
    return out


def traj(case: str) -> Callable[[Path], list[tuple[str, float]]]:
    def f(folder: Path) -> list[tuple[str, float]]:
        r = pick(rows(folder, "trajectory.md"), case=case)
        return [(r["case"], num(r["armature / peer"]))] if r else []

    return f


def toppra_duration(folder: Path) -> list[tuple[str, float]]:
    r = pick(rows(folder, "trajectory.md"), case="TOPP-RA + 1 kHz")
    m = re.search(r"\(([-+\d.e]+) relative\)", r["check"]) if r else None
    return [("relative duration difference", abs(float(m.group(1))))] if m else []


def batch_ratio(folder: Path) -> list[tuple[str, float]]:
    t = rows(folder, "batch.md")
    return [(f"{r['call']}, N = {r['N']}", num(r["batch / singles"]))
            for r in t if "N" in r and "batch / singles" in r]  # fmt: skip


def batch_threads(folder: Path) -> list[tuple[str, float]]:
    """Threads that worked during the batch (load cannot bias this, unlike CPU / wall)."""
    t = rows(folder, "batch.md")
    # 0 is "too little work to tell", not a measurement
    return [(f"{r['call']}, N = {r['N']}", num(r["threads"])) for r in t
            if "threads" in r and num(r["N"]) >= 1000 and num(r["threads"]) > 0]  # fmt: skip


def startup(what: str) -> Callable[[Path], list[tuple[str, float]]]:
    def f(folder: Path) -> list[tuple[str, float]]:
        r = pick(rows(folder, "startup.md"), measurement=what)
        return [(r["measurement"], num(r["median"]))] if r else []

    return f


# (target, bound, unit, measure, higher is better, a peer is compared, collapse met cases)
TARGETS: list[tuple[str, float, str, Callable[[Path], list[tuple[str, float]]], bool, bool,
                    bool]] = [
    ("`ik_all` ≤ 0.8× EAIK `calculate_IK` (all solutions)", 0.8, "×",
     ik_all_vs("EAIK calculate_IK(T)"), False, True, False),
    ("`ik_all` ≤ 0.8× ik-geo `get_ik` (all solutions)", 0.8, "×", ik_all_vs("ik-geo"),
     False, True, False),
    ("single FK ≤ 1.0× Pinocchio's SE3 call", 1.0, "×", fk_vs_pin_se3, False, True, False),
    # ruckig's fastest documented use: its objects built once and reused
    ("jerk plan-only ≤ 1.5× ruckig `calculate`", 1.5, "×",
     traj("jerk 7-DOF plan only (reused"), False, True, False),
    ("TOPP-RA plan ≤ 1.2× toppra `compute_trajectory`", 1.2, "×", traj("TOPP-RA plan only"),
     False, True, False),
    ("TOPP-RA: same duration as toppra to 1e-6", 1e-6, "", toppra_duration, False, False,
     False),
    ("quintic ≤ 1.0× `rtb.jtraj`", 1.0, "×", traj("quintic"), False, True, False),
    ("a batch of N ≤ 2× N single calls, every N ≥ 1", 2.0, "×", batch_ratio, False, False,
     True),
    ("both cores from N = 1,000 (threads working during the batch ≥ 2)", 2.0, "",
     batch_threads, True, False, True),
    ("cold `armature demo` ≤ 20 s (median)", 20.0, "s",
     startup("`armature demo` (its plot written): cold"), False, False, False),
    ("cached `armature demo` ≤ 1.5 s (median)", 1.5, "s",
     startup("`armature demo` (its plot written): cached"), False, False, False),
    ("first FK + Jacobian of a URDF robot ≤ 5 s (median)", 5.0, "s",
     startup("first FK + Jacobian, panda_urdf"), False, False, False),
    ("first closed-form IK of a 6R ≤ 15 s (median)", 15.0, "s",
     startup("first closed-form IK, puma560"), False, False, False),
    ("first numeric IK of a 7R ≤ 15 s (median)", 15.0, "s",
     startup("first numeric IK, panda"), False, False, False),
    ("cold FK + Jacobian + IK + jerk trajectory ≤ 30 s", 30.0, "s",
     startup("FK + Jacobian + IK + jerk trajectory, puma560: cold"), False, False, False),
]  # fmt: skip


def _fmt(x: float) -> str:
    return f"{x:.1e}" if 0 < abs(x) < 1e-3 else f"{x:.2f}" if abs(x) < 100 else f"{x:.0f}"


REPORTS = ("ik.md", "kinematics.md", "trajectory.md", "batch.md", "startup.md")


def environment_lines(folder: Path) -> list[str]:
    """The union of the reports' environment bullets (``- **key**: value``), first wins."""
    seen: dict[str, str] = {}
    for name in REPORTS:
        f = folder / name
        if not f.exists():
            continue
        for line in f.read_text(encoding="utf-8").splitlines():
            m = re.match(r"- \*\*(.+?)\*\*: (.*)", line)
            if m and m.group(1) not in seen and not m.group(1).startswith("load"):
                seen[m.group(1)] = m.group(2)
    return [f"- **{k}**: {v}" for k, v in seen.items()]


def summarise(folders: list[Path]) -> str:
    lines = [
        "# Speed targets (issue 11, §4): measured against each target",
        "",
        f"From {len(folders)} full run(s) of the benchmarks on the same machine"
        " (the reports beside this file are the last run). *×*: armature's time / the"
        " peer's (min over each run's interleaved repeats; < 1: armature is faster, > 1:"
        " **the peer is faster**); *s*: seconds of wall time. Each cell lists every run's"
        " value; the verdict uses the worst run.",
        "",
        "| target | case | runs | worst | verdict |",
        "|---|---|---|--:|---|",
    ]
    for text, bound, unit, measure, higher, peer, collapse in TARGETS:
        sci = bound < 1e-3  # a tolerance: scientific notation

        def f(x: float, sci: bool = sci) -> str:
            return f"{x:.1e}" if sci else _fmt(x)

        per_run = [dict(measure(folder)) for folder in folders]
        cases = list(dict.fromkeys(k for d in per_run for k in d))
        if not cases:
            lines.append(f"| {text} | — | not measured | — | — |")
            continue
        met: list[str] = []
        for case in cases:
            vals = [d[case] for d in per_run if case in d]
            worst = min(vals) if higher else max(vals)
            ok = worst >= bound if higher else worst <= bound
            if ok and collapse:
                met.append(case)
                continue
            if ok:
                verdict = "met"
            elif higher:
                verdict = f"missed: {f(worst)} vs ≥ {f(bound)}"
            else:
                got, want = f"{f(worst)}{unit}", f"{f(bound)}{unit}"
                verdict = f"missed by {worst / bound:.2g}× ({got} vs {want})"
            if peer and worst > 1:
                verdict += "; **the peer is faster**"
            runs = ", ".join(f(v) for v in vals)
            lines.append(f"| {text} | {case} | {runs} | {f(worst)}{unit} | {verdict} |")
        if met:
            lines.append(f"| {text} | the other {len(met)} cases: {'; '.join(met)} | — | — |"
                         " met in every run |")  # fmt: skip
    lines += ["", "## Environment (last run)", "", *environment_lines(folders[-1])]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path, help="result folders, one per run")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    text = summarise(args.folders)
    if args.out:
        args.out.write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
