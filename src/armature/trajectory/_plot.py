"""Plots with matplotlib (the optional ``plot`` extra), imported only when a plot is made."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from armature._errors import InputError

if TYPE_CHECKING:
    from armature.trajectory._trajectory import Trajectory

__all__ = ["plot", "plot_path_3d"]


def _pyplot():
    try:
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise InputError(
            "plot", "matplotlib is not installed: pip install 'armature[plot]'"
        ) from exc
    return plt


def plot(
    traj: Trajectory,
    path: str | None = None,
    *,
    hz: float = 500.0,
    jerk: bool | None = None,
    title: str | None = None,
) -> Any:
    """Position, velocity, acceleration and jerk of every joint, with the limits dashed.

    Args:
        traj: The trajectory.
        path: Image file to save (``.png``, ``.svg`` ...), or ``None``.
        hz: Sample rate [Hz] of the curves.
        jerk: Draw the jerk row; default for ``"jerk"`` and ``"quintic"`` profiles.
        title: Figure title; default the profile and duration.

    Returns:
        The matplotlib ``Figure``.

    Raises:
        InputError: matplotlib is missing.
    """
    plt = _pyplot()
    if jerk is None:
        jerk = traj.profile in ("jerk", "quintic", "cartesian", "toppra")
    # the breakpoints (and just before them) keep the corners of piecewise profiles sharp
    eps = 1e-9 * max(traj.duration, 1.0)
    t = np.unique(np.concatenate([
        np.linspace(0.0, traj.duration, max(int(traj.duration * hz), 2) + 1),
        traj.breaks, np.maximum(traj.breaks[1:] - eps, 0.0)]))  # fmt: skip
    data = [traj.position(t), traj.velocity(t), traj.acceleration(t)]
    labels = ["position", "velocity", "acceleration"]
    lims = []
    L = traj.limits
    if L is not None:
        lims = [(L.lower, L.upper), (-L.velocity, L.velocity), (-L.acceleration, L.acceleration)]
    if jerk:
        # jerk is piecewise constant for ruckig: evaluate just inside each piece
        data.append(traj.jerk(t))
        labels.append("jerk")
        if L is not None:
            lims.append((-L.jerk, L.jerk))
    fig, axes = plt.subplots(len(data), 1, sharex=True, figsize=(9, 2.2 * len(data) + 0.6))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for r, (ax, y, lab) in enumerate(zip(axes, data, labels, strict=True)):
        for i, name in enumerate(traj.joint_names):
            c = colors[i % len(colors)]
            ax.plot(t, y[:, i], color=c, lw=1.4, label=name if r == 0 else None)
            if lims:
                for b in (lims[r][0][i], lims[r][1][i]):
                    if np.isfinite(b) and (r > 0 or abs(b) < 10):
                        ax.axhline(b, color=c, lw=0.8, ls="--", alpha=0.5)
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
        if r > 0:
            top = np.nanmax(np.abs(y)) if y.size else 1.0
            ax.set_ylim(-1.25 * top - 1e-9, 1.25 * top + 1e-9)
    axes[-1].set_xlabel("time [s]")
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.suptitle(title or f"{traj.profile} trajectory, {traj.duration:.3f} s")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def plot_path_3d(traj: Trajectory, path: str | None = None, *, hz: float = 200.0) -> Any:
    """The tool path in 3D: FK of the trajectory, start and end marked.

    Args:
        traj: A trajectory that knows its robot (every planner sets ``traj.robot``).
        path: Image file to save, or ``None``.
        hz: Sample rate [Hz] of the curve.

    Returns:
        The matplotlib ``Figure``.

    Raises:
        InputError: matplotlib is missing, or the trajectory has no robot.
    """
    plt = _pyplot()
    if traj.robot is None:
        raise InputError("traj", "the trajectory has no robot to compute the tool path with")
    t = np.linspace(0.0, traj.duration, max(int(traj.duration * hz), 2) + 1)
    p = traj.robot.fk(traj.position(t))[:, :3, 3]
    fig = plt.figure(figsize=(6, 5.5))
    ax = fig.add_subplot(projection="3d")
    ax.plot(p[:, 0], p[:, 1], p[:, 2], lw=1.6, label="tool path")
    ax.scatter(*p[0], color="green", label="start")
    ax.scatter(*p[-1], color="red", label="end")
    if traj.poses is not None:
        w = traj.poses[:, :3, 3]
        ax.plot(w[:, 0], w[:, 1], w[:, 2], ls=":", color="k", lw=0.8, label="commanded")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    span = np.ptp(p, axis=0).max() / 2 or 0.1
    mid = 0.5 * (p.max(axis=0) + p.min(axis=0))
    ax.set_xlim(mid[0] - span, mid[0] + span)
    ax.set_ylim(mid[1] - span, mid[1] + span)
    ax.set_zlim(mid[2] - span, mid[2] + span)
    ax.legend(fontsize=8)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
