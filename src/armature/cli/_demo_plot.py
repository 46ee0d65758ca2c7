"""The demo's plot (joints against time, the tool path), drawn by a process started early.

Importing matplotlib and drawing its first figure (fonts, the 3-D toolkit) takes about a
second of one core: as long as the rest of a cached demo. :class:`PlotWorker` starts a
child process at the demo's start that does those imports and a warm-up drawing on the
second core while the arm moves; at the end the demo hands it the log and waits only for
the drawing itself. Where the child cannot start, the plot is drawn in this process.

Run as a script (``python _demo_plot.py``) this module is the child: it imports nothing
of armature (that import would cost the child a numba start-up for nothing), reads one
pickled payload from stdin, writes the PNG and exits 0, or exits 3 at once when matplotlib
is missing.
"""

from __future__ import annotations

import io
import pickle
import subprocess
import sys
from pathlib import Path
from typing import Any

__all__ = ["PlotWorker", "draw", "payload"]

# the child's exit status when matplotlib is not installed
_NO_MATPLOTLIB = 3
# [s] the longest the demo waits for the drawing (it takes well under a second)
_WAIT = 120.0


def payload(out: dict[str, Any], path: str) -> dict[str, Any]:
    """What the drawing needs of ``rccl_program``'s result: plain arrays and strings."""
    log, robot = out["log"], out["robot"]
    return {
        "path": str(path),
        "t": log.t,
        "q": log.q,
        "poses": out["poses"],
        "goal": out["goal"][:3, 3],
        "names": list(robot.joint_names),
        "robot": robot.name,
    }


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw(data: dict[str, Any], target: Any = None) -> None:
    """Draw :func:`payload`'s ``data`` into one PNG at ``data["path"]`` (or ``target``)."""
    plt = _pyplot()
    t, q, P, g = data["t"], data["q"], data["poses"], data["goal"]
    fig = plt.figure(figsize=(11, 4.5))
    ax = fig.add_subplot(1, 2, 1)
    for j in range(q.shape[1]):
        ax.plot(t, q[:, j], label=data["names"][j])
    ax.set_xlabel("controller time [s]")
    ax.set_ylabel("commanded q [rad]")
    ax.set_title(f"{data['robot']}: joints")
    ax.legend(fontsize=7, loc="best")
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    ax3.plot(P[:, 0], P[:, 1], P[:, 2], lw=1.5)
    ax3.scatter([g[0]], [g[1]], [g[2]], color="red", label="P·T")
    ax3.scatter([P[0, 0]], [P[0, 1]], [P[0, 2]], color="green", label="start")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.set_title("tool path")
    ax3.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(data["path"] if target is None else target, dpi=110, format="png")
    plt.close(fig)


def _warm_up() -> None:
    """Draw a small figure of the same kinds into memory: its first drawing loads the rest."""
    import numpy as np

    s = np.linspace(0.0, 1.0, 8)
    draw(
        {"path": "", "t": s, "q": s[:, None], "poses": np.c_[s, s, s], "goal": s[:3],
         "names": ["j"], "robot": "warm-up"},
        target=io.BytesIO(),
    )  # fmt: skip


class PlotWorker:
    """A child that draws the demo's plot: :meth:`start` it early, :meth:`draw` at the end."""

    __slots__ = ("_proc",)

    def __init__(self, proc: subprocess.Popen[bytes] | None) -> None:
        self._proc = proc

    @classmethod
    def start(cls) -> PlotWorker:
        """Start the child (it imports and warms up while the caller goes on)."""
        try:
            proc = subprocess.Popen(
                # -P: the script's folder (armature/cli) is not put on sys.path
                [sys.executable, "-P", str(Path(__file__).resolve())],
                stdin=subprocess.PIPE,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.PIPE,
            )
        except OSError:  # no child here: drawn in this process
            proc = None
        return cls(proc)

    def draw(self, out: dict[str, Any], path: str) -> None:
        """Draw ``rccl_program``'s result into ``path``; waits until it is written.

        Raises:
            ImportError: matplotlib is not installed.
            RuntimeError: the child failed (its error output is in the message).
        """
        data = payload(out, path)
        proc = self._proc
        if proc is None or proc.poll() not in (None, _NO_MATPLOTLIB):
            self.close()
            draw(data)
            return
        try:
            _, err = proc.communicate(pickle.dumps(data, protocol=5), timeout=_WAIT)
        except (BrokenPipeError, subprocess.TimeoutExpired):
            self.close()
            draw(data)
            return
        if proc.returncode == _NO_MATPLOTLIB:
            raise ImportError("matplotlib")
        if proc.returncode != 0:
            raise RuntimeError(f"the plot's process failed: {err.decode(errors='replace')}")

    def close(self) -> None:
        """Stop the child if it still runs (the demo ended before drawing, or failed)."""
        proc, self._proc = self._proc, None
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()


def _child() -> int:
    try:
        _pyplot()
        from mpl_toolkits import mplot3d  # noqa: F401  (the 3-D axes' projection)
    except ImportError:
        return _NO_MATPLOTLIB
    _warm_up()
    raw = sys.stdin.buffer.read()
    if not raw:  # the demo ended without a plot
        return 0
    # the payload comes from the parent that started this process: trusted
    draw(pickle.loads(raw))  # noqa: S301
    return 0


if __name__ == "__main__":
    sys.exit(_child())
