"""Make castable in a real FreeCAD, headless: the deformation of seed 000 §5.2-§6.2 as a mesh object with its report."""

from __future__ import annotations

import dataclasses
import json
import time

import FreeCAD
import manifold3d
import Mesh
import numpy as np
import Part
from freecad_case import FreshDocumentCase

from kernel.casting.analysis.castability import CastState, castability_energy, violating_faces
from kernel.casting.analysis.search import best_state
from kernel.casting.deformation.deform import ImpossibleCastError
from kernel.casting.deformation.settings import DeformSettings
from kernel.core.parameters import ParameterError
from kernel.core.tolerances import TOLERANCES
from kernel.mesh.manifold import to_arrays, union

from fabkernel_freecad import castable_feature
from fabkernel_freecad.castability_analysis import SourceError, checked_triangles
from fabkernel_freecad.castable_feature import (
    ENERGY_PREFIX,
    PROGRESS_TOTAL,
    NotCastableResultError,
    add_castable_object,
    castable_mesh,
    interior_pin,
    is_castable_result,
    make_castable_mesh,
    marked_triangles,
    refusal,
    report_of,
    suggested_pin_points,
)

BAR_SIZE = (40.0, 6.0, 6.0)
"""mm: the bar of seed 000 Fig. 8, centred on the origin."""
BAR_TILT = 30.0
"""degrees about y: the bar against the plane z = 0."""
PLANE = (0.0, 0.0, 1.0, 0.0)
"""The given cut plane z = 0 through the bar's centre."""
FLOAT32_DISTANCE = 1e-4
"""mm: FreeCAD stores mesh points as float32 (6e-8 relative: 2e-6 mm at 40 mm)."""
CHEVRON_ARM = (24.0, 6.0, 6.0)
"""mm: each arm of the chevron, centred, then turned by +-BAR_TILT about y."""
CHEVRON_SPREAD = 10.0
"""mm: the arms' centres at x = +-this: they overlap at the apex."""
SETTINGS = DeformSettings(tolerance=0.01)
"""tau = 0.01 for the bar: at the default 0.02 the kernel's post-processing left E ~ 1e-4 mm^2 on
about 1 in 6 runs of this bar (fTetWild's tetrahedra differ from run to run); at 0.01, 12 of 12 castable."""
TORUS = (10.0, 3.0)
"""mm: major and minor radius of each torus of the Hopf link."""


def mesh_of(vertices, faces) -> Mesh.Mesh:
    return Mesh.Mesh(([FreeCAD.Vector(*row) for row in np.asarray(vertices).tolist()], [tuple(row) for row in np.asarray(faces).tolist()]))


def tilted_bar() -> manifold3d.Manifold:
    return manifold3d.Manifold.cube(BAR_SIZE, center=True).rotate((0.0, BAR_TILT, 0.0))


def bar_axis() -> np.ndarray:
    angle = np.radians(BAR_TILT)
    return np.array([np.cos(angle), 0.0, -np.sin(angle)])  # x turned by +30 degrees about y


def hopf_tori() -> tuple[np.ndarray, np.ndarray]:
    major, minor = TORUS

    def torus():
        return manifold3d.Manifold.revolve(manifold3d.CrossSection.circle(minor, 16).translate((major, 0.0)), 32)

    return to_arrays(union([torus(), torus().rotate((90.0, 0.0, 0.0)).translate((major, 0.0, 0.0))]))


class CastableCase(FreshDocumentCase):
    bar_result = None
    bar_progress = None
    bar_seconds = None

    def add_bar_mesh(self, name="Bar"):
        obj = self.doc.addObject("Mesh::Feature", name)
        obj.Mesh = mesh_of(*to_arrays(tilted_bar()))
        return obj

    def add_bar_solid(self, name="BarSolid"):
        obj = self.doc.addObject("Part::Box", name)
        obj.Length, obj.Width, obj.Height = BAR_SIZE
        # Centred on the origin, then turned 30 degrees about y.
        centre = FreeCAD.Placement(FreeCAD.Vector(*(-size / 2 for size in BAR_SIZE)), FreeCAD.Rotation())
        obj.Placement = FreeCAD.Placement(FreeCAD.Vector(), FreeCAD.Rotation(FreeCAD.Vector(0, 1, 0), BAR_TILT)).multiply(centre)
        self.doc.recompute()
        return obj

    def object_names(self):
        return sorted(obj.Name for obj in self.doc.Objects)

    def bar_job(self):
        """The tilted bar deformed with one suggested pin and its top triangles marked: computed once."""
        if CastableCase.bar_result is None:
            source = self.add_bar_mesh("BarForTheJob")
            pins = suggested_pin_points(source, 1)
            vertices, faces = checked_triangles(source)
            marks = np.zeros(len(faces), dtype=np.int64)
            marks[:2] = 1
            messages = []
            start = time.perf_counter()
            result = castable_mesh(
                source, plane=PLANE, pins=pins, face_marks=marks, settings=SETTINGS, progress=lambda *call: messages.append(call)
            )
            CastableCase.bar_seconds = time.perf_counter() - start
            CastableCase.bar_result, CastableCase.bar_progress = result, messages
            self.doc.removeObject(source.Name)
        return CastableCase.bar_result


class CastableBarTest(CastableCase):
    def test_the_tilted_bar_becomes_castable_with_energy_zero(self):
        source = self.add_bar_mesh()
        vertices, faces = checked_triangles(source)
        # Not castable as it is on z = 0, even with its optimal directions, at the asked tau.
        optimal = best_state(vertices, faces, PLANE).state.with_(tolerance=SETTINGS.tolerance)
        self.assertGreater(castability_energy(optimal), 0.01)
        self.assertTrue(violating_faces(optimal, None, TOLERANCES.removability).any())
        result = self.bar_job()
        deformation = result.job.deformation
        self.assertTrue(result.castable)
        self.assertEqual(deformation.energy, 0.0)
        self.assertFalse(result.stopped)
        self.assertEqual(refusal(result), None)
        state = deformation.state
        np.testing.assert_allclose(state.plane_normal, PLANE[:3])
        self.assertEqual(state.plane_offset, PLANE[3])
        self.assertEqual(state.tolerance, SETTINGS.tolerance)
        self.assertFalse(violating_faces(state, None, TOLERANCES.removability).any())
        self.assertLess(result.report["relative_hausdorff"], 0.1)
        # About -3 % when the parting line slides; up to about -20 % in the runs where it
        # crossed itself and the post-processing held it instead (kernel.casting.deformation.deform.postprocess).
        self.assertLess(abs(result.report["volume_change"]), 0.3)

    def test_progress_runs_to_the_total_and_reports_the_energy_of_each_run(self):
        result = self.bar_job()
        messages = CastableCase.bar_progress
        self.assertTrue(all(0 <= done <= total == PROGRESS_TOTAL for done, total, _ in messages))
        self.assertEqual(messages[-1][:2], (PROGRESS_TOTAL, PROGRESS_TOTAL))
        energies = [float(message[len(ENERGY_PREFIX):]) for _, _, message in messages if message.startswith(ENERGY_PREFIX)]
        self.assertEqual(len(energies), result.report["runs"])
        np.testing.assert_allclose(energies, result.report["castability_energy_by_run"][1:], rtol=1e-3)
        loop = [done for done, _, message in messages if message.startswith(ENERGY_PREFIX)]
        # No minimum number of runs here: fTetWild's boundary of the bar differs from run to
        # run and is now and then castable at tau = 0 already (the chevron test runs the loop).
        self.assertEqual(loop, sorted(loop), "the loop's progress goes backwards")

    def test_the_result_is_added_as_a_mesh_with_the_report_properties(self):
        result = self.bar_job()
        source_label = result.source_label
        before = len(self.doc.Objects)
        obj = add_castable_object(self.doc, result)
        self.assertEqual(len(self.doc.Objects), before + 1)
        self.assertEqual(obj.TypeId, "Mesh::Feature")
        self.assertTrue(is_castable_result(obj))
        self.assertEqual(obj.Label, f"{source_label} castable")
        self.assertTrue(obj.Mesh.isSolid(), "the result is not a closed mesh")
        vertices, faces = result.arrays()
        self.assertEqual((obj.Mesh.CountPoints, obj.Mesh.CountFacets), (len(vertices), len(faces)))
        report = report_of(obj)
        self.assertEqual(report, json.loads(json.dumps(result.report)))
        self.assertEqual(report["source"], source_label)
        self.assertEqual(report["weighted_faces"], 2)
        self.assertTrue(obj.Castable)
        self.assertEqual(obj.Energy, 0.0)
        self.assertEqual(obj.Energy, report["energy"])
        self.assertEqual(obj.Tolerance, report["tolerance"])
        self.assertEqual(obj.Runs, report["runs"])
        self.assertFalse(obj.Stopped)
        self.assertEqual(obj.Stalled, report["stalled"])
        self.assertEqual(obj.RelativeHausdorff, report["relative_hausdorff"])
        self.assertEqual(obj.VolumeChange, report["volume_change"])
        self.assertEqual(tuple(obj.PlaneNormal), tuple(report["plane"]["normal"]))
        self.assertEqual(obj.PlaneOffset.Value, report["plane"]["offset"])
        self.assertEqual(tuple(obj.Direction1), tuple(report["direction_1"]))
        self.assertEqual(tuple(obj.Direction2), tuple(report["direction_2"]))
        self.assertEqual(len(obj.Pins), 1)
        self.assertEqual(obj.WeightedFaces, 2)
        self.assertEqual(list(obj.Limitations), report["limitations"])
        for name in ("CastableReport", "Castable", "Energy", "Pins", "Limitations"):
            self.assertIn("ReadOnly", obj.getEditorMode(name), name)
        # The float32 points FreeCAD keeps are still castable for the plane and directions.
        points, facets = obj.Mesh.Topology
        stored = CastState(
            np.array([(point.x, point.y, point.z) for point in points]),
            np.asarray(facets),
            np.array(report["plane"]["normal"]),
            report["plane"]["offset"],
            np.array(report["direction_1"]),
            np.array(report["direction_2"]),
            0.0,
        )
        self.assertEqual(castability_energy(stored), 0.0)
        np.testing.assert_allclose(stored.vertices, vertices, atol=FLOAT32_DISTANCE)
        (state,) = self.recompute(obj)
        self.assertFalse({"Invalid", "Touched"} & set(state), state)

    def test_the_preview_offset_lies_in_the_plane_beside_the_result(self):
        result = self.bar_job()
        offset = result.beside_offset(1.5)
        vertices, _ = result.arrays()
        self.assertAlmostEqual(float(np.dot(offset, PLANE[:3])), 0.0, places=12)
        self.assertAlmostEqual(float(np.linalg.norm(offset)), 1.5 * float(np.linalg.norm(np.ptp(vertices, axis=0))), places=9)
        self.assertGreater(offset[0], 0.0)

    def test_a_result_that_is_not_castable_is_refused_and_adds_nothing(self):
        result = self.bar_job()
        job = result.job
        failed = dataclasses.replace(
            result,
            job=dataclasses.replace(job, deformation=dataclasses.replace(job.deformation, castable=False, energy=1.5)),
            report={**result.report, "castable": False, "energy": 1.5},
        )
        before = self.object_names()
        with self.assertRaisesRegex(NotCastableResultError, r"not castable yet .*energy 1\.5 mm.*nothing created"):
            add_castable_object(self.doc, failed)
        self.assertEqual(self.object_names(), before)


class CastableStopTest(CastableCase):
    def test_stop_ends_the_loop_after_the_current_run_and_the_post_processing_still_runs(self):
        # A chevron (two bars turned +-30 degrees, apex up) cut at z = 0: no removal
        # directions make it castable as it is (E ~ 51 mm^2), so the loop must run.
        arm = Part.makeBox(*CHEVRON_ARM)
        arm.translate(FreeCAD.Vector(*(-size / 2 for size in CHEVRON_ARM)))
        arms = []
        for sign in (1.0, -1.0):
            turned = arm.copy()
            turned.rotate(FreeCAD.Vector(), FreeCAD.Vector(0, 1, 0), -sign * BAR_TILT)
            turned.translate(FreeCAD.Vector(sign * CHEVRON_SPREAD, 0.0, 0.0))
            arms.append(turned)
        source = self.doc.addObject("Part::Feature", "Chevron")
        source.Shape = arms[0].fuse(arms[1]).removeSplitter()
        self.assertEqual(len(source.Shape.Solids), 1)
        polls, messages = [], []

        def stop() -> bool:
            polls.append(True)
            return len(polls) > 1  # let one run through, then stop

        result = castable_mesh(source, plane=PLANE, stop=stop, progress=lambda *call: messages.append(call))
        self.assertTrue(result.stopped)
        self.assertTrue(result.report["stopped"])
        self.assertEqual(result.report["runs"], 1)
        self.assertEqual(len([message for _, _, message in messages if message.startswith(ENERGY_PREFIX)]), 1)
        self.assertEqual(len(result.report["castability_energy_by_run"]), 2)
        self.assertGreater(result.report["castability_energy_by_run"][0], 10.0)
        self.assertEqual(messages[-1][:2], (PROGRESS_TOTAL, PROGRESS_TOTAL))
        before = self.object_names()
        if result.castable:  # the post-processing alone finished the job
            obj = add_castable_object(self.doc, result)
            self.assertTrue(obj.Stopped)
            self.assertEqual((obj.Label, obj.Runs), ("Chevron castable", 1))
        else:
            with self.assertRaisesRegex(NotCastableResultError, "Chevron: not castable yet .stopped after 1 run.*nothing created"):
                add_castable_object(self.doc, result)
            self.assertEqual(self.object_names(), before)


class CastableRefusalTest(CastableCase):
    def test_linked_tori_raise_impossible_cast_error_at_once_and_add_nothing(self):
        source = self.doc.addObject("Mesh::Feature", "Tori")
        source.Mesh = mesh_of(*hopf_tori())
        before = self.object_names()
        for plane in (PLANE, None):
            with self.subTest(plane=plane):
                start = time.perf_counter()
                with self.assertRaisesRegex(ImpossibleCastError, r"Tori: 1 pair of linked parts.*nothing created"):
                    make_castable_mesh(self.doc, source, plane=plane)
                self.assertLess(time.perf_counter() - start, 10.0, "refused only after the slow steps")
        self.assertEqual(self.object_names(), before)

    def test_an_open_mesh_is_refused_as_a_source(self):
        vertices, faces = to_arrays(tilted_bar())
        source = self.doc.addObject("Mesh::Feature", "OpenBar")
        source.Mesh = mesh_of(vertices, faces[1:])
        before = self.object_names()
        with self.assertRaisesRegex(SourceError, "OpenBar: not closed"):
            make_castable_mesh(self.doc, source, plane=PLANE)
        self.assertEqual(self.object_names(), before)

    def test_malformed_inputs_are_refused_by_name(self):
        source = self.add_bar_mesh()
        before = self.object_names()
        for arguments, message in (
            ({"plane": (0.0, 0.0, 1.0)}, "plane"),
            ({"pins": [(0.0, 0.0, float("nan"))]}, "pins"),
            ({"face_marks": np.ones(5, dtype=int)}, "face marks"),
            ({"face_marks": -np.ones(12, dtype=int)}, "face marks"),
        ):
            with self.subTest(arguments=arguments):
                with self.assertRaisesRegex(ValueError, message):
                    make_castable_mesh(self.doc, source, **arguments)
        with self.assertRaisesRegex(ParameterError, "smoothing_strength"):
            make_castable_mesh(self.doc, source, plane=PLANE, settings=DeformSettings(smoothing_strength=2.0))
        self.assertEqual(self.object_names(), before)


class PinAndWeightTest(CastableCase):
    def test_suggested_pins_lie_inside_the_bar(self):
        source = self.add_bar_mesh()
        pins = suggested_pin_points(source, 3)
        self.assertGreaterEqual(len(pins), 1)
        turn = FreeCAD.Rotation(FreeCAD.Vector(0, 1, 0), -BAR_TILT)
        for pin in pins:
            local = turn.multVec(FreeCAD.Vector(*pin))
            for value, size in zip(local, BAR_SIZE):
                self.assertLess(abs(value), size / 2)
        with self.assertRaisesRegex(ValueError, "count"):
            suggested_pin_points(source, 0)

    def test_an_interior_pin_is_the_midpoint_of_the_view_ray_through_the_solid(self):
        source = self.doc.addObject("Part::Box", "Block")
        source.Length, source.Width, source.Height = 20.0, 10.0, 8.0
        self.doc.recompute()
        pin = interior_pin(source, FreeCAD.Vector(5.0, 5.0, 8.0), FreeCAD.Vector(0.0, 0.0, -1.0))
        np.testing.assert_allclose(pin, (5.0, 5.0, 4.0), atol=1e-9)
        slanted = interior_pin(source, (0.0, 5.0, 4.0), (1.0, 0.0, 0.0))  # picked on the side face x = 0
        np.testing.assert_allclose(slanted, (10.0, 5.0, 4.0), atol=1e-9)
        with self.assertRaisesRegex(ValueError, "misses the solid"):
            interior_pin(source, (50.0, 50.0, 50.0), (0.0, 0.0, -1.0))
        with self.assertRaisesRegex(ValueError, "view direction"):
            interior_pin(source, (5.0, 5.0, 8.0), (0.0, 0.0, 0.0))

    def test_picked_solid_faces_and_mesh_facets_give_their_triangles(self):
        solid = self.doc.addObject("Part::Box", "Block")
        self.doc.recompute()
        vertices, faces = checked_triangles(solid)
        all_faces = marked_triangles(solid, [f"Face{number}" for number in range(1, 7)])
        np.testing.assert_array_equal(all_faces, np.arange(len(faces)))
        top = solid.Shape.Faces[5]  # Part::Box: Face6 is z = Height
        self.assertAlmostEqual(top.CenterOfMass.z, solid.Height.Value)
        chosen = marked_triangles(solid, ["Face6", "Edge1", "Vertex2"])
        self.assertEqual(len(chosen), 2)
        np.testing.assert_allclose(vertices[faces[chosen]][:, :, 2], solid.Height.Value)
        with self.assertRaisesRegex(ValueError, "Face7 is not one of its 6 faces"):
            marked_triangles(solid, ["Face7"])
        mesh = self.add_bar_mesh()
        np.testing.assert_array_equal(marked_triangles(mesh, ["Facet3", "Facet0", "Facet3", "Main"]), [0, 3])
        with self.assertRaisesRegex(ValueError, "Facet12 is not one of its 12 facets"):
            marked_triangles(mesh, ["Facet12"])

    def test_points_picked_on_a_mesh_weight_the_triangles_under_them_or_within_reach(self):
        mesh = self.doc.addObject("Mesh::Feature", "Plate")
        mesh.Mesh = Mesh.createBox(20.0, 20.0, 2.0)  # centred on the origin: top at z = 1
        vertices, faces = checked_triangles(mesh)
        corners = vertices[faces]
        on_top = np.flatnonzero(np.all(corners[:, :, 2] == 1.0, axis=1))
        self.assertEqual(len(on_top), 2)
        first = corners[on_top[0]].mean(axis=0)
        np.testing.assert_array_equal(marked_triangles(mesh, ["Main"], [FreeCAD.Vector(*first)]), on_top[:1])
        everything_near = marked_triangles(mesh, ["Main"], [(0.0, 0.0, 1.0)], reach=1.5)
        touching = np.flatnonzero(np.linalg.norm(corners - (0.0, 0.0, 1.0), axis=2).min(axis=1) <= 1.5)
        self.assertTrue(set(on_top) <= set(everything_near))
        self.assertTrue(set(touching) <= set(everything_near))
        self.assertTrue(set(np.flatnonzero(corners[:, :, 2].max(axis=1) < 1.0 - 1.5)).isdisjoint(everything_near))
        with self.assertRaisesRegex(ValueError, "reach"):
            marked_triangles(mesh, [], [(0.0, 0.0, 1.0)], reach=-1.0)
        self.assertEqual(len(marked_triangles(mesh)), 0)

    def test_a_mesh_or_a_solid_is_a_source_and_nothing_else(self):
        source = self.add_bar_mesh()
        self.assertTrue(castable_feature.can_make_castable(source))
        self.assertFalse(castable_feature.can_make_castable(self.doc.addObject("App::DocumentObjectGroup", "Group")))
        solid = self.doc.addObject("Part::Feature", "Solid")
        solid.Shape = Part.makeBox(1, 2, 3)
        self.assertTrue(castable_feature.can_make_castable(solid))
