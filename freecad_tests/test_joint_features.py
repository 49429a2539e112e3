"""FabHinge, FabBallSocket, FabSlider in a real FreeCAD, headless."""

from __future__ import annotations

import math
import os
import tempfile

import FreeCAD
from freecad_case import FreshDocumentCase

from fabkernel_freecad import joint_features
from fabkernel_freecad.joint_features import kernel_joint, make_joint

JOINT_NAMES = ("hinge", "ball_socket", "slider")


def kernel_volumes(obj) -> list[float]:
    result = kernel_joint(obj).build()
    return [result.part_a.volume, result.part_b.volume]


class JointFeatureTest(FreshDocumentCase):
    def test_every_joint_recomputes_to_the_kernel_volumes(self):
        for joint_name in JOINT_NAMES:
            with self.subTest(joint=joint_name):
                obj = make_joint(self.doc, joint_name)
                self.assertEqual(self.recompute(obj), [["Up-to-date"]])
                self.assertTrue(obj.Shape.isValid())
                self.assertEqual(len(obj.Shape.Solids), 2)
                for solid, expected in zip(obj.Shape.Solids, kernel_volumes(obj)):
                    self.assertAlmostEqual(solid.Volume / expected, 1.0, delta=1e-6)

    def test_properties_are_typed_and_derived_values_read_only(self):
        hinge = make_joint(self.doc, "hinge")
        self.recompute(hinge)
        self.assertEqual(hinge.getTypeIdOfProperty("Radius"), "App::PropertyLength")
        self.assertEqual(hinge.getTypeIdOfProperty("MaxAngle"), "App::PropertyAngle")
        self.assertEqual(hinge.getTypeIdOfProperty("KnuckleCount"), "App::PropertyInteger")
        for name, _, _ in joint_features.HINGE_SPEC.derived:
            self.assertIn("ReadOnly", hinge.getEditorMode(name), name)
        self.assertIn("ReadOnly", hinge.getEditorMode("MinAngle"))  # limits off by default
        hinge.LimitRotation = True
        self.assertNotIn("ReadOnly", hinge.getEditorMode("MinAngle"))

    def test_knuckle_count_follows_the_length(self):
        hinge = make_joint(self.doc, "hinge", Radius=5, Length=40)
        self.recompute(hinge)
        self.assertEqual(hinge.KnuckleCount, 4)
        volume_before = hinge.Shape.Volume
        hinge.Length = 61
        self.recompute(hinge)
        count = math.ceil(61 / (2 * 5))
        self.assertEqual(hinge.KnuckleCount, count)
        self.assertAlmostEqual(hinge.KnuckleLength.Value, (61 - 0.3 * (count - 1)) / count, places=9)
        self.assertEqual(len(hinge.Shape.Solids), 2)
        self.assertAlmostEqual(hinge.PinLength.Value, 61 + 0.6, places=9)
        self.assertGreater(hinge.Shape.Volume, volume_before)

    def test_expressions_drive_lengths(self):
        hinge = make_joint(self.doc, "hinge")
        hinge.setExpression("Length", "Radius * 10")
        hinge.Radius = 4
        self.recompute(hinge)
        self.assertAlmostEqual(hinge.Length.Value, 40.0)
        self.assertEqual(hinge.KnuckleCount, 5)

    def test_placement_positions_the_joint(self):
        slider = make_joint(self.doc, "slider")
        self.recompute(slider)
        centre = slider.Shape.BoundBox.Center
        slider.Placement = FreeCAD.Placement(FreeCAD.Vector(100, 20, 5), FreeCAD.Rotation(FreeCAD.Vector(0, 0, 1), 90))
        self.recompute(slider)
        moved = slider.Shape.BoundBox.Center
        expected = slider.Placement.multVec(centre)
        self.assertLess((moved - expected).Length, 1e-6)
        self.assertAlmostEqual(slider.Shape.Volume, sum(kernel_volumes(slider)), delta=1e-6 * slider.Shape.Volume)

    def test_unset_lengths_read_zero_as_the_table_default(self):
        ball = make_joint(self.doc, "ball_socket", Clearance=0.25)
        self.recompute(ball)
        self.assertAlmostEqual(ball.WallThickness.Value, 0.5)
        ball.SocketThickness = 0.8
        self.recompute(ball)
        self.assertAlmostEqual(ball.WallThickness.Value, 0.8)

    def test_limits_switch_builds_notches(self):
        hinge = make_joint(self.doc, "hinge")
        self.recompute(hinge)
        free_range = (hinge.RangeStart.Value, hinge.RangeEnd.Value)
        hinge.LimitRotation, hinge.MinAngle, hinge.MaxAngle = True, -45, 120
        self.recompute(hinge)
        self.assertEqual((hinge.RangeStart.Value, hinge.RangeEnd.Value), (-45.0, 120.0))
        self.assertNotEqual(free_range, (-45.0, 120.0))
        self.assertAlmostEqual(hinge.Shape.Volume, sum(kernel_volumes(hinge)), delta=1e-6 * hinge.Shape.Volume)


class ErrorStateTest(FreshDocumentCase):
    def test_a_bad_value_fails_the_feature_keeps_its_shape_and_recovers(self):
        hinge = make_joint(self.doc, "hinge")
        self.recompute(hinge)
        volume = hinge.Shape.Volume
        box = self.add_box("Other", 5, 5, 5, (50, 0, 0))
        hinge.Clearance = 0
        self.doc.recompute()
        self.assertIn("Invalid", hinge.State)
        self.assertFalse(hinge.isValid())
        self.assertAlmostEqual(hinge.Shape.Volume, volume, places=6)
        self.assertAlmostEqual(box.Shape.Volume, 125.0)
        hinge.Clearance = 0.3
        self.recompute(hinge)
        self.assertEqual(hinge.State, ["Up-to-date"])
        self.assertAlmostEqual(hinge.Shape.Volume, volume, places=6)

    def test_every_joint_rejects_a_zero_clearance(self):
        for joint_name in JOINT_NAMES:
            with self.subTest(joint=joint_name):
                obj = make_joint(self.doc, joint_name, Clearance=0)
                self.doc.recompute()
                self.assertIn("Invalid", obj.State)
                self.assertTrue(obj.Shape.isNull())


class SaveAndReopenTest(FreshDocumentCase):
    def test_save_close_reopen_gives_the_same_volumes(self):
        objects = [make_joint(self.doc, name) for name in JOINT_NAMES]
        objects[0].LimitRotation = True
        self.doc.recompute()
        volumes = {obj.Name: obj.Shape.Volume for obj in objects}
        hinge_name = objects[0].Name
        path = os.path.join(tempfile.mkdtemp(), "joints.FCStd")
        self.doc.saveAs(path)
        FreeCAD.closeDocument(self.doc.Name)
        self.doc = FreeCAD.openDocument(path)
        for name, volume in volumes.items():
            obj = self.doc.getObject(name)
            self.assertIsInstance(obj.Proxy, joint_features.JointFeature)
            self.assertAlmostEqual(obj.Shape.Volume, volume, delta=1e-9 * volume)
            obj.touch()
        self.doc.recompute()
        for name, volume in volumes.items():
            obj = self.doc.getObject(name)
            self.assertEqual(obj.State, ["Up-to-date"])
            self.assertAlmostEqual(obj.Shape.Volume, volume, delta=1e-9 * volume)
        self.assertIn("ReadOnly", self.doc.getObject(hinge_name).getEditorMode("KnuckleCount"))
