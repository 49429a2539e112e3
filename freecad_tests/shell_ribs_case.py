"""What the rib reinforcement tests share: the shelf of thesis Fig. 3.24, as a Part plane or the kernel's mesh."""

from __future__ import annotations

import FreeCAD
import Mesh
import numpy as np
from freecad_case import FreshDocumentCase

from kernel.reinforcement.brep import rib_solid_brep
from kernel.reinforcement.pipeline import reinforce
from kernel.samples.shells import shelf

from fabkernel_freecad.shell_ribs_feature import inputs_of, make_shell_ribs
from fabkernel_freecad.shell_ribs_supports import shell_problem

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
