"""FabCastabilityAnalysis and its colours mesh in a real FreeCAD, headless (seed 000 §3-5.1, §6.3)."""

from __future__ import annotations

import math
import os
import tempfile

import FreeCAD
import Mesh
import numpy as np
import Part
from freecad_case import FreshDocumentCase

from kernel.casting.analysis.castability import CastState, castability_energy
from kernel.casting.analysis.report import removability_colours

from fabkernel_freecad import castability_analysis
from fabkernel_freecad.castability_analysis import (
    CUT_BY_PLANE,
    REMOVABLE_1,
    REMOVABLE_2,
    VIOLATING,
    cast_state,
    find_optimal_directions,
    find_optimal_plane,
    make_castability_analysis,
    make_colour_mesh,
    rounded_if_no_worse,
    source_triangles,
)

BOX = (10.0, 20.0, 30.0)
"""Length (x), width (y), height (z) of the test box, mm."""
BOX_BASE = (5.0, -7.0, 2.0)
COLOUR_TOLERANCE = 1e-6
"""FreeCAD holds colours (0..1) as float32: compare them to this."""
SAVED_COLOUR_TOLERANCE = 0.5 / 255 + COLOUR_TOLERANCE
"""A saved document keeps 8 bits per colour channel."""


def tilted(degrees: float) -> FreeCAD.Vector:
    """+z turned by ``degrees`` towards +x."""
    return FreeCAD.Vector(math.sin(math.radians(degrees)), 0.0, math.cos(math.radians(degrees)))


class CastabilityCase(FreshDocumentCase):
    def add_sphere_mesh(self, name="Sphere", radius=10.0, sampling=50):
        obj = self.doc.addObject("Mesh::Feature", name)
        obj.Mesh = Mesh.createSphere(radius, sampling)
        return obj

    def add_test_box(self):
        return self.add_box("Box", *BOX, BOX_BASE)

    def assert_up_to_date(self, *objects):
        for obj in objects:
            self.assertEqual(obj.State, ["Up-to-date"], f"{obj.Label}: {obj.getStatusString()}")


class CastableStatesTest(CastabilityCase):
    def test_a_sphere_mesh_cut_through_its_centre_is_castable_up_and_down(self):
        sphere = self.add_sphere_mesh()
        analysis = make_castability_analysis(self.doc, sphere)
        self.recompute()
        self.assert_up_to_date(analysis)
        self.assertAlmostEqual(analysis.PlaneOffset.Value, 0.0, places=12)
        self.assertEqual(analysis.Energy, 0.0)
        self.assertTrue(analysis.Castable)
        self.assertEqual((analysis.ViolatingFaces, analysis.ViolatingAreaFraction), (0, 0.0))
        classes = analysis.FaceClasses
        self.assertEqual(len(classes), sphere.Mesh.CountFacets)
        self.assertNotIn(VIOLATING, classes)
        self.assertGreater(classes.count(REMOVABLE_1), 0)
        self.assertGreater(classes.count(REMOVABLE_2), 0)

    def test_both_halves_pulled_up_leave_the_lower_one_stuck(self):
        sphere = self.add_sphere_mesh()
        analysis = make_castability_analysis(self.doc, sphere)
        analysis.Direction2 = FreeCAD.Vector(0, 0, 1)
        self.recompute()
        self.assertGreater(analysis.Energy, 0.0)
        self.assertFalse(analysis.Castable)
        self.assertAlmostEqual(analysis.ViolatingAreaFraction, 0.5, delta=0.02)

    def test_a_box_cut_at_half_height_is_castable_with_its_walls_cut(self):
        box = self.add_test_box()
        self.doc.recompute()
        analysis = make_castability_analysis(self.doc, box)
        self.recompute()
        self.assert_up_to_date(analysis)
        self.assertAlmostEqual(analysis.PlaneOffset.Value, BOX_BASE[2] + BOX[2] / 2, places=9)
        self.assertEqual(analysis.Energy, 0.0)
        self.assertTrue(analysis.Castable)
        self.assertNotIn(VIOLATING, analysis.FaceClasses)
        self.assertEqual(sorted(analysis.FaceClasses), [CUT_BY_PLANE] * 8 + [REMOVABLE_1] * 2 + [REMOVABLE_2] * 2)

    def test_d1_tilted_60_degrees_makes_the_upper_back_wall_violate_by_the_closed_form(self):
        """-x wall above the plane: area W H / 2 with N.d1 = -sin 60: E = 1/2 (W H / 2) sin^2 60."""
        box = self.add_test_box()
        self.doc.recompute()
        analysis = make_castability_analysis(self.doc, box)
        analysis.Direction1 = tilted(60.0)
        self.recompute()
        self.assert_up_to_date(analysis)
        length, width, height = BOX
        wall_half = width * height / 2
        self.assertAlmostEqual(analysis.Energy, 0.5 * wall_half * math.sin(math.radians(60.0)) ** 2, places=9)
        total_area = 2 * (length * width + length * height + width * height)
        self.assertAlmostEqual(analysis.ViolatingAreaFraction, wall_half / total_area, places=12)
        self.assertFalse(analysis.Castable)
        self.assertEqual(analysis.ViolatingFaces, 2)  # the two triangles of the -x wall
        self.assertEqual(analysis.FaceClasses.count(VIOLATING), 2)

    def test_tolerance_makes_vertical_walls_violate_by_the_closed_form(self):
        """tau = 0.1 with d = +-z: every wall (N.d = 0) falls short by tau: E = 1/2 A_walls tau^2."""
        box = self.add_test_box()
        self.doc.recompute()
        analysis = make_castability_analysis(self.doc, box)
        analysis.Tolerance = 0.1
        self.recompute()
        length, width, height = BOX
        walls = 2 * (length + width) * height
        self.assertAlmostEqual(analysis.Energy, 0.5 * walls * 0.1**2, places=9)
        self.assertEqual(analysis.ViolatingFaces, 8)

    def test_optimal_directions_repair_a_tilted_direction(self):
        box = self.add_test_box()
        self.doc.recompute()
        analysis = make_castability_analysis(self.doc, box)
        analysis.Direction1 = tilted(60.0)
        self.recompute()
        self.assertGreater(analysis.Energy, 0.0)
        result = find_optimal_directions(analysis)
        self.assertEqual(result.energy, 0.0)
        self.recompute()
        self.assertEqual(analysis.Energy, 0.0)
        self.assertTrue(analysis.Castable)
        self.assertAlmostEqual(analysis.Direction1.Length, 1.0, places=9)

    def test_optimal_plane_of_a_torus_is_across_its_axis(self):
        torus = self.doc.addObject("Part::Feature", "Torus")
        torus.Shape = Part.makeTorus(20, 5)
        analysis = make_castability_analysis(self.doc, torus)
        analysis.PlaneNormal = FreeCAD.Vector(1, 0, 0)
        analysis.Direction1, analysis.Direction2 = FreeCAD.Vector(1, 0, 0), FreeCAD.Vector(-1, 0, 0)
        self.recompute()
        energy_across = analysis.Energy
        self.assertGreater(energy_across, 1.0)
        result = find_optimal_plane(analysis)
        self.recompute()
        self.assert_up_to_date(analysis)
        self.assertGreater(abs(analysis.PlaneNormal.z), 0.999)
        self.assertAlmostEqual(analysis.PlaneOffset.Value, 0.0, delta=0.01)
        self.assertLess(result.energy, 1e-6 * energy_across)
        self.assertEqual(analysis.Energy, 0.0)  # the search's last digits rounded away (SEARCH_DECIMALS)
        self.assertTrue(analysis.Castable)

    def test_optimal_plane_of_a_box_is_exactly_castable(self):
        box = self.add_test_box()
        self.doc.recompute()
        analysis = make_castability_analysis(self.doc, box)
        analysis.PlaneNormal = FreeCAD.Vector(1, 1, 1)
        analysis.Direction1, analysis.Direction2 = FreeCAD.Vector(1, 1, 1), FreeCAD.Vector(-1, -1, -1)
        self.recompute()
        self.assertGreater(analysis.Energy, 1.0)
        find_optimal_plane(analysis)
        self.recompute()
        self.assertEqual((analysis.Energy, analysis.ViolatingFaces, analysis.Castable), (0.0, 0, True))
        for direction in (analysis.Direction1, analysis.Direction2):
            self.assertAlmostEqual(max(abs(direction.x), abs(direction.y), abs(direction.z)), 1.0, places=12)

    def test_rounding_a_search_result_never_raises_the_energy(self):
        box = self.add_test_box()
        self.doc.recompute()
        vertices, faces = source_triangles(box)
        noisy = CastState(vertices, faces, (0, 0, 1), 17.0, (3e-11, -2e-11, 1), (-1e-11, 4e-12, -1))
        self.assertGreater(castability_energy(noisy), 0.0)
        rounded = rounded_if_no_worse(noisy)
        self.assertEqual(castability_energy(rounded), 0.0)
        np.testing.assert_array_equal(rounded.direction_1, (0, 0, 1))
        # the box turned by 3e-7 rad about y, pulled along its turned axis: rounding the
        # directions to +-z would make the +x wall overhang by 3e-7; so they stay as they are
        angle = 3e-7
        rotation = np.array([[math.cos(angle), 0, math.sin(angle)], [0, 1, 0], [-math.sin(angle), 0, math.cos(angle)]])
        centre = vertices.mean(axis=0)
        turned = (vertices - centre) @ rotation.T + centre
        up = rotation @ np.array([0.0, 0.0, 1.0])
        exact = CastState(turned, faces, up, float(centre @ up), up, -up)
        naive = exact.with_(direction_1=np.round(up, 6), direction_2=np.round(-up, 6))
        self.assertGreater(castability_energy(naive), castability_energy(exact))
        self.assertIs(rounded_if_no_worse(exact, with_plane=False), exact)


class VisualTest(CastabilityCase):
    def test_the_shape_is_the_plane_square_and_two_arrows(self):
        box = self.add_test_box()
        self.doc.recompute()
        analysis = make_castability_analysis(self.doc, box)
        self.recompute()
        shape = analysis.Shape
        diagonal = math.sqrt(sum(size**2 for size in BOX))
        (square,) = shape.Faces
        self.assertAlmostEqual(square.Area, (castability_analysis.PLANE_SIZE_FACTOR * diagonal) ** 2, places=6)
        centre = FreeCAD.Vector(*(base + size / 2 for base, size in zip(BOX_BASE, BOX)))
        self.assertLess((square.CenterOfMass - centre).Length, 1e-9)
        self.assertAlmostEqual(abs(square.normalAt(0, 0).z), 1.0, places=12)
        self.assertEqual(len(shape.Edges), 4 + 3 + 3)
        shafts = shape.Edges[4], shape.Edges[7]
        for shaft, sign in zip(shafts, (1.0, -1.0)):
            start, end = (vertex.Point for vertex in shaft.Vertexes)
            self.assertLess((start - centre).Length, 1e-9)
            self.assertAlmostEqual(shaft.Length, castability_analysis.ARROW_LENGTH_FACTOR * diagonal, places=9)
            self.assertAlmostEqual((end - start).normalize().z, sign, places=12)

    def test_the_plane_square_is_centred_on_the_projection_of_the_mesh_centre(self):
        sphere = self.add_sphere_mesh()
        sphere.Placement.Base = FreeCAD.Vector(40, 0, 0)
        analysis = make_castability_analysis(self.doc, sphere)
        analysis.PlaneNormal = FreeCAD.Vector(1, 0, 0)
        analysis.PlaneOffset = 43.0
        self.recompute()
        (square,) = analysis.Shape.Faces
        centre = square.CenterOfMass
        self.assertAlmostEqual(centre.x, 43.0, places=6)
        self.assertAlmostEqual(math.hypot(centre.y, centre.z), 0.0, delta=0.1)  # float32 mesh box centre


class ColourMeshTest(CastabilityCase):
    def test_colours_are_the_kernel_removability_colours_per_triangle(self):
        box = self.add_test_box()
        self.doc.recompute()
        analysis = make_castability_analysis(self.doc, box)
        analysis.Direction1 = tilted(60.0)
        colours = make_colour_mesh(self.doc, analysis)
        self.recompute()
        self.assert_up_to_date(analysis, colours)
        self.assertEqual(colours.Label, f"{analysis.Label}_colours")
        self.assertTrue(colours.isDerivedFrom("Mesh::Feature"))
        self.assertEqual(colours.Mesh.CountFacets, len(analysis.FaceClasses))
        vertices, faces = source_triangles(box)
        expected = removability_colours(cast_state(analysis, vertices, faces))
        shown = np.array([colour[:3] for colour in colours.FaceColors])
        np.testing.assert_allclose(shown, expected, atol=COLOUR_TOLERANCE)
        self.assertEqual(castability_analysis.colour_meshes(analysis), [colours])

    def test_colours_follow_a_change_of_the_analysis(self):
        sphere = self.add_sphere_mesh(sampling=20)
        analysis = make_castability_analysis(self.doc, sphere)
        colours = make_colour_mesh(self.doc, analysis)
        self.recompute()
        red = tuple(castability_analysis.class_colours()[VIOLATING])

        def count_red():
            return sum(1 for colour in colours.FaceColors if np.allclose(colour[:3], red, atol=COLOUR_TOLERANCE))

        self.assertEqual(count_red(), 0)
        analysis.Direction2 = FreeCAD.Vector(0, 0, 1)
        self.recompute()
        self.assert_up_to_date(analysis, colours)
        self.assertEqual(count_red(), analysis.ViolatingFaces)
        self.assertGreater(count_red(), 0)


class ErrorStateTest(CastabilityCase):
    def test_an_open_mesh_fails_the_analysis_naming_the_hole_and_keeps_the_last_results(self):
        sphere = self.add_sphere_mesh(sampling=20)
        analysis = make_castability_analysis(self.doc, sphere)
        self.recompute()
        classes, area = list(analysis.FaceClasses), analysis.Shape.Area
        opened = self.doc.addObject("Mesh::Feature", "Open")
        mesh = Mesh.createSphere(10, 20)
        mesh.removeFacets([0])
        opened.Mesh = mesh
        analysis.Source = opened
        self.doc.recompute()
        self.assertIn("Invalid", analysis.State)
        self.assertIn("not closed", analysis.getStatusString())
        self.assertIn("3 boundary edges", analysis.getStatusString())
        self.assertEqual(list(analysis.FaceClasses), classes)
        self.assertAlmostEqual(analysis.Shape.Area, area, places=9)
        analysis.Source = sphere
        self.recompute()
        self.assert_up_to_date(analysis)

    def test_an_open_mesh_from_the_start_fails_with_not_closed(self):
        opened = self.doc.addObject("Mesh::Feature", "Open")
        mesh = Mesh.createSphere(10, 20)
        mesh.removeFacets([0])
        opened.Mesh = mesh
        analysis = make_castability_analysis(self.doc, opened)
        self.doc.recompute()
        self.assertIn("Invalid", analysis.State)
        self.assertIn("not closed", analysis.getStatusString())

    def test_a_shell_that_is_no_solid_is_refused(self):
        face = self.doc.addObject("Part::Feature", "Sheet")
        face.Shape = Part.makePlane(10, 10)
        analysis = make_castability_analysis(self.doc, face)
        self.doc.recompute()
        self.assertIn("not closed", analysis.getStatusString())

    def test_kernel_rules_on_the_inputs_fail_the_analysis(self):
        sphere = self.add_sphere_mesh(sampling=20)
        analysis = make_castability_analysis(self.doc, sphere)
        for name, value, message in (
            ("PlaneNormal", FreeCAD.Vector(0, 0, 0), "plane_normal"),
            ("Direction1", FreeCAD.Vector(0, 0, 0), "direction_1"),
            ("Tolerance", 1.0, "tolerance"),
        ):
            with self.subTest(property=name):
                saved = getattr(analysis, name)
                setattr(analysis, name, value)
                self.doc.recompute()
                self.assertIn("Invalid", analysis.State)
                self.assertIn(message, analysis.getStatusString())
                setattr(analysis, name, saved)
                self.recompute()
                self.assert_up_to_date(analysis)

    def test_no_source_fails_the_analysis(self):
        sphere = self.add_sphere_mesh(sampling=20)
        analysis = make_castability_analysis(self.doc, sphere)
        analysis.Source = None
        self.doc.recompute()
        self.assertIn("no Source", analysis.getStatusString())
        with self.assertRaises(ValueError):
            find_optimal_plane(analysis)


class SourcesTest(CastabilityCase):
    def test_placements_of_mesh_and_part_sources_are_applied(self):
        box = self.add_test_box()
        mesh = self.doc.addObject("Mesh::Feature", "MeshBox")
        mesh.Mesh = Mesh.createBox(*BOX)
        mesh.Placement.Base = FreeCAD.Vector(0, 0, 100)
        self.doc.recompute()
        box_vertices, _ = source_triangles(box)
        mesh_vertices, _ = source_triangles(mesh)
        np.testing.assert_allclose(box_vertices.min(axis=0), BOX_BASE, atol=1e-12)
        np.testing.assert_allclose(mesh_vertices.mean(axis=0), (0, 0, 100), atol=1e-5)  # createBox is centred
        self.assertAlmostEqual(make_castability_analysis(self.doc, mesh).PlaneOffset.Value, 100.0, places=5)

    def test_only_meshes_and_solids_can_be_analysed(self):
        box = self.add_test_box()
        sphere = self.add_sphere_mesh(sampling=20)
        sheet = self.doc.addObject("Part::Feature", "Sheet")
        sheet.Shape = Part.makePlane(10, 10)
        self.doc.recompute()
        analysis = make_castability_analysis(self.doc, box)
        colours = make_colour_mesh(self.doc, analysis)
        self.recompute()
        verdicts = {obj.Name: castability_analysis.can_analyse(obj) for obj in (box, sphere, sheet, analysis, colours)}
        expected = {box.Name: True, sphere.Name: True, sheet.Name: False, analysis.Name: False, colours.Name: False}
        self.assertEqual(verdicts, expected)


class SaveAndReopenTest(CastabilityCase):
    def test_save_close_reopen_keeps_the_results(self):
        box = self.add_test_box()
        self.doc.recompute()
        analysis = make_castability_analysis(self.doc, box)
        analysis.Direction1 = tilted(60.0)
        colours = make_colour_mesh(self.doc, analysis)
        self.recompute()
        names = analysis.Name, colours.Name
        result_names = ("Energy", "ViolatingAreaFraction", "ViolatingFaces", "FaceClasses", "Castable")
        saved = {name: getattr(analysis, name) for name in result_names}
        saved_colours = list(colours.FaceColors)
        path = os.path.join(tempfile.mkdtemp(), "castability.FCStd")
        self.doc.saveAs(path)
        FreeCAD.closeDocument(self.doc.Name)
        self.doc = FreeCAD.openDocument(path)
        analysis, colours = (self.doc.getObject(name) for name in names)
        self.assertIsInstance(analysis.Proxy, castability_analysis.CastabilityAnalysis)
        self.assertIsInstance(colours.Proxy, castability_analysis.CastabilityColours)
        self.assert_results_equal(analysis, saved)
        np.testing.assert_allclose(np.array(colours.FaceColors), np.array(saved_colours), atol=SAVED_COLOUR_TOLERANCE)
        self.assertEqual(colours.Analysis, analysis)
        self.assertAlmostEqual(analysis.Direction1.x, math.sin(math.radians(60.0)), places=12)
        for name in saved:
            self.assertIn("ReadOnly", analysis.getEditorMode(name), name)
        analysis.touch()
        self.recompute()
        self.assert_up_to_date(analysis, colours)
        self.assert_results_equal(analysis, saved)

    def assert_results_equal(self, analysis, saved):
        """Equal results; floats to 1e-12 relative (FreeCAD writes 16 significant digits)."""
        for name, value in saved.items():
            if isinstance(value, float):
                self.assertAlmostEqual(getattr(analysis, name), value, delta=1e-12 * abs(value), msg=name)
            else:
                self.assertEqual(getattr(analysis, name), value, name)
