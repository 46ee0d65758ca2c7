"""``armature view``: export without a browser, and serving until interrupted."""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest

import armature as am
from armature.cli import main
from tests._shared import sigint_default

pytestmark = pytest.mark.filterwarnings("ignore::armature.ArmatureWarning")


def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def test_png_export_exits_0_and_writes_a_picture(tmp_path: Path, capsys) -> None:
    out = tmp_path / "out.png"
    assert main(["view", "puma560", "--q", "0", "-0.5", "0.5", "0", "0.3", "0",
                 "--png", str(out)]) == 0  # fmt: skip
    assert _png_size(out) == (960, 720)
    assert str(out) in capsys.readouterr().out


def test_traj_json_of_plan_is_drawn_into_the_exports(tmp_path: Path) -> None:
    motion = tmp_path / "motion.json"
    assert main(["plan", "puma560", "--from", "0", "0", "0", "0", "0", "0", "--to", "0.5",
                 "-0.5", "0.5", "0.3", "0.4", "0.2", "--profile", "quintic", "--duration",
                 "1", "--json", str(motion)]) == 0  # fmt: skip
    png, html = tmp_path / "m.png", tmp_path / "m.html"
    assert main(["view", "puma560", "--traj", str(motion), "--png", str(png),
                 "--html", str(html)]) == 0  # fmt: skip
    assert _png_size(png) == (960, 720)
    assert html.stat().st_size > 10_000
    # a trajectory of another robot is refused, naming the file
    panda = tmp_path / "panda.json"
    panda.write_text(json.dumps({"t": [0.0], "positions": [[0.0] * 7]}))
    assert main(["view", "puma560", "--traj", str(panda), "--png", str(png)]) == 2


def test_bad_q_is_a_one_line_error(capsys) -> None:
    assert main(["view", "puma560", "--q", "0", "0", "--png", "x.png"]) == 2
    err = capsys.readouterr().err
    assert "--q" in err and "expected 6 values" in err


def test_serving_a_urdf_prints_the_address_answers_and_stops_on_sigint() -> None:
    urdf = Path(am.models.bundled_path("ur5_urdf"))
    proc = subprocess.Popen(
        [sys.executable, "-m", "armature", "view", str(urdf), "--tip", "tool0", "--port", "0",
         "--no-browser"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=sigint_default,  # as from a terminal, whatever shell runs the tests
    )  # fmt: skip
    try:
        line = proc.stdout.readline()  # type: ignore[union-attr]
        m = re.search(r"(http://127\.0\.0\.1:(\d+))", line)
        assert m, line
        assert int(m.group(2)) > 0
        with urllib.request.urlopen(m.group(1), timeout=30) as r:
            assert r.status == 200
            assert b"<html" in r.read(4096).lower()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    assert out.strip() == ""  # nothing after the address line (viser's banner kept off)


def test_display_detection(monkeypatch: pytest.MonkeyPatch) -> None:
    from armature.cli import _view

    monkeypatch.setattr(_view.sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert not _view.has_display()
    monkeypatch.setenv("WAYLAND_DISPLAY", "wayland-0")
    assert _view.has_display()
