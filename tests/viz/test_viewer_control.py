"""A viewer following a running controller changes nothing in the loop.

Under the simulated clock a program's log is the same bit for bit on every run, so a
viewer that delayed or perturbed the loop would show up as a different log; the timing
counters (late, missed cycles) must match too. Closing the viewer mid-run must leave the
run to finish normally.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import pytest

import armature as am
from armature.control import Log

pytestmark = pytest.mark.filterwarnings("ignore::armature.ArmatureWarning")

PARK = np.array([0.0, -0.6, 0.9, 0.0, 0.5, 0.0])
FIELDS = ("t", "q", "qd", "qdd", "q_measured")


def _program(with_viewer: str) -> tuple[dict[str, Log], Any, dict[str, Any]]:
    """Two arms, a few motions; ``with_viewer``: "none", "follow" or "close-mid-run"."""
    seen: dict[str, Any] = {}
    puma = am.models.puma560()
    Z = np.eye(4)
    Z[:3, 3] = [0.0, 1.0, 0.0]
    with am.Controller(rate=500, clock="sim", response_timeout=5.0) as ctl:
        left = ctl.attach(puma, name="left", q0=PARK)
        right = ctl.attach(puma, name="right", q0=PARK, base=Z)
        viewer = follower = None
        if with_viewer != "none":
            viewer = am.viz.Viewer(port=0)
            follower = viewer.follow(ctl, fps=60)
            seen["robots"] = viewer.robots
            seen["right_base"] = np.array(viewer._shown["right"].base)
        left.movej(PARK + 0.3)
        right.movej(PARK - 0.2)
        ctl.wait_all()
        if follower is not None:
            # the follower has run alongside the motion and drawn its end
            deadline = time.monotonic() + 10.0
            while time.monotonic() < deadline and not np.allclose(viewer.q("left"), left.q, atol=0):
                time.sleep(0.02)
            seen["left_q"] = viewer.q("left")
            seen["left_measured"] = left.q
            seen["frames"] = follower.frames
        if with_viewer == "close-mid-run":
            viewer.close()
            seen["closed_running"] = follower.running
        left.movej(PARK)
        right.movej(PARK + 0.1)
        ctl.wait_all()
        logs = {"left": left.log(), "right": right.log()}
        timing = ctl.timing()
        if with_viewer == "follow":
            viewer.close()
    if follower is not None:
        seen["ended"] = follower.ended
    return logs, timing, seen


@pytest.fixture(scope="module")
def baseline() -> tuple[dict[str, Log], Any]:
    logs, timing, _ = _program("none")
    return logs, timing


def _same(a: dict[str, Log], b: dict[str, Log]) -> None:
    for arm in a:
        for f in FIELDS:
            assert np.array_equal(getattr(a[arm], f), getattr(b[arm], f)), (arm, f)


def test_following_viewer_leaves_the_log_bit_for_bit_and_the_timing(baseline: Any) -> None:
    logs0, timing0 = baseline
    logs, timing, seen = _program("follow")
    _same(logs0, logs)
    assert (timing.late, timing.missed, timing.cycles) == (
        timing0.late, timing0.missed, timing0.cycles,
    )  # fmt: skip
    # it did follow: every arm under its manipulator's name, at its base, drawn at its q
    assert seen["robots"] == ("left", "right")
    assert seen["right_base"][1, 3] == 1.0
    assert seen["frames"] > 0
    assert np.array_equal(seen["left_q"], seen["left_measured"])


def test_closing_the_viewer_mid_run_leaves_the_run_intact(baseline: Any) -> None:
    logs0, timing0 = baseline
    logs, timing, seen = _program("close-mid-run")
    assert not seen["closed_running"]
    _same(logs0, logs)
    assert (timing.late, timing.missed) == (timing0.late, timing0.missed)


def test_follower_ends_when_the_controller_closes() -> None:
    with am.viz.Viewer(port=0) as viewer:
        with am.Controller(rate=500, clock="sim", response_timeout=5.0) as ctl:
            arm = ctl.attach(am.models.puma560(), name="puma", q0=PARK)
            follower = viewer.follow(arm, fps=100)
            ctl.sleep(0.05)
        follower._thread.join(timeout=10.0)
        assert not follower.running
        assert follower.ended is not None and "closed" in follower.ended
