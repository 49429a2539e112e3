"""A unittest case with a fresh FreeCAD document per test."""

from __future__ import annotations

import unittest

import FreeCAD


class FreshDocumentCase(unittest.TestCase):
    """Opens a new document before each test and closes it after."""

    def setUp(self):
        self.doc = FreeCAD.newDocument(self.id().rsplit(".", 1)[-1][:40])

    def tearDown(self):
        FreeCAD.closeDocument(self.doc.Name)

    def recompute(self, *objects):
        """Recompute the document; return the objects' states."""
        self.doc.recompute()
        return [obj.State for obj in objects]

    def add_box(self, name, length, width, height, base):
        """A Part::Box of the given sizes (mm) at ``base`` (x, y, z)."""
        box = self.doc.addObject("Part::Box", name)
        box.Length, box.Width, box.Height = length, width, height
        box.Placement.Base = FreeCAD.Vector(*base)
        return box
