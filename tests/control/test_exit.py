"""Leaving the program, however it ends, stops every robot under control before closing.

Each case runs a user's program in a subprocess whose driver records every call it gets
(in the loop's process) to a file: the record must end braked to rest — the commanded
velocity zero, every step within the limits — then ``hold()``, then ``close()``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import armature as am
from tests._shared import sigint_default

_PROGRAM = """
import os, sys, time
import numpy as np
import armature as am
from armature.drivers import SimDriver

class Recorder(SimDriver):
    def __init__(self, path):
        super().__init__()
        self.path = path
    def open(self, robot, q0, period):
        super().open(robot, q0, period)
        self.f = open(self.path, "w", buffering=1)
    def write(self, q, qd, qdd):
        self.f.write("w " + " ".join(repr(float(x)) for x in [*q, *qd, *qdd]) + "\\n")
        super().write(q, qd, qdd)
    def hold(self):
        self.f.write("hold\\n")
        super().hold()
    def close(self):
        self.f.write("close\\n")
        self.f.close()

with am.Controller(rate=500, clock="{clock}", response_timeout=5.0) as ctl:
    arm = ctl.attach(am.models.ur5(), driver=Recorder(sys.argv[1]))
    arm.movej(np.full(6, 1.5), speed=0.6)
    ctl.sleep(0.4) if "{clock}" == "sim" else time.sleep(0.4)
    print("moving", flush=True)
    {ending}
"""


def _start(rec: Path, clock: str, ending: str) -> subprocess.Popen[str]:
    """The user's program, in its own session, recording to ``rec``."""
    code = textwrap.dedent(_PROGRAM).format(clock=clock, ending=ending)
    return subprocess.Popen(
        [sys.executable, "-c", code, str(rec)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=sigint_default,  # as from a terminal, whatever shell runs the tests
    )


def _moving(p: subprocess.Popen[str]) -> None:
    """Wait until the program says its arm is moving."""
    assert p.stdout is not None
    assert p.stdout.readline().strip() == "moving"


def _run(
    tmp_path: Path, clock: str, ending: str, signal_after: int | None = None
) -> tuple[Path, int, str]:
    """Run the program to its end (signalled once it moves): the record, exit code, stderr."""
    rec = tmp_path / "record.txt"
    p = _start(rec, clock, ending)
    if signal_after is not None:
        _moving(p)
        os.kill(p.pid, signal_after)
    _, err = p.communicate(timeout=240)
    return rec, p.returncode, err


def _check_record(rec: Path) -> None:
    lines = rec.read_text().splitlines()
    assert lines[-1] == "close" and "hold" in lines[-3:], lines[-3:]
    W = np.array([[float(x) for x in ln.split()[1:]] for ln in lines if ln.startswith("w ")])
    q, qd, qdd = W[:, :6], W[:, 6:12], W[:, 12:]
    from armature.control._limits import resolve_control_limits

    lim = resolve_control_limits(am.models.ur5())
    dt = 1 / 500
    assert np.abs(qd).max() > 0.2  # it was moving
    assert np.all(qd[-1] == 0) and np.all(qdd[-1] == 0)  # and ended at rest
    assert np.all(np.abs(qd) <= lim.velocity * (1 + 1e-9))
    assert np.all(np.abs(qdd) <= lim.acceleration * (1 + 1e-9))
    assert np.all(np.abs(np.diff(q, axis=0)) <= lim.velocity * dt * (1 + 1e-6) + 1e-12)
    assert np.all(np.abs(np.diff(qd, axis=0)) <= lim.acceleration * dt * (1 + 1e-6) + 1e-9)
    # short of the goal: the motion was stopped, not finished
    assert np.abs(q[-1] - 1.5).max() > 0.1


@pytest.mark.parametrize("clock", ["sim", "real"])
def test_an_exception_in_the_with_block_brakes_then_holds_then_closes(tmp_path, clock):
    rec, code, err = _run(tmp_path, clock, 'raise RuntimeError("the user\'s bug")')
    assert code == 1 and "the user's bug" in err
    _check_record(rec)


def test_a_forgotten_wait_brakes_at_the_end_of_the_block(tmp_path):
    rec, code, _ = _run(tmp_path, "real", "pass")
    assert code == 0
    _check_record(rec)


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 1), (signal.SIGTERM, 1)])
def test_ctrl_c_and_sigterm_stop_the_robot_under_control(tmp_path, sig, code):
    rec, rc, err = _run(tmp_path, "real", "time.sleep(60)", signal_after=sig)
    assert rc != 0 and rc != -signal.SIGKILL
    # one traceback at most, the user's; none from the loop's process
    assert err.count("Traceback") <= 1, err
    _check_record(rec)


def test_the_loop_brakes_when_its_parent_dies(tmp_path):
    rec = _run_and_kill_parent(tmp_path)
    _check_record(rec)


def _run_and_kill_parent(tmp_path: Path) -> Path:
    rec = tmp_path / "record.txt"
    p = _start(rec, "real", "time.sleep(60)")
    _moving(p)
    p.kill()  # SIGKILL: no handler, no atexit, no with-block exit
    p.wait(timeout=30)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if rec.exists() and rec.read_text().endswith("close\n"):
            break
        time.sleep(0.1)
    return rec
