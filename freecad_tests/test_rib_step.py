"""Round trip of issue 8: the reinforced shell's STEP, as ``fabkernel ribs`` writes it, opened by a real FreeCAD.

The kernel builds the optimized shelf (thesis 003 Fig. 3.24) as a B-rep and
writes it with :func:`kernel.reinforcement.brep.write_step`; FreeCAD must read it back,
by ``Part.read`` and by ``Import.insert`` (File > Import), as one valid
solid of the kernel's volume.
"""

from __future__ import annotations

import os
import tempfile

import Import
import Part
from freecad_case import FreshDocumentCase

from kernel.reinforcement.brep import rib_solid_brep, write_step
from kernel.reinforcement.pipeline import reinforce
from kernel.samples.shells import shelf

SAMPLE_RESOLUTION = 0.5
"""The shelf at half the thesis's triangle count (1,224 triangles): the same layout, in a quarter of the time."""
VOLUME_TOLERANCE = 1e-6
"""Relative: the issue's round-trip bound (STEP keeps 15 significant digits)."""
MIN_FEATURE = 0.8
"""mm: a printer's smallest wall, so that the second file holds raised ribs too."""


class RibStepRoundTripTest(FreshDocumentCase):
    @classmethod
    def setUpClass(cls):
        problem = shelf(resolution=SAMPLE_RESOLUTION)
        reinforcement = reinforce(problem)
        cls.folder = tempfile.TemporaryDirectory()
        cls.files = {}
        for min_feature in (0.0, MIN_FEATURE):
            brep = rib_solid_brep(problem, reinforcement.network, reinforcement.design, min_feature=min_feature)
            path = write_step(brep, os.path.join(cls.folder.name, f"shelf_ribs_{min_feature:g}.step"))
            cls.files[min_feature] = (str(path), brep.volume, len(brep.streams))

    @classmethod
    def tearDownClass(cls):
        cls.folder.cleanup()

    def assert_one_valid_solid(self, shape, volume, what):
        self.assertEqual(len(shape.Solids), 1, what)
        self.assertTrue(shape.Solids[0].isValid(), what)
        self.assertTrue(shape.Solids[0].isClosed(), what)
        self.assertAlmostEqual(shape.Volume / volume, 1.0, delta=VOLUME_TOLERANCE, msg=what)

    def test_part_read_gives_one_valid_solid_of_the_kernels_volume(self):
        for min_feature, (path, volume, ribs) in self.files.items():
            self.assertGreater(ribs, 0)
            self.assert_one_valid_solid(Part.read(path), volume, f"min_feature {min_feature} mm")

    def test_import_insert_adds_that_one_solid_to_the_document(self):
        """Whatever the user's import mode (a Part container or a plain feature), the file adds one solid."""
        for min_feature, (path, volume, _) in self.files.items():
            before = {obj.Name for obj in self.doc.Objects}
            Import.insert(path, self.doc.Name)
            self.doc.recompute()
            added = [obj for obj in self.doc.Objects if obj.Name not in before]
            top = [obj for obj in added if not any(parent in added for parent in obj.InList)]
            shape = Part.makeCompound([Part.getShape(obj) for obj in top])
            what = f"min_feature {min_feature} mm: {[(obj.Name, obj.TypeId) for obj in added]}"
            self.assertTrue(all(obj.isValid() for obj in added), what)
            self.assert_one_valid_solid(shape, volume, what)
