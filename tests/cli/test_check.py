"""``armature check`` and ``armature plan --scene / --avoid``: output, JSON, exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from armature.cli import main
from tests._shared import ROBOTS, ROOT

PANDA = [str(ROBOTS / "franka_panda.urdf"), "--package-root", str(ROBOTS / "packages")]
SCENE = ["--scene", str(ROOT / "examples" / "scenes" / "panda_table.toml")]
READY = ["0", "-0.785", "0", "-2.356", "0", "1.571", "0.785", "0.02"]
INTO_BALL = ["0.6", "0.3", "0", "-2.0", "0", "2.3", "0.785", "0.02"]
LEFT = ["-1.0", "0.3", "0", "-2.2", "0", "2.5", "0.785", "0.02"]
RIGHT = ["1.0", "0.3", "0", "-2.2", "0", "2.5", "0.785", "0.02"]


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_free_configuration_exits_0(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = run(capsys, "check", *PANDA, *SCENE, "--q", *READY)
    assert rc == 0, err
    assert "collision-free" in out and "5 objects" in out and "minimum distance" in out
    assert "contacts" not in out


def test_colliding_configuration_exits_1_and_lists_the_pairs(
    capsys: pytest.CaptureFixture[str],
) -> None:
    rc, out, _ = run(capsys, "check", *PANDA, *SCENE, "--q", *INTO_BALL)
    assert rc == 1
    assert "IN COLLISION" in out and "panda_hand - ball" in out


def test_json_and_margin(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = run(capsys, "check", *PANDA, *SCENE, "--q", *READY, "--json")
    d = json.loads(out)
    assert rc == 0 and d["in_collision"] is False and d["contacts"] == []
    assert 0 < d["distance"] < 0.5 and d["objects"][0] == "table"
    # a margin beyond the minimum distance makes the closest pair count
    margin = str(d["distance"] + 0.01)
    rc, out, _ = run(capsys, "check", *PANDA, *SCENE, "--q", *READY, "--json", "--margin", margin)
    d2 = json.loads(out)
    assert rc == 1 and d2["in_collision"] is True and d2["contacts"]
    assert min(c["distance"] for c in d2["contacts"]) == pytest.approx(d["distance"], abs=1e-9)
    assert len(d2["contacts"][0]["point_a"]) == 3


def test_a_held_object_is_reported_and_checked(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    cell = tmp_path / "cell.toml"
    # a bar held 0.12-0.34 m below the hand, its end 5 cm into a plate below
    cell.write_text(
        '[[object]]\nname = "bar"\ntype = "box"\nsize = [0.03, 0.03, 0.22]\n'
        'link = "panda_hand"\nxyz = [0.0, 0.0, 0.23]\n'
        '[[object]]\nname = "plate"\ntype = "box"\nsize = [0.2, 0.2, 0.02]\n'
        "xyz = [0.307, 0.0, 0.29]\n",
        encoding="utf-8",
    )
    rc, out, _ = run(capsys, "check", *PANDA, "--scene", str(cell), "--q", *READY, "--json")
    d = json.loads(out)
    assert rc == 1 and d["held"] == {"bar": "panda_hand"} and d["objects"] == ["plate"]
    assert [(c["a"], c["b"]) for c in d["contacts"]] == [("bar", "plate")]
    rc, out, _ = run(capsys, "check", *PANDA, "--scene", str(cell), "--q", *READY)
    assert rc == 1 and "1 objects, 1 held" in out and "bar - plate" in out


def test_without_a_scene_the_robot_is_checked_against_itself(
    capsys: pytest.CaptureFixture[str],
) -> None:
    srdf = ROBOTS / "packages/example-robot-data/robots/panda_description/srdf/panda.srdf"
    rc, out, err = run(capsys, "check", *PANDA, "--srdf", str(srdf), "--q", *READY)
    assert rc == 0, err
    assert "0 objects" in out


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--q", "0", "0"], "--q: expected 8 values"),
        (["--scene", "missing.toml"], "missing.toml: cannot read"),
    ],
)
def test_bad_input_exits_2_with_one_line(
    capsys: pytest.CaptureFixture[str], extra: list[str], words: str
) -> None:
    rc, out, err = run(capsys, "check", *PANDA, *SCENE, *extra)
    assert rc == 2 and out == ""
    assert err.startswith("armature: error:") and words in err and len(err.splitlines()) == 1


def test_a_misspelt_key_exits_2_naming_file_and_key(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('[[object]]\nname = "ball"\ntype = "sphere"\nraduis = 0.1\n')
    rc, _, err = run(capsys, "check", *PANDA, "--scene", str(bad), "--q", *READY)
    assert rc == 2
    assert f"{bad}: 'object.ball': unknown key 'raduis'" in err


def test_plan_with_a_scene_reports_the_collision(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out_json = tmp_path / "m.json"
    rc, out, _ = run(capsys, "plan", *PANDA, *SCENE, "--from", *LEFT, "--to", *RIGHT,
                     "--json", str(out_json))  # fmt: skip
    assert rc == 1
    assert "the motion collides: panda_" in out and "--avoid" in out
    assert not out_json.exists()  # nothing exported for a motion that collides
    spun = [*READY[:6], "-0.5", "0.02"]  # the wrist turns where nothing is near
    rc, out, _ = run(capsys, "plan", *PANDA, *SCENE, "--from", *READY, "--to", *spun)
    assert rc == 0 and "trajectory" in out


def test_plan_avoid_plans_around_the_scene(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    from armature.viz import read_trajectory_json

    out_json = tmp_path / "m.json"
    rc, out, err = run(capsys, "plan", *PANDA, *SCENE, "--avoid", "--timeout", "30",
                       "--from", *LEFT, "--to", *RIGHT, "--json", str(out_json))  # fmt: skip
    assert rc == 0, err + out
    assert "collision-free path" in out and "waypoint 0:" in out
    samples = read_trajectory_json(out_json)
    assert samples.q.shape[1] == 8


def test_plan_avoid_refuses_what_it_cannot_honour(capsys: pytest.CaptureFixture[str]) -> None:
    for extra, words in ((["--duration", "2"], "--duration"),
                         (["--via", *READY], "--via")):  # fmt: skip
        rc, _, err = run(capsys, "plan", *PANDA, *SCENE, "--avoid", "--from", *LEFT,
                         "--to", *RIGHT, *extra)  # fmt: skip
        assert rc == 2 and words in err


def test_plan_avoid_from_a_colliding_start_exits_1(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = run(capsys, "plan", *PANDA, *SCENE, "--avoid", "--from", *INTO_BALL,
                     "--to", *RIGHT)  # fmt: skip
    assert rc == 1 and "no collision-free path" in out and "ball" in out
