#!/usr/bin/env bash
# Set everything up, then run the whole test suite:
#   0. the linter (ruff, the rules in pyproject.toml) over the whole tree;
#   1. the kernel tests in .venv (build123d 0.13), pytest;
#   2. the CadQuery interop test in .venv-cadquery (build123d 0.12 + CadQuery 2.8);
#   3. the FreeCAD workbench tests headless under freecadcmd (unittest);
#   4. the FreeCAD GUI smoke test under Xvfb (screenshot in test-output/gui/).
# Extra arguments go to the first pytest run. Exits non-zero if any part failed.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh" --cadquery
bash "$ROOT/scripts/install_freecad.sh"
cd "$ROOT"
status=0
.venv/bin/ruff check . || status=$?
.venv/bin/python -m pytest -q "$@" || status=$?
.venv-cadquery/bin/python -m pytest -q -m cadquery tests/brep/test_interop.py || status=$?
mkdir -p test-output
if ! timeout 1200 freecadcmd freecad_tests/run_app_tests.py > test-output/freecad_app_tests.log 2>&1; then
    status=1
    sed -n '/^======/,$p' test-output/freecad_app_tests.log  # the failures, with their tracebacks
fi
grep -E "^freecad: " test-output/freecad_app_tests.log || { echo "freecad tests: no result line" >&2; status=1; }
bash freecad_tests/run_gui_smoke.sh || status=$?
exit "$status"
