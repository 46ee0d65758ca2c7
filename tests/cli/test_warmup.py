"""``armature warmup`` and the compile-on-first-use machinery behind it (issue 19)."""

from __future__ import annotations

import threading
import time

import pytest

import armature as am
from armature.cli import main
from armature.ik import _warmup
from armature.ik._layout import KIND_SW_PARALLEL
from armature.kinematics._kernels import _sig


def test_warmup_compiles_the_robots_parts(capsys):
    rc = main(["warmup", "puma560", "--serial"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "puma560" in out and f"cf:{KIND_SW_PARALLEL}:nearest" in out and "numeric" in out
    # the control loop's kernels too (a controller's first start then compiles nothing)
    assert "control" in out and _warmup.missing(["control"]) == []


def test_parts_follow_the_family():
    puma = _warmup.parts_for(am.models.puma560())
    assert f"cf:{KIND_SW_PARALLEL}:nearest" in puma and "numeric" in puma
    panda = _warmup.parts_for(am.models.get("panda"))
    assert not any(p.startswith("cf:") for p in panda)
    assert "numeric" in panda and "kinematics" in panda
    assert "numeric-batch" in _warmup.parts_for(am.models.get("panda"), batch=True)


def test_unknown_part_is_refused():
    with pytest.raises(ValueError, match="unknown warm-up part"):
        _warmup.compile_parts(["nope"])


class _Slow:
    """Stands in for a dispatcher whose compile takes ``seconds``."""

    def __init__(self, seconds: float) -> None:
        self.seconds = seconds

        def py_func() -> None:  # its module names the notice's words
            pass

        py_func.__module__ = "armature.ik._kernels"
        self.py_func = py_func


@pytest.fixture
def fresh_notice(monkeypatch, tmp_path):
    monkeypatch.setattr(_sig, "_noticed", False)
    monkeypatch.setattr(_sig, "NOTICE_AFTER", 0.05)
    monkeypatch.setattr(_sig, "_notice_mark", lambda: str(tmp_path / "mark"))


def test_a_long_compile_says_so_once(fresh_notice, capsys):
    for _ in range(2):
        with _sig.compiling(_Slow(0.3)):
            time.sleep(0.3)
    err = capsys.readouterr().err
    assert err.count("armature: compiling the numeric IK kernels") == 1
    assert "once per machine" in err


def test_a_quick_load_says_nothing(fresh_notice, capsys):
    with _sig.compiling(_Slow(0.0)):
        pass
    time.sleep(0.1)
    assert capsys.readouterr().err == ""


def test_loads_share_one_notice_thread(fresh_notice, capsys):
    """A cached start readies ~25 kernels: one watching thread, not a timer each."""
    for _ in range(30):
        with _sig.compiling(_Slow(0.0)):
            pass
    names = [t.name for t in threading.enumerate()]
    assert names.count("armature-compile-notice") == 1
    with _sig.compiling(_Slow(0.3)):  # and that thread still tells a long one
        time.sleep(0.3)
    assert capsys.readouterr().err.count("armature: compiling the numeric IK kernels") == 1


def test_a_sibling_process_notice_keeps_this_one_quiet(fresh_notice, capsys, tmp_path):
    (tmp_path / "mark").write_text("")  # another process of this program just said it
    with _sig.compiling(_Slow(0.3)):
        time.sleep(0.3)
    assert capsys.readouterr().err == ""


def test_the_lock_serialises_compiles_of_one_kernel():
    from armature.ik import _kernels as K

    order = []

    def hold(tag: str) -> None:
        with _sig.compiling(K.lm_solve):
            order.append(tag + "+")
            time.sleep(0.2)
            order.append(tag + "-")

    # flock locks are per open file description: two threads with two opens exclude
    # each other as two processes would
    ts = [threading.Thread(target=hold, args=(t,)) for t in "ab"]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert order in (["a+", "a-", "b+", "b-"], ["b+", "b-", "a+", "a-"])


def _plus_one(x):  # a kernel body for the test below
    return x + 1


def test_ready_from_several_threads_compiles_once():
    from numba import int64

    k = _sig.lazy(int64(int64))(_plus_one)
    errors: list[BaseException] = []

    def go() -> None:
        try:
            assert _sig.ready(k)(1) == 2
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    ts = [threading.Thread(target=go) for _ in range(4)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert not errors and len(k.signatures) == 1


def test_missing_names_the_parts_not_in_the_cache(monkeypatch):
    parts = _warmup.parts_for(am.models.puma560())
    _warmup.compile_parts(parts)
    assert _warmup.missing(parts) == []
    numeric = _warmup._kernels_of("numeric")
    monkeypatch.setattr(_sig, "cached", lambda k: k not in numeric)
    assert _warmup.missing(parts) == ["numeric"]


@pytest.fixture
def helpers(monkeypatch):
    """The helper processes ahead/background would start, recorded instead of started."""
    started: list[list[str]] = []
    monkeypatch.setattr(_warmup, "_helper", lambda parts, quiet: started.append(list(parts)))
    monkeypatch.setattr(_warmup, "_started", set())
    monkeypatch.setattr(_warmup.os, "cpu_count", lambda: 2)
    monkeypatch.delenv(_warmup._ENV_BACKGROUND, raising=False)
    return started


def test_ahead_starts_one_helper_in_order_once(helpers):
    assert _warmup.ahead(["cf-verify", "numeric", "fk-batch"])
    assert helpers == [["cf-verify", "numeric", "fk-batch"]]
    assert not _warmup.ahead(["numeric"])  # started already
    _warmup.background(["numeric", "fk-batch"])  # nor does background start them again
    assert helpers == [["cf-verify", "numeric", "fk-batch"]]


def test_ahead_respects_the_switch_and_one_cpu(helpers, monkeypatch):
    monkeypatch.setenv(_warmup._ENV_BACKGROUND, "0")
    assert not _warmup.ahead(["numeric"])
    monkeypatch.delenv(_warmup._ENV_BACKGROUND)
    monkeypatch.setattr(_warmup.os, "cpu_count", lambda: 1)
    assert not _warmup.ahead(["numeric"])
    assert helpers == []


def test_the_demo_compiles_ahead_only_what_is_missing(helpers, monkeypatch):
    from armature.cli import _demo

    robot = am.models.puma560()
    monkeypatch.setattr(_warmup, "missing", lambda parts: [])  # a warm cache
    _demo._compile_ahead(robot)
    assert helpers == []
    monkeypatch.setattr(_warmup, "missing", lambda parts: list(parts))  # a cold one
    _demo._compile_ahead(robot)
    k = KIND_SW_PARALLEL
    # what the controller's warm-up asks for that this process does not compile itself
    # (FK, the Jacobian, the loop's kernels, the family's nearest solution), then the
    # log's FK; not ik_all's kernel (only config= needs it)
    assert helpers == [["cf-verify", "numeric", "fk-batch"]]
    # nor does the closed form's first call start a helper for it beside the demo's
    _warmup.background(["cf-verify", f"cf:{k}:solve"])
    assert helpers == [["cf-verify", "numeric", "fk-batch"]]


def _times_two(x):  # kernel bodies for the test below
    return 2 * x


def _minus_one(x):
    return x - 1


def test_ready_inside_a_compile_does_not_deadlock_with_another_thread():
    """A thread in ready() and one already holding numba's compiler lock (a caller being
    compiled meets a nested function or an Extern and readies it) take the locks in one
    order."""
    from numba import int64
    from numba.core.compiler_lock import global_compiler_lock

    k1 = _sig.lazy(int64(int64))(_times_two)
    k2 = _sig.lazy(int64(int64))(_minus_one)
    holding = threading.Event()
    results: list[int] = []

    def compiling_caller() -> None:  # what numba's typing of a caller does
        with global_compiler_lock:
            holding.set()
            time.sleep(0.3)  # the other thread is in ready() by now
            results.append(_sig.ready(k2)(5))

    def plain_ready() -> None:
        holding.wait()
        results.append(_sig.ready(k1)(5))

    ts = [threading.Thread(target=f, daemon=True) for f in (compiling_caller, plain_ready)]
    for t in ts:
        t.start()
    for t in ts:
        t.join(timeout=60)
    assert not any(t.is_alive() for t in ts), "deadlock"
    assert sorted(results) == [4, 10]


def test_the_demo_says_at_once_that_it_compiles_on_a_cold_cache(
    helpers, fresh_notice, monkeypatch, capsys
):
    from armature.cli import _demo

    robot = am.models.puma560()
    monkeypatch.setattr(_warmup, "missing", lambda parts: [])
    _demo._compile_ahead(robot)
    assert capsys.readouterr().err == ""  # warm: not a word
    monkeypatch.setattr(_warmup, "missing", lambda parts: list(parts))
    _demo._compile_ahead(robot)
    _demo._compile_ahead(robot)
    err = capsys.readouterr().err
    assert err.count("armature: compiling the demo's kernels") == 1 and "once per machine" in err


def test_warmup_collision_makes_every_collision_kernels_first_call(capsys, monkeypatch):
    from armature.collision import _compile

    calls: list[str] = []
    real = _compile.first_call

    def spy(kernel, *args):
        calls.append(getattr(kernel, "__name__", repr(kernel)))
        return real(kernel, *args)

    from armature.collision import _scene

    monkeypatch.setattr(_compile, "first_call", spy)
    monkeypatch.setattr(_scene, "first_call", spy)
    monkeypatch.setattr(_compile, "_DONE", set())  # every kernel's first call again
    rc = main(["warmup", "panda_urdf", "--serial", "--collision"])
    out = capsys.readouterr().out
    assert rc == 0 and "collision checks" in out and "planner" in out
    want = {
        "check_one",
        "check_convex",
        "check_batch",
        "check_block",
        "distances",
        "distance_one",
        "drive",
        "rrt_connect",
    }
    assert want <= set(calls), sorted(set(calls))


def test_beside_starts_one_helper_for_what_comes_next(monkeypatch):
    """The first FK on a cold cache compiles the Jacobian in a helper (issue 19)."""
    started: list[list[str]] = []

    class _Popen:
        def __init__(self, cmd, **kw):
            assert kw["env"]["ARMATURE_JIT_BACKGROUND"] == "0"  # no helper of a helper
            started.append(cmd[3:])

    monkeypatch.setattr("subprocess.Popen", _Popen)
    monkeypatch.setattr(_sig, "_beside", set())
    monkeypatch.setattr(_sig.os, "cpu_count", lambda: 2)
    monkeypatch.setattr(_sig.os, "getloadavg", lambda: (0.2, 0.2, 0.2))  # an idle machine
    monkeypatch.delenv("ARMATURE_JIT_BACKGROUND", raising=False)
    monkeypatch.setattr(_warmup, "_started", set())
    assert _sig.beside("armature.kinematics._kernels", "jac_only")
    assert not _sig.beside("armature.kinematics._kernels", "jac_only")  # once
    assert started == [["armature.kinematics._kernels", "jac_only"]]
    monkeypatch.setattr(_sig, "_beside", set())
    monkeypatch.setattr(_warmup, "_started", {"numeric"})  # an IK helper runs already
    assert not _sig.beside("armature.kinematics._kernels", "jac_only")
    monkeypatch.setattr(_warmup, "_started", set())
    monkeypatch.setenv("ARMATURE_JIT_BACKGROUND", "0")
    assert not _sig.beside("armature.kinematics._kernels", "jac_only")
    monkeypatch.delenv("ARMATURE_JIT_BACKGROUND")
    monkeypatch.setattr(_sig.os, "getloadavg", lambda: (1.6, 1.0, 1.0))  # no core free
    assert not _sig.beside("armature.kinematics._kernels", "jac_only")
    monkeypatch.setattr(_sig.os, "getloadavg", lambda: (0.2, 0.2, 0.2))
    monkeypatch.setattr(_sig.os, "cpu_count", lambda: 1)
    assert not _sig.beside("armature.kinematics._kernels", "jac_only")
    assert len(started) == 1


_FIRST_FK = """
import json, numpy as np
import armature as am
robot = am.models.get("panda")
q = robot.random_q(seed=3)
T = robot.fk(q)  # cold: compiles here, the Jacobian in a helper
J = robot.jacobian(q)  # the helper's, waited for and loaded (or compiled here)
eps = 1e-6
num = np.empty((3, robot.dof))
for i in range(robot.dof):
    d = np.zeros(robot.dof)
    d[i] = eps
    num[:, i] = (robot.fk(q + d)[:3, 3] - robot.fk(q - d)[:3, 3]) / (2 * eps)
print(json.dumps({"dv": float(np.abs(J[:3] - num).max())}))
"""


def test_the_first_fk_on_a_cold_cache_and_the_jacobian_after_it(tmp_path):
    import json
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    env.pop("ARMATURE_JIT_BACKGROUND", None)
    p = subprocess.run(
        [sys.executable, "-c", _FIRST_FK], env=env, capture_output=True, text=True, check=True
    )
    assert json.loads(p.stdout.strip().splitlines()[-1])["dv"] < 1e-6
