"""The kernels compiled without numba's reference counting compile from an empty cache first.

A kernel built with ``_nrt=False`` types every callee not compiled yet with its own flags:
a callee that allocates then fails to compile, but only in a process where that kernel is
the first to need it (an empty cache, the bare kernel called first). The warm suite never
sees that order (the demo fills the cache first), so a fresh process on an empty cache
calls each bare entry point before anything else, and compares with this process.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

import armature as am

_PROGRAM = """
import json, sys
import numpy as np
import armature as am

r = am.models.get("puma560")
Q = r.random_q(12, seed=5)
out = {
    # single-pose FK and Jacobians first, then the small-batch rows, then a large batch
    "fk": r.fk(Q[0]).tolist(),
    "jac": r.jacobian(Q[0]).tolist(),
    "jac_pose": [a.tolist() for a in r.jacobian_and_pose(Q[0])],
    "fk_rows": r.fk(Q[:5]).tolist(),
    "jac_rows": r.jacobian(Q[:5]).tolist(),
    "fk_batch": r.fk(np.repeat(Q, 100, axis=0))[::100].tolist(),
}
print(json.dumps(out))
"""


def test_bare_kernels_compile_first_on_an_empty_cache(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    p = subprocess.run(
        [sys.executable, "-c", _PROGRAM], env=env, capture_output=True, text=True, timeout=600
    )
    assert p.returncode == 0, p.stderr[-4000:]
    got = json.loads(p.stdout.splitlines()[-1])
    r = am.models.get("puma560")
    Q = r.random_q(12, seed=5)
    np.testing.assert_array_equal(np.array(got["fk"]), r.fk(Q[0]))
    np.testing.assert_array_equal(np.array(got["jac"]), r.jacobian(Q[0]))
    J, T = r.jacobian_and_pose(Q[0])
    np.testing.assert_array_equal(np.array(got["jac_pose"][0]), J)
    np.testing.assert_array_equal(np.array(got["jac_pose"][1]), T)
    np.testing.assert_array_equal(np.array(got["fk_rows"]), r.fk(Q[:5]))
    np.testing.assert_array_equal(np.array(got["jac_rows"]), r.jacobian(Q[:5]))
    np.testing.assert_array_equal(np.array(got["fk_batch"]), r.fk(Q))
