"""The licence holds: LICENSE matches pyproject, every bundled third-party file is in NOTICE
with a licence text beside it, and nothing non-free ships (issue 18: two CC BY-NC-ND
URDFs were in tests/robots)."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "src" / "armature" / "models" / "data"
NOTICE = (ROOT / "NOTICE").read_text(encoding="utf-8")


def test_licence_file_is_the_one_pyproject_names():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert meta["license"] == "BSD-3-Clause"
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("BSD 3-Clause License") and "armature contributors" in text
    assert "Neither the name of the copyright holder" in text  # the third clause


@pytest.mark.parametrize("path", sorted(DATA.glob("*.urdf")), ids=lambda p: p.name)
def test_every_bundled_robot_is_in_notice_with_its_licence_text(path):
    block = NOTICE[NOTICE.index(path.name) :].split("\n\n")[0]
    texts = re.findall(r"[\w.-]+_(?:Apache-2\.0|BSD-3-Clause|MIT)\.txt", block)
    assert texts, f"NOTICE gives no licence text for {path.name}"
    assert (DATA / texts[0]).is_file(), texts[0]


def test_every_licence_text_named_in_notice_exists():
    for name in re.findall(r"(?:licenses/)?([\w.-]+_[\w.-]+\.txt)", NOTICE):
        assert (DATA / name).is_file() or (ROOT / "tests/robots/licenses" / name).is_file(), name


_NON_FREE = re.compile(r"NonCommercial|NoDerivs|BY-NC|BY-ND", re.IGNORECASE)


def test_no_non_free_file_ships():
    shipped = [*DATA.rglob("*"), *(ROOT / "tests" / "robots").rglob("*")]
    robots = [p for p in shipped if p.suffix in {".urdf", ".srdf", ".xacro", ".xml"}]
    assert len(robots) > 40  # the folders are where they were
    bad = [
        str(p.relative_to(ROOT))
        for p in robots
        if _NON_FREE.search(p.read_text("utf-8", "replace"))
    ]
    assert bad == []
