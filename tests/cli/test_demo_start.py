"""``armature demo`` starts the controller's forkserver first, with the controller's preload."""

from __future__ import annotations

import json
import subprocess
import sys

_PROGRAM = """
import json
from multiprocessing import forkserver

from armature.cli import _demo

_demo._start_loop_server()
fs = forkserver._forkserver
out = {"preload": list(fs._preload_modules), "pid": fs._forkserver_pid}
import armature as am
from armature.control import _controller

out["controller_preload"] = _controller._PRELOAD
with am.Controller(rate=500, clock="sim") as ctl:
    ctl.sleep(0.01)  # the loop is up: forked by the server started above
out["pid_after"] = fs._forkserver_pid
print(json.dumps(out))
"""


def test_the_demo_starts_the_loop_server_the_controller_then_uses():
    p = subprocess.run(
        [sys.executable, "-c", _PROGRAM], capture_output=True, text=True, check=True, timeout=300
    )
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["preload"] == [out["controller_preload"]]
    assert out["pid"] is not None and out["pid_after"] == out["pid"]
