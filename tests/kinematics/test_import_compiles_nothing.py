"""Importing armature's kinematics and IK, and building robots, compiles no kernel (issue 19).

Every kernel compiles (or loads from numba's cache) on its first call; an import that
compiles makes every program pay for kernels it may never call, on every cold cache.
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
import armature.ik
import armature.kinematics
from armature.ik import _cf_kernels, _kernels, _lanes, _warmup  # noqa: F401
puma = am.models.get("puma560")
am.models.get("panda_urdf")
_warmup.parts_for(puma)
puma.analyze()
print(json.dumps(compiled))
"""


def test_imports_and_models_compile_nothing(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}  # empty: nothing to load either
    out = subprocess.run(
        [sys.executable, "-c", _PROGRAM], env=env, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip().splitlines()[-1] == "[]", out.stdout
