"""Two-piece mold boxes as mesh objects in a real FreeCAD, headless (seed 000 §7, on the plane of §6.3)."""

from __future__ import annotations

import json
import os
import tempfile
from unittest import mock

import FreeCAD
import Mesh
import numpy as np
import Part
from freecad_case import FreshDocumentCase

from kernel.casting.analysis.search import best_state
from kernel.casting.mold.box import NotCastableError, build_mold
from kernel.casting.mold import pipeline as mold_pipeline
from kernel.casting.mold.demolding import RemovalProof, mold_demolding
from kernel.casting.mold.settings import MoldBox
from kernel.core.parameters import ParameterError
from kernel.samples.figurine import FIGURINE_PLANE, figurine

from fabkernel_freecad import mold_box_feature
from fabkernel_freecad.castability_analysis import SourceError
from fabkernel_freecad.mold_box_feature import (
    PROGRESS_TOTAL,
    DemoldingError,
    MoldNotCastableError,
    add_mold_objects,
    is_mold_half,
    make_two_piece_mold,
    report_of,
    two_piece_mold,
)

OFFSET = (40.0, -25.0, 10.0)
"""mm: where the figurine mesh is placed (its Placement), to check the halves follow it."""
VOLUME_TOLERANCE = 1e-6
"""Relative: a half's volume (from its stored triangles, in double) against the kernel's."""
FLOAT32_VOLUME_TOLERANCE = 1e-5
"""Relative: ``Mesh.Volume``, which FreeCAD sums in single precision (1.1e-6 off on the figurine itself)."""
FLOAT32_DISTANCE = 1e-4
"""mm: FreeCAD stores mesh points as float32 (6e-8 relative: 6e-6 mm at 100 mm)."""
NOT_CASTABLE_PLANE = (1.0, 0.0, 0.0, 0.0)
"""The figurine cut by x = 0: ears and limbs hang over (energy ~98 mm^2)."""


def stored_volume(mesh) -> float:
    """mm^3: the volume of a FreeCAD mesh's triangles summed in double precision."""
    points, facets = mesh.Topology
    vertices = np.array([(point.x, point.y, point.z) for point in points])
    triangles = vertices[np.asarray(facets)]
    return float(np.einsum("ij,ij->i", triangles[:, 0], np.cross(triangles[:, 1], triangles[:, 2])).sum() / 6.0)


def figurine_mesh(scale: float = 1.0) -> Mesh.Mesh:
    vertices, faces = figurine(scale)
    return Mesh.Mesh(([FreeCAD.Vector(*row) for row in vertices.tolist()], [tuple(row) for row in faces.tolist()]))


def figurine_solid() -> Part.Shape:
    """The figurine as a Part solid of planar triangles (one face per triangle)."""
    vertices, faces = figurine()
    shell = Part.Shape()
    shell.makeShapeFromMesh(([FreeCAD.Vector(*row) for row in vertices.tolist()], [tuple(row) for row in faces.tolist()]), 1e-7)
    return Part.makeSolid(Part.Shell(shell.Faces))


def kernel_mold(vertices, faces, plane, box=None):
    """The kernel alone, as ``fabkernel mold`` runs it: (mold, traces)."""
    state = best_state(vertices, faces, plane).state
    mold = build_mold(state, box or MoldBox())
    return mold, mold_demolding(mold)


class MoldCase(FreshDocumentCase):
    solid_shape = None

    def add_figurine_mesh(self, name="Figurine", placed=True):
        obj = self.doc.addObject("Mesh::Feature", name)
        obj.Mesh = figurine_mesh()
        if placed:
            obj.Placement.Base = FreeCAD.Vector(*OFFSET)
        return obj

    def add_figurine_solid(self, name="FigurineSolid"):
        if MoldCase.solid_shape is None:
            MoldCase.solid_shape = figurine_solid()  # ~3 s: built once
        obj = self.doc.addObject("Part::Feature", name)
        obj.Shape = MoldCase.solid_shape
        return obj

    def object_state(self):
        return sorted(obj.Name for obj in self.doc.Objects), len(self.doc.Objects)

    def assert_mold(self, group, halves, source, kernel_halves, plane_offset):
        """Labels, grouping, closed halves in the assembled pose, volumes and report against the kernel."""
        self.assertEqual(group.TypeId, "App::DocumentObjectGroup")
        self.assertEqual(group.Label, f"{source.Label} mold")
        self.assertEqual([obj.Name for obj in group.Group], [obj.Name for obj in halves])
        for half, (obj, kernel_half) in enumerate(zip(halves, kernel_halves), start=1):
            with self.subTest(half=half):
                self.assertEqual(obj.TypeId, "Mesh::Feature")
                self.assertTrue(is_mold_half(obj))
                self.assertEqual(obj.Label, f"{source.Label} mold half {half}")
                self.assertTrue(obj.Mesh.isSolid(), "half is not a closed mesh")
                self.assertEqual(obj.Mesh.CountFacets, len(kernel_half.to_mesh64().tri_verts))
                kernel_volume = kernel_half.volume()
                self.assertAlmostEqual(stored_volume(obj.Mesh) / kernel_volume, 1.0, delta=VOLUME_TOLERANCE)
                self.assertAlmostEqual(obj.Mesh.Volume / kernel_volume, 1.0, delta=FLOAT32_VOLUME_TOLERANCE)
                self.assertAlmostEqual(obj.HalfVolume.Value / kernel_volume, 1.0, delta=VOLUME_TOLERANCE)
                report = report_of(obj)
                self.assertEqual(report["source"], source.Label)
                self.assertEqual(obj.Half, half)
                self.assertEqual(obj.Energy, report["energy"])
                self.assertEqual(obj.Energy, 0.0)
                self.assertEqual(obj.ViolatingAreaFraction, 0.0)
                self.assertAlmostEqual(obj.MinimumWall.Value, report["minimum_wall_mm"], places=12)
                self.assertGreater(obj.MinimumWall.Value, 0.0)
                self.assertEqual(tuple(obj.BlockSize), tuple(report["block_size_mm"]))
                for name, key in (("BlockVolume", "block"), ("HalfVolume", f"half_{half}"), ("CavityVolume", "cavities"),
                                  ("ChannelVolume", "channels")):
                    self.assertAlmostEqual(getattr(obj, name).Value, report["volumes_mm3"][key], places=6, msg=name)
                self.assertEqual(tuple(obj.RemovalDirection), tuple(report[f"direction_{half}"]))
                self.assertEqual(tuple(obj.PlaneNormal), tuple(report["plane"]["normal"]))
                self.assertAlmostEqual(obj.PlaneOffset.Value, plane_offset, delta=1e-9)
                self.assertTrue(obj.DemoldingClear)
                self.assertTrue(all(path["clear"] for path in report["demolding"].values()))
                self.assertEqual(len(report["demolding"]), 4)
                self.assertEqual((obj.Keys, obj.Slits, obj.Cavities), (len(report["keys"]), len(report["slits"]), 1))
                self.assertLessEqual(obj.LargestInterference.Value, 1e-6)
                self.assertIn("ReadOnly", obj.getEditorMode("MoldReport"))
                self.assertIn("ReadOnly", obj.getEditorMode("MinimumWall"))
        half_1, half_2 = halves
        # Half 1 lies on the normal's side (+z here), from the plane up; half 2 below, its key bumps crossing it.
        self.assertAlmostEqual(half_1.Mesh.BoundBox.ZMin, plane_offset, delta=FLOAT32_DISTANCE)
        self.assertGreater(half_2.Mesh.BoundBox.ZMax, plane_offset)
        self.assertAlmostEqual(half_2.Mesh.BoundBox.ZMax - plane_offset, report_of(half_2)["keys"][0]["height_mm"], delta=1e-3)
        outer = FreeCAD.BoundBox(half_1.Mesh.BoundBox)
        outer.add(half_2.Mesh.BoundBox)
        source_box = source.Mesh.BoundBox if source.isDerivedFrom("Mesh::Feature") else source.Shape.BoundBox
        self.assertTrue(outer.isInside(source_box), "the block does not enclose the source")
        self.assertAlmostEqual(outer.Center.x, source_box.Center.x, delta=1.0)


class MoldOfMeshTest(MoldCase):
    def test_figurine_mesh_on_the_optimal_plane_gives_two_closed_halves_around_it(self):
        source = self.add_figurine_mesh()
        before = len(self.doc.Objects)
        result = two_piece_mold(source)
        self.assertEqual(len(self.doc.Objects), before, "computing added objects")
        normal = result.mold.state.plane_normal
        self.assertAlmostEqual(abs(normal[2]), 1.0, places=9, msg=f"optimal plane normal {normal}")
        group, half_1, half_2 = add_mold_objects(self.doc, result)
        self.assertEqual(len(self.doc.Objects), before + 3)
        vertices = np.asarray(figurine()[0]) + OFFSET  # the kernel on the placed triangles, without FreeCAD
        mold, traces = kernel_mold(vertices, figurine()[1], (0.0, 0.0, 1.0, OFFSET[2]))
        self.assertTrue(all(trace.clear for trace in traces.values()))
        self.assertAlmostEqual(result.mold.half_1.volume() / mold.half_1.volume(), 1.0, delta=VOLUME_TOLERANCE)
        offset = OFFSET[2] if normal[2] > 0 else -OFFSET[2]
        self.assertAlmostEqual(result.mold.state.plane_offset, offset, delta=1e-6)
        ordered = (mold.half_1, mold.half_2) if normal[2] > 0 else (mold.half_2, mold.half_1)
        self.assert_mold(group, (half_1, half_2) if normal[2] > 0 else (half_2, half_1), source, ordered, OFFSET[2])
        for state in self.recompute(half_1, half_2):
            self.assertFalse({"Invalid", "Touched"} & set(state), state)

    def test_report_property_is_the_full_json_report(self):
        source = self.add_figurine_mesh(placed=False)
        result = two_piece_mold(source, plane=FIGURINE_PLANE)
        _, half_1, half_2 = add_mold_objects(self.doc, result)
        for obj in (half_1, half_2):
            self.assertEqual(json.loads(obj.MoldReport), json.loads(json.dumps(result.report)))
        report = report_of(half_1)
        self.assertEqual(report["parameters"], {name: getattr(MoldBox(), name) for name in MoldBox.__dataclass_fields__})
        self.assertEqual((report["vertices"], report["faces"]), (len(figurine()[0]), len(figurine()[1])))
        self.assertEqual(report["direction_1"], [0.0, 0.0, 1.0])
        self.assertEqual(report["direction_2"], [0.0, 0.0, -1.0])

    def test_halves_and_report_survive_saving_and_reopening(self):
        source = self.add_figurine_mesh(placed=False)
        _, half_1, half_2 = make_two_piece_mold(self.doc, source, MoldBox(), plane=FIGURINE_PLANE)
        names = half_1.Name, half_2.Name
        volumes = [obj.HalfVolume.Value for obj in (half_1, half_2)]
        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "mold.FCStd")
            self.doc.saveAs(path)
            FreeCAD.closeDocument(self.doc.Name)
            self.doc = FreeCAD.openDocument(path)
            for name, volume in zip(names, volumes):
                obj = self.doc.getObject(name)
                self.assertTrue(obj.Mesh.isSolid())
                self.assertEqual(obj.HalfVolume.Value, volume)
                self.assertEqual(report_of(obj)["volumes_mm3"][f"half_{obj.Half}"], volume)
                self.assertIn("ReadOnly", obj.getEditorMode("MoldReport"))

    def test_opening_offsets_move_each_half_along_its_removal_direction(self):
        result = two_piece_mold(self.add_figurine_mesh(placed=False), plane=FIGURINE_PLANE)
        offsets = result.opening_offsets(0.5)
        thickness = float(result.mold.block_size[2])
        np.testing.assert_allclose(offsets[1], 0.5 * thickness * result.mold.state.direction_1)
        np.testing.assert_allclose(offsets[2], 0.5 * thickness * result.mold.state.direction_2)


class MoldOfSolidTest(MoldCase):
    def test_figurine_solid_with_its_plane_matches_the_kernel_and_the_mesh(self):
        source = self.add_figurine_solid()
        self.doc.recompute()
        calls = []
        group, half_1, half_2 = make_two_piece_mold(
            self.doc, source, MoldBox(), plane=FIGURINE_PLANE, progress=lambda *call: calls.append(call)
        )
        mold, _ = kernel_mold(*figurine(), FIGURINE_PLANE)
        self.assert_mold(group, (half_1, half_2), source, (mold.half_1, mold.half_2), 0.0)
        self.assertEqual(report_of(half_1)["faces"], len(figurine()[1]))
        done = [call[0] for call in calls]
        self.assertEqual(done, sorted(done), "progress went backwards")
        self.assertEqual(done[-1], PROGRESS_TOTAL)
        self.assertEqual({call[1] for call in calls}, {PROGRESS_TOTAL})

    def test_shrinkage_and_two_cavities_reach_the_properties(self):
        source = self.add_figurine_solid()
        self.doc.recompute()
        box = MoldBox(columns=2, shrinkage=2.0, keys=2)
        _, half_1, _ = make_two_piece_mold(self.doc, source, box, plane=FIGURINE_PLANE)
        mold, _ = kernel_mold(*figurine(), FIGURINE_PLANE, box)
        self.assertEqual(half_1.Cavities, 2)
        self.assertEqual(half_1.Keys, 2)
        self.assertAlmostEqual(half_1.CavityVolume.Value / sum(cavity.volume() for cavity in mold.cavities), 1.0, delta=1e-9)
        self.assertAlmostEqual(stored_volume(half_1.Mesh) / mold.half_1.volume(), 1.0, delta=VOLUME_TOLERANCE)
        self.assertEqual(report_of(half_1)["parameters"]["columns"], 2)


class RefusalTest(MoldCase):
    def assert_unchanged(self, before):
        self.assertEqual(self.object_state(), before, "a refused mold left objects in the document")

    def test_a_non_castable_plane_raises_with_energy_and_area_and_adds_nothing(self):
        source = self.add_figurine_mesh(placed=False)
        self.doc.recompute()
        before = self.object_state()
        with self.assertRaises(MoldNotCastableError) as caught:
            make_two_piece_mold(self.doc, source, MoldBox(), plane=NOT_CASTABLE_PLANE)
        error = caught.exception
        self.assertIsInstance(error, NotCastableError)
        self.assertIsInstance(error, ValueError)
        vertices, faces = figurine()
        expected = best_state(vertices, faces, NOT_CASTABLE_PLANE)
        self.assertAlmostEqual(error.energy, expected.energy, delta=1e-6 * expected.energy)
        self.assertGreater(error.energy, 1.0)
        self.assertAlmostEqual(error.violating_area_fraction, expected.violating_area_fraction, delta=1e-6)
        self.assertGreater(error.faces, 0)
        message = str(error)
        self.assertIn(source.Label, message)
        self.assertIn(f"energy {error.energy:.6g} mm", message)
        self.assertIn(f"{100 * error.violating_area_fraction:.2f} % of the area", message)
        self.assertIn("nothing created", message)
        self.assert_unchanged(before)

    def test_a_bad_parameter_raises_parameter_error_naming_it(self):
        with self.assertRaises(ParameterError) as caught:
            MoldBox(wall=0.0)
        self.assertEqual(caught.exception.name, "wall")
        self.assertIn("wall", str(caught.exception))
        source = self.add_figurine_mesh(placed=False)
        before = self.object_state()
        with self.assertRaises(ParameterError) as caught:  # fits the rules of MoldBox, not this block: 2 slits of 50 mm a face
            make_two_piece_mold(self.doc, source, MoldBox(slits=4, slit_length=50.0), plane=FIGURINE_PLANE)
        self.assertEqual(caught.exception.name, "slit_length")
        self.assertIn("slit_length", str(caught.exception))
        self.assert_unchanged(before)

    def test_a_malformed_plane_or_direction_is_refused_by_name(self):
        source = self.add_figurine_mesh(placed=False)
        before = self.object_state()
        with self.assertRaisesRegex(ValueError, "^plane = "):
            make_two_piece_mold(self.doc, source, plane=(0.0, 0.0, 1.0))
        with self.assertRaisesRegex(ValueError, "^up = "):
            make_two_piece_mold(self.doc, source, plane=FIGURINE_PLANE, up=(0.0, float("nan"), 1.0))
        self.assert_unchanged(before)

    def test_an_open_mesh_is_refused_as_a_source(self):
        source = self.doc.addObject("Mesh::Feature", "Open")
        mesh = figurine_mesh()
        mesh.removeFacets([0])
        source.Mesh = mesh
        before = self.object_state()
        with self.assertRaisesRegex(SourceError, "not closed"):
            make_two_piece_mold(self.doc, source, plane=FIGURINE_PLANE)
        self.assert_unchanged(before)

    def test_a_demolding_proof_with_interference_adds_nothing(self):
        source = self.add_figurine_mesh(placed=False)
        before = self.object_state()
        locked = RemovalProof(np.array([0.0, 0.0, 1.0]), travel=30.0, swept=0.5, unswept=0.0)
        clear = RemovalProof(np.array([0.0, 0.0, -1.0]), travel=30.0, swept=0.0, unswept=0.0)

        def proof(mold):  # a failed proof injected: the feature must add nothing
            return {"half_1_off_casting": locked, "half_2_off_casting": clear, "half_1_off_half_2": clear, "half_2_off_half_1": clear}

        with mock.patch.object(mold_pipeline, "mold_demolding", proof):
            with self.assertRaisesRegex(DemoldingError, r"half_1_off_casting: up to 0\.5 mm"):
                make_two_piece_mold(self.doc, source, plane=FIGURINE_PLANE)
        self.assert_unchanged(before)

    def test_a_failure_while_adding_removes_what_was_added(self):
        source = self.add_figurine_mesh(placed=False)
        result = two_piece_mold(source, plane=FIGURINE_PLANE)
        before = self.object_state()
        original = mold_box_feature.write_report

        def fail_on_half_2(obj, result, half):
            if half == 2:
                raise RuntimeError("simulated failure")
            original(obj, result, half)

        with mock.patch.object(mold_box_feature, "write_report", fail_on_half_2):
            with self.assertRaisesRegex(RuntimeError, "simulated"):
                add_mold_objects(self.doc, result)
        self.assert_unchanged(before)

    def test_a_mold_half_is_no_source_for_another_mold(self):
        source = self.add_figurine_mesh(placed=False)
        _, half_1, _ = make_two_piece_mold(self.doc, source, plane=FIGURINE_PLANE)
        self.assertTrue(mold_box_feature.can_make_mold(source))
        self.assertFalse(mold_box_feature.can_make_mold(half_1))
