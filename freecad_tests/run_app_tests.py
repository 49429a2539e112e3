"""Run the FreeCAD App-side test suite headless: ``freecadcmd freecad_tests/run_app_tests.py``.

Discovers ``test_*.py`` beside this file (unittest), prints a closing line
``N passed, N failed`` and exits with status 0 only if every test passed.
The workbench must be installed (``scripts/install_freecad.sh``), so FreeCAD's
start-up has run its Init.py like a user's FreeCAD would.
"""

import os
import sys
import unittest

TESTS_DIR = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, TESTS_DIR)

suite = unittest.defaultTestLoader.discover(TESTS_DIR, pattern="test_*.py", top_level_dir=TESTS_DIR)
result = unittest.TextTestRunner(stream=sys.stdout, verbosity=2).run(suite)
failed = len(result.failures) + len(result.errors)
passed = result.testsRun - failed - len(result.skipped)
print(f"freecad: {passed} passed, {failed} failed, {len(result.skipped)} skipped", flush=True)
sys.stdout.flush()
os._exit(0 if result.wasSuccessful() and result.testsRun > 0 else 1)
