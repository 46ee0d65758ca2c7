#!/usr/bin/env bash
# Install armature with its test extra into a fresh virtual environment, then run the
# checks CI enforces: ruff (lint + format), mypy, and the test suite on 2 workers.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${ARMATURE_VENV:-.venv}"
python3 -m venv "$VENV"
"$VENV/bin/python" -m pip install -q --upgrade pip
"$VENV/bin/python" -m pip install -q -e '.[test]'
# the viewer's tests drive Debian's Chromium through Playwright (Playwright's own browser
# download cannot reach its host from CI machines); ARMATURE_CHROMIUM names another binary
if [ -z "${ARMATURE_CHROMIUM:-}" ] && ! command -v chromium >/dev/null 2>&1; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq && $SUDO apt-get install -y -qq chromium >/dev/null
fi
"$VENV/bin/ruff" check src tests benchmarks examples
"$VENV/bin/ruff" format --check src tests benchmarks examples
"$VENV/bin/mypy"
# the demo is the main job's smoke test, and it compiles the numba kernels once into their
# on-disk cache before two pytest workers would each compile them
"$VENV/bin/armature" demo
# screenshots the browser tests take are kept here (a CI artifact)
export ARMATURE_TEST_ARTIFACTS="${ARMATURE_TEST_ARTIFACTS:-$PWD/test-artifacts}"
# the slowest tests are listed so that the suite's 8-minute budget can be watched
"$VENV/bin/python" -m pytest -n 2 --durations=25
