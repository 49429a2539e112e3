"""The workbench without some of its packages, as an Addon Manager install may leave it.

Each case starts a fresh ``freecadcmd`` (FreeCAD's start-up runs the
workbench's Init.py, as for a user) on ``missing_packages_probe.py``, which
hides the packages before the workbench imports anything, and reads its JSON
report. Hidden extras (deform: pytetwild, pyvista; ribs: clarabel, lagrange):
every module loads, every command is the real one, joints and the castability
analysis work, and Make castable and Reinforce shell name the missing package
and its extra. Hidden manifold3d (not on the Addon Manager's allow-list): joints
and analysis still work; the mold commands say they need manifold3d. Hidden
build123d (FreeCAD 1.1's Addon Manager pins 0.11.1, below fabkernel's range):
the castability analysis still works; every other command names build123d.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import tempfile
import tomllib
import unittest
from pathlib import Path

PROBE = Path(__file__).resolve().parent / "missing_packages_probe.py"
PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"
PROBE_TIMEOUT_S = 600
"""s: a fresh FreeCAD, build123d's import, a hinge and an analysis; about a minute on 2 loaded cores."""
EXTRAS_HIDDEN = ("pytetwild", "pyvista", "clarabel", "lagrange")
JOINT_COMMANDS = (
    "FabKernel_Hinge",
    "FabKernel_BallSocket",
    "FabKernel_Slider",
    "FabKernel_AttachHinge",
    "FabKernel_AttachBallSocket",
    "FabKernel_AttachSlider",
    "FabKernel_SplitBodies",
    "FabKernel_ExportForPrint",
)
ANALYSIS_COMMAND = "FabKernel_AnalyzeCastability"
MOLD_COMMAND = "FabKernel_TwoPieceMold"
CASTABLE_COMMAND = "FabKernel_MakeCastable"
RIBS_COMMAND = "FabKernel_ReinforceShell"
ENERGY_SLACK_MM2 = 1e-9
"""mm^2: a box's side faces are parallel to d = +-z; only rounding may leave energy."""


def requirement(distribution: str) -> str:
    """pyproject.toml's requirement for ``distribution`` (default or extra), e.g. ``"manifold3d>=3.0"``."""
    project = tomllib.loads(PYPROJECT.read_text())["project"]
    listed = [*project["dependencies"], *(entry for entries in project["optional-dependencies"].values() for entry in entries)]
    matches = [entry.replace(" ", "") for entry in listed if re.match(rf"{re.escape(distribution)}\s*[<>=!~]", entry)]
    if not matches:
        raise AssertionError(f"{distribution} is not a dependency in {PYPROJECT}")
    return matches[0]


def run_probe(hidden: tuple[str, ...], steps: tuple[str, ...]) -> dict:
    """The probe's report after a fresh ``freecadcmd`` with ``hidden`` modules hidden, running ``steps``."""
    freecadcmd = shutil.which("freecadcmd")
    if freecadcmd is None:
        raise unittest.SkipTest("freecadcmd is not on PATH")
    with tempfile.TemporaryDirectory() as folder:
        report_path = Path(folder) / "report.json"
        environment = {
            **os.environ,
            "FABKERNEL_HIDDEN_MODULES": ",".join(hidden),
            "FABKERNEL_PROBE_STEPS": ",".join(steps),
            "FABKERNEL_PROBE_REPORT": str(report_path),
            "FABKERNEL_NO_DIALOGS": "1",
        }
        finished = subprocess.run(
            [freecadcmd, str(PROBE)], env=environment, cwd=folder, capture_output=True, text=True, timeout=PROBE_TIMEOUT_S
        )
        if not report_path.is_file():
            raise AssertionError(f"the probe wrote no report (exit {finished.returncode}):\n{finished.stdout[-3000:]}\n{finished.stderr[-3000:]}")
        return json.loads(report_path.read_text())


class ProbeCase(unittest.TestCase):
    hidden: tuple[str, ...] = ()
    steps: tuple[str, ...] = ("hinge", "analysis")
    report: dict = {}

    @classmethod
    def setUpClass(cls):
        cls.report = run_probe(cls.hidden, cls.steps)

    def commands(self) -> dict:
        registration = self.report["registration"]
        self.assertNotIn("exception", registration, registration.get("traceback"))
        return registration["commands"]

    def assert_works(self, command_name: str):
        """The real command is registered and nothing it needs is missing."""
        command = self.commands()[command_name]
        self.assertEqual(command["kind"], "GuardedCommand", command_name)
        self.assertIsNone(command["missing"], command_name)
        self.assertNotIn("Not available", command["tooltip"], command_name)

    def assert_names(self, command_name: str, packages: tuple[str, ...], advice: str):
        """The command's tooltip and the report view, when it runs, name each package and ``advice``."""
        command = self.commands()[command_name]
        reported = " ".join(command["activated_errors"])
        for text in (command["missing"] or "", command["tooltip"], reported):
            for package in packages:
                self.assertIn(package, text, command_name)
            self.assertIn(advice, text, command_name)

    def assert_hinge_and_analysis_work(self):
        hinge = self.report["hinge"]
        self.assertNotIn("exception", hinge, hinge.get("traceback"))
        self.assertEqual(hinge["state"], ["Up-to-date"], hinge)
        self.assertEqual((hinge["solids"], hinge["valid"]), (2, True))
        analysis = self.report["analysis"]
        self.assertNotIn("exception", analysis, analysis.get("traceback"))
        self.assertEqual(analysis["state"], ["Up-to-date"], analysis)
        self.assertTrue(analysis["castable"])  # a box, cut through its middle with d = +-z
        self.assertLessEqual(analysis["energy"], ENERGY_SLACK_MM2)


class ExtrasHiddenTest(ProbeCase):
    hidden = EXTRAS_HIDDEN
    steps = ("hinge", "analysis", "castable", "ribs")

    def test_nothing_the_probe_hides_was_imported_before(self):
        self.assertEqual(self.report["preloaded"], [])

    def test_every_app_module_a_document_names_imports(self):
        self.assertEqual({name: result for name, result in self.report["imports"].items() if result != "ok"}, {})

    def test_every_command_is_the_real_one(self):
        self.assertEqual(self.report["registration"]["stand_ins"], [])
        self.assertEqual(self.report["registration"]["errors"], [])
        self.assertEqual({command["kind"] for command in self.commands().values()}, {"GuardedCommand"})

    def test_joint_analysis_and_mold_commands_can_run(self):
        for name in (*JOINT_COMMANDS, ANALYSIS_COMMAND, MOLD_COMMAND):
            self.assert_works(name)

    def test_make_castable_names_the_deform_extra(self):
        self.assert_names(CASTABLE_COMMAND, ("pytetwild", "pyvista", requirement("pytetwild")), "fabkernel[deform]")

    def test_reinforce_shell_names_the_ribs_extra(self):
        self.assert_names(RIBS_COMMAND, ("clarabel", "adobe-lagrange", requirement("adobe-lagrange")), "fabkernel[ribs]")

    def test_the_workbench_start_lists_what_is_missing(self):
        warnings = " ".join(self.report["registration"]["warnings"])
        for text in ("fabkernel[deform]", "fabkernel[ribs]", "Make castable", "Reinforce shell"):
            self.assertIn(text, warnings)
        self.assertNotIn("Hinge", warnings)

    def test_a_hinge_and_a_castability_analysis_recompute(self):
        self.assert_hinge_and_analysis_work()

    def test_the_kernel_refuses_a_castable_mesh_naming_the_extra(self):
        castable = self.report["castable"]
        self.assertEqual(castable["exception"], "MissingExtraError", castable)
        self.assertIn("pytetwild", castable["message"])
        self.assertIn("fabkernel[deform]", castable["message"])

    def test_a_ribs_feature_fails_and_the_report_view_names_the_extra(self):
        ribs = self.report["ribs"]
        self.assertNotIn("exception", ribs, ribs.get("traceback"))
        self.assertIn("Invalid", ribs["state"])
        reported = " ".join(ribs["errors"])
        self.assertIn("clarabel", reported)
        self.assertIn("fabkernel[ribs]", reported)


class Manifold3dHiddenTest(ProbeCase):
    hidden = ("manifold3d",)

    def test_joint_and_analysis_modules_import(self):
        for name in ("joint_features", "joined_parts", "split_bodies", "print_export", "castability_analysis", "shell_ribs_feature"):
            self.assertEqual(self.report["imports"][name], "ok", name)

    def test_joint_and_analysis_commands_can_run(self):
        for name in (*JOINT_COMMANDS, ANALYSIS_COMMAND):
            self.assert_works(name)

    def test_the_mold_commands_stand_in_and_name_manifold3d(self):
        registration = self.report["registration"]
        self.assertEqual(registration["errors"], [])  # a missing package is no error at start-up
        for name in (MOLD_COMMAND, CASTABLE_COMMAND, RIBS_COMMAND):
            self.assert_names(name, ("manifold3d",), requirement("manifold3d"))
        self.assertEqual(set(registration["stand_ins"]), {MOLD_COMMAND, CASTABLE_COMMAND})
        self.assertEqual(self.commands()[MOLD_COMMAND]["kind"], "UnavailableCommand")

    def test_a_hinge_and_a_castability_analysis_recompute(self):
        self.assert_hinge_and_analysis_work()


class Build123dHiddenTest(ProbeCase):
    hidden = ("build123d", "OCP")
    steps = ("analysis",)

    def test_the_analysis_module_and_command_work(self):
        self.assertEqual(self.report["imports"]["castability_analysis"], "ok")
        self.assert_works(ANALYSIS_COMMAND)
        analysis = self.report["analysis"]
        self.assertNotIn("exception", analysis, analysis.get("traceback"))
        self.assertEqual(analysis["state"], ["Up-to-date"], analysis)
        self.assertTrue(analysis["castable"])

    def test_every_other_command_names_build123d_with_its_bounds(self):
        self.assertEqual(self.report["registration"]["errors"], [])
        for name in self.commands():
            if name != ANALYSIS_COMMAND:
                self.assert_names(name, ("build123d",), requirement("build123d"))


if __name__ == "__main__":
    unittest.main()
