#!/usr/bin/env bash
# Install the package with its test extras into a virtual environment, lint with ruff and run
# the test suite.
# Usage (from anywhere): scripts/test.sh [PYTEST ARGS...]
# BEDLOAD_VENV chooses the environment folder (default .venv; .ci/run uses .ci/venv).
# "No tests collected" (pytest exit code 5) counts as a failure.
set -euo pipefail
cd "$(dirname "$0")/.."
venv="${BEDLOAD_VENV:-.venv}"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet -e '.[test]'
"$venv/bin/python" -m ruff check src tests scripts notebooks
status=0
"$venv/bin/python" -m pytest "$@" || status=$?
if [ "$status" -eq 5 ]; then
    echo "scripts/test.sh: no tests collected; that is a failure" >&2
    exit 1
fi
exit "$status"
