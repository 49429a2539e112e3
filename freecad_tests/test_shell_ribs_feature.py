"""Reinforce shell in a real FreeCAD, headless: the FabShellRibs feature of thesis 003 ch. 3 and its network mesh."""

from __future__ import annotations

import os
import tempfile
from unittest import mock

import FreeCAD
import numpy as np
from shell_ribs_case import (
    FLOAT32_DISTANCE,
    FLOAT32_RELATIVE,
    MESH_SIZE,
    SAVED_COLOUR_TOLERANCE,
    SHELF_LOAD,
    SHELL_THICKNESS,
    VOLUME_TOLERANCE,
    ShellRibsCase,
    end_vertices,
)

from kernel.reinforcement.brep import rib_solid_brep
from kernel.reinforcement.pipeline import reinforce

from fabkernel_freecad import shell_ribs_feature
from fabkernel_freecad.shell_ribs_feature import (
    PROPERTIES,
    RESULT_PROPERTIES,
    inputs_of,
    is_network_mesh,
    is_shell_ribs,
    network_meshes,
)
from fabkernel_freecad.shell_ribs_inputs import ShellRibsInputs
from fabkernel_freecad.shell_ribs_supports import shell_problem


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
