"""Importing the control layer and building a controller compile no kernel (issue 19).

The loop's checks and joint-rate kernels compile (or load from numba's cache) in the
arm's warm-up, before its first cycle, not at import: a program that never attaches an
arm pays nothing for them, and the loop's process imports them without compiling.
"""

from __future__ import annotations

import os
import subprocess
import sys

_PROGRAM = """
import json
from numba.core import event

compiled = []


class Listener(event.Listener):
    def on_start(self, ev):
        d = ev.data["dispatcher"]
        compiled.append(f"{d.py_func.__module__}.{d.py_func.__qualname__}")

    def on_end(self, ev):
        pass


event.register("numba:compile", Listener())
import armature as am
import armature.control
from armature.control import _controller, _gate_kernel, _loop, _preload, _rates_kernel  # noqa: F401
am.Controller(rate=500, clock="sim")
print(json.dumps(compiled))
"""


def test_control_imports_compile_nothing(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}  # empty: nothing to load either
    out = subprocess.run(
        [sys.executable, "-c", _PROGRAM], env=env, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip().splitlines()[-1] == "[]", out.stdout


def test_the_loop_kernels_are_ready_after_warm_up():
    # what warm_kernels readies is what a cycle calls: their entry points, no compile left
    import numpy as np

    import armature as am
    from armature.control._arm import warm_kernels
    from armature.control._preload import cycle_kernels
    from armature.kinematics._kernels._sig import cached

    robot = am.models.puma560()
    warm_kernels(robot, np.zeros(6))
    kernels = cycle_kernels()  # what the loop's preload loads
    for k in kernels:
        assert cached(k), k
        assert len(k.overloads) == 1, k  # its one signature, frozen
