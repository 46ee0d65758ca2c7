"""The collision kernels' compile helper: started once, on a cold cache, on a free core."""

from __future__ import annotations

import pytest

from armature.collision import _warmup
from armature.kinematics._kernels import _sig


@pytest.fixture
def idle(monkeypatch: pytest.MonkeyPatch) -> list[list[str]]:
    """An idle two-core machine with nothing cached; the helpers' command lines collected."""
    started: list[list[str]] = []

    class _Popen:
        def __init__(self, cmd: list[str], **kw: object) -> None:
            env = kw["env"]
            assert isinstance(env, dict) and env["ARMATURE_JIT_BACKGROUND"] == "0"
            started.append(cmd[1:])

    monkeypatch.setattr("subprocess.Popen", _Popen)
    monkeypatch.setattr(_warmup, "_started", False)
    monkeypatch.setattr(_sig, "cached", lambda kernel: False)
    monkeypatch.setattr(_sig.os, "cpu_count", lambda: 2)
    monkeypatch.setattr(_sig.os, "getloadavg", lambda: (0.2, 0.2, 0.2))
    monkeypatch.delenv("ARMATURE_JIT_BACKGROUND", raising=False)
    return started


def test_one_helper_per_process_for_the_planner(idle: list[list[str]]) -> None:
    assert _warmup.beside()
    assert not _warmup.beside()  # once
    assert idle == [["-m", "armature.collision._warmup"]]


@pytest.mark.parametrize("why", ["cached", "disabled", "busy", "one cpu"])
def test_no_helper(idle: list[list[str]], monkeypatch: pytest.MonkeyPatch, why: str) -> None:
    if why == "cached":
        monkeypatch.setattr(_sig, "cached", lambda kernel: True)
    elif why == "disabled":
        monkeypatch.setenv("ARMATURE_JIT_BACKGROUND", "0")
    elif why == "busy":
        monkeypatch.setattr(_sig.os, "getloadavg", lambda: (1.6, 1.0, 1.0))  # no core free
    else:
        monkeypatch.setattr(_sig.os, "cpu_count", lambda: 1)
    assert not _warmup.beside()
    assert idle == []


def test_the_first_collision_call_of_a_cold_process_starts_it(
    idle: list[list[str]], monkeypatch: pytest.MonkeyPatch
) -> None:
    from armature.collision import _compile

    ran: list[int] = []
    monkeypatch.setattr(_compile, "_DONE", set())
    assert _compile.first_call(lambda x: ran.append(x) or x, 3) == 3
    assert ran == [3] and idle == [["-m", "armature.collision._warmup"]]


def test_the_helper_compiles_the_planner_last_kernel_first(monkeypatch: pytest.MonkeyPatch) -> None:
    """The helper takes the edge checks first, leaving the tree search to the user's process.

    Each kernel's lock lets one process compile it and the other load it: the user's
    process, whose first plan asks for the tree search first, then compiles that while the
    helper compiles the edge checks, instead of waiting on the helper for both. Two
    entries, no more (``_plan.drive`` holds the three edge operations): numba generates a
    kernel's callees again in each entry called from Python.
    """
    import numpy as np

    from armature import models
    from armature.collision import _compile, _planning, plan_path

    order: list[str] = []
    real = _compile.first_call

    def spy(kernel, *args):  # type: ignore[no-untyped-def]
        order.append(kernel.__name__)
        return real(kernel, *args)

    monkeypatch.setattr(_compile, "first_call", spy)
    monkeypatch.setattr(_compile, "_DONE", set())
    monkeypatch.setattr(_planning, "HELPER_ORDER", False)  # restored after ahead() sets it
    robot = models.puma560()
    scene = _warmup._scene_of(robot)
    q0 = np.clip(robot.q_zero, robot.lower, robot.upper)
    kernels = ["rrt_connect", "drive", "check_batch"]

    def planner_order() -> list[str]:
        order.clear()
        _compile._DONE.clear()
        plan_path(scene, q0, q0 + 0.01, timeout=0.05, seed=0)
        return [k for k in order if k in kernels]

    assert planner_order() == kernels  # a user's plan: the tree search first
    _warmup.ahead()  # the helper's work (cached here: loads); it sets the helper's order
    assert _planning.HELPER_ORDER
    assert planner_order() == kernels[::-1]
