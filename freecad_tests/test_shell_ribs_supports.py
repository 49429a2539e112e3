"""Picked elements and loads to the kernel's problem (fabkernel_freecad.shell_ribs_supports), headless."""

from __future__ import annotations

import FreeCAD
import numpy as np
import Part
from shell_ribs_case import MESH_SIZE, ON_END, SHELF, SHELF_LOAD, SHELL_THICKNESS, ShellRibsCase

from kernel.reinforcement.problem import STANDARD_GRAVITY, vertex_areas

from fabkernel_freecad.shell_ribs_inputs import FORCE_PER_AREA, PRESSURE, ShellRibsInputs, ShellSourceError
from fabkernel_freecad.shell_ribs_supports import shell_problem


class PartSupportsTest(ShellRibsCase):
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


class MeshSupportsTest(ShellRibsCase):
    def test_boundary_loop_of_a_mesh_is_its_whole_boundary(self):
        source, sample = self.add_shelf_mesh()
        loop = ShellRibsInputs(source=source, support_loop_points=((40.0, -1.0, 0.0),))
        whole = ShellRibsInputs(source=source, support_boundary=True)
        supports = shell_problem(loop).supports
        np.testing.assert_array_equal(supports, shell_problem(whole).supports)
        on_rim = (np.isclose(sample.vertices[:, 0], 0) | np.isclose(sample.vertices[:, 0], SHELF[0])
                  | np.isclose(sample.vertices[:, 1], 0) | np.isclose(sample.vertices[:, 1], SHELF[1]))
        np.testing.assert_array_equal(supports, np.flatnonzero(on_rim))


class RefusalTest(ShellRibsCase):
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
