"""Environment facts for benchmark reports (shared by every script in benchmarks/).

API (keep it this small):

* ``environment(packages=()) -> dict``: python, platform, numpy, numba, armature version and
  commit, CPU model, ``nproc``, NUMBA_NUM_THREADS, load average, plus the version of each
  extra distribution named in ``packages`` (``None`` when it is not installed).
* ``markdown_env(d) -> str``: that dict as a markdown bullet list.

Nothing here imports a peer library: versions come from package metadata.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path

_REPO = Path(__file__).resolve().parent.parent


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def _commit() -> str:
    try:
        sha = subprocess.run(
            ["git", "-C", str(_REPO), "rev-parse", "--short=10", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(_REPO), "status", "--porcelain", "--untracked-files=no", "src"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        return sha + (" (src/ has uncommitted changes)" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _numba_threads() -> str:
    env = os.environ.get("NUMBA_NUM_THREADS")
    try:
        import numba

        return f"{numba.config.NUMBA_NUM_THREADS} (env: {env or 'unset'})"
    except ImportError:
        return f"numba not installed (env: {env or 'unset'})"


def environment(packages: tuple[str, ...] | list[str] = ()) -> dict:
    """Facts about this machine and these packages, for a benchmark report."""
    try:
        load = "{:.2f} {:.2f} {:.2f}".format(*os.getloadavg())
    except OSError:
        load = "unknown"
    d: dict = {
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "cpu": _cpu_model(),
        "nproc": os.cpu_count(),
        "affinity": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "NUMBA_NUM_THREADS": _numba_threads(),
        "load average (1/5/15 min)": load,
        "numpy": _version("numpy"),
        "numba": _version("numba"),
        "armature": _version("armature"),
        "armature commit": _commit(),
    }
    for p in packages:
        d[p] = _version(p) or "not installed"
    return d


def markdown_env(d: dict) -> str:
    """The dict from :func:`environment` as a markdown bullet list."""
    return "\n".join(f"- **{k}**: {v}" for k, v in d.items())


if __name__ == "__main__":
    print(markdown_env(environment()))
