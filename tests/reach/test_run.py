"""Execution: one process vs a LocalCluster, a worker killed mid-run, resume, bad clusters."""

from __future__ import annotations

import logging
import os
import signal
import socket
import sys

import numpy as np
import pytest
from distributed import Client, LocalCluster

import armature as am
from armature.reach import ClusterError

# small maps: the numeric Panda (where seeds matter) and the closed-form UR5
PANDA = {"voxel": 0.3, "orientations": 8, "chunk_size": 6, "max_restarts": 2,
         "bounds": [[-0.3, -0.9, -0.3], [0.9, 0.9, 1.2]], "progress": False}  # fmt: skip
UR5 = {"voxel": 0.3, "orientations": 8, "chunk_size": 40, "progress": False}


@pytest.fixture(scope="module")
def client():
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0", silence_logs=logging.ERROR) as lc:  # fmt: skip
        with Client(lc) as c:
            yield c


@pytest.fixture(scope="module")
def panda_local():
    return am.reachability(am.models.panda(), client="local-process", **PANDA)


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_one_process_and_a_cluster_of_two_give_the_same_map(client, panda_local):
    m2 = am.reachability(am.models.panda(), client=client, **PANDA)
    assert panda_local.scores.max() > 0 and panda_local.scores.min() == 0
    assert np.array_equal(m2.bits, panda_local.bits)
    assert m2.meta == panda_local.meta


def test_address_and_default_cluster_give_the_same_map(client):
    robot = am.models.ur5()
    here = am.reachability(robot, client="local-process", **UR5)
    by_address = am.reachability(robot, client=client.scheduler.address, **UR5)
    own_cluster = am.reachability(robot, client=None, n_workers=2, **UR5)
    assert here.scores.max() == 1.0
    assert np.array_equal(by_address.bits, here.bits)
    assert np.array_equal(own_cluster.bits, here.bits)


def test_a_worker_killed_mid_run_loses_nothing(client, panda_local):
    pids = client.run(os.getpid)
    victim = sorted(pids)[0]
    seen = []

    def kill_one(done, total):
        seen.append(done)
        if len(seen) == 1:  # the run has started: one worker dies, its tasks move on
            os.kill(pids[victim], signal.SIGKILL)

    m = am.reachability(am.models.panda(), client=client, callback=kill_one, **PANDA)
    client.wait_for_workers(2, timeout=60)
    after = set(client.scheduler_info()["workers"])
    assert victim not in after  # the nanny started a new worker in its place
    assert len(seen) == m.grid.size // PANDA["chunk_size"] + (m.grid.size % PANDA["chunk_size"] > 0)
    assert np.array_equal(m.bits, panda_local.bits)


class _Stop(Exception):
    pass


def test_an_interrupted_run_resumes_without_recomputing(tmp_path):
    robot = am.models.planar3r(1.0, 0.6, 0.3)
    kw = {"voxel": 0.25, "orientations": 8, "chunk_size": 20, "client": "local-process",
          "progress": False, "workdir": tmp_path / "parts"}  # fmt: skip
    whole = am.reachability(robot, **{**kw, "workdir": None})
    total = whole.grid.size // 20 + (whole.grid.size % 20 > 0)
    assert total >= 6

    def stop_after_3(done, total):
        if done == 3:
            raise _Stop

    with pytest.raises(_Stop):
        am.reachability(robot, **kw, callback=stop_after_3)
    solved = []
    resumed = am.reachability(robot, **kw, callback=lambda d, t: solved.append(d))
    assert len(solved) == total - 3 and solved[0] == 4
    assert np.array_equal(resumed.bits, whole.bits)
    # a finished run: nothing left to solve; a damaged part is solved again, only it
    again = []
    am.reachability(robot, **kw, callback=lambda d, t: again.append(d))
    assert again == []
    parts = sorted((tmp_path / "parts").glob("*/*.npy"))
    assert len(parts) == total
    parts[2].write_bytes(b"garbage")
    fixed = am.reachability(robot, **kw, callback=lambda d, t: again.append(d))
    assert len(again) == 1 and np.array_equal(fixed.bits, whole.bits)
    # another parameter set does not reuse these parts
    other = []
    am.reachability(robot, **{**kw, "seed": 1}, callback=lambda d, t: other.append(d))
    assert len(other) == total
    assert len(list((tmp_path / "parts").iterdir())) == 2


def test_a_scheduler_that_does_not_answer():
    addr = f"tcp://127.0.0.1:{_closed_port()}"
    with pytest.raises(ClusterError, match=addr.replace(".", r"\.")) as info:
        am.reachability(am.models.ur5(), client=addr, timeout=2, **UR5)
    assert info.value.address == addr and "did not answer" in str(info.value)


def test_without_the_dask_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    robot = am.models.ur5()
    m = am.reachability(robot, client=None, **UR5)  # the default solves in this process
    assert np.array_equal(m.bits, am.reachability(robot, client="local-process", **UR5).bits)
    with pytest.raises(ClusterError, match=r"pip install 'armature\[dask\]'"):
        am.reachability(robot, client="tcp://127.0.0.1:8786", **UR5)
