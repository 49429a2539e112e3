#!/usr/bin/env bash
# Set everything up, then run the whole test suite:
#   1. every test in .venv (build123d 0.13);
#   2. the CadQuery interop test in .venv-cadquery (build123d 0.12 + CadQuery 2.8).
# Extra arguments go to the first pytest run.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh" --cadquery
cd "$ROOT"
status=0
.venv/bin/python -m pytest -q "$@" || status=$?
.venv-cadquery/bin/python -m pytest -q -m cadquery tests/test_interop.py || status=$?
exit "$status"
