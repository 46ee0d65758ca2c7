"""``armature reach``: a map file from the command line; a dead scheduler is one line."""

from __future__ import annotations

import socket

import numpy as np

import armature as am
from armature.cli import main


def test_reach_writes_a_map_and_a_plot(tmp_path, capsys):
    out = tmp_path / "p3.npz"
    png = tmp_path / "p3.png"
    rc = main(["reach", "planar3r", "--voxel", "0.4", "--orientations", "6", "--local",
               "--out", str(out), "--no-progress", "--plot", str(png)])  # fmt: skip
    text = capsys.readouterr().out
    assert rc == 0 and f"-> {out}" in text and "6 orientations" in text
    m = am.ReachabilityMap.load(out)
    api = am.reachability(am.models.planar3r(), voxel=0.4, orientations=6,
                          client="local-process", progress=False)  # fmt: skip
    assert np.array_equal(m.bits, api.bits) and m.meta["robot"] == "planar3r"
    assert png.stat().st_size > 1000
    assert not (tmp_path / "p3.npz.parts").exists()  # removed once the map is written


def test_reach_dead_scheduler_is_one_line(tmp_path, capsys):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    addr = f"tcp://127.0.0.1:{port}"
    rc = main(["reach", "ur5", "--voxel", "0.5", "--orientations", "4", "--scheduler", addr,
               "--timeout", "1", "--out", str(tmp_path / "m.npz"), "--no-progress"])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("armature: error: Dask scheduler " + addr) and err.count("\n") == 1
