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


def test_the_planner_is_one_compiled_entry(monkeypatch: pytest.MonkeyPatch) -> None:
    """A plan calls one planner kernel from Python (``_plan.drive``), and the single check.

    numba links a kernel's callees into it and generates their code again for each kernel
    called from Python: the edge checks (the block check, advancement) inside four entries
    were generated four times, a first plan's compile 50 s where one entry takes ? s.
    """
    import numpy as np

    from armature import models
    from armature.collision import _compile, plan_path

    order: list[str] = []
    real = _compile.first_call

    def spy(kernel, *args):  # type: ignore[no-untyped-def]
        order.append(kernel.__name__)
        return real(kernel, *args)

    monkeypatch.setattr(_compile, "first_call", spy)
    monkeypatch.setattr(_compile, "_DONE", set())
    robot = models.puma560()
    scene = _warmup._scene_of(robot)
    q0 = np.clip(robot.q_zero, robot.lower, robot.upper)
    q1 = q0.copy()
    q1[0] = min(q0[0] + 2.0, robot.upper[0])
    res = plan_path(scene, q0, q1, timeout=1.0, seed=0)
    assert res.success
    assert order == ["drive", "check_batch"]
