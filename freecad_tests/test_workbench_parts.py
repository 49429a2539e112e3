"""Attach to parts, split bodies, export for print, preferences, App imports."""

from __future__ import annotations

import ast
import importlib
import os
import pkgutil
import tempfile

import FreeCAD
import trimesh
from freecad_case import FreshDocumentCase

import fabkernel_freecad
from fabkernel_freecad import preferences
from fabkernel_freecad.joined_parts import attach_joint
from fabkernel_freecad.joint_features import make_joint
from fabkernel_freecad.print_export import export_for_print
from fabkernel_freecad.split_bodies import split_bodies


class AttachToPartsTest(FreshDocumentCase):
    def assert_joined(self, joined_a, joined_b, clearance):
        for joined in (joined_a, joined_b):
            self.assertEqual(joined.State, ["Up-to-date"])
            self.assertTrue(joined.Shape.isValid())
            self.assertEqual(len(joined.Shape.Solids), 1)
        self.assertLess(joined_a.Shape.common(joined_b.Shape).Volume, 1e-9)
        self.assertGreaterEqual(joined_a.Shape.distToShape(joined_b.Shape)[0], clearance - 1e-6)

    def test_hinge_joins_two_touching_boxes(self):
        part_a = self.add_box("PlateA", 40, 3, 40, (-40, -1.5, -20))
        part_b = self.add_box("PlateB", 40, 3, 40, (0, -1.5, -20))
        self.doc.recompute()
        edge_axis = FreeCAD.Vector(0, 0, 1)
        joint, joined_a, joined_b = attach_joint(self.doc, "hinge", part_a, part_b, FreeCAD.Vector(0, 0, 0), edge_axis, LimitRotation=True)
        self.assert_joined(joined_a, joined_b, joint.Clearance.Value)
        self.assertFalse(part_a.Visibility or part_b.Visibility)
        self.assertIsNotNone(self.doc.getObject(part_a.Name))  # hidden, not deleted

    def test_hinge_on_a_box_edge_faces_part_b(self):
        part_a = self.add_box("Lid", 30, 20, 4, (0, 0, 0))
        part_b = self.add_box("Body", 30, 20, 4, (0, 25, 0))
        self.doc.recompute()
        origin, axis = FreeCAD.Vector(15, 22.5, 2), FreeCAD.Vector(1, 0, 0)
        joint, joined_a, joined_b = attach_joint(self.doc, "hinge", part_a, part_b, origin, axis, Radius=2, Length=26, LeafWidth=8, LeafThickness=2)
        self.assert_joined(joined_a, joined_b, joint.Clearance.Value)
        self.assertGreater(joined_b.Shape.BoundBox.YMax, joined_a.Shape.BoundBox.YMax)

    def test_slider_and_ball_join_boxes(self):
        block = self.add_box("Block", 60, 30, 10, (-30, -15, -12))
        carriage = self.add_box("Carriage", 12, 20, 6, (-11, -10, 6))
        base = self.add_box("Base", 30, 30, 10, (85, -15, -15))
        arm = self.add_box("Arm", 10, 10, 20, (95, -5, 10))
        self.doc.recompute()
        slider, joined_block, joined_carriage = attach_joint(self.doc, "slider", block, carriage, (0, 0, 0), (1, 0, 0))
        self.assert_joined(joined_block, joined_carriage, slider.Clearance.Value)
        ball, joined_base, joined_arm = attach_joint(self.doc, "ball_socket", base, arm, (100, 0, 0), None, PinLength=14, Radius=6)
        self.assert_joined(joined_base, joined_arm, ball.Clearance.Value)

    def test_a_joint_away_from_the_parts_is_refused_and_leaves_the_document_as_it_was(self):
        part_a = self.add_box("PlateA", 40, 3, 40, (-42, -1.5, -20))
        part_b = self.add_box("PlateB", 40, 3, 40, (2, -1.5, -20))
        self.doc.recompute()
        names = sorted(obj.Name for obj in self.doc.Objects)
        with self.assertRaises(ValueError) as caught:
            attach_joint(self.doc, "hinge", part_a, part_b, (0, 200, 0), (0, 0, 1))
        self.assertIn("reaches into part", str(caught.exception))
        self.assertEqual(sorted(obj.Name for obj in self.doc.Objects), names)
        self.assertTrue(part_a.Visibility and part_b.Visibility)

    def test_joined_parts_follow_the_joint(self):
        part_a = self.add_box("PlateA", 40, 3, 40, (-42, -1.5, -20))
        part_b = self.add_box("PlateB", 40, 3, 40, (2, -1.5, -20))
        self.doc.recompute()
        joint, joined_a, _ = attach_joint(self.doc, "hinge", part_a, part_b, (0, 0, 0), (0, 0, 1))
        volume = joined_a.Shape.Volume
        joint.Radius = 6
        self.doc.recompute()
        self.assertEqual(joined_a.State, ["Up-to-date"])
        self.assertNotAlmostEqual(joined_a.Shape.Volume, volume, places=3)


class SplitAndExportTest(FreshDocumentCase):
    def test_split_bodies_makes_two_solids_with_the_body_volumes(self):
        hinge = make_joint(self.doc, "hinge", LimitRotation=True)
        self.doc.recompute()
        copies = split_bodies(self.doc, hinge)
        self.doc.recompute()
        self.assertEqual([copy.Label for copy in copies], ["FabHinge_A", "FabHinge_B"])
        for copy, solid in zip(copies, hinge.Shape.Solids):
            self.assertTrue(copy.Shape.isValid())
            self.assertAlmostEqual(copy.Shape.Volume, solid.Volume, places=6)

    def test_export_for_print_writes_one_watertight_stl_with_every_body(self):
        joints = [make_joint(self.doc, name) for name in ("hinge", "slider")]
        self.doc.recompute()
        path = os.path.join(tempfile.mkdtemp(), "print.stl")
        export_for_print(joints, path)
        mesh = trimesh.load_mesh(path)
        bodies = mesh.split(only_watertight=True)
        self.assertEqual(len(bodies), 4)
        expected = sum(obj.Shape.Volume for obj in joints)
        self.assertAlmostEqual(mesh.volume / expected, 1.0, delta=5e-3)

    def test_export_refuses_an_empty_selection_and_other_suffixes(self):
        with self.assertRaises(ValueError):
            export_for_print([], os.path.join(tempfile.mkdtemp(), "x.stl"))
        with self.assertRaises(ValueError):
            export_for_print([make_joint(self.doc, "slider")], os.path.join(tempfile.mkdtemp(), "x.obj"))


class PreferencesTest(FreshDocumentCase):
    def setUp(self):
        super().setUp()
        parameters = FreeCAD.ParamGet(preferences.PARAMETER_PATH)
        self.saved = parameters.GetInt("PrinterKind", 0), parameters.GetFloat("ClearanceSLA", 0.2)

    def tearDown(self):
        parameters = FreeCAD.ParamGet(preferences.PARAMETER_PATH)
        parameters.SetInt("PrinterKind", self.saved[0])
        parameters.SetFloat("ClearanceSLA", self.saved[1])
        super().tearDown()

    def test_new_joints_take_the_clearance_of_the_printer_kind(self):
        preferences.set_printer("SLA", 0.15)
        self.assertAlmostEqual(make_joint(self.doc, "hinge").Clearance.Value, 0.15)
        preferences.set_printer("FDM")
        self.assertAlmostEqual(make_joint(self.doc, "slider").Clearance.Value, preferences.clearance_for("FDM"))

    def test_bad_preferences_are_refused(self):
        with self.assertRaises(ValueError):
            preferences.set_printer("inkjet")
        with self.assertRaises(ValueError):
            preferences.set_printer("SLA", 0.0)


class AppImportsTest(FreshDocumentCase):
    def test_every_app_module_imports_without_the_gui(self):
        self.assertFalse(FreeCAD.GuiUp)
        package_dir = os.path.dirname(fabkernel_freecad.__file__)
        app_modules = [info.name for info in pkgutil.iter_modules([package_dir]) if not info.name.endswith("_gui")]
        self.assertGreaterEqual(len(app_modules), 7)
        for name in app_modules:
            module = importlib.import_module(f"fabkernel_freecad.{name}")
            with open(module.__file__) as source:
                tree = ast.parse(source.read())
            imported = {alias.name for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names}
            imported |= {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.module}
            self.assertNotIn("FreeCADGui", imported, name)
