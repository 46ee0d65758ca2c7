"""The command's rule on every subcommand: bad input exits 2 with one ``armature: error:`` line.

Issue 18: ``armature plan puma560 ...`` (the default jerk profile on a model without
limits) printed ``armature plan: LimitError: ...`` and exited 1.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from armature.cli import main

# A URDF whose joints give no velocity limit (``velocity="0"``, as the PUMA 560 of the ROS
# wiki does): every planner that needs one must refuse it with a LimitError.
NO_LIMITS = (
    '<robot name="r"><link name="a"/><link name="b"/><link name="c"/>'
    '<joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
    '<limit lower="-3" upper="3" effort="1" velocity="0"/></joint>'
    '<joint name="j2" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/>'
    '<origin xyz="0 0 0.5"/><limit lower="-3" upper="3" effort="1" velocity="0"/></joint>'
    "</robot>"
)


@pytest.fixture
def no_limits(tmp_path):
    path = tmp_path / "no_limits.urdf"
    path.write_text(NO_LIMITS)
    return str(path)


def _one_error_line(err: str) -> None:
    lines = err.splitlines()
    errors = [ln for ln in lines if ln.startswith("armature: error:")]
    assert len(errors) == 1, err
    # anything else on stderr is a one-line warning of ours, never a traceback or usage
    assert all(ln.startswith(("armature: error:", "armature: warning:")) for ln in lines), err
    assert "Traceback" not in err


PLAN = ["plan", "puma560", "--from", *"000000", "--to", *"111111"]
BAD = {
    "no command": [],
    "unknown command": ["nope"],
    "info: unknown model": ["info", "no_such_model"],
    "info: unknown tip": ["info", "ur5", "--tip", "nolink"],
    "fk: wrong dof": ["fk", "puma560", "--q", "1", "2"],
    "fk: not a number": ["fk", "puma560", "--q", "x"],
    "jacobian: unknown frame": ["jacobian", "puma560", "--frame", "nowhere"],
    "jacobian: unknown model": ["jacobian", "no_such_model"],
    "ik: missing target": ["ik", "puma560"],
    "ik: unknown model": ["ik", "no_such_model", "--pose", "0.5", "0", "0.5", "0", "0", "0"],
    "analyze: unknown model": ["analyze", "no_such_model"],
    "analyze: bad tolerance": ["analyze", "puma560", "--tol-length", "-1"],
    "plan: missing --to": ["plan", "puma560", "--from", "0", "0", "0", "0", "0", "0"],
    "plan: wrong dof": ["plan", "puma560", "--from", "0", "0", "--to", "1", "1"],
    "plan: unknown profile": [*PLAN, "--profile", "septic"],
    "plan: negative limit": [*PLAN, "--v-max", "-1"],
    "plan: duration too short": [
        *PLAN,
        "--v-max",
        "1",
        "--a-max",
        "2",
        "--j-max",
        "10",
        "--duration",
        "0.01",
    ],  # fmt: skip
    "demo: unknown robot": ["demo", "--robot", "no_such_model"],
    "run: no such program": ["run", "/no/such/program.py"],
    "view: unknown model": ["view", "no_such_model", "--png", "never.png"],
    "view: wrong dof": ["view", "puma560", "--q", "1", "2", "--png", "never.png"],
    "reach: unknown model": ["reach", "no_such_model", "--local"],
    "reach: bad voxel": ["reach", "planar3r", "--voxel", "x"],
}


@pytest.mark.parametrize("argv", list(BAD.values()), ids=list(BAD))
def test_bad_input_exits_2_with_one_error_line(capsys, argv):
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse's usage errors leave through SystemExit
        rc = exc.code
    err = capsys.readouterr().err
    assert rc == 2, err
    _one_error_line(err)


@pytest.mark.parametrize("profile", ["jerk", "quintic", "trapezoid", "cubic"])
def test_plan_without_limits_is_one_line_naming_the_joint(capsys, no_limits, profile):
    rc = main(["plan", no_limits, "--from", "0", "0", "--to", "1", "1", "--profile", profile])
    err = capsys.readouterr().err
    assert rc == 2, err
    _one_error_line(err)
    assert "'j1'" in err and "limit" in err


def test_plan_builtin_without_limits_through_the_entry_point():
    """The issue's command, run as a user runs it (``python -m armature``)."""
    argv = ["plan", "puma560_urdf", "--from", *"000000", "--to", *"111111"]
    p = subprocess.run([sys.executable, "-m", "armature", *argv], capture_output=True,
                       text=True, timeout=600)  # fmt: skip
    assert p.returncode == 2, p.stderr
    _one_error_line(p.stderr)
    assert "LimitError" not in p.stderr and "'j1'" in p.stderr


def test_plan_succeeds_with_limits(capsys, no_limits):
    rc = main(["plan", no_limits, "--from", "0", "0", "--to", "1", "1", "--v-max", "1",
               "--a-max", "2", "--j-max", "10"])  # fmt: skip
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert "jerk trajectory" in out.out


def test_failed_solve_exits_1_with_one_line(capsys):
    # out of reach: a failed solve, not bad input
    rc = main(["ik", "puma560", "--pose", "9", "9", "9", "0", "0", "0"])
    out = capsys.readouterr()
    assert rc == 1
    assert "NOT solved" in out.out and "Traceback" not in out.err
