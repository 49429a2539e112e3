"""The shell as the kernel's triangle mesh (fabkernel_freecad.shell_ribs_mesh), in a real FreeCAD, headless."""

from __future__ import annotations

import numpy as np
from shell_ribs_case import MESH_SIZE, SHELF, SHELF_LOAD, SHELL_THICKNESS, ShellRibsCase, end_vertices

from kernel.reinforcement.problem import vertex_areas

from fabkernel_freecad.shell_ribs_inputs import ShellRibsInputs
from fabkernel_freecad.shell_ribs_supports import shell_problem


class PartFacesTest(ShellRibsCase):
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

    def test_a_shell_folded_at_a_box_edge_is_refused_naming_the_crease(self):
        box = self.add_box("Board", SHELF[0], SHELF[1], SHELL_THICKNESS, (0, 0, 0))
        self.doc.recompute()
        inputs = ShellRibsInputs(source=box, shell_faces=("Face6", "Face4"), mesh_size=MESH_SIZE, shell_thickness=SHELL_THICKNESS,
                                 support_elements=((box, ("Face1", "Face2")),), total_force=SHELF_LOAD)
        with self.assertRaisesRegex(ValueError, "turns by up to 90 degrees .*creases.*Round the creases"):
            shell_problem(inputs)
