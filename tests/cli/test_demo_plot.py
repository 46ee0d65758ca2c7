"""The demo's plot process draws what the demo's own process would, and fails plainly."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from matplotlib import image  # noqa: E402

from armature.cli._demo_plot import PlotWorker, draw, payload  # noqa: E402


def _out() -> dict:
    t = np.linspace(0.0, 2.0, 400)
    q = np.sin(t[:, None] + np.arange(6))
    poses = np.c_[np.cos(t), np.sin(t), 0.1 * t]
    goal = np.eye(4)
    goal[:3, 3] = poses[-1]
    robot = SimpleNamespace(name="puma560", joint_names=[f"j{i}" for i in range(6)])
    return {"log": SimpleNamespace(t=t, q=q), "poses": poses, "goal": goal, "robot": robot}


def test_the_worker_draws_the_same_picture_as_this_process(tmp_path):
    out = _out()
    worker = PlotWorker.start()
    worker.draw(out, str(tmp_path / "worker.png"))
    worker.close()
    draw(payload(out, str(tmp_path / "here.png")))
    a, b = image.imread(tmp_path / "worker.png"), image.imread(tmp_path / "here.png")
    assert a.shape == b.shape == (495, 1210, 4)
    np.testing.assert_array_equal(a, b)
    assert a[..., :3].std() > 0.05  # a picture, not a blank page


def test_a_missing_matplotlib_in_the_worker_is_an_import_error(tmp_path, monkeypatch):
    fake = tmp_path / "fake" / "matplotlib"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("raise ImportError('no matplotlib here')\n")
    monkeypatch.setenv("PYTHONPATH", str(fake.parent))
    worker = PlotWorker.start()
    with pytest.raises(ImportError):
        worker.draw(_out(), str(tmp_path / "x.png"))
    worker.close()
    assert not (tmp_path / "x.png").exists()


def test_closing_an_unused_worker_stops_its_process():
    worker = PlotWorker.start()
    proc = worker._proc
    assert proc is not None
    worker.close()
    assert proc.poll() is not None
