"""The public surface: every exported name resolves; import stays fast."""

from __future__ import annotations

import subprocess
import sys

import armature


def test_public_names_resolve():
    for mod in (armature, armature.spatial, armature.kinematics, armature.model, armature.models):
        missing = [n for n in mod.__all__ if not hasattr(mod, n)]
        assert not missing, (mod.__name__, missing)


def test_error_tree():
    for name in ("URDFError", "DHError", "ConfigError"):
        assert issubclass(getattr(armature, name), armature.ModelError)
    for name in ("ModelError", "InputError", "LimitError", "UnreachableError", "SingularityError"):
        assert issubclass(getattr(armature, name), armature.ArmatureError)
        assert not issubclass(getattr(armature, name), ValueError)
    e = armature.JointLimitError(joint="panda_joint4", value=0.31, lower=-3.07, upper=-0.07)
    assert str(e) == "joint 'panda_joint4' = 0.31 rad outside [-3.07, -0.07]"


def test_import_under_one_second_once_compiled():
    code = "import time; t = time.perf_counter(); import armature; print(time.perf_counter() - t)"
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)  # warm cache
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert float(out.stdout) < 1.0, out.stdout
