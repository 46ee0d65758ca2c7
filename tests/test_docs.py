"""The docs run: every fenced ``python`` snippet of README.md and docs/*.md is executed.

The rule, per Markdown file:

* Every block fenced as ```` ```python ```` is a snippet; other fences (``bash``,
  ``console``, bare) are not run.
* The snippets of one file run **in order, in one namespace**, so a snippet may use what an
  earlier one of the same file defined (README's tutorial builds on ``puma`` and ``q``).
* What a snippet takes as given (the user's ``q``, a target ``T_goal``) is set by an HTML
  comment right before it, invisible on the rendered page::

      <!-- setup: q = np.zeros(7); T_goal = robot.fk(q) -->

  Its code runs in the file's namespace just before the snippet.
* A snippet that is not meant to run is marked ``<!-- no-run: reason -->`` right before
  it. The reason must be one of :data:`NO_RUN`, each of which comes with a check that it
  holds for that snippet (a figure-making snippet must write only figures that are in the
  repository), so a snippet cannot be switched off by a comment alone.
* A snippet that fails today because of a known bug is marked
  ``<!-- fails: ExceptionName: reason -->``: it is run and must raise that exception, so
  the mark goes once the bug is fixed (the test then fails and says so).
* Each file runs in a fresh temporary working directory holding the robot files the docs
  name by file (``panda.urdf``, ``franka_panda.urdf``, ...: copies of the bundled URDFs),
  so pictures and maps the snippets write land there.
* Controllers in snippets run under the simulated clock (``clock="sim"``, written in the
  snippet and checked here), so a motion takes the machine's time, not the motion's.

A failure names the file and the snippet's first line; the traceback's line numbers are the
Markdown file's.
"""

from __future__ import annotations

import os
import re
import shutil
import textwrap
import warnings
from dataclasses import dataclass
from pathlib import Path

import pytest

import armature as am

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
DATA = ROOT / "src" / "armature" / "models" / "data"

#: File names the docs use -> the bundled file that stands in for it.
PLACEHOLDERS = {
    "panda.urdf": DATA / "franka_panda.urdf",
    "franka_panda.urdf": DATA / "franka_panda.urdf",
    "ur5.urdf": DATA / "ur5.urdf",
    "puma560.urdf": DATA / "puma560.urdf",
}

_FENCE = re.compile(r"^```(\S*)\s*$")
_COMMENT = re.compile(r"<!--\s*(setup|no-run|fails):(.*?)-->", re.DOTALL)
_FIGURE = re.compile(r"[\"'](docs/img/[^\"']+)[\"']")


def _writes_only_committed_figures(code: str) -> str | None:
    figures = _FIGURE.findall(code)
    if not figures:
        return "it writes no docs/img figure"
    missing = [f for f in figures if not (ROOT / f).is_file()]
    return f"figures not in the repository: {missing}" if missing else None


#: The accepted reasons for ``no-run`` (a prefix of the comment's text) -> a check that the
#: reason holds for the snippet: ``None`` when it does, else what is wrong.
NO_RUN = {"regenerates the figures in docs/img": _writes_only_committed_figures}


@dataclass(frozen=True)
class Snippet:
    """One fenced python block: where it starts, its code, its setup, why it is not run."""

    file: Path
    line: int  # 1-based line of the first code line
    code: str
    setup: str = ""
    setup_line: int = 0
    no_run: str | None = None
    fails: tuple[str, str] | None = None  # (exception class name, reason)

    @property
    def where(self) -> str:
        return f"{self.file.relative_to(ROOT)}:{self.line}"


def snippets(path: Path) -> list[Snippet]:
    """The python snippets of one Markdown file, with the comments right before each."""
    lines = path.read_text(encoding="utf-8").splitlines()
    out: list[Snippet] = []
    setup, setup_line, no_run = "", 0, None  # from comments since the last other text
    fails: tuple[str, str] | None = None
    i = 0
    while i < len(lines):
        ln = lines[i]
        if ln.startswith("<!--"):
            j = i
            while "-->" not in lines[j]:
                j += 1
            body = "\n".join(lines[i : j + 1])
            m = _COMMENT.fullmatch(body.strip())
            if m and m.group(1) == "no-run":
                no_run = m.group(2).strip()
                if not no_run:
                    raise AssertionError(f"{path}:{i + 1}: no-run without a reason")
            elif m and m.group(1) == "fails":
                exc, _, why = m.group(2).strip().partition(":")
                if not why.strip():
                    raise AssertionError(f"{path}:{i + 1}: fails without 'Exception: reason'")
                fails = (exc.strip(), why.strip())
            elif m:
                # the code starts on the comment's own line, after "setup:"
                setup, setup_line = m.group(2), i + 1
            i = j + 1
            continue
        fence = _FENCE.match(ln)
        if fence:
            j = i + 1
            while j < len(lines) and not lines[j].startswith("```"):
                j += 1
            if fence.group(1) == "python":
                code = "\n".join(lines[i + 1 : j])
                out.append(Snippet(path, i + 2, code, setup, setup_line, no_run, fails))
            i = j + 1
        elif ln.strip():
            i += 1
        else:
            i += 1
            continue
        setup, setup_line, no_run, fails = "", 0, None, None
    return out


def _dedent(setup: str) -> str:
    # "<!-- setup: a = 1" then more lines: the first line's code follows "setup:"
    first, _, rest = setup.partition("\n")
    return first.strip() + ("\n" + textwrap.dedent(rest) if rest else "")


def _run(code: str, line: int, filename: str, ns: dict) -> None:
    # padded so that a traceback's line number is the Markdown file's
    exec(compile("\n" * (line - 1) + code, filename, "exec"), ns)


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_doc_snippets_run(doc: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    found = snippets(doc)
    if not found:
        pytest.skip("no python snippets")
    for name, src in PLACEHOLDERS.items():
        shutil.copy(src, tmp_path / name)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    ns: dict = {"__name__": "__doc__"}
    skipped = []
    for s in found:
        if s.no_run is not None:
            skipped.append(f"{s.where}: {s.no_run}")
            continue
        with warnings.catch_warnings():
            # the bundled URDFs' known defects warn at load; other warnings stay visible
            warnings.simplefilter("ignore", am.URDFWarning)
            if s.setup:
                _run(_dedent(s.setup), s.setup_line, str(doc), ns)
            try:
                _run(s.code, s.line, str(doc), ns)
            except Exception as exc:
                if s.fails is not None and type(exc).__name__ == s.fails[0]:
                    skipped.append(f"{s.where}: fails as marked ({s.fails[1]}): {exc}")
                    continue
                raise AssertionError(f"snippet at {s.where} failed: {exc!r}") from exc
            if s.fails is not None:
                raise AssertionError(
                    f"snippet at {s.where} is marked 'fails: {s.fails[0]}' but ran: the bug is "
                    "fixed, remove the mark"
                )
    assert os.getcwd() == str(tmp_path)
    if skipped:
        print("not run:", *skipped, sep="\n  ")


_ALL = [s for doc in DOCS for s in snippets(doc)]


@pytest.mark.parametrize("s", _ALL, ids=lambda s: s.where)
def test_snippet_parses_and_keeps_the_rules(s: Snippet) -> None:
    """Each snippet and setup compiles; a no-run reason is a known one and holds; a
    controller runs on the simulated clock; every robot file it names is provided."""
    compile(s.code, s.where, "exec")
    if s.setup:
        compile(_dedent(s.setup), s.where, "exec")
    if s.no_run is not None:
        check = next((c for r, c in NO_RUN.items() if s.no_run.startswith(r)), None)
        assert check is not None, f"{s.where}: no-run reason {s.no_run!r} not in {list(NO_RUN)}"
        problem = check(s.code)
        assert problem is None, f"{s.where}: no-run reason {s.no_run!r} does not hold: {problem}"
        return
    for m in re.finditer(r"am\.Controller\(([^)]*)\)", s.code):
        assert 'clock="sim"' in m.group(1), f'{s.where}: a Controller without clock="sim"'
    for name in re.findall(r"[\"']([\w.-]+\.urdf)[\"']", s.code + s.setup):
        assert name in PLACEHOLDERS, f"{s.where}: names {name!r}, which the test does not provide"


def test_the_docs_have_snippets() -> None:
    # the parser finds what is there: a format change that hid every block would pass
    assert len(_ALL) >= 10
    assert {s.file.name for s in _ALL} >= {"README.md", "control.md", "reach.md", "viewer.md"}
