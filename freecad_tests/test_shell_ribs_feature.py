"""Reinforce shell in a real FreeCAD, headless: the rib reinforcement of thesis 003 ch. 3 as a parametric feature."""

from __future__ import annotations

import dataclasses
import math
import os
import tempfile
from unittest import mock

import FreeCAD
import Mesh
import Part
import numpy as np
from freecad_case import FreshDocumentCase

from kernel.reinforcement.brep import rib_solid_brep
from kernel.reinforcement.pictures import colour_ramp
from kernel.reinforcement.problem import STANDARD_GRAVITY, vertex_areas
from kernel.reinforcement.pipeline import reinforce
from kernel.samples.shells import shelf

from fabkernel_freecad import shell_ribs_feature
from fabkernel_freecad.shell_ribs_feature import (
    FORCE_PER_AREA,
    NETWORK_GAP_SHARE,
    PRESSURE,
    PROGRESS_TOTAL,
    PROPERTIES,
    RESULT_PROPERTIES,
    ShellRibsInputs,
    ShellSourceError,
    add_shell_ribs,
    inputs_of,
    is_network_mesh,
    is_shell_ribs,
    make_shell_ribs,
    network_meshes,
    network_strips,
    reinforce_shell,
    shell_problem,
)

SHELF = (80.0, 38.0)
"""mm: the shelf of thesis Fig. 3.24 (kernel.samples.shells.shelf), on its two short ends."""
SHELF_LOAD = 20.0
"""N, downwards: the sample's total load."""
SHELL_THICKNESS = 0.5
"""mm: the sample's h_s."""
MESH_SIZE = 2.5
"""mm: triangle edges of the Part shelf: MeshPart's Mefisto gives ~1,700 triangles (the default 1.6 mm ~1,900)."""
SAMPLE_RESOLUTION = 0.5
"""The kernel's shelf at half the thesis's triangle count (1,224 triangles), as the mesh source."""
VOLUME_TOLERANCE = 1e-6
"""Relative: the feature's solid against the kernel's."""
FLOAT32_DISTANCE = 1e-4
"""mm: FreeCAD stores mesh points as float32 (6e-8 relative: 5e-6 mm at 80 mm)."""
FLOAT32_RELATIVE = 1e-5
"""Relative: loads of float32 vertices against the sample's (areas change by ~1e-7)."""
SAVED_COLOUR_TOLERANCE = 0.5 / 255 + 1e-6
"""A saved document keeps 8 bits per colour channel."""
ON_END = 1e-6
"""mm: a vertex of the shelf is on an end when its x is this close to 0 or 80."""


def kernel_solid(problem, reinforcement, min_feature: float):
    """The kernel's reinforced solid of ``reinforcement``, as ``fabkernel ribs`` builds it for STEP."""
    return rib_solid_brep(problem, reinforcement.network, reinforcement.design, min_feature=min_feature)


def end_vertices(vertices: np.ndarray) -> np.ndarray:
    return np.flatnonzero((np.abs(vertices[:, 0]) < ON_END) | (np.abs(vertices[:, 0] - SHELF[0]) < ON_END))


class ShellRibsCase(FreshDocumentCase):
    def add_shelf_plane(self, name="Shelf"):
        """A Part::Plane 80 x 38 mm in z = 0 (normal +z); Edge1 is x = 0, Edge3 is x = 80."""
        plane = self.doc.addObject("Part::Plane", name)
        plane.Length, plane.Width = SHELF
        self.doc.recompute()
        return plane

    def add_shelf_mesh(self, name="ShelfMesh"):
        """The kernel's shelf sample as a Mesh::Feature."""
        problem = shelf(resolution=SAMPLE_RESOLUTION)
        obj = self.doc.addObject("Mesh::Feature", name)
        obj.Mesh = Mesh.Mesh(([FreeCAD.Vector(*row) for row in problem.vertices.tolist()], [tuple(row) for row in problem.faces.tolist()]))
        self.doc.recompute()
        return obj, problem

    def plane_ribs(self, plane, **values):
        values = {"ShellThickness": SHELL_THICKNESS, "MeshSize": MESH_SIZE, "SupportElements": [(plane, ("Edge1", "Edge3"))], **values}
        return make_shell_ribs(self.doc, plane, **values)

    def mesh_ribs(self, source, **values):
        values = {
            "ShellThickness": SHELL_THICKNESS,
            "SupportPlanePoints": [FreeCAD.Vector(0, 0, 0), FreeCAD.Vector(SHELF[0], 0, 0)],
            "SupportPlaneNormals": [FreeCAD.Vector(1, 0, 0), FreeCAD.Vector(1, 0, 0)],
            "SupportPlaneTolerance": 1e-4,
            **values,
        }
        return make_shell_ribs(self.doc, source, **values)

    def assert_up_to_date(self, *objects):
        for obj in objects:
            self.assertEqual(obj.State, ["Up-to-date"], f"{obj.Label}: {obj.getStatusString()}")

    def assert_kernel_solid(self, ribs):
        """One valid solid whose volume is the kernel's, run on the feature's problem; the figures are the kernel's."""
        inputs = inputs_of(ribs)
        problem = shell_problem(inputs)
        reinforcement = reinforce(problem)
        solid = kernel_solid(problem, reinforcement, inputs.min_feature)
        shape = ribs.Shape
        self.assertEqual(len(shape.Solids), 1)
        self.assertTrue(shape.isValid())
        self.assertAlmostEqual(shape.Volume / solid.volume, 1.0, delta=VOLUME_TOLERANCE)
        self.assertAlmostEqual(ribs.SolidVolume.Value / solid.volume, 1.0, delta=VOLUME_TOLERANCE)
        self.assertAlmostEqual(ribs.RibVolume.Value / reinforcement.design.volume, 1.0, delta=1e-12)
        self.assertEqual(ribs.LargestStressRatio, reinforcement.design.max_stress_ratio)
        self.assertEqual(ribs.Cells, len(reinforcement.network.cell_sizes))
        self.assertEqual(ribs.ShellTriangles, len(problem.faces))
        self.assertEqual(ribs.SupportedVertices, len(problem.supports))
        return problem, reinforcement


class PartShelfTest(ShellRibsCase):
    def test_a_part_plane_on_its_short_edges_gives_the_kernels_solid_and_network(self):
        plane = self.add_shelf_plane()
        ribs = self.plane_ribs(plane)
        (network,) = network_meshes(ribs)
        self.doc.recompute()
        self.assert_up_to_date(ribs, network)
        self.assertTrue(is_shell_ribs(ribs) and is_network_mesh(network))
        self.assertEqual(ribs.Label, "Shelf ribs")
        self.assertEqual(network.Label, "Shelf ribs_network")
        problem, reinforcement = self.assert_kernel_solid(ribs)
        np.testing.assert_array_equal(problem.supports, end_vertices(problem.vertices))
        self.assertEqual(ribs.OverloadedBlocks, 0)
        self.assertLessEqual(ribs.LargestStressRatio, 1.0 + 1e-6)
        np.testing.assert_allclose(tuple(ribs.LoadSum), (0.0, 0.0, -SHELF_LOAD), atol=1e-9)
        bound = ribs.Shape.BoundBox
        self.assertAlmostEqual(bound.ZMin, 0.0, places=6)  # the slab grows from the face along its normal, +z
        self.assertAlmostEqual(bound.ZMax, SHELL_THICKNESS + 4.0, delta=0.1)
        self.assertEqual(network.Mesh.CountFacets, len(network.FaceColors))
        self.assertEqual(network.Mesh.CountFacets, ribs.NetworkMesh.CountFacets)
        self.assertGreater(network.Mesh.CountFacets, 0)

    def test_centered_ribs_reach_half_their_height_beyond_the_back_face_with_the_kernels_volume(self):
        plane = self.add_shelf_plane()
        ribs = self.plane_ribs(plane, RibPlacement="centered")
        self.doc.recompute()
        self.assert_up_to_date(ribs)
        inputs = inputs_of(ribs)
        problem = shell_problem(inputs)
        reinforcement = reinforce(problem)
        solid = rib_solid_brep(problem, reinforcement.network, reinforcement.design, min_feature=inputs.min_feature,
                               placement="centered")
        self.assertTrue(all(rib.centered for rib in solid.streams))
        tallest = max(float(rib.thickness.max()) for rib in solid.streams)
        self.assertEqual(len(ribs.Shape.Solids), 1)
        self.assertTrue(ribs.Shape.isValid())
        self.assertAlmostEqual(ribs.Shape.Volume / solid.volume, 1.0, delta=VOLUME_TOLERANCE)
        self.assertAlmostEqual(ribs.Shape.BoundBox.ZMin, -tallest / 2, delta=1e-4)

    def test_a_document_without_a_newer_property_gets_it_at_its_default(self):
        plane = self.add_shelf_plane()
        ribs = self.plane_ribs(plane, RibPlacement="centered")
        ribs.removeProperty("RibPlacement")
        shell_ribs_feature.add_missing_input_properties(ribs)
        self.assertEqual(ribs.RibPlacement, "auto")
        self.assertEqual(ribs.getEnumerationsOfProperty("RibPlacement"), ["auto", "standing", "centered"])

    def test_a_box_top_face_supported_by_its_end_faces_is_fixed_along_its_short_edges(self):
        box = self.add_box("Board", SHELF[0], SHELF[1], SHELL_THICKNESS, (0, 0, -SHELL_THICKNESS))
        inputs = ShellRibsInputs(source=box, shell_faces=("Face6",), shell_thickness=SHELL_THICKNESS, mesh_size=MESH_SIZE,
                                 support_elements=((box, ("Face1", "Face2")),))
        problem = shell_problem(inputs)
        np.testing.assert_allclose(problem.vertices[:, 2], 0.0, atol=1e-12)  # the top face, placement applied
        np.testing.assert_array_equal(problem.supports, end_vertices(problem.vertices))
        self.assertEqual(set(np.round(problem.vertices[problem.supports, 0], 9)), {0.0, SHELF[0]})
        self.assertAlmostEqual(float(vertex_areas(problem.vertices, problem.faces).sum()), SHELF[0] * SHELF[1], places=6)
        np.testing.assert_allclose(problem.loads.sum(axis=0), (0.0, 0.0, -SHELF_LOAD), atol=1e-9)
        corners = problem.vertices[problem.faces]
        normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        self.assertTrue((normals[:, 2] > 0).all())  # oriented like the face: the ribs grow up, out of the board

    def test_edges_of_another_object_support_the_shell_where_they_touch_it(self):
        plane = self.add_shelf_plane()
        wall = self.add_box("Wall", 5.0, SHELF[1], 20.0, (-5.0, 0.0, -10.0))
        inputs = ShellRibsInputs(source=plane, shell_thickness=SHELL_THICKNESS, mesh_size=MESH_SIZE,
                                 support_elements=((wall, ("Face2",)),))  # the wall's face x = 0
        problem = shell_problem(inputs)
        np.testing.assert_array_equal(problem.supports, np.flatnonzero(np.abs(problem.vertices[:, 0]) < ON_END))

    def test_loads_per_area_pressure_and_gravity_sum_to_their_closed_forms(self):
        plane = self.add_shelf_plane()
        area = SHELF[0] * SHELF[1]
        base = ShellRibsInputs(source=plane, shell_thickness=SHELL_THICKNESS, mesh_size=MESH_SIZE,
                               support_elements=((plane, ("Edge1",)),), force_per_area=0.002)
        cases = {
            "per area along x": (base.with_(load_kind=FORCE_PER_AREA, load_direction=(2.0, 0.0, 0.0)), (0.002 * area, 0.0, 0.0)),
            "pressure along +z normals": (base.with_(load_kind=PRESSURE), (0.0, 0.0, 0.002 * area)),
            "gravity of 1 mm of water alone": (
                base.with_(load_kind="None", gravity_density=1000.0, gravity_thickness=1.0),
                (0.0, 0.0, -1000.0 * 1e-9 * 1.0 * STANDARD_GRAVITY * area),
            ),
        }
        for name, (inputs, expected) in cases.items():
            with self.subTest(load=name):
                np.testing.assert_allclose(shell_problem(inputs).loads.sum(axis=0), expected, rtol=1e-12, atol=1e-12)

    def test_load_faces_take_the_load_on_their_triangles_only(self):
        half = SHELF[0] / 2
        halves = self.doc.addObject("Part::Feature", "Halves")  # the shelf as two faces of one shell, split at x = 40
        halves.Shape = Part.Shell([Part.makePlane(half, SHELF[1], FreeCAD.Vector(x, 0, 0)) for x in (0.0, half)])
        wall = self.add_box("Wall", 5.0, SHELF[1], 20.0, (-5.0, 0.0, -10.0))
        self.doc.recompute()
        loaded_face = next(f"Face{index + 1}" for index, face in enumerate(halves.Shape.Faces) if face.CenterOfMass.x < half)
        inputs = ShellRibsInputs(source=halves, shell_faces=("Face1", "Face2"), mesh_size=MESH_SIZE, shell_thickness=SHELL_THICKNESS,
                                 support_elements=((wall, ("Face2",)),), load_faces=(loaded_face,), total_force=SHELF_LOAD)
        problem = shell_problem(inputs)
        loaded = np.flatnonzero(np.linalg.norm(problem.loads, axis=1) > 0)
        self.assertTrue(np.all(problem.vertices[loaded, 0] <= half + ON_END))  # the loaded half, not the other
        np.testing.assert_allclose(problem.loads.sum(axis=0), (0.0, 0.0, -SHELF_LOAD), atol=1e-9)
        first = problem.faces[np.all(problem.vertices[problem.faces, 0] <= half + ON_END, axis=1)]
        self.assertAlmostEqual(float(vertex_areas(problem.vertices, first).sum()), half * SHELF[1], places=6)

    def test_a_shell_folded_at_a_box_edge_is_refused_naming_the_crease(self):
        box = self.add_box("Board", SHELF[0], SHELF[1], SHELL_THICKNESS, (0, 0, 0))
        self.doc.recompute()
        inputs = ShellRibsInputs(source=box, shell_faces=("Face6", "Face4"), mesh_size=MESH_SIZE, shell_thickness=SHELL_THICKNESS,
                                 support_elements=((box, ("Face1", "Face2")),), total_force=SHELF_LOAD)
        with self.assertRaisesRegex(ValueError, "turns by up to 90 degrees .*creases.*Round the creases"):
            shell_problem(inputs)


class MeshShelfTest(ShellRibsCase):
    def test_the_kernels_shelf_as_a_mesh_on_two_planes_is_the_kernels_problem_and_solid(self):
        source, sample = self.add_shelf_mesh()
        ribs = self.mesh_ribs(source)
        self.doc.recompute()
        self.assert_up_to_date(ribs, *network_meshes(ribs))
        problem, _ = self.assert_kernel_solid(ribs)
        np.testing.assert_allclose(problem.vertices, sample.vertices, atol=FLOAT32_DISTANCE)
        np.testing.assert_array_equal(problem.faces, sample.faces)
        np.testing.assert_array_equal(problem.supports, sample.supports)
        np.testing.assert_allclose(problem.loads, sample.loads, rtol=FLOAT32_RELATIVE, atol=1e-12)

    def test_boundary_loop_of_a_mesh_is_its_whole_boundary(self):
        source, sample = self.add_shelf_mesh()
        loop = ShellRibsInputs(source=source, support_loop_points=((40.0, -1.0, 0.0),))
        whole = ShellRibsInputs(source=source, support_boundary=True)
        supports = shell_problem(loop).supports
        np.testing.assert_array_equal(supports, shell_problem(whole).supports)
        on_rim = (np.isclose(sample.vertices[:, 0], 0) | np.isclose(sample.vertices[:, 0], SHELF[0])
                  | np.isclose(sample.vertices[:, 1], 0) | np.isclose(sample.vertices[:, 1], SHELF[1]))
        np.testing.assert_array_equal(supports, np.flatnonzero(on_rim))


class PropertiesTest(ShellRibsCase):
    def test_properties_are_typed_with_the_kernels_defaults(self):
        plane = self.add_shelf_plane()
        ribs = self.plane_ribs(plane)
        for property_type, name, *_ in PROPERTIES:
            self.assertEqual(ribs.getTypeIdOfProperty(name), property_type, name)
        for property_type, name, _ in RESULT_PROPERTIES:
            self.assertEqual(ribs.getTypeIdOfProperty(name), property_type, name)
            self.assertIn("ReadOnly", ribs.getEditorMode(name), name)
        self.assertEqual(ribs.getTypeIdOfProperty("Source"), "App::PropertyLinkSub")
        self.assertEqual(ribs.getTypeIdOfProperty("SupportElements"), "App::PropertyLinkSubList")
        self.assertEqual(ribs.getTypeIdOfProperty("NetworkMesh"), "Mesh::PropertyMeshKernel")
        self.assertEqual(ribs.YoungsModulus.getValueAs("MPa"), 3500.0)
        self.assertEqual(ribs.AllowedStress.getValueAs("MPa"), 40.0)
        self.assertEqual(ribs.TotalForce.getValueAs("N"), SHELF_LOAD)
        self.assertEqual(ribs.ShellThickness.Value, SHELL_THICKNESS)
        self.assertEqual(inputs_of(ribs), ShellRibsInputs(source=plane, shell_thickness=SHELL_THICKNESS, mesh_size=MESH_SIZE,
                                                          support_elements=((plane, ("Edge1", "Edge3")),)))

    def test_save_close_reopen_keeps_inputs_results_and_network_and_recomputes_the_same(self):
        source, _ = self.add_shelf_mesh()
        ribs = self.mesh_ribs(source, AllowedStress="30 MPa", CellSize=10.0, Iterations=15)
        self.doc.recompute()
        self.assert_up_to_date(ribs)
        names = ribs.Name, network_meshes(ribs)[0].Name, source.Name
        inputs = inputs_of(ribs)
        results = {name: getattr(ribs, name) for _, name, _ in RESULT_PROPERTIES if name != "Seconds"}
        volume, colours = ribs.Shape.Volume, list(network_meshes(ribs)[0].FaceColors)
        path = os.path.join(tempfile.mkdtemp(), "ribs.FCStd")
        self.doc.saveAs(path)
        FreeCAD.closeDocument(self.doc.Name)
        self.doc = FreeCAD.openDocument(path)
        ribs, network, source = (self.doc.getObject(name) for name in names)
        self.assertIsInstance(ribs.Proxy, shell_ribs_feature.ShellRibs)
        self.assertIsInstance(network.Proxy, shell_ribs_feature.ShellRibsNetwork)
        self.assertEqual(inputs_of(ribs), inputs.with_(source=source))
        self.assertEqual(ribs.AllowedStress.getValueAs("MPa"), 30.0)
        for name, value in results.items():
            reopened = getattr(ribs, name)
            if isinstance(value, float):
                self.assertAlmostEqual(reopened, value, delta=1e-12 * abs(value), msg=name)
            elif hasattr(value, "Value"):
                self.assertAlmostEqual(reopened.Value, value.Value, delta=1e-12 * abs(value.Value), msg=name)
            else:
                self.assertEqual(reopened, value, name)
        self.assertAlmostEqual(ribs.Shape.Volume, volume, delta=1e-9 * volume)
        self.assertEqual(network.Ribs, ribs)
        self.assertEqual(network.Mesh.CountFacets, len(colours))
        np.testing.assert_allclose(np.array(network.FaceColors), np.array(colours), atol=SAVED_COLOUR_TOLERANCE)
        ribs.touch()
        self.doc.recompute()
        self.assert_up_to_date(ribs, network)
        self.assertAlmostEqual(ribs.Shape.Volume, volume, delta=VOLUME_TOLERANCE * volume)


class ErrorStateTest(ShellRibsCase):
    def test_no_supports_fails_the_feature_reports_it_and_keeps_the_last_good_shape(self):
        source, _ = self.add_shelf_mesh()
        ribs = self.mesh_ribs(source)
        (network,) = network_meshes(ribs)
        self.doc.recompute()
        self.assert_up_to_date(ribs, network)
        volume, facets = ribs.Shape.Volume, network.Mesh.CountFacets
        points, normals = ribs.SupportPlanePoints, ribs.SupportPlaneNormals
        ribs.SupportPlanePoints, ribs.SupportPlaneNormals = [], []
        with mock.patch.object(FreeCAD.Console, "PrintError") as print_error:
            self.doc.recompute()
        self.assertIn("Invalid", ribs.State)
        self.assertIn("supports are missing", ribs.getStatusString())
        reported = " ".join(str(call.args[0]) for call in print_error.call_args_list)
        self.assertIn(f"{ribs.Label}: supports are missing", reported)
        self.assertAlmostEqual(ribs.Shape.Volume, volume, delta=1e-9 * volume)
        self.assertEqual(network.Mesh.CountFacets, facets)
        ribs.SupportPlanePoints, ribs.SupportPlaneNormals = points, normals
        self.doc.recompute()
        self.assert_up_to_date(ribs, network)
        self.assertAlmostEqual(ribs.Shape.Volume, volume, delta=VOLUME_TOLERANCE * volume)

    def test_bad_inputs_are_refused_with_the_reason(self):
        plane = self.add_shelf_plane()
        far = self.add_box("Far", 5, 5, 5, (200, 0, 0))
        source, _ = self.add_shelf_mesh()
        base = ShellRibsInputs(source=plane, mesh_size=MESH_SIZE, support_elements=((plane, ("Edge1",)),))
        cases = {
            "no vertex of the shell lies on it": base.with_(support_elements=((far, ("Face1",)),)),
            "is not one of its": base.with_(shell_faces=("Face7",)),
            "supports are missing": base.with_(support_elements=()),
            "no vertex lies within": base.with_(support_elements=(), support_plane_points=((500, 0, 0),),
                                                support_plane_normals=((1, 0, 0),)),
            "normals": base.with_(support_plane_points=((0, 0, 0),)),
            "min_thickness": base.with_(min_thickness=5.0),
            "cell_size": base.with_(cell_size=100.0),
            "allowed_stress": base.with_(allowed_stress=0.0),
            "load kind": base.with_(load_kind="Wind"),
            "load faces need a Part source": base.with_(source=source, support_elements=(), support_boundary=True,
                                                        load_faces=("Face1",)),
            "no Source": base.with_(source=None),
        }
        for message, inputs in cases.items():
            with self.subTest(message=message), self.assertRaises(ValueError) as raised:
                shell_problem(inputs)
            self.assertIn(message, str(raised.exception))
        self.assertTrue(issubclass(ShellSourceError, ValueError))


class ComputedResultTest(ShellRibsCase):
    def test_a_computed_result_is_added_up_to_date_with_its_progress_and_colours(self):
        source, _ = self.add_shelf_mesh()
        inputs = ShellRibsInputs(source=source, shell_thickness=SHELL_THICKNESS, support_plane_tolerance=1e-4,
                                 support_plane_points=((0, 0, 0), (SHELF[0], 0, 0)), support_plane_normals=((1, 0, 0), (1, 0, 0)))
        reports = []
        result = reinforce_shell(inputs, progress=lambda done, total, message: reports.append((done, total, message)))
        self.assertEqual({total for _, total, _ in reports}, {PROGRESS_TOTAL})
        done = [value for value, _, _ in reports]
        self.assertEqual(done, sorted(done))
        self.assertEqual((done[0], done[-1]), (0, PROGRESS_TOTAL))
        self.assertTrue(any(message.startswith("cells") for _, _, message in reports))
        before = len(self.doc.Objects)
        with mock.patch.object(shell_ribs_feature, "reinforce_shell", side_effect=AssertionError("the kernel ran again")):
            ribs, network = add_shell_ribs(self.doc, result)
            self.doc.recompute()
        self.assertEqual(len(self.doc.Objects), before + 2)
        self.assert_up_to_date(ribs, network)
        self.assertEqual(inputs_of(ribs), inputs)
        self.assertAlmostEqual(ribs.Shape.Volume / result.solid.volume, 1.0, delta=VOLUME_TOLERANCE)
        vertices, _, colours = result.network
        # Each cap lies flat just above its rib's top, h_s + its block's thickness + the gap; the ribs at h_max are red.
        gap = NETWORK_GAP_SHARE * 4.0
        cap_thickness = vertices[:, 2].reshape(-1, 4) - (SHELL_THICKNESS + gap)
        self.assertLessEqual(float(np.ptp(cap_thickness, axis=1).max()), 1e-9)
        cap_thickness = cap_thickness[:, 0]
        self.assertTrue(np.isclose(cap_thickness[:, None], result.design.thickness.ravel()[None, :], atol=1e-9)
                        .any(axis=1).all())
        self.assertLessEqual(vertices[:, 2].max(), ribs.Shape.BoundBox.ZMax + gap + 1e-9)
        tallest = np.isclose(cap_thickness, 4.0, atol=1e-9)
        self.assertTrue(tallest.any())
        np.testing.assert_allclose(colours[: len(cap_thickness)][tallest],
                                   np.tile(colour_ramp(np.array([1.0])), (int(tallest.sum()), 1)), atol=1e-12)
        self.assertEqual(len(network.FaceColors), network.Mesh.CountFacets)
        np.testing.assert_allclose(np.array(network.FaceColors)[:, :3], colours, atol=1e-6)
        self.assertTrue(math.isfinite(ribs.Seconds) and ribs.Seconds > 0)
        # Thicknesses from 1 to 4 mm = h_max: the thinnest block is the blue end of the ramp, the thickest the red one.
        varied = np.linspace(1.0, 4.0, result.design.thickness.size).reshape(result.design.thickness.shape)
        design = dataclasses.replace(result.design, thickness=varied)
        _, _, colours = network_strips(dataclasses.replace(result.reinforcement, design=design))
        for end in colour_ramp(np.array([0.0, 1.0])):
            self.assertTrue(np.isclose(colours, end, atol=1e-6).all(axis=1).any(), end)
